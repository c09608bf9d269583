//! One step of the run, in LAMMPS Verlet order ([model: integrator](../../../docs/model.md#integrator)):
//! initial integrate → box control (affine remap) → neighbour check/rebuild → forces and
//! torques (pair + friction with contact history) → damping/thermostat → prescribed motion →
//! final integrate → blow-up check. The energy ledger is kept here.

mod relax;
pub use relax::{BoxDof, FireIteration, RelaxOutcome, RelaxTolerance};

use super::plan::{Motion, Plan};
use super::prepare;
use crate::analysis::{self, Thermo};
use crate::control::StressServo;
use crate::error::{Error, Result};
use crate::integrate::{final_integrate, initial_integrate, Damping, Rotation};
use crate::interaction::friction::{Friction, FrictionStep, TraceRecord};
use crate::interaction::model::Model;
use crate::interaction::PairSums;
use crate::math::DVec3;
use crate::neighbor::{ListReference, NeighborList};
use crate::system::{ContactHistory, ContactRecord, System};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The energy ledger: what left or entered the system other than through its Hamiltonian
/// ([model: energy ledger](../../../docs/model.md#energy-ledger)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Ledger {
    /// energy removed by the thermostat/damping so far, −∫ F_L·v dt (1e-15 J)
    pub w_damping: f64,
    /// energy dissipated by friction so far (1e-15 J)
    pub w_friction: f64,
    /// work done on the system by the box, −∫ σ dV (1e-15 J); zero while the box is fixed
    pub w_box: f64,
}

/// What a simulation restored from a checkpoint starts from (besides its plan).
pub struct Restored {
    /// the state
    pub system: System,
    /// neighbour-list reference (positions and box at the last build)
    pub neighbor: ListReference,
    /// neighbour builds so far
    pub neighbor_builds: u64,
    /// energy ledger
    pub ledger: Ledger,
    /// totals of the last force evaluation (its virial is the servo's input)
    pub last: PairSums,
    /// the neighbour build count right after the last spatial reordering
    pub neighbor_sorted_at: u64,
}

/// A state at rest to come back to: the particles and box with the forces of their last
/// evaluation, the friction springs and the energy ledger. A quasi-static target takes one
/// before each strain increment and returns to it when the increment overshoots
/// ([model: quasi-static loading](../../../docs/model.md#quasi-static-loading)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    system: System,
    contacts: Vec<ContactRecord>,
    last: PairSums,
    ledger: Ledger,
    unbalanced: f64,
    unbalanced_torque: f64,
    trace: Option<usize>,
}

/// A system with its interaction, neighbour list, contact history and integrator settings.
pub struct Simulation {
    system: System,
    model: Model,
    nl: NeighborList,
    dt: f64,
    rotation: Rotation,
    thermostat: Option<Damping>,
    last: PairSums,
    ledger: Ledger,
    friction: Option<Friction>,
    /// the friction of relaxations and strain increments: `friction` without its tangential
    /// damping (a rate term; FIRE's velocities are not physical)
    friction_static: Option<Friction>,
    contacts: ContactHistory,
    strain_rate: DVec3,
    kinematics: Vec<(DVec3, DVec3)>,
    setup_done: bool,
    motions: Vec<Motion>,
    servo: Option<StressServo>,
    inertial_number: f64,
    unbalanced: f64,
    unbalanced_torque: f64,
    /// the mean rim radius a (µm), the lever arm of the torque ratio
    rim_mean: f64,
    /// the sample's mass M (1e-15 kg), for the box inertia of `fire-box`
    mass_total: f64,
    /// FIRE scratch: each particle's (Δx, Δθ) since the last force evaluation, and its ω
    moved: Vec<(DVec3, DVec3)>,
    omega_scratch: Vec<DVec3>,
    /// per-particle terms of a FIRE iteration's parallel passes, summed in order afterwards
    fire_terms: Vec<[f64; 4]>,
    /// FIRE scratch of the stiffness preconditioner: each particle's contact stiffness K_k
    stiffness: Vec<f64>,
    trace: Option<(usize, std::sync::Mutex<Option<TraceRecord>>)>,
    /// list builds between spatial reorderings (0: never), and the build count right after
    /// the last one
    sort_every: u64,
    sorted_at: u64,
    /// the phase timer when profiling is on, with the instant of its last lap
    profile: Option<(StepProfile, std::time::Instant)>,
}

