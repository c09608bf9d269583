//! Protocol keys: `[[stage]]` schedules, `[control]` (the stress servo) and `[[motion]]`
//! (prescribed motion).

use super::schema::FrictionConfig;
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
    /// window of the equilibrium criterion (steps)
    #[serde(default = "default_window")]
    pub window: u64,
    /// step budget per target; reaching it is reported as not converged
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// equilibrium: window mean of Σ_k|F_k| / Σ_pairs|F_ij| must be below this (0: off)
    #[serde(default = "default_force_ratio")]
    pub force_ratio: f64,
    /// equilibrium: window mean of the kinetic energy over the window mean of |pair energy|
    /// must be below this (0: off)
    #[serde(default = "default_ke_ratio")]
    pub ke_ratio: f64,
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
}

fn default_force_ratio() -> f64 {
    1e-3
}
fn default_ke_ratio() -> f64 {
    1e-4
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
fn default_window() -> u64 {
    1000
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
