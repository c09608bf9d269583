//! Protocol keys: `[[stage]]` schedules, `[control]` (the stress servo) and `[[motion]]`
//! (prescribed motion).

use super::schema::FrictionConfig;
use crate::integrate::fire::Preconditioner;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Kind of a loading stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StageKind {
    /// the sample as `[system]` prepares it (no loading)
    Prepare,
    /// isotropic compression to `p_kpa`
    Isotropic,
    /// one-dimensional loading through `targets_kpa` in order
    Oedometer,
}

/// `[[stage]]`: one loading stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageConfig {
    /// `prepare`, `isotropic` or `oedometer`
    pub kind: StageKind,
    /// isotropic target p' (kPa)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p_kpa: Option<f64>,
    /// oedometer targets σ'_v (kPa), in order (up or down)
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub targets_kpa: Vec<f64>,
    /// log-spaced segments `[from, to, per_decade]` appended after `targets_kpa`: each gives
    /// the targets from·10^(k/per_decade) strictly after `from` up to `to` inclusive (up or
    /// down), so `[[0.1, 200, 10], [200, 10, 10], [10, 1000, 10]]` is the paper's loop
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub log_steps: Vec<[f64; 3]>,
    /// relative tolerance of the window-averaged stress
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// how each target is reached: damped `dynamics` under the servo, or `fire` (strain
    /// increments at a fixed box, each relaxed by FIRE 2.0)
    #[serde(default)]
    pub relax: RelaxMethod,
    /// window of the equilibrium criteria (steps), or `"auto"`: from the sample's inertial and
    /// viscous relaxation times at the target stress, at least 1000 steps (dynamics only)
    #[serde(default)]
    pub window: Window,
    /// step budget per target (for `fire`: FIRE iterations)
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// what a target that spends its budget does: `stop` the run (with a checkpoint, to be
    /// continued with a larger budget) or `continue` to the next target (marked `converged = 0`)
    #[serde(default)]
    pub on_budget: OnBudget,
    /// equilibrium: window mean of Σ_k|F_k| / Σ_pairs|F_ij| must be at most this (0: off)
    #[serde(default = "default_force_ratio")]
    pub force_ratio: f64,
    /// equilibrium: window mean of Σ_k|τ_k| / (a Σ_pairs|F_ij|), a the platelet radius, must be
    /// at most this (0: off)
    #[serde(default = "default_force_ratio")]
    pub torque_ratio: f64,
    /// equilibrium: window mean of the kinetic energy (less the bath's equipartition value when
    /// a random thermostat is on) over N σ' d³ must be at most this (0: off)
    #[serde(default = "default_ke_ratio")]
    pub ke_ratio: f64,
    /// equilibrium: the change of the void ratio across the window, |e_last − e_first|, must
    /// be at most this (0: off)
    #[serde(default = "default_creep")]
    pub creep: f64,
    /// `fire` only: the largest box strain of one increment (per axis)
    #[serde(default = "default_strain_increment")]
    pub strain_increment: f64,
    /// `fire` only: FIRE iterations after which a relaxation whose stress is more than ten
    /// tolerances from the target is cut short by the next increment (nearer the target a
    /// relaxation goes on until it is relaxed)
    #[serde(default = "default_relax_iterations")]
    pub relax_iterations: u64,
    /// `fire` only: what a judged state under tension (σ < −tolerance · target: a cohesive
    /// network pulling on the box) does: hand the rest of the target to `fire-box`, or go on
    /// with compressive increments
    #[serde(default)]
    pub on_tension: OnTension,
    /// `fire` only: a relaxed state that lies across the target from the state before its
    /// increment by more than this factor (above `overshoot`·target coming from below, below
    /// target/`overshoot` coming from above) is undone, and the increment taken again at half
    /// its length, up to ten times; the rest of the target steps no further (0: off)
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub overshoot: f64,
    /// `fire` and `fire-box` only: FIRE's masses during this stage (replaces
    /// `[fire] preconditioner`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preconditioner: Option<Preconditioner>,
    /// inertial-number limit during this stage (replaces `control.inertial_number`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertial_number: Option<f64>,
    /// `prepare` only: take the sample from the checkpoint of another run (its output
    /// folder, relative to this config file) instead of `[system]`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<PathBuf>,
    /// friction during this stage (replaces `[friction]`; `{ mu = 0.0, h_f = … }` to switch it off)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionConfig>,
    /// `isotropic` only: what the box is servoed on, the mean stress p' (`mean`) or every
    /// normal stress on its own (`each-axis`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo: Option<IsotropicServo>,
    /// `dynamics` only: steps each reached target is held under its servo before its row is
    /// written (the creep over the hold is reported; 0: no hold)
    #[serde(default, skip_serializing_if = "is_zero")]
    pub hold: u64,
}

fn is_zero(x: &u64) -> bool {
    *x == 0
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

/// What an isotropic stage servoes the box on (docs/config.md#stage).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IsotropicServo {
    /// the three axes together on p' = tr σ/3: the other normal stresses may differ from it
    #[default]
    Mean,
    /// each axis on its own normal stress σ_aa, the target met when every one is within
    /// tolerance
    EachAxis,
}

fn default_force_ratio() -> f64 {
    1e-3
}
fn default_ke_ratio() -> f64 {
    1e-4
}
fn default_creep() -> f64 {
    1e-3
}
fn default_strain_increment() -> f64 {
    0.01
}
fn default_relax_iterations() -> u64 {
    2000
}

