//! The run loop, in LAMMPS Verlet order: initial integrate → neighbour check/rebuild →
//! forces and torques → thermostat → final integrate → observers (thermo, dump, checkpoint).
//!
//! Stop reasons are typed; a non-finite or exploding state stops the run with the step and
//! particle id, leaving the last good checkpoint in place. Every file in the output folder
//! is either appended row by row with flushes (curves, trajectory) or written atomically.

use crate::analysis::{self, Thermo};
use crate::dlvo::calibrate::RadialParams;
use crate::dlvo::DomainPair;
use crate::error::{Error, Result};
use crate::integrate::{final_integrate, initial_integrate, Langevin, Rotation};
use crate::interaction::clay::{Clay, ClayParams, ClaySite};
use crate::interaction::friction::{carry_history, Friction, FrictionLaw, FrictionStep, History, TraceRecord};
use crate::interaction::gay_berne::{GayBerne, GbPairCoeff, GbSite, GbType};
use crate::interaction::{compute_forces, ForceWork, PairSums};
use crate::io::checkpoint::{self, Checkpoint};
use crate::io::config::{Config, InteractionConfig, InteractionKind, LoadedConfig, ThermostatKind};
use crate::io::dump::DumpWriter;
use crate::io::provenance::Provenance;
use crate::io::thermo::ThermoWriter;
use crate::io::{lammps_data, write_atomic};
use crate::math::DVec3;
use crate::neighbor::NeighborList;
use crate::protocol::prepare;
use crate::system::{Species, System};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The interaction chosen by the configuration; the force loop is monomorphised per variant.
pub enum Model {
    /// LAMMPS-compatible Gay-Berne
    GayBerne {
        /// the potential
        pot: GayBerne,
        /// force-loop buffers
        work: ForceWork<GbSite>,
    },
    /// the three-domain clay potential
    Clay {
        /// the potential (boxed: its parameter tables make it much larger than the others)
        pot: Box<Clay>,
        /// force-loop buffers
        work: ForceWork<ClaySite>,
    },
}

/// The clay potential from resolved `[interaction]` tables (validated beforehand).
pub fn clay_from_config(c: &InteractionConfig, species: &[Species]) -> Result<Clay> {
    for (t, s) in species.iter().enumerate() {
        if !(s.radii.z < s.radii.x && s.radii.z < s.radii.y) {
            return Err(Error::Unsupported(format!(
                "type {}: the clay potential needs platelets whose thin axis is body z (radii {} {} {})",
                t + 1,
                s.radii.x,
                s.radii.y,
                s.radii.z
            )));
        }
    }
    let mut radial = [RadialParams { gamma_sb: 0.0, sigma: 1.0, c12: 0.0, c6: 0.0, c3: 0.0, h_th: 0.0, a_q: 0.0, b_q: 0.0, c_q: 0.0 }; 6];
    for d in &c.domain_pair {
        let dp = DomainPair::from_label(&d.pair).expect("validated label");
        let k = DomainPair::ALL.iter().position(|&q| q == dp).expect("listed");
        radial[k] = d.radial();
    }
    let wells = c.wells.clone().unwrap_or_default();
    let params = ClayParams {
        upsilon: c.upsilon.expect("validated"),
        mu: c.mu.expect("validated"),
        a_exp: c.a_exp.expect("validated"),
        cutoff: c.cutoff.expect("validated"),
        face_wells: DVec3::from_array(wells.si),
        radial,
        forces: c.forces.unwrap_or_default(),
        gap: c.gap.unwrap_or_default(),
        h_assoc: c.h_assoc.unwrap_or(0.02),
    };
    let radii: Vec<DVec3> = species.iter().map(|s| s.radii).collect();
    Ok(Clay::new(params, &radii))
}

impl Model {
    /// Build the interaction for the given species from `[interaction]`.
    pub fn from_config(c: &InteractionConfig, species: &[Species]) -> Result<Model> {
        match c.kind {
            InteractionKind::GayBerne => {
                let nt = species.len();
                let bad = |m: String| Error::ConfigInvalid {
                    path: "interaction".into(),
                    problems: vec![crate::error::ConfigProblem { path: "interaction.coeff".into(), value: "…".into(), allowed: m }],
                };
                let mut table: Vec<Option<GbPairCoeff>> = vec![None; nt * nt];
                let mut wells: Vec<Option<DVec3>> = vec![None; nt];
                for cf in &c.coeff {
                    let (i, j) = (cf.types[0] as usize, cf.types[1] as usize);
                    if i > nt || j > nt {
                        return Err(bad(format!("types {:?}: the system has {nt} type(s)", cf.types)));
                    }
                    let v = GbPairCoeff { epsilon: cf.epsilon, sigma: cf.sigma };
                    table[(i - 1) * nt + (j - 1)] = Some(v);
                    table[(j - 1) * nt + (i - 1)] = Some(v);
                    wells[i - 1] = Some(DVec3::from_array(cf.well_i));
                    wells[j - 1] = Some(DVec3::from_array(cf.well_j));
                }
                // missing I≠J pairs: geometric mixing as LAMMPS (pair_modify mix geometric)
                for i in 0..nt {
                    for j in 0..nt {
                        if table[i * nt + j].is_none() {
                            match (table[i * nt + i], table[j * nt + j]) {
                                (Some(a), Some(b)) => {
                                    table[i * nt + j] =
                                        Some(GbPairCoeff { epsilon: (a.epsilon * b.epsilon).sqrt(), sigma: (a.sigma * b.sigma).sqrt() })
                                }
                                _ => {
                                    return Err(bad(format!("no coefficients for types [{}, {}] and none to mix them from", i + 1, j + 1)))
                                }
                            }
                        }
                    }
                }
                let types: Vec<GbType> = species
                    .iter()
                    .enumerate()
                    .map(|(t, s)| {
                        wells[t]
                            .map(|w| GbType { radii: s.radii, wells: w })
                            .ok_or_else(|| bad(format!("type {} has no well depths", t + 1)))
                    })
                    .collect::<Result<_>>()?;
                let coeff = table.into_iter().map(|c| c.expect("filled")).collect();
                let pot = GayBerne::new(
                    c.gamma.expect("validated"),
                    c.upsilon.expect("validated"),
                    c.mu.expect("validated"),
                    c.cutoff.expect("validated"),
                    &types,
                    coeff,
                )?;
                Ok(Model::GayBerne { pot, work: ForceWork::default() })
            }
            InteractionKind::Clay => Ok(Model::Clay { pot: Box::new(clay_from_config(c, species)?), work: ForceWork::default() }),
        }
    }

