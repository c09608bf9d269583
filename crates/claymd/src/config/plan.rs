//! From a validated configuration and its particles to the checked [`Plan`]: the interaction
//! tables, the friction law of every stage, motions, servo, targets and outputs. Every check
//! that needs the particle types or ids is made here, all in one pass, and reported together.

use super::validate::Problems;
use super::*;
use crate::control::{ControlMode, StressServo};
use crate::error::{Error, Result};
use crate::integrate::{Damping, Langevin, LocalDamping};
use crate::interaction::clay::{Clay, ClayParams, DomainPair, RadialParams};
use crate::interaction::friction::{Friction, FrictionLaw};
use crate::interaction::gay_berne::{GayBerne, GbPairCoeff, GbType};
use crate::interaction::model::Model;
use crate::io::dump::DumpColumn;
use crate::math::DVec3;
use crate::protocol::plan::{Motion, OutputPlan, Plan, Target, TracePlan};
use crate::system::{Species, System};

impl LoadedConfig {
    /// The checked plan of this configuration for `system` (its species and particle ids).
    /// All problems are reported at once, with key path, value and allowed range.
    pub fn plan(&self, system: &System) -> Result<Plan> {
        let c = &self.config;
        let species = &system.species;
        let mut p = Problems(Vec::new());
        let model = model(&c.interaction, species, &mut p);
        let friction = friction_law(c.friction.as_ref(), "friction", c, species, &mut p);
        let stage_friction: Vec<Option<Friction>> = c
            .stage
            .iter()
            .enumerate()
            .map(|(n, st)| match &st.friction {
                Some(f) => friction_law(Some(f), &format!("stage[{n}].friction"), c, species, &mut p),
                None => friction.clone(),
            })
            .collect();
        let motions = motions(c, system, &mut p);
        let trace = c.output.trace.as_ref().and_then(|t| match system.particles.id.iter().position(|&id| id == t.id) {
            Some(particle) => Some(TracePlan { file: t.file.clone(), particle, every: t.every }),
            None => {
                p.push("output.trace.id", t.id, "no particle has this id");
                None
            }
        });
        let dump_columns = c.output.dump.columns.iter().filter_map(|s| DumpColumn::parse(s)).collect();
        let model = match model {
            Some(m) if p.0.is_empty() => m,
            _ => return Err(Error::ConfigInvalid { path: self.origin.clone(), problems: p.0 }),
        };
        let t = &c.thermostat;
        Ok(Plan {
            model,
            dt: c.integrator.timestep,
            rotation: c.integrator.rotation,
            thermostat: match t.kind {
                ThermostatKind::None => None,
                ThermostatKind::Langevin => Some(Damping::Langevin(Langevin {
                    temperature: t.temperature,
                    damp_trans: t.damp_trans,
                    damp_rot: t.damp_rot,
                    random: t.random,
                    seed: t.seed,
                })),
                ThermostatKind::Local => Some(Damping::Local(LocalDamping { coefficient: t.coefficient })),
            },
            skin: c.neighbor.skin,
            gap_aware: c.neighbor.gap_aware,
            sort_every: if system.len() >= c.neighbor.sort_above { c.neighbor.sort_every } else { 0 },
            friction,
            stage_friction,
            motions,
            servo: c.control.as_ref().map(|k| servo(k, species, &c.thermostat)),
            targets: targets(c, system),
            fire: c.fire,
            steps: c.run.steps,
            output: OutputPlan {
                thermo_every: c.output.thermo_every,
                checkpoint_every: c.output.checkpoint_every,
                dump_every: c.output.dump.every,
                dump_columns,
                trace,
                vtu_every: c.output.vtu.as_ref().map(|v| v.every),
                gsd_every: c.output.gsd.as_ref().map(|g| g.every),
            },
            resolved_toml: self.resolved_toml(),
        })
    }
}