/// Where the wall time of steps (or FIRE iterations) went, phase by phase (seconds, summed
/// since profiling was switched on with [`Simulation::enable_profile`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepProfile {
    /// steps and FIRE iterations timed
    pub steps: u64,
    /// initial and final integration (FIRE: its power, mixing and moves, the ledger's sums)
    pub integrate: f64,
    /// stress servo and the affine remap of the box
    pub box_control: f64,
    /// the neighbour list's rebuild check and its rebuilds
    pub neighbor: f64,
    /// rebuilds among them
    pub rebuilds: u64,
    /// the force loop, phase by phase
    pub forces: crate::interaction::ForcePhases,
    /// the rest of the force evaluation: friction kinematics, unbalanced-force sums, damping,
    /// prescribed motion
    pub forces_other: f64,
    /// the blow-up check, and whatever the caller does between steps (a driver's criteria)
    pub check: f64,
}

impl StepProfile {
    /// The phases as (key, label, seconds), in step order: the one list that printers and
    /// [`total`](Self::total) read.
    pub fn phases(&self) -> [(&'static str, &'static str, f64); 8] {
        [
            ("integrate", "integrate", self.integrate),
            ("box", "box", self.box_control),
            ("neighbor", "neighbour list", self.neighbor),
            ("sites", "sites", self.forces.sites),
            ("pairs", "pair loop", self.forces.pairs),
            ("gather", "gather", self.forces.gather),
            ("forces_other", "rest of forces", self.forces_other),
            ("check", "between steps (checks, criteria, output)", self.check),
        ]
    }

    /// Total time over the phases (s).
    pub fn total(&self) -> f64 {
        self.phases().iter().map(|p| p.2).sum()
    }
}

/// A bucket of [`StepProfile`].
type Bucket = fn(&mut StepProfile) -> &mut f64;

impl Simulation {
    /// A simulation of `system` as `plan` says (no forces computed yet: call [`setup`](Self::setup)).
    pub fn new(plan: &Plan, system: System) -> Self {
        let n = system.len();
        let rim_mean = (0..n).map(|k| system.species[system.particles.kind[k] as usize].radii.max_element()).sum::<f64>() / n.max(1) as f64;
        let mass_total = (0..n).map(|k| system.mass(k)).sum();
        Simulation {
            system,
            model: plan.model.clone(),
            nl: NeighborList::new(plan.model.cutoff(), plan.skin)
                .with_gap_filter(plan.model.gap_cutoff().filter(|_| plan.gap_aware))
                .with_berne_pechukas_gap(plan.model.gap_is_berne_pechukas()),
            dt: plan.dt,
            rotation: plan.rotation,
            thermostat: plan.thermostat.clone(),
            last: PairSums::default(),
            ledger: Ledger::default(),
            // the top-level friction; a stage schedule switches to its own when the first target starts
            friction: plan.friction.clone(),
            friction_static: plan.friction.as_ref().map(Friction::without_damping),
            contacts: ContactHistory::default(),
            strain_rate: DVec3::ZERO,
            kinematics: Vec::new(),
            setup_done: false,
            motions: plan.motions.clone(),
            servo: plan.servo.clone(),
            inertial_number: 0.0,
            unbalanced: 0.0,
            unbalanced_torque: 0.0,
            rim_mean,
            mass_total,
            moved: Vec::new(),
            omega_scratch: Vec::new(),
            fire_terms: Vec::new(),
            stiffness: Vec::new(),
            trace: plan.output.trace.as_ref().map(|t| (t.particle, std::sync::Mutex::new(None))),
            sort_every: plan.sort_every,
            sorted_at: 0,
            profile: None,
        }
    }