    /// Largest centre–centre cut-off (µm).
    pub fn cutoff(&self) -> f64 {
        match self {
            Model::GayBerne { pot, .. } => pot.cutoff_distance(),
            Model::Clay { pot, .. } => pot.params().cutoff,
        }
    }

    /// Pair forces and torques into the system, with friction when given.
    pub fn compute(
        &mut self,
        sys: &mut System,
        nl: &NeighborList,
        friction: Option<(&FrictionStep<'_>, &mut [History], &mut [u32])>,
    ) -> PairSums {
        match self {
            Model::GayBerne { pot, work } => compute_forces(pot, sys, nl, work, friction),
            Model::Clay { pot, work } => compute_forces(&**pot, sys, nl, work, friction),
        }
    }

    /// Warnings about settings that are allowed but risky (time step against the stiffest
    /// core, SPEC §6.3: Δt ≤ (2π/50) √(m_red / k_max), m_red = m/2).
    pub fn warnings(&self, species: &[Species], dt: f64) -> Vec<String> {
        let mut w = Vec::new();
        if let Model::Clay { pot, .. } = self {
            let p = pot.params();
            let (k, pair) = p.radial.iter().zip(DomainPair::ALL).map(|(r, d)| (2.0 * r.a_q, d)).fold((0.0, DomainPair::AfAf), |a, b| {
                if b.0 > a.0 {
                    b
                } else {
                    a
                }
            });
            let m = species.iter().map(|s| s.mass).fold(f64::INFINITY, f64::min);
            if k > 0.0 {
                let dt_max = std::f64::consts::TAU / 50.0 * (0.5 * m / k).sqrt();
                if dt > dt_max {
                    w.push(format!(
                        "integrator.timestep = {dt} µs exceeds (2π/50)√(m_red/k_core) = {dt_max:.3e} µs for the stiffest core ({} k = {:.3e} N/m, SPEC §6.3): the run may blow up",
                        pair.label(),
                        k * crate::units::STIFFNESS_N_PER_M
                    ));
                }
            }
        }
        w
    }
}

/// A system with its interaction, neighbour list and integrator settings.
pub struct Simulation {
    /// the state
    pub system: System,
    /// the interaction
    pub model: Model,
    /// the Verlet list
    pub nl: NeighborList,
    /// time step (µs)
    pub dt: f64,
    /// rotation scheme
    pub rotation: Rotation,
    /// thermostat, when on
    pub thermostat: Option<Langevin>,
    /// totals of the last force evaluation
    pub last: PairSums,
    /// energy removed by the thermostat/damping so far, −∫ F_L·v dt (1e-15 J)
    pub w_damping: f64,
    /// friction model, when on
    pub friction: Option<Friction>,
    /// friction history, aligned with the neighbour list's pairs
    pub history: Vec<History>,
    /// energy dissipated by friction so far (1e-15 J)
    pub w_friction: f64,
    /// work done on the system by the box, −∫ σ dV (1e-15 J); zero while the box is fixed
    pub w_box: f64,
    /// box strain rate (1/µs), used by `affine_slip`
    pub strain_rate: DVec3,
    kinematics: Vec<(DVec3, DVec3)>,
    /// active contacts per row of the neighbour list (derived from `history`)
    row_contacts: Vec<u32>,
    setup_done: bool,
    /// prescribed motions
    pub motions: Vec<Motion>,
    /// box control, when on
    pub servo: Option<crate::control::StressServo>,
    /// inertial number of the last box step
    pub inertial_number: f64,
    /// Σ_k |F_k| of the interparticle forces (pair + friction) of the last evaluation, with
    /// box control on (the numerator of the unbalanced-force ratio, SPEC §7.4); else 0
    pub unbalanced: f64,
    /// traced particle (index) and its contact in the last force evaluation
    trace: Option<(usize, std::sync::Mutex<Option<TraceRecord>>)>,
}

/// A resolved `[[motion]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// particle indices
    pub idx: Vec<usize>,
    /// prescribed components
    pub prescribe: [bool; 3],
    /// orientation held fixed
    pub fix_orientation: bool,
    /// force added to the free components
    pub add_force: DVec3,
    /// (velocity, end time) of each segment
    pub segments: Vec<(DVec3, f64)>,
}

impl Motion {
    /// Prescribed velocity at time t (zero after the last segment).
    pub fn velocity_at(&self, t: f64) -> DVec3 {
        self.segments.iter().find(|(_, end)| t < *end).map_or(DVec3::ZERO, |(v, _)| *v)
    }
}