/// The interaction of `[interaction]` for these species (None when a problem was found).
fn model(c: &InteractionConfig, species: &[Species], p: &mut Problems) -> Option<Model> {
    let before = p.0.len();
    // the keys each kind needs were checked by `validate`; a missing one is reported again
    // here rather than unwrapped
    fn need(p: &mut Problems, key: &str, v: Option<f64>) -> f64 {
        if v.is_none() {
            p.push(format!("interaction.{key}"), "(missing)", "required");
        }
        v.unwrap_or(f64::NAN)
    }
    let (upsilon, mu, cutoff) = (need(p, "upsilon", c.upsilon), need(p, "mu", c.mu), need(p, "cutoff", c.cutoff));
    match c.kind {
        InteractionKind::GayBerne => {
            let gamma = need(p, "gamma", c.gamma);
            let nt = species.len();
            let mut table: Vec<Option<GbPairCoeff>> = vec![None; nt * nt];
            let mut wells: Vec<Option<DVec3>> = vec![None; nt];
            for (n, cf) in c.coeff.iter().enumerate() {
                let (i, j) = (cf.types[0] as usize, cf.types[1] as usize);
                if i > nt || j > nt {
                    p.push(format!("interaction.coeff[{n}].types"), format!("{:?}", cf.types), format!("the system has {nt} type(s)"));
                    continue;
                }
                let v = GbPairCoeff { epsilon: cf.epsilon, sigma: cf.sigma };
                table[(i - 1) * nt + (j - 1)] = Some(v);
                table[(j - 1) * nt + (i - 1)] = Some(v);
                wells[i - 1] = Some(DVec3::from_array(cf.well_i));
                wells[j - 1] = Some(DVec3::from_array(cf.well_j));
            }
            // missing I≠J pairs: geometric mixing as LAMMPS (pair_modify mix geometric)
            let mut coeff = Vec::with_capacity(nt * nt);
            for i in 0..nt {
                for j in 0..nt {
                    match (table[i * nt + j], table[i * nt + i], table[j * nt + j]) {
                        (Some(v), _, _) => coeff.push(v),
                        (None, Some(a), Some(b)) => {
                            coeff.push(GbPairCoeff { epsilon: (a.epsilon * b.epsilon).sqrt(), sigma: (a.sigma * b.sigma).sqrt() })
                        }
                        _ if j >= i => p.push(
                            "interaction.coeff",
                            "…",
                            format!("no coefficients for types [{}, {}] and none to mix them from", i + 1, j + 1),
                        ),
                        _ => {}
                    }
                }
            }
            let mut types = Vec::with_capacity(nt);
            for (t, s) in species.iter().enumerate() {
                match wells[t] {
                    Some(w) => types.push(GbType { radii: s.radii, wells: w }),
                    None => p.push("interaction.coeff", "…", format!("type {} has no well depths", t + 1)),
                }
            }
            if p.0.len() > before {
                return None;
            }
            match GayBerne::new(gamma, upsilon, mu, cutoff, &types, coeff) {
                Ok(pot) => Some(Model::gay_berne(pot)),
                Err(e) => {
                    p.push("interaction", "(the data file's shapes)", e.to_string());
                    None
                }
            }
        }
        InteractionKind::Clay => {
            for (t, s) in species.iter().enumerate() {
                if !(s.radii.z < s.radii.x && s.radii.z < s.radii.y) {
                    p.push(
                        "interaction.kind",
                        "\"clay\"",
                        format!(
                            "the clay potential needs platelets whose thin axis is body z; type {} has radii {} {} {}",
                            t + 1,
                            s.radii.x,
                            s.radii.y,
                            s.radii.z
                        ),
                    );
                }
            }
            let a_exp = need(p, "A", c.a_exp);
            if p.0.len() > before {
                return None;
            }
            Some(Model::clay(clay(c, species, upsilon, mu, a_exp, cutoff)))
        }
    }
}

/// The clay potential from resolved `[interaction]` tables (every domain pair present, checked
/// by `validate_clay_tables`).
fn clay(c: &InteractionConfig, species: &[Species], upsilon: f64, mu: f64, a_exp: f64, cutoff: f64) -> Clay {
    let mut radial = [RadialParams { gamma_sb: 0.0, sigma: 1.0, c12: 0.0, c6: 0.0, c3: 0.0, h_th: 0.0, a_q: 0.0, b_q: 0.0, c_q: 0.0 }; 6];
    for d in &c.domain_pair {
        if let Some(k) = DomainPair::ALL.iter().position(|&q| q == d.pair) {
            radial[k] = d.radial();
        }
    }
    let wells = c.wells.clone().unwrap_or_default();
    let params = ClayParams {
        upsilon,
        mu,
        a_exp,
        cutoff,
        face_wells: DVec3::from_array(wells.si),
        radial,
        forces: c.forces.unwrap_or_default(),
        gap: c.gap.unwrap_or_default(),
        weights: c.weights.unwrap_or_default(),
        h_assoc: c.h_assoc.unwrap_or(crate::interaction::model::DEFAULT_H_ASSOC),
    };
    let radii: Vec<DVec3> = species.iter().map(|s| s.radii).collect();
    Clay::new(params, &radii)
}