    /// Start timing the phases of every step and FIRE iteration from now (a few clock reads
    /// per step; off by default).
    pub fn enable_profile(&mut self) {
        self.profile = Some((StepProfile::default(), std::time::Instant::now()));
        *self.model.force_phases_mut() = Some(Default::default());
    }

    /// The phase times since [`enable_profile`](Self::enable_profile), and stop timing.
    pub fn take_profile(&mut self) -> Option<StepProfile> {
        let (mut p, _) = self.profile.take()?;
        if let Some(f) = self.model.force_phases_mut().take() {
            p.forces_other -= f.sites + f.pairs + f.gather;
            p.forces = f;
        }
        Some(p)
    }

    /// Book the time since the last lap into `bucket` (no-op unless profiling).
    #[inline]
    fn lap(&mut self, bucket: Bucket) {
        if let Some((p, t)) = &mut self.profile {
            let now = std::time::Instant::now();
            *bucket(p) += (now - *t).as_secs_f64();
            *t = now;
        }
    }

    /// Count a timed step, its time so far going to `bucket`.
    fn lap_step(&mut self, bucket: Bucket) {
        self.lap(bucket);
        if let Some((p, _)) = &mut self.profile {
            p.steps += 1;
        }
    }

    /// Check the list and rebuild it if needed, timed as the neighbour phase.
    fn update_list(&mut self) -> Result<()> {
        if self.nl.needs_rebuild(&self.system) {
            self.rebuild_now()?;
            if let Some((p, _)) = &mut self.profile {
                p.rebuilds += 1;
            }
        }
        self.lap(|p| &mut p.neighbor);
        Ok(())
    }

    /// A simulation continuing from saved state: the list is restored (no rebuild), the
    /// forces of the saved step are those in `saved.system`. Friction and its springs are set
    /// with [`set_friction`](Self::set_friction) and [`restore_contacts`](Self::restore_contacts).
    pub fn restore(plan: &Plan, saved: Restored) -> Result<Self> {
        let mut sim = Simulation::new(plan, saved.system);
        sim.friction = None;
        sim.friction_static = None;
        sim.nl.restore(saved.neighbor, &sim.system)?;
        sim.nl.builds = saved.neighbor_builds;
        sim.sorted_at = saved.neighbor_sorted_at;
        sim.ledger = saved.ledger;
        sim.last = saved.last;
        sim.setup_done = true;
        Ok(sim)
    }

    /// The neighbour build count right after the last spatial reordering (for checkpoints).
    pub fn sorted_at(&self) -> u64 {
        self.sorted_at
    }

    /// Reorder the particles in space when `sort_every` list builds have passed since the
    /// last time (at the start of a step or FIRE iteration, when no per-step scratch is live):
    /// every per-particle array, the contact history (renumbered), the prescribed motions, the
    /// traced particle and FIRE's per-particle `scale` follow the permutation, and the list is
    /// built anew. The physics is unchanged; sums over particles change their order, so results
    /// agree with an unsorted run to round-off, not bit for bit. The decision depends only on
    /// the build count, which checkpoints keep, so a resumed run reorders at the same steps.
    fn sort_if_due(&mut self, scale: Option<&mut Vec<(f64, f64)>>) -> Result<()> {
        if self.sort_every == 0 || self.nl.builds < self.sorted_at + self.sort_every {
            return Ok(());
        }
        self.sort_now(scale)
    }