fn motions_from_config(config: &Config, sys: &System) -> Result<Vec<Motion>> {
    let index: std::collections::HashMap<u64, usize> = sys.particles.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    config
        .motion
        .iter()
        .enumerate()
        .map(|(n, m)| {
            let idx = m
                .ids
                .iter()
                .map(|id| {
                    index.get(id).copied().ok_or_else(|| Error::ConfigInvalid {
                        path: "motion".into(),
                        problems: vec![crate::error::ConfigProblem {
                            path: format!("motion[{n}].ids"),
                            value: id.to_string(),
                            allowed: "no particle has this id".into(),
                        }],
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            let mut end = 0.0;
            let segments = m
                .segment
                .iter()
                .map(|s| {
                    end += s.duration;
                    (DVec3::from_array(s.velocity), end)
                })
                .collect();
            let has = |c: &str| m.prescribe.iter().any(|p| p == c);
            Ok(Motion {
                idx,
                prescribe: [has("x"), has("y"), has("z")],
                fix_orientation: m.fix_orientation,
                add_force: DVec3::from_array(m.add_force),
                segments,
            })
        })
        .collect()
}

/// The friction model of a configuration (`[friction]`), checked against the clay gap cut-off.
pub fn friction_from_config(config: &Config, species: &[Species]) -> Result<Option<Friction>> {
    friction_from(config.friction.as_ref(), config, species)
}

/// The friction model of a `[friction]` table (or a stage's override).
pub fn friction_from(f: Option<&crate::io::config::FrictionConfig>, config: &Config, species: &[Species]) -> Result<Option<Friction>> {
    let Some(f) = f else { return Ok(None) };
    let nt = species.len();
    let base = FrictionLaw { mu: f.mu, h_f: f.h_f, k_t: f.k_t, gamma_t: f.gamma_t };
    let mut laws = vec![base; nt * nt];
    let bad = |path: String, value: String, allowed: String| Error::ConfigInvalid {
        path: "friction".into(),
        problems: vec![crate::error::ConfigProblem { path, value, allowed }],
    };
    for (n, p) in f.pair.iter().enumerate() {
        let (i, j) = (p.types[0] as usize, p.types[1] as usize);
        if i > nt || j > nt {
            return Err(bad(format!("friction.pair[{n}].types"), format!("{:?}", p.types), format!("the system has {nt} type(s)")));
        }
        let mut l = base;
        l.mu = p.mu.unwrap_or(l.mu);
        l.h_f = p.h_f.unwrap_or(l.h_f);
        l.k_t = p.k_t.unwrap_or(l.k_t);
        l.gamma_t = p.gamma_t.unwrap_or(l.gamma_t);
        laws[(i - 1) * nt + (j - 1)] = l;
        laws[(j - 1) * nt + (i - 1)] = l;
    }
    // friction needs h_f ≤ the gap cut-off r_c − (a_i + b_i + a_j + b_j)/2 (SPEC §2.7)
    if let Some(cut) = config.interaction.cutoff {
        for i in 0..nt {
            for j in 0..nt {
                let gap_cut = cut - 0.5 * (species[i].radii.x + species[i].radii.y + species[j].radii.x + species[j].radii.y);
                let h_f = laws[i * nt + j].h_f;
                if h_f > gap_cut + 1e-12 {
                    return Err(bad(
                        "friction.h_f".into(),
                        h_f.to_string(),
                        format!(
                            "must not exceed the gap cut-off r_c − d_e = {gap_cut} µm of types [{}, {}]; raise interaction.cutoff",
                            i + 1,
                            j + 1
                        ),
                    ));
                }
            }
        }
    }
    let m_eff = (0..nt * nt).map(|k| {
        let (mi, mj) = (species[k / nt].mass, species[k % nt].mass);
        mi * mj / (mi + mj)
    });
    Ok(Some(Friction {
        laws,
        ntypes: nt,
        update: f.tangent_update,
        affine_slip: f.affine_slip,
        contact_point: f.contact_point,
        m_eff: m_eff.collect(),
    }))
}

/// Build the initial system of a configuration (data file or lattice, then velocities).
pub fn initial_system(lc: &LoadedConfig) -> Result<System> {
    let c = &lc.config;
    if let Some(dir) = lc.from_path() {
        // branch from the end state of another run (its clock restarts at 0)
        if !dir.join(files::CHECKPOINT).is_file() {
            return Err(Error::Protocol(format!("stage[0].from = {}: no run there (no {})", dir.display(), files::CHECKPOINT)));
        }
        let ck = checkpoint::read(&dir.join(files::CHECKPOINT))?;
        if !run_complete(&dir)? {
            return Err(Error::Protocol(format!(
                "stage[0].from = {}: that run has not finished; finish it (claymd resume) before branching from it",
                dir.display()
            )));
        }
        let mut sys = ck.system;
        sys.step = 0;
        sys.time = 0.0;
        return Ok(sys);
    }
    let mut sys = if let Some(path) = lc.data_path() {
        lammps_data::read(&path)?
    } else {
        let l = c.system.lattice.as_ref().expect("validated: lattice or data");
        let radii = 0.5 * DVec3::from_array(l.diameters);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(l.seed);
        prepare::lattice(l.n, l.spacing, Species::new(radii, l.density), l.orientation, &mut rng)
    };
    if let Some(v) = &c.system.velocity {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(v.seed);
        prepare::assign_velocities(&mut sys, v.temperature, &mut rng);
    }
    Ok(sys)
}

impl Simulation {
    /// A simulation of `system` with the settings of `config` (no forces computed yet).
    pub fn new(config: &Config, system: System) -> Result<Self> {
        let model = Model::from_config(&config.interaction, &system.species)?;
        let friction = friction_from_config(config, &system.species)?;
        let motions = motions_from_config(config, &system)?;
        let servo = config.control.as_ref().map(|k| {
            // the inertial number uses the largest diameter and the smallest mass
            let d = system.species.iter().map(|s| 2.0 * s.radii.max_element()).fold(0.0, f64::max);
            let m = system.species.iter().map(|s| s.mass).fold(f64::INFINITY, f64::min);
            crate::control::StressServo {
                mode: k.mode,
                target: k.target_kpa,
                inertial_number: k.inertial_number,
                max_strain_per_step: k.max_strain_per_step,
                stress_floor: k.stress_floor_kpa,
                diameter: d,
                mass: m,
                band: k.proportional_band,
            }
        });
        let trace = match &config.output.trace {
            Some(t) => Some((
                system.particles.id.iter().position(|&id| id == t.id).ok_or_else(|| Error::ConfigInvalid {
                    path: "output.trace".into(),
                    problems: vec![crate::error::ConfigProblem {
                        path: "output.trace.id".into(),
                        value: t.id.to_string(),
                        allowed: "no particle has this id".into(),
                    }],
                })?,
                std::sync::Mutex::new(None),
            )),
            None => None,
        };
        let nl = NeighborList::new(model.cutoff(), config.neighbor.skin);
        let t = &config.thermostat;
        let thermostat = (t.kind == ThermostatKind::Langevin).then_some(Langevin {
            temperature: t.temperature,
            damp_trans: t.damp_trans,
            damp_rot: t.damp_rot,
            random: t.random,
            seed: t.seed,
        });
        Ok(Simulation {
            system,
            model,
            nl,
            dt: config.integrator.timestep,
            rotation: config.integrator.rotation,
            thermostat,
            last: PairSums::default(),
            w_damping: 0.0,
            friction,
            history: Vec::new(),
            w_friction: 0.0,
            w_box: 0.0,
            strain_rate: DVec3::ZERO,
            kinematics: Vec::new(),
            row_contacts: Vec::new(),
            setup_done: false,
            motions,
            trace,
            servo,
            inertial_number: 0.0,
            unbalanced: 0.0,
        })
    }

    /// Set up a fresh run: build the list, reject overlaps, compute the step-0 forces.
    pub fn setup(&mut self) -> Result<()> {
        self.nl.build(&mut self.system)?;
        prepare::check_overlaps(&self.system, &self.nl)?;
        if self.friction.is_some() {
            self.history = vec![History::default(); self.nl.pairs()];
            self.count_row_contacts();
        }
        self.forces();
        self.motion_velocities();
        self.check_state()
    }

    fn forces(&mut self) {
        let increment = self.setup_done;
        self.setup_done = true;
        match &self.friction {
            Some(fr) => {
                let sys = &self.system;
                self.kinematics.resize(sys.len(), (DVec3::ZERO, DVec3::ZERO));
                self.kinematics.par_iter_mut().enumerate().with_min_len(2048).for_each(|(k, w)| *w = (sys.particles.v[k], sys.omega(k)));
                if let Some((_, rec)) = &self.trace {
                    *rec.lock().expect("trace lock") = None;
                }
                let trace = self.trace.as_ref().map(|(k, rec)| (*k, rec));
                let fs = FrictionStep {
                    friction: fr,
                    kinematics: &self.kinematics,
                    strain_rate: self.strain_rate,
                    dt: self.dt,
                    increment,
                    trace,
                };
                self.last = self.model.compute(&mut self.system, &self.nl, Some((&fs, &mut self.history, &mut self.row_contacts)));
                self.w_friction += self.last.friction.dissipated;
            }
            None => self.last = self.model.compute(&mut self.system, &self.nl, None),
        }
        if self.servo.is_some() {
            self.unbalanced = analysis::norm_sum(&self.system.particles.f);
        }
        if let Some(th) = &self.thermostat {
            self.w_damping -= th.apply(&mut self.system, self.dt) * self.dt;
        }
        self.motion_forces();
    }

    /// Prescribed motion, force part: discard the forces of prescribed components (fix
    /// setforce), add the constant force to the free ones (fix addforce), zero the torque of
    /// fixed orientations.
    fn motion_forces(&mut self) {
        let p = &mut self.system.particles;
        for m in &self.motions {
            for &k in &m.idx {
                for a in 0..3 {
                    if m.prescribe[a] {
                        p.f[k][a] = 0.0;
                    } else {
                        p.f[k][a] += m.add_force[a];
                    }
                }
                if m.fix_orientation {
                    p.torque[k] = DVec3::ZERO;
                }
            }
        }
    }

    /// Prescribed motion, velocity part: set the prescribed components for the coming drift
    /// (the segment containing t + Δt/2) and hold fixed orientations at rest.
    fn motion_velocities(&mut self) {
        let t = self.system.time + 0.5 * self.dt;
        let p = &mut self.system.particles;
        for m in &self.motions {
            let v = m.velocity_at(t);
            for &k in &m.idx {
                for a in 0..3 {
                    if m.prescribe[a] {
                        p.v[k][a] = v[a];
                    }
                }
                if m.fix_orientation {
                    p.angmom[k] = DVec3::ZERO;
                }
            }
        }
    }

    /// The traced contact of the last force evaluation.
    pub fn trace_record(&self) -> Option<TraceRecord> {
        self.trace.as_ref().and_then(|(_, r)| *r.lock().expect("trace lock"))
    }

    /// Index of the traced particle.
    pub fn trace_index(&self) -> Option<usize> {
        self.trace.as_ref().map(|(k, _)| *k)
    }

    /// Rebuild the neighbour list, carrying the friction history over.
    fn rebuild(&mut self) -> Result<()> {
        if self.friction.is_some() {
            let (start, partner) = (std::mem::take(&mut self.nl.start), std::mem::take(&mut self.nl.partner));
            self.nl.build(&mut self.system)?;
            self.history = carry_history(&start, &partner, &self.history, &self.nl.start, &self.nl.partner);
            self.count_row_contacts();
            Ok(())
        } else {
            self.nl.build(&mut self.system)
        }
    }

    /// Replace the friction model (stages switch it), keeping the history of a model that stays on.
    pub fn set_friction(&mut self, friction: Option<Friction>) {
        match &friction {
            Some(_) if self.history.len() != self.nl.pairs() => {
                self.history = vec![History::default(); self.nl.pairs()];
                self.count_row_contacts();
            }
            Some(_) => {}
            None => {
                // erasing the springs dissipates their energy
                if let Some(old) = &self.friction {
                    for (k, h) in self.history.iter().enumerate().filter(|(_, h)| h.active) {
                        let (i, j) = (self.nl.first[k], self.nl.partner[k]);
                        let law = old.law(self.system.particles.kind[i as usize], self.system.particles.kind[j as usize]);
                        self.w_friction += 0.5 * law.k_t * h.xi.length_squared();
                    }
                }
                self.history.clear();
                self.row_contacts.clear();
            }
        }
        self.friction = friction;
    }

    /// Rebuild the neighbour list now (carrying the friction history), whatever the skin says.
    pub fn rebuild_now(&mut self) -> Result<()> {
        self.rebuild()
    }

    /// Active contacts as (i, j, ξ), in list order (for checkpoints).
    pub fn contacts(&self) -> Vec<(u32, u32, DVec3)> {
        self.history.iter().enumerate().filter(|(_, h)| h.active).map(|(k, h)| (self.nl.first[k], self.nl.partner[k], h.xi)).collect()
    }

    /// Restore the history from (i, j, ξ) after the list was restored.
    pub fn restore_contacts(&mut self, contacts: &[(u32, u32, DVec3)]) {
        if self.friction.is_none() {
            return;
        }
        let n = self.system.len();
        let mut start = vec![0u32; n + 1];
        for &(i, _, _) in contacts {
            start[i as usize + 1] += 1;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        let partner: Vec<u32> = contacts.iter().map(|c| c.1).collect();
        let old: Vec<History> = contacts.iter().map(|c| History { xi: c.2, active: true }).collect();
        self.history = carry_history(&start, &partner, &old, &self.nl.start, &self.nl.partner);
        self.count_row_contacts();
        self.setup_done = true;
    }

    fn count_row_contacts(&mut self) {
        let n = self.system.len();
        self.row_contacts.clear();
        self.row_contacts.resize(n, 0);
        for i in 0..n {
            self.row_contacts[i] =
                self.history[self.nl.start[i] as usize..self.nl.start[i + 1] as usize].iter().filter(|h| h.active).count() as u32;
        }
    }

    /// Advance one step.
    pub fn step(&mut self) -> Result<()> {
        self.system.step += 1;
        self.system.time = self.system.step as f64 * self.dt;
        initial_integrate(&mut self.system, self.dt, self.rotation);
        self.box_step()?;
        if self.nl.needs_rebuild(&self.system) {
            self.rebuild()?;
        }
        self.forces();
        final_integrate(&mut self.system, self.dt);
        self.motion_velocities();
        self.check_state()
    }

    /// Strain the box as the servo asks (stress of the last force evaluation), remapping
    /// positions affinely, and book the box work −Σ_a W_aa ε̇_a Δt (configurational virial).
    fn box_step(&mut self) -> Result<()> {
        let Some(servo) = &self.servo else { return Ok(()) };
        let w = self.last.virial;
        let s = servo.step(self.stress_diag(), self.dt);
        self.strain_rate = s.strain_rate;
        self.inertial_number = s.inertial_number;
        if s.strain_rate == DVec3::ZERO {
            return Ok(());
        }
        self.w_box -= (w[0] * s.strain_rate.x + w[4] * s.strain_rate.y + w[8] * s.strain_rate.z) * self.dt;
        let new_len = self.system.domain.len * (DVec3::ONE + s.strain_rate * self.dt);
        let mut x = std::mem::take(&mut self.system.particles.x);
        self.system.domain.deform(new_len, &mut x);
        self.system.particles.x = x;
        self.nl.check_box(&self.system.domain)
    }

    /// Diagonal of the stress tensor (kinetic + configurational, kPa) of the last force
    /// evaluation: what the servo and the stage criteria read, without the rest of [`Thermo`].
    pub fn stress_diag(&self) -> DVec3 {
        self.stress_diag_and_kinetic().0
    }

    /// The stress diagonal and the kinetic energy, translational + rotational (peculiar
    /// velocities; 1e-15 J), from one pass over the particles.
    pub fn stress_diag_and_kinetic(&self) -> (DVec3, f64) {
        let vol = self.system.domain.volume();
        let (kt, kr, kin) = analysis::kinetic(&self.system);
        let w = self.last.virial;
        (DVec3::new((kin[0] + w[0]) / vol, (kin[4] + w[4]) / vol, (kin[8] + w[8]) / vol), kt + kr)
    }

    /// Observables of the current step, with the energy ledger.
    pub fn thermo(&self) -> Thermo {
        let mut t = analysis::measure(&self.system, &self.last);
        t.w_friction = self.w_friction;
        t.w_damping = self.w_damping;
        t.w_box = self.w_box;
        t.inertial_number = self.inertial_number;
        t
    }

    /// Detect a blow-up: any non-finite coordinate, velocity, force or torque, or a particle
    /// moving more than a quarter of the smallest box length in one step.
    fn check_state(&self) -> Result<()> {
        let p = &self.system.particles;
        let limit = 0.25 * self.system.domain.len.min_element();
        let dt = self.dt;
        let bad = (0..p.len()).into_par_iter().with_min_len(1024).find_first(|&k| {
            !(p.x[k].is_finite()
                && p.v[k].is_finite()
                && p.f[k].is_finite()
                && p.torque[k].is_finite()
                && p.angmom[k].is_finite()
                && p.q[k].norm_sq().is_finite())
                || p.v[k].length() * dt > limit
        });
        if let Some(k) = bad {
            let what = if !p.x[k].is_finite() {
                format!("has a non-finite position {:?}", p.x[k])
            } else if !p.f[k].is_finite() || !p.torque[k].is_finite() {
                format!("has a non-finite force {:?} / torque {:?}", p.f[k], p.torque[k])
            } else if !p.v[k].is_finite() || !p.angmom[k].is_finite() {
                format!("has a non-finite velocity {:?} / angular momentum {:?}", p.v[k], p.angmom[k])
            } else {
                format!(
                    "moved {:.3} µm in one step (speed {:.3e} µm/µs): the time step is too large or particles overlap",
                    p.v[k].length() * dt,
                    p.v[k].length()
                )
            };
            return Err(Error::Unstable { step: self.system.step, particle: p.id[k], what });
        }
        Ok(())
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// all steps done
    Completed,
    /// interrupted (Ctrl-C); a checkpoint was written
    Interrupted,
}

/// The result of a run.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// why it stopped
    pub reason: StopReason,
    /// the last step
    pub step: u64,
    /// steps done in this invocation
    pub steps_done: u64,
    /// wall time of the loop (s)
    pub wall_s: f64,
    /// observables at the last step
    pub last: Thermo,
}

/// Names of the files in an output folder.
pub mod files {
    /// resolved configuration
    pub const RUN_TOML: &str = "run.toml";
    /// provenance record
    pub const PROVENANCE: &str = "provenance.toml";
    /// thermodynamic curves
    pub const THERMO: &str = "thermo.csv";
    /// trajectory
    pub const DUMP: &str = "dump.lammpstrj";
    /// checkpoint
    pub const CHECKPOINT: &str = "checkpoint.bin";
    /// one row per stage target
    pub const CURVES: &str = "curves.csv";
}

/// Whether the run in `dir` has finished: its checkpoint is at the last step of `run.steps`,
/// or past the last target of its stage schedule. A folder without a checkpoint is not.
pub fn run_complete(dir: &Path) -> Result<bool> {
    let path = dir.join(files::CHECKPOINT);
    if !path.exists() {
        return Ok(false);
    }
    let ck = checkpoint::read(&path)?;
    let lc = LoadedConfig::from_str(&ck.config_toml, &path.display().to_string(), dir, "check", &[])?;
    Ok(match &ck.stage {
        Some(st) if !lc.config.stage.is_empty() => st.target >= flatten_targets(&lc.config).len(),
        _ => ck.system.step >= lc.config.run.steps,
    })
}

/// A run attached to its output folder.
pub struct Driver {
    /// the simulation
    pub sim: Simulation,
    config: Config,
    resolved_toml: String,
    out_dir: PathBuf,
    thermo: ThermoWriter,
    dump: DumpWriter,
    trace: Option<TraceWriter>,
    /// last step of the run
    pub total_steps: u64,
    stages: Option<Stages>,
    /// the last step closed a stage (a dump frame is due)
    stage_ended: bool,
}

/// One target of a schedule.
#[derive(Clone, Debug)]
struct Target {
    stage: usize,
    mode: crate::control::ControlMode,
    target: f64,
    tolerance: f64,
    window: u64,
    max_steps: u64,
    force_ratio: f64,
    ke_ratio: f64,
}

/// Progress through the schedule (part of the checkpoint).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageState {
    /// index of the current target in the flattened schedule
    pub target: usize,
    /// steps spent on it
    pub steps: u64,
    /// per step of the last `window`: (controlled stress, Σ|F_k|, Σ|F_ij|, kinetic energy,
    /// |pair energy|)
    pub window: std::collections::VecDeque<[f64; 5]>,
}

/// Window means of the equilibrium criteria (SPEC §7.4).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Equilibrium {
    /// mean controlled stress (kPa)
    pub stress: f64,
    /// mean Σ_k|F_k| / mean Σ_pairs|F_ij|
    pub force_ratio: f64,
    /// mean kinetic energy / mean |pair energy|
    pub ke_ratio: f64,
}

impl StageState {
    fn means(&self) -> Equilibrium {
        let n = self.window.len().max(1) as f64;
        let mut m = [0.0; 5];
        for w in &self.window {
            for k in 0..5 {
                m[k] += w[k];
            }
        }
        let ratio = |a: f64, b: f64| {
            if b > 0.0 {
                a / b
            } else if a > 0.0 {
                f64::INFINITY
            } else {
                0.0
            }
        };
        Equilibrium { stress: m[0] / n, force_ratio: ratio(m[1], m[2]), ke_ratio: ratio(m[3], m[4]) }
    }
}

struct Stages {
    targets: Vec<Target>,
    state: StageState,
    curves: std::fs::File,
    curves_path: PathBuf,
}

/// Column names of `curves.csv`.
pub const CURVE_COLUMNS: &[&str] = &[
    "stage",
    "target_kpa",
    "sigma_v_kpa",
    "sigma_h_kpa",
    "p_kpa",
    "q_kpa",
    "k0",
    "e",
    "phi_xx",
    "phi_yy",
    "phi_zz",
    "coordination",
    "ff",
    "ef",
    "ee",
    "sliding_fraction",
    "w_friction",
    "inertial_number",
    "steps",
    "converged",
    "pxx",
    "pyy",
    "pzz",
    "pxy",
    "pxz",
    "pyz",
    "phi_xy",
    "phi_xz",
    "phi_yz",
    "phi_1",
    "phi_2",
    "phi_3",
    "sigma_window_kpa",
    "force_ratio",
    "ke_ratio",
    "step",
    "ff_share",
    "ef_share",
    "ee_share",
    "overlap_max_nm",
];

fn flatten_targets(c: &Config) -> Vec<Target> {
    use crate::control::ControlMode;
    use crate::io::config::StageKind;
    let mut out = Vec::new();
    for (n, st) in c.stage.iter().enumerate() {
        let (mode, list) = match st.kind {
            StageKind::Prepare => continue,
            StageKind::Isotropic => (ControlMode::Isotropic, vec![st.p_kpa.expect("validated")]),
            StageKind::Oedometer => (ControlMode::Oedometer, st.targets()),
        };
        for t in list {
            out.push(Target {
                stage: n,
                mode,
                target: t,
                tolerance: st.tolerance,
                window: st.window,
                max_steps: st.max_steps,
                force_ratio: st.force_ratio,
                ke_ratio: st.ke_ratio,
            });
        }
    }
    out
}

impl Stages {
    fn open(dir: &Path, c: &Config, state: StageState) -> Result<Stages> {
        use std::io::Write;
        let path = dir.join(files::CURVES);
        let mut f = std::fs::OpenOptions::new().create(true).append(true).open(&path).map_err(|e| Error::io(&path, e))?;
        if f.metadata().map_err(|e| Error::io(&path, e))?.len() == 0 {
            writeln!(f, "{}", CURVE_COLUMNS.join(",")).map_err(|e| Error::io(&path, e))?;
        }
        Ok(Stages { targets: flatten_targets(c), state, curves: f, curves_path: path })
    }

    fn row(&mut self, t: &Thermo, tg: &Target, converged: bool, eq: &Equilibrium) -> Result<()> {
        use std::io::Write;
        let p = &t.pressure;
        let (sv, sh) = (p.zz, 0.5 * (p.xx + p.yy));
        let mut l = format!("{}", tg.stage + 1);
        let vals = [
            tg.target,
            sv,
            sh,
            (p.xx + p.yy + p.zz) / 3.0,
            sv - sh,
            if sv != 0.0 { sh / sv } else { f64::NAN },
            t.void_ratio,
            t.fabric.xx,
            t.fabric.yy,
            t.fabric.zz,
            t.coordination,
            t.assoc[0],
            t.assoc[1],
            t.assoc[2],
            t.sliding_fraction,
            t.w_friction,
            t.inertial_number,
        ];
        for v in vals {
            l.push(',');
            crate::io::fmt_f64(v, &mut l);
        }
        l.push_str(&format!(",{},{}", self.state.steps, u8::from(converged)));
        for v in [
            p.xx,
            p.yy,
            p.zz,
            p.xy,
            p.xz,
            p.yz,
            t.fabric.xy,
            t.fabric.xz,
            t.fabric.yz,
            t.fabric_eig[0],
            t.fabric_eig[1],
            t.fabric_eig[2],
            eq.stress,
            eq.force_ratio,
            eq.ke_ratio,
        ] {
            l.push(',');
            crate::io::fmt_f64(v, &mut l);
        }
        l.push_str(&format!(",{}", t.step));
        // association shares ff/(ff + ef + ee), …: flocculated (edge–face) vs dispersed (face–face)
        let total = t.assoc[0] + t.assoc[1] + t.assoc[2];
        for a in t.assoc {
            l.push(',');
            crate::io::fmt_f64(if total > 0.0 { a / total } else { 0.0 }, &mut l);
        }
        l.push(',');
        crate::io::fmt_f64(t.max_overlap * 1e3, &mut l);
        l.push('\n');
        self.curves.write_all(l.as_bytes()).map_err(|e| Error::io(&self.curves_path, e))
    }
}

/// Appending writer of `[output.trace]` rows.
struct TraceWriter {
    path: PathBuf,
    file: std::fs::File,
    every: u64,
    x0: DVec3,
}

impl TraceWriter {
    fn open(dir: &Path, c: &crate::io::config::TraceConfig, x0: DVec3) -> Result<Self> {
        use std::io::Write;
        let path = dir.join(&c.file);
        let mut file = std::fs::OpenOptions::new().create(true).append(true).open(&path).map_err(|e| Error::io(&path, e))?;
        if file.metadata().map_err(|e| Error::io(&path, e))?.len() == 0 {
            writeln!(file, "time,disp_x,disp_y,fn,mu_fn,ft_x,ft_y,ft_z,ft,sliding").map_err(|e| Error::io(&path, e))?;
        }
        Ok(TraceWriter { path, file, every: c.every, x0 })
    }

    fn write(&mut self, sim: &Simulation) -> Result<()> {
        use std::io::Write;
        let Some(k) = sim.trace_index() else { return Ok(()) };
        let p = &sim.system.particles;
        let xu = p.x[k] + DVec3::new(p.image[k][0] as f64, p.image[k][1] as f64, p.image[k][2] as f64) * sim.system.domain.len;
        let d = xu - self.x0;
        let r = sim.trace_record().unwrap_or_default();
        let mut l = String::new();
        for (n, v) in [sim.system.time, d.x, d.y, r.f_n, r.mu_f_n, r.f_t.x, r.f_t.y, r.f_t.z, r.f_t.length()].iter().enumerate() {
            if n > 0 {
                l.push(',');
            }
            crate::io::fmt_f64(*v, &mut l);
        }
        l.push_str(if r.sliding { ",1\n" } else { ",0\n" });
        self.file.write_all(l.as_bytes()).map_err(|e| Error::io(&self.path, e))
    }
}

fn unwrapped(sys: &System, k: usize) -> DVec3 {
    let p = &sys.particles;
    p.x[k] + DVec3::new(p.image[k][0] as f64, p.image[k][1] as f64, p.image[k][2] as f64) * sys.domain.len
}

fn prepare_out_dir(dir: &Path, force: bool) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let ours = [files::RUN_TOML, files::THERMO, files::DUMP, files::CHECKPOINT, files::PROVENANCE, files::CURVES];
    for f in ours {
        let p = dir.join(f);
        if p.exists() {
            if !force {
                return Err(Error::OutputExists { path: dir.to_path_buf(), found: f.to_string() });
            }
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    Ok(())
}

impl Driver {
    /// Start a new run in `out_dir` (refused if it holds a run, unless `force`).
    pub fn start(lc: &LoadedConfig, out_dir: &Path, force: bool, provenance: &Provenance) -> Result<Driver> {
        let system = initial_system(lc)?;
        let mut sim = Simulation::new(&lc.config, system)?;
        sim.setup()?;
        prepare_out_dir(out_dir, force)?;
        let resolved = lc.resolved_toml();
        write_atomic(&out_dir.join(files::RUN_TOML), resolved.as_bytes())?;
        let prov = toml::to_string(provenance).expect("provenance serialises");
        write_atomic(&out_dir.join(files::PROVENANCE), prov.as_bytes())?;
        let trace = match (&lc.config.output.trace, sim.trace_index()) {
            (Some(t), Some(k)) => Some(TraceWriter::open(out_dir, t, unwrapped(&sim.system, k))?),
            _ => None,
        };
        let stages = if lc.config.stage.is_empty() { None } else { Some(Stages::open(out_dir, &lc.config, StageState::default())?) };
        let mut d = Driver {
            thermo: ThermoWriter::open(&out_dir.join(files::THERMO))?,
            dump: DumpWriter::open(&out_dir.join(files::DUMP), &lc.config.output.dump.columns)?,
            trace,
            stages,
            stage_ended: false,
            sim,
            total_steps: lc.config.run.steps,
            config: lc.config.clone(),
            resolved_toml: resolved,
            out_dir: out_dir.to_path_buf(),
        };
        d.thermo.write(&d.sim.thermo(), d.sim.nl.builds)?;
        d.dump.write_frame(&d.sim.system)?;
        if let Some(t) = &mut d.trace {
            t.write(&d.sim)?;
        }
        d.apply_target()?;
        d.checkpoint()?;
        Ok(d)
    }

    /// Continue the run in `out_dir` from its checkpoint; `steps` replaces `run.steps`.
    pub fn resume(out_dir: &Path, steps: Option<u64>) -> Result<Driver> {
        let ck_path = out_dir.join(files::CHECKPOINT);
        let ck = checkpoint::read(&ck_path)?;
        let lc = LoadedConfig::from_str(&ck.config_toml, &ck_path.display().to_string(), out_dir, "resume", &[])?;
        let mut sim = Simulation::new(&lc.config, ck.system)?;
        sim.nl.restore(ck.neighbor, &sim.system.domain)?;
        sim.nl.builds = ck.neighbor_builds;
        sim.w_damping = ck.w_damping;
        sim.w_friction = ck.w_friction;
        sim.w_box = ck.w_box;
        sim.last.virial = ck.last_virial;
        // cut the appended outputs back to the checkpoint so that no row appears twice
        let mut cut = vec![(files::THERMO.to_string(), ck.thermo_bytes), (files::DUMP.to_string(), ck.dump_bytes)];
        if let Some(t) = &lc.config.output.trace {
            cut.push((t.file.clone(), ck.trace_bytes));
        }
        if !lc.config.stage.is_empty() {
            cut.push((files::CURVES.to_string(), ck.curves_bytes));
        }
        for (f, len) in cut {
            let p = out_dir.join(f);
            let file = std::fs::OpenOptions::new().write(true).open(&p).map_err(|e| Error::io(&p, e))?;
            file.set_len(len).map_err(|e| Error::io(&p, e))?;
        }
        let total_steps = steps.unwrap_or(lc.config.run.steps);
        let contacts = ck.contacts.clone();
        let trace = match &lc.config.output.trace {
            Some(t) => Some(TraceWriter::open(out_dir, t, ck.trace_x0)?),
            None => None,
        };
        let stages =
            if lc.config.stage.is_empty() { None } else { Some(Stages::open(out_dir, &lc.config, ck.stage.clone().unwrap_or_default())?) };
        let mut d = Driver {
            thermo: ThermoWriter::open(&out_dir.join(files::THERMO))?,
            dump: DumpWriter::open(&out_dir.join(files::DUMP), &lc.config.output.dump.columns)?,
            trace,
            stages,
            stage_ended: false,
            sim,
            total_steps,
            config: lc.config,
            resolved_toml: ck.config_toml,
            out_dir: out_dir.to_path_buf(),
        };
        // the stage decides which friction model is on; then its springs come back
        d.apply_target()?;
        d.sim.restore_contacts(&contacts);
        Ok(d)
    }

    /// Point the servo (and friction) at the current target of the schedule.
    fn apply_target(&mut self) -> Result<()> {
        let Some(st) = &self.stages else { return Ok(()) };
        let Some(tg) = st.targets.get(st.state.target).cloned() else { return Ok(()) };
        let stage = &self.config.stage[tg.stage];
        if let Some(servo) = &mut self.sim.servo {
            servo.mode = tg.mode;
            servo.target = tg.target;
            if let Some(c) = &self.config.control {
                servo.inertial_number = stage.inertial_number.unwrap_or(c.inertial_number);
            }
        }
        let f = friction_from(stage.friction.as_ref().or(self.config.friction.as_ref()), &self.config, &self.sim.system.species)?;
        if f != self.sim.friction {
            self.sim.set_friction(f);
        }
        // upper bound for progress: the steps so far plus every remaining budget
        let remaining: u64 = st.targets[st.state.target..].iter().map(|t| t.max_steps).sum::<u64>() - st.state.steps;
        self.total_steps = self.sim.system.step + remaining;
        Ok(())
    }

    /// After a step of a staged run: update the window, and close the target when the
    /// window-averaged stress is within tolerance (or the budget is spent). Returns true when
    /// the whole schedule is done.
    fn stage_step(&mut self) -> Result<bool> {
        let Some(st) = &mut self.stages else { return Ok(false) };
        let Some(tg) = st.targets.get(st.state.target).cloned() else { return Ok(true) };
        let sim = &self.sim;
        let (diag, ke) = sim.stress_diag_and_kinetic();
        let sigma = sim.servo.as_ref().map_or(0.0, |s| s.measured(diag));
        st.state.steps += 1;
        st.state.window.push_back([sigma, sim.unbalanced, sim.last.force_sum, ke, sim.last.energy.abs()]);
        if st.state.window.len() as u64 > tg.window {
            st.state.window.pop_front();
        }
        let full = st.state.window.len() as u64 == tg.window;
        let eq = st.state.means();
        // the window mean and the final value (the one curves.csv reports) both within tolerance
        let converged = full
            && (eq.stress - tg.target).abs() <= tg.tolerance * tg.target
            && (sigma - tg.target).abs() <= tg.tolerance * tg.target
            && (tg.force_ratio == 0.0 || eq.force_ratio <= tg.force_ratio)
            && (tg.ke_ratio == 0.0 || eq.ke_ratio <= tg.ke_ratio);
        if converged || st.state.steps >= tg.max_steps {
            let t = self.sim.thermo();
            st.row(&t, &tg, converged, &eq)?;
            st.state = StageState { target: st.state.target + 1, steps: 0, window: Default::default() };
            let done = st.state.target >= st.targets.len();
            self.stage_ended = done || st.targets[st.state.target].stage != tg.stage;
            if !done {
                self.apply_target()?;
            }
            return Ok(done);
        }
        Ok(false)
    }

    /// Write a checkpoint of the current step.
    pub fn checkpoint(&mut self) -> Result<()> {
        let len = |f: &str| -> Result<u64> {
            let p = self.out_dir.join(f);
            Ok(std::fs::metadata(&p).map_err(|e| Error::io(&p, e))?.len())
        };
        let ck = Checkpoint {
            claymd_version: env!("CARGO_PKG_VERSION").to_string(),
            config_toml: self.resolved_toml.clone(),
            system: self.sim.system.clone(),
            neighbor: self.sim.nl.reference.clone(),
            neighbor_builds: self.sim.nl.builds,
            thermo_bytes: len(files::THERMO)?,
            dump_bytes: len(files::DUMP)?,
            w_damping: self.sim.w_damping,
            w_friction: self.sim.w_friction,
            w_box: self.sim.w_box,
            contacts: self.sim.contacts(),
            trace_bytes: match &self.trace {
                Some(t) => std::fs::metadata(&t.path).map_err(|e| Error::io(&t.path, e))?.len(),
                None => 0,
            },
            trace_x0: self.trace.as_ref().map_or(DVec3::ZERO, |t| t.x0),
            stage: self.stages.as_ref().map(|s| s.state.clone()),
            last_virial: self.sim.last.virial,
            curves_bytes: match &self.stages {
                Some(s) => std::fs::metadata(&s.curves_path).map_err(|e| Error::io(&s.curves_path, e))?.len(),
                None => 0,
            },
        };
        checkpoint::write(&self.out_dir.join(files::CHECKPOINT), &ck)
    }

    /// Step until `total_steps` or an interrupt. `progress(step, total)` is called as it goes.
    pub fn run(&mut self, interrupt: &AtomicBool, progress: &mut dyn FnMut(u64, u64)) -> Result<RunSummary> {
        let t0 = std::time::Instant::now();
        let first = self.sim.system.step;
        let out = self.config.output.clone();
        let mut reason = StopReason::Completed;
        let staged = self.stages.is_some();
        if staged && self.stages.as_ref().is_some_and(|st| st.state.target >= st.targets.len()) {
            self.total_steps = self.sim.system.step;
        }
        while self.sim.system.step < self.total_steps {
            if interrupt.load(Ordering::Relaxed) {
                reason = StopReason::Interrupted;
                break;
            }
            self.sim.step()?;
            let s = self.sim.system.step;
            if staged && self.stage_step()? {
                self.total_steps = s;
            }
            if s % out.thermo_every == 0 || s == self.total_steps {
                self.thermo.write(&self.sim.thermo(), self.sim.nl.builds)?;
            }
            // a frame at the end of each stage (for its picture) and every `dump.every` steps
            if out.dump.every > 0 && (s % out.dump.every == 0 || std::mem::take(&mut self.stage_ended)) {
                self.dump.write_frame(&self.sim.system)?;
            }
            if let Some(t) = &mut self.trace {
                if s % t.every == 0 {
                    t.write(&self.sim)?;
                }
            }
            if out.checkpoint_every > 0 && s % out.checkpoint_every == 0 && s != self.total_steps {
                self.checkpoint()?;
            }
            if s % 16 == 0 || s == self.total_steps {
                progress(s, self.total_steps);
            }
        }
        self.checkpoint()?;
        Ok(RunSummary {
            reason,
            step: self.sim.system.step,
            steps_done: self.sim.system.step - first,
            wall_s: t0.elapsed().as_secs_f64(),
            last: self.sim.thermo(),
        })
    }
}