/// The clay potential of a configuration's `[interaction]` for these species (for tests and
/// tools that want the potential alone).
pub fn clay_potential(lc: &LoadedConfig, species: &[Species]) -> Result<Clay> {
    let sys = System {
        particles: Default::default(),
        species: species.to_vec(),
        domain: crate::system::Domain::new(DVec3::ZERO, DVec3::ONE),
        step: 0,
        time: 0.0,
    };
    match lc.plan(&sys)?.model {
        Model::Clay { pot, .. } => Ok(*pot),
        Model::GayBerne { .. } => Err(Error::Unsupported("not a clay configuration".into())),
    }
}

/// The friction model of a `[friction]` table (top level or a stage's override at `path`),
/// with per-type-pair laws, checked against the clay gap cut-off of every type pair.
fn friction_law(f: Option<&FrictionConfig>, path: &str, config: &Config, species: &[Species], p: &mut Problems) -> Option<Friction> {
    let f = f?;
    let nt = species.len();
    let base = FrictionLaw { mu: f.mu, h_f: f.h_f, k_t: f.k_t, gamma_t: f.gamma_t };
    let mut laws = vec![base; nt * nt];
    for (n, fp) in f.pair.iter().enumerate() {
        let (i, j) = (fp.types[0] as usize, fp.types[1] as usize);
        if i == 0 || j == 0 || i > nt || j > nt {
            p.push(format!("{path}.pair[{n}].types"), format!("{:?}", fp.types), format!("the system has {nt} type(s), counted from 1"));
            continue;
        }
        let mut l = base;
        l.mu = fp.mu.unwrap_or(l.mu);
        l.h_f = fp.h_f.unwrap_or(l.h_f);
        l.k_t = fp.k_t.unwrap_or(l.k_t);
        l.gamma_t = fp.gamma_t.unwrap_or(l.gamma_t);
        laws[(i - 1) * nt + (j - 1)] = l;
        laws[(j - 1) * nt + (i - 1)] = l;
    }
    // friction needs h_f ≤ the gap cut-off r_c − (a_i + b_i + a_j + b_j)/2
    // ([model: cut-offs](docs/model.md#cut-offs))
    if let Some(cut) = config.interaction.cutoff {
        'pairs: for i in 0..nt {
            for j in 0..nt {
                let gap_cut = cut - 0.5 * (species[i].radii.x + species[i].radii.y + species[j].radii.x + species[j].radii.y);
                let h_f = laws[i * nt + j].h_f;
                if h_f > gap_cut + 1e-12 {
                    p.push(
                        format!("{path}.h_f"),
                        h_f,
                        format!(
                            "must not exceed the gap cut-off r_c − d_e = {gap_cut} µm of types [{}, {}]; raise interaction.cutoff",
                            i + 1,
                            j + 1
                        ),
                    );
                    break 'pairs;
                }
            }
        }
    }
    let m_eff = (0..nt * nt).map(|k| {
        let (mi, mj) = (species[k / nt].mass, species[k % nt].mass);
        mi * mj / (mi + mj)
    });
    Some(Friction {
        laws,
        ntypes: nt,
        update: f.tangent_update,
        affine_slip: f.affine_slip,
        contact_point: f.contact_point,
        normal: f.normal,
        cap: f.cap,
        m_eff: m_eff.collect(),
    })
}

fn motions(config: &Config, sys: &System, p: &mut Problems) -> Vec<Motion> {
    let index: std::collections::HashMap<u64, usize> = sys.particles.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    let mut out = Vec::with_capacity(config.motion.len());
    for (n, m) in config.motion.iter().enumerate() {
        let mut idx = Vec::with_capacity(m.ids.len());
        for id in &m.ids {
            match index.get(id) {
                Some(&k) => idx.push(k),
                None => p.push(format!("motion[{n}].ids"), id, "no particle has this id"),
            }
        }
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
        out.push(Motion {
            idx,
            prescribe: [has("x"), has("y"), has("z")],
            fix_orientation: m.fix_orientation,
            add_force: DVec3::from_array(m.add_force),
            segments,
        });
    }
    out
}