    /// Reorder the particles in space now and build the list (see [`sort_if_due`](Self::sort_if_due)).
    fn sort_now(&mut self, scale: Option<&mut Vec<(f64, f64)>>) -> Result<()> {
        let n = self.system.len();
        let order = crate::neighbor::spatial_order(&self.system, self.nl.r_list);
        let mut new_index = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            new_index[old as usize] = new as u32;
        }
        let records = (!self.contacts.is_empty()).then(|| self.contact_records());
        self.system.particles.permute(&order);
        if let Some(s) = scale.filter(|s| s.len() == n) {
            crate::system::particles::permute(s, &order);
        }
        for m in &mut self.motions {
            m.idx.iter_mut().for_each(|k| *k = new_index[*k] as usize);
        }
        if let Some((k, _)) = &mut self.trace {
            *k = new_index[*k] as usize;
        }
        self.nl.build(&mut self.system)?;
        if let Some(mut rec) = records {
            ContactHistory::renumber(&mut rec, &new_index);
            self.contacts.restore(&rec, &self.nl.start, &self.nl.partner);
        }
        self.sorted_at = self.nl.builds;
        if let Some((p, _)) = &mut self.profile {
            p.rebuilds += 1;
        }
        self.lap(|p| &mut p.neighbor);
        Ok(())
    }

    /// Set up a fresh run: reorder the particles in space (when on), build the list, reject
    /// overlaps, compute the step-0 forces.
    pub fn setup(&mut self) -> Result<()> {
        if self.sort_every > 0 {
            // a fresh sample starts in space order (and with its list built)
            self.sort_now(None)?;
        } else {
            self.nl.build(&mut self.system)?;
        }
        prepare::check_overlaps(&self.system, &self.nl)?;
        if self.friction.is_some() {
            self.contacts.reset(&self.nl.start);
        }
        self.forces();
        self.motion_velocities();
        self.check_state()
    }

    /// The state.
    pub fn system(&self) -> &System {
        &self.system
    }

    /// The state, for changes between steps (tests, tools). The neighbour list notices moved
    /// particles at the next step.
    pub fn system_mut(&mut self) -> &mut System {
        &mut self.system
    }

    /// The interaction.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The Verlet list.
    pub fn neighbor_list(&self) -> &NeighborList {
        &self.nl
    }

    /// Time step (µs).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Totals of the last force evaluation.
    pub fn last(&self) -> &PairSums {
        &self.last
    }

    /// The energy ledger.
    pub fn ledger(&self) -> Ledger {
        self.ledger
    }

    /// The friction model in force, if any.
    pub fn friction(&self) -> Option<&Friction> {
        self.friction.as_ref()
    }

    /// The contact history (empty while friction is off).
    pub fn contact_history(&self) -> &ContactHistory {
        &self.contacts
    }

    /// Box strain rate of the last box step (1/µs).
    pub fn strain_rate(&self) -> DVec3 {
        self.strain_rate
    }

    /// Impose a box strain rate (1/µs) for the affine part of the sliding velocity
    /// (`affine_slip`) until the next box step sets it (tests and tools without box control).
    pub fn set_strain_rate(&mut self, rate: DVec3) {
        self.strain_rate = rate;
    }

    /// Σ_k |F_k| of the interparticle forces of the last evaluation with box control on (the
    /// numerator of the unbalanced-force ratio); else 0.
    pub fn unbalanced(&self) -> f64 {
        self.unbalanced
    }

    /// Σ_k |τ_k| of the interparticle torques of the last evaluation with box control on (the
    /// numerator of the unbalanced-torque ratio); else 0.
    pub fn unbalanced_torque(&self) -> f64 {
        self.unbalanced_torque
    }

    /// The stress servo, when box control is on.
    pub fn servo(&self) -> Option<&StressServo> {
        self.servo.as_ref()
    }

    /// The stress servo, to point it at a new target.
    pub fn servo_mut(&mut self) -> Option<&mut StressServo> {
        self.servo.as_mut()
    }

    fn forces(&mut self) {
        let increment = self.setup_done;
        self.setup_done = true;
        match &self.friction {
            Some(fr) => {
                let sys = &self.system;
                self.kinematics.resize(sys.len(), (DVec3::ZERO, DVec3::ZERO));
                self.kinematics
                    .par_iter_mut()
                    .enumerate()
                    .with_min_len(crate::PARTICLES_PER_TASK)
                    .for_each(|(k, w)| *w = (sys.particles.v[k], sys.omega(k)));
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
                self.last = self.model.compute(&mut self.system, &self.nl, Some((&fs, &mut self.contacts)));
                self.ledger.w_friction += self.last.friction.dissipated;
            }
            None => self.last = self.model.compute(&mut self.system, &self.nl, None),
        }
        if self.servo.is_some() {
            self.unbalanced = analysis::norm_sum(&self.system.particles.f);
            self.unbalanced_torque = analysis::norm_sum(&self.system.particles.torque);
        }
        if let Some(Damping::Langevin(th)) = &self.thermostat {
            self.ledger.w_damping -= th.apply(&mut self.system, self.dt) * self.dt;
        }
        self.motion_forces();
        // local damping acts on the whole net force, the added external forces included
        if let Some(Damping::Local(ld)) = &self.thermostat {
            self.ledger.w_damping -= ld.apply(&mut self.system) * self.dt;
        }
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

    /// The state now, to come back to with [`return_to`](Self::return_to).
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            system: self.system.clone(),
            contacts: self.contact_records(),
            last: self.last,
            ledger: self.ledger,
            unbalanced: self.unbalanced,
            unbalanced_torque: self.unbalanced_torque,
            trace: self.trace_index(),
        }
    }

    /// Return to a snapshot: its particles, box, forces, springs and ledger come back, and the
    /// list is built anew for them (the particles may have been reordered since). The clock
    /// (step and time) goes on: the iterations spent since were spent.
    pub fn return_to(&mut self, s: &Snapshot) -> Result<()> {
        let (step, time) = (self.system.step, self.system.time);
        self.system.clone_from(&s.system);
        self.system.step = step;
        self.system.time = time;
        self.nl.check_box(&self.system.domain)?;
        self.nl.build(&mut self.system)?;
        if self.friction.is_some() {
            self.contacts.restore(&s.contacts, &self.nl.start, &self.nl.partner);
        }
        self.last = s.last;
        self.ledger = s.ledger;
        self.unbalanced = s.unbalanced;
        self.unbalanced_torque = s.unbalanced_torque;
        if let (Some((k, _)), Some(t)) = (&mut self.trace, s.trace) {
            *k = t;
        }
        self.strain_rate = DVec3::ZERO;
        Ok(())
    }

    /// Rebuild the neighbour list now (whatever the skin says), carrying the contact history over.
    pub fn rebuild_now(&mut self) -> Result<()> {
        if self.contacts.is_empty() {
            return self.nl.build(&mut self.system);
        }
        let (start, partner) = (std::mem::take(&mut self.nl.start), std::mem::take(&mut self.nl.partner));
        self.nl.build(&mut self.system)?;
        self.contacts.carry_over(&start, &partner, &self.nl.start, &self.nl.partner);
        Ok(())
    }

    /// Replace the friction model (stages switch it), keeping the springs of a model that
    /// stays on; switching friction off erases the springs, and their energy is dissipated.
    pub fn set_friction(&mut self, friction: Option<Friction>) {
        match (&friction, &self.friction) {
            (Some(_), _) if self.contacts.is_empty() => self.contacts.reset(&self.nl.start),
            (Some(_), _) => {}
            (None, Some(old)) => {
                let kind = &self.system.particles.kind;
                self.contacts.erase(&self.nl.first, &self.nl.partner, |i, j| old.law(kind[i], kind[j]).k_t, &mut self.ledger.w_friction);
            }
            (None, None) => self.contacts.clear(),
        }
        self.friction_static = friction.as_ref().map(Friction::without_damping);
        self.friction = friction;
    }

    /// Active contacts as records, in list order (for checkpoints).
    pub fn contact_records(&self) -> Vec<ContactRecord> {
        self.contacts.records(&self.nl.first, &self.nl.partner)
    }

    /// Restore the springs of a checkpoint after the list was restored (no-op while friction is off).
    pub fn restore_contacts(&mut self, records: &[ContactRecord]) {
        if self.friction.is_some() {
            self.contacts.restore(records, &self.nl.start, &self.nl.partner);
        }
    }

    /// Advance one step.
    pub fn step(&mut self) -> Result<()> {
        self.lap(|p| &mut p.check);
        self.sort_if_due(None)?;
        self.system.step += 1;
        self.system.time = self.system.step as f64 * self.dt;
        initial_integrate(&mut self.system, self.dt, self.rotation);
        self.lap(|p| &mut p.integrate);
        self.box_step()?;
        self.lap(|p| &mut p.box_control);
        self.update_list()?;
        self.forces();
        self.lap(|p| &mut p.forces_other);
        final_integrate(&mut self.system, self.dt);
        self.motion_velocities();
        self.lap_step(|p| &mut p.integrate);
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
        self.ledger.w_box -= (w[0] * s.strain_rate.x + w[4] * s.strain_rate.y + w[8] * s.strain_rate.z) * self.dt;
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
        let (p, ke) = self.stress_and_kinetic();
        (DVec3::new(p.xx, p.yy, p.zz), ke)
    }

    /// The stress tensor (kinetic + configurational, kPa; its symmetric part) and the kinetic
    /// energy (translational + rotational, 1e-15 J) of the last force evaluation.
    pub fn stress_and_kinetic(&self) -> (crate::math::Sym3, f64) {
        let vol = self.system.domain.volume();
        let (kt, kr, kin) = analysis::kinetic(&self.system);
        let w = self.last.virial;
        let p = |a: usize, b: usize| 0.5 * ((kin[3 * a + b] + w[3 * a + b]) + (kin[3 * b + a] + w[3 * b + a])) / vol;
        (crate::math::Sym3 { xx: p(0, 0), yy: p(1, 1), zz: p(2, 2), xy: p(0, 1), xz: p(0, 2), yz: p(1, 2) }, kt + kr)
    }

    /// Observables of the current step, with the energy ledger (of the microfabric only the
    /// nematic order; see [`Simulation::thermo_with_microfabric`]).
    pub fn thermo(&self) -> Thermo {
        let mut t = analysis::measure(&self.system, &self.last);
        t.w_friction = self.ledger.w_friction;
        t.w_damping = self.ledger.w_damping;
        t.w_box = self.ledger.w_box;
        t.inertial_number = self.inertial_number;
        t.neigh_builds = self.nl.builds;
        t
    }

    /// The [microfabric](analysis::microfabric) of the current step: a pass over the pairs
    /// with the exact gap.
    pub fn microfabric(&self) -> analysis::microfabric::Microfabric {
        analysis::microfabric::measure(&self.system, &self.nl, self.model.h_assoc(), self.model.clay_potential())
    }

    /// Each particle's associated pairs (exact gap ≤ h_assoc), in particle order.
    pub fn coordination(&self) -> Vec<u32> {
        self.microfabric().coordination
    }

    /// [`Simulation::thermo`] with the [microfabric](Self::microfabric) measures (what the
    /// written rows carry).
    pub fn thermo_with_microfabric(&self) -> Thermo {
        let mut t = self.thermo();
        t.micro = self.microfabric();
        t
    }

    /// Detect a blow-up: any non-finite coordinate, velocity, force or torque, or a particle
    /// moving more than a quarter of the smallest box length in one step.
    fn check_state(&self) -> Result<()> {
        self.check_state_over(self.dt)
    }

    /// [`check_state`](Self::check_state) for a move of the pseudo-time `dt`: a FIRE
    /// iteration moves by its own step h (at most `dmax`), however large its pseudo-velocities.
    fn check_state_over(&self, dt: f64) -> Result<()> {
        let p = &self.system.particles;
        let limit = 0.25 * self.system.domain.len.min_element();
        let bad = (0..p.len()).into_par_iter().with_min_len(crate::PARTICLES_PER_TASK).find_first(|&k| {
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
