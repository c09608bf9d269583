//! The checked plan of a run: every object the run needs, built and checked once from the
//! configuration by the `config` module (which reports all problems at once). Nothing after the
//! plan reads the configuration or unwraps an optional key.

pub use crate::config::{OnBudget, OnTension, RelaxMethod};
use crate::control::{ControlMode, StressServo};
use crate::integrate::fire::FireParams;
use crate::integrate::{Damping, Rotation};
use crate::interaction::friction::Friction;
use crate::interaction::model::Model;
use crate::io::dump::DumpColumn;
use crate::math::DVec3;

/// Everything a run does, resolved for its particles.
#[derive(Clone)]
pub struct Plan {
    /// the pair interaction
    pub model: Model,
    /// time step (µs)
    pub dt: f64,
    /// rotation scheme
    pub rotation: Rotation,
    /// damping or thermostat, when on
    pub thermostat: Option<Damping>,
    /// Verlet skin (µm)
    pub skin: f64,
    /// gap-aware neighbour list (`[neighbor] gap_aware`)
    pub gap_aware: bool,
    /// list builds between spatial reorderings of the particles (0: never; `[neighbor]
    /// sort_every`, 0 below `sort_above` particles)
    pub sort_every: u64,
    /// the friction of a plain run (`[friction]`), when on
    pub friction: Option<Friction>,
    /// friction during each stage (its override, else `[friction]`), one per `[[stage]]`
    pub stage_friction: Vec<Option<Friction>>,
    /// prescribed motions
    pub motions: Vec<Motion>,
    /// box control, when on
    pub servo: Option<StressServo>,
    /// the targets of the stage schedule in order (empty: a plain run of `steps`)
    pub targets: Vec<Target>,
    /// FIRE 2.0 settings of `relax = "fire"` stages
    pub fire: FireParams,
    /// steps of a plain run
    pub steps: u64,
    /// what is written where
    pub output: OutputPlan,
    /// the fully resolved configuration (TOML) for `run.toml` and checkpoints
    pub resolved_toml: String,
}

impl Plan {
    /// True when the run follows a stage schedule.
    pub fn staged(&self) -> bool {
        !self.stage_friction.is_empty()
    }
}

/// One target of a stage schedule, with its equilibrium criteria
/// ([model: equilibrium criteria](../../../docs/model.md#equilibrium-criteria)).
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// index of its `[[stage]]`
    pub stage: usize,
    /// what the servo controls
    pub mode: ControlMode,
    /// target stress (kPa)
    pub target: f64,
    /// relative tolerance of the window-mean and final stress
    pub tolerance: f64,
    /// window of the criteria (steps)
    pub window: u64,
    /// step budget
    pub max_steps: u64,
    /// bound of the window-mean unbalanced-force ratio (0: off)
    pub force_ratio: f64,
    /// bound of the window-mean unbalanced-torque ratio (0: off)
    pub torque_ratio: f64,
    /// bound of the window-mean kinetic-energy ratio (0: off)
    pub ke_ratio: f64,
    /// bound of the change of e across the window (0: off)
    pub creep: f64,
    /// the kinetic-energy scale N σ_ref d³ (1e-15 J), σ_ref = max(target, stress floor)
    pub ke_scale: f64,
    /// the bath's equipartition kinetic energy 3 N kT (1e-15 J; 0 without a random force)
    pub ke_bath: f64,
    /// inertial-number limit of the servo while this target runs
    pub inertial_number: f64,
    /// how the target is reached
    pub relax: RelaxMethod,
    /// FIRE's masses for this target (the stage's `preconditioner`, else `[fire]`'s)
    pub preconditioner: crate::integrate::fire::Preconditioner,
    /// what a spent budget does
    pub on_budget: OnBudget,
    /// `fire`: largest box strain of one increment
    pub strain_increment: f64,
    /// `fire`: iterations after which a relaxation outside the stress tolerance is cut short
    pub relax_iterations: u64,
    /// `fire`: what a judged state under tension does
    pub on_tension: OnTension,
    /// `fire`: the factor by which a relaxed state may lie across the target from the state
    /// before its increment; beyond it the increment is undone and taken at half its length
    /// (0: off)
    pub overshoot: f64,
    /// `dynamics`: steps the reached target is held under its servo before its row is written
    pub hold: u64,
}

impl Target {
    /// Whether the window means meet every criterion: the window mean and the final stress
    /// within tolerance, and each ratio at or below its bound (a bound of 0 is off).
    pub fn met(&self, means: &crate::protocol::Equilibrium, last_stress: f64) -> bool {
        let within = |x: f64| (x - self.target).abs() <= self.tolerance * self.target;
        let ok = |x: f64, bound: f64| bound == 0.0 || x <= bound;
        within(means.stress)
            && within(last_stress)
            && ok(means.force_ratio, self.force_ratio)
            && ok(means.torque_ratio, self.torque_ratio)
            && ok(means.ke_ratio, self.ke_ratio)
            && ok(means.creep, self.creep)
    }
}

/// A resolved `[[motion]]` (LAMMPS `fix move`, `fix setforce`, `fix addforce`).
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

/// Output settings.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputPlan {
    /// steps between rows of thermo.csv
    pub thermo_every: u64,
    /// steps between checkpoints (0: only at the end and on interrupt)
    pub checkpoint_every: u64,
    /// steps between trajectory frames (0: step 0 and stage ends only)
    pub dump_every: u64,
    /// trajectory columns
    pub dump_columns: Vec<DumpColumn>,
    /// per-step contact trace of one particle
    pub trace: Option<TracePlan>,
    /// steps between VTK frames (None: no VTK output)
    pub vtu_every: Option<u64>,
    /// steps between GSD frames (None: no GSD output)
    pub gsd_every: Option<u64>,
}

/// `[output.trace]`, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct TracePlan {
    /// file name in the output folder
    pub file: String,
    /// index of the traced particle
    pub particle: usize,
    /// steps between rows
    pub every: u64,
}