fn servo(k: &ControlConfig, species: &[Species], t: &ThermostatConfig) -> StressServo {
    let (d, m) = servo_scales(species);
    StressServo {
        mode: k.mode,
        target: k.target_kpa,
        inertial_number: k.inertial_number,
        viscous_number: k.viscous_number,
        // the drag coefficient ζ = m/τ_t of the damping applied (none: no viscous limit)
        drag: if t.kind == ThermostatKind::Langevin { m / t.damp_trans } else { 0.0 },
        max_strain_per_step: k.max_strain_per_step,
        stress_floor: k.stress_floor_kpa,
        diameter: d,
        mass: m,
        band: k.proportional_band,
    }
}

/// The number of targets of the stage schedule.
pub(super) fn target_count(c: &Config) -> usize {
    c.stage
        .iter()
        .map(|st| match st.kind {
            StageKind::Prepare => 0,
            StageKind::Isotropic => usize::from(st.p_kpa.is_some()),
            StageKind::Oedometer => st.targets().len(),
        })
        .sum()
}

/// The targets of the stage schedule for these particles, in order, with their windows
/// (`"auto"` resolved at the target stress) and kinetic-energy scales
/// (docs/model.md#equilibrium-criteria).
pub(super) fn targets(c: &Config, system: &System) -> Vec<Target> {
    let mut out = Vec::new();
    let base_inertial = c.control.as_ref().map_or(0.0, |k| k.inertial_number);
    let floor = c.control.as_ref().map_or(0.0, |k| k.stress_floor_kpa);
    let (d, m) = servo_scales(&system.species);
    let n_particles = system.len() as f64;
    let th = &c.thermostat;
    let drag = (th.kind == ThermostatKind::Langevin).then(|| m / th.damp_trans);
    let ke_bath = if th.kind == ThermostatKind::Langevin && th.random { 3.0 * n_particles * crate::units::kt(th.temperature) } else { 0.0 };
    for (n, st) in c.stage.iter().enumerate() {
        let (mode, list) = match (st.kind, st.p_kpa) {
            (StageKind::Prepare, _) => continue,
            (StageKind::Isotropic, Some(p)) => match st.servo.unwrap_or_default() {
                super::loading::IsotropicServo::Mean => (ControlMode::Isotropic, vec![p]),
                super::loading::IsotropicServo::EachAxis => (ControlMode::IsotropicEachAxis, vec![p]),
            },
            (StageKind::Isotropic, None) => continue,
            (StageKind::Oedometer, _) => (ControlMode::Oedometer, st.targets()),
        };
        for target in list {
            let sref = target.max(floor);
            let window = match st.window {
                Window::Steps(w) => w,
                Window::Auto => auto_window(sref, d, m, drag, c.integrator.timestep),
            };
            out.push(Target {
                stage: n,
                mode,
                target,
                tolerance: st.tolerance,
                window,
                max_steps: st.max_steps,
                force_ratio: st.force_ratio,
                torque_ratio: st.torque_ratio,
                ke_ratio: st.ke_ratio,
                creep: st.creep,
                ke_scale: n_particles * sref * d.powi(3),
                ke_bath,
                inertial_number: st.inertial_number.unwrap_or(base_inertial),
                relax: st.relax,
                preconditioner: st.preconditioner.unwrap_or(c.fire.preconditioner),
                on_budget: st.on_budget,
                strain_increment: st.strain_increment,
                relax_iterations: st.relax_iterations,
                on_tension: st.on_tension,
                overshoot: st.overshoot,
                hold: st.hold,
            });
        }
    }
    out
}

/// The `"auto"` window at the reference stress σ (kPa): the longer of the inertial time
/// √(m/(σ d)) and the viscous time ζ/(σ d) (ζ the drag coefficient, when damping is on), in
/// steps, and at least 1000 steps.
pub fn auto_window(sigma: f64, d: f64, m: f64, drag: Option<f64>, dt: f64) -> u64 {
    let t_inertial = (m / (sigma * d)).sqrt();
    let t_viscous = drag.map_or(0.0, |z| z / (sigma * d));
    ((t_inertial.max(t_viscous) / dt).ceil() as u64).max(1000)
}

/// The diameter and mass of the servo's dimensionless numbers: the largest diameter and the
/// smallest mass of the species.
fn servo_scales(species: &[Species]) -> (f64, f64) {
    let d = species.iter().map(|s| 2.0 * s.radii.max_element()).fold(0.0, f64::max);
    let m = species.iter().map(|s| s.mass).fold(f64::INFINITY, f64::min);
    (d, m)
}