/// How the targets of a stage are reached (docs/config.md#relaxation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RelaxMethod {
    /// damped dynamics under the stress servo, judged over a window
    #[default]
    Dynamics,
    /// strain increments at a fixed box, each relaxed to static equilibrium by FIRE 2.0
    Fire,
    /// FIRE 2.0 over the particles and the box strain of the controlled axes together: one
    /// relaxation of the enthalpy at the target stress (LAMMPS `fix box/relax` with a minimiser)
    FireBox,
}

impl RelaxMethod {
    /// Reached by FIRE relaxation (`fire` or `fire-box`): a step is one FIRE iteration.
    pub fn is_fire(self) -> bool {
        matches!(self, RelaxMethod::Fire | RelaxMethod::FireBox)
    }
}

/// What a `fire` target does with a judged state under tension (docs/config.md#stage).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnTension {
    /// relax particles and box together (`fire-box`) for the rest of the target
    #[default]
    FireBox,
    /// go on with strain increments at a fixed box
    Increment,
    /// go on with strain increments at a fixed box, bracketing the target: an increment
    /// after which the stress has crossed the target is followed by half of it back, and
    /// no increment is longer than the one before it, so that the box closes in on the
    /// target between a network in tension and one pressed into its cores instead of
    /// jumping between the two (docs/model.md#quasi-static-loading)
    Bracket,
}

/// What a target does when it spends its step budget without meeting its criteria.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnBudget {
    /// stop the run with a message and a checkpoint
    #[default]
    Stop,
    /// write the row with `converged = 0` and go on to the next target
    Continue,
}

/// The window of the equilibrium criteria: a number of steps, or `"auto"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Window {
    /// from the relaxation times at the target stress (docs/model.md#equilibrium-criteria)
    #[default]
    Auto,
    /// this many steps
    Steps(u64),
}

impl Serialize for Window {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Window::Auto => s.serialize_str("auto"),
            Window::Steps(n) => s.serialize_u64(*n),
        }
    }
}

impl<'de> Deserialize<'de> for Window {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Window;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number of steps or \"auto\"")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<Window, E> {
                Ok(Window::Steps(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Window, E> {
                u64::try_from(v).map(Window::Steps).map_err(|_| E::custom(format!("window must be ≥ 1 or \"auto\", not {v}")))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<Window, E> {
                match v {
                    "auto" => Ok(Window::Auto),
                    _ => Err(E::custom(format!("window must be a number of steps or \"auto\", not \"{v}\""))),
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl StageConfig {
    /// The oedometer targets in order: `targets_kpa`, then the `log_steps` segments expanded
    /// (the last point of a segment is exactly `to`).
    pub fn targets(&self) -> Vec<f64> {
        let mut out = self.targets_kpa.clone();
        for &[a, b, n] in &self.log_steps {
            let decades = (b / a).log10();
            let steps = (decades.abs() * n).ceil().max(1.0) as usize;
            for k in 1..=steps {
                let t = if k == steps { b } else { a * 10f64.powf(decades * k as f64 / steps as f64) };
                out.push(t);
            }
        }
        out
    }
}

fn default_tolerance() -> f64 {
    0.01
}
fn default_max_steps() -> u64 {
    1_000_000
}

/// `[[motion]]`: prescribed motion of particles chosen by id (as LAMMPS `fix move`,
/// `fix setforce` and `fix addforce`): the listed velocity components follow a schedule of
/// segments (their forces are discarded), the other components stay free and feel
/// `add_force`; `fix_orientation` holds the orientation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    /// particle ids
    pub ids: Vec<u64>,
    /// prescribed velocity components, any of `"x"`, `"y"`, `"z"`
    #[serde(default)]
    pub prescribe: Vec<String>,
    /// hold the orientation fixed (zero torque and angular momentum)
    #[serde(default)]
    pub fix_orientation: bool,
    /// constant force added to the free components (1e-9 N)
    #[serde(default)]
    pub add_force: [f64; 3],
    /// velocity schedule; after the last segment the prescribed components are at rest
    #[serde(default)]
    pub segment: Vec<SegmentConfig>,
}

/// `[[motion.segment]]`: a velocity held for a duration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentConfig {
    /// velocity (µm/µs = m/s); only the prescribed components are used
    pub velocity: [f64; 3],
    /// duration (µs)
    pub duration: f64,
}

/// `[control]`: a stress servo on the box (see `control`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlConfig {
    /// `isotropic` (p' = tr σ/3, all axes) or `oedometer` (σ_zz, L_z only)
    pub mode: crate::control::ControlMode,
    /// target stress (kPa)
    pub target_kpa: f64,
    /// inertial-number limit of the strain rate
    #[serde(default = "default_inertial_number")]
    pub inertial_number: f64,
    /// viscous-number limit of the strain rate, J = ε̇ ζ/(σ' d) with the drag ζ the damping
    /// actually applies (no limit without drag)
    #[serde(default = "default_inertial_number")]
    pub viscous_number: f64,
    /// largest strain per step
    #[serde(default = "default_max_strain")]
    pub max_strain_per_step: f64,
    /// floor of the reference stress in the rate law (kPa)
    #[serde(default = "default_stress_floor")]
    pub stress_floor_kpa: f64,
    /// relative stress error at which the strain rate saturates at its cap
    #[serde(default = "default_band")]
    pub proportional_band: f64,
}

fn default_band() -> f64 {
    0.1
}

fn default_inertial_number() -> f64 {
    1e-3
}
fn default_max_strain() -> f64 {
    1e-5
}
fn default_stress_floor() -> f64 {
    0.1
}
