//! The configuration schema: serde structs read straight from TOML (`deny_unknown_fields`).
//! Units are the internal ones (µm, pg, µs, K) unless a key says otherwise; the reference is
//! `docs/config.md`. This file holds the model keys (system, interaction, friction,
//! integrator, thermostat, neighbour list, run); `loading.rs` the protocol keys and
//! `output.rs` the output keys.

use super::clay_params::DomainPairConfig;
use super::loading::{ControlConfig, MotionConfig, StageConfig};
use super::output::OutputConfig;
use crate::integrate::Rotation;
use crate::protocol::prepare::Orientation;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A whole run configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// where the particles come from
    #[serde(default)]
    pub system: SystemConfig,
    /// the pair interaction
    pub interaction: InteractionConfig,
    /// interparticle friction (clay potential only)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionConfig>,
    /// time integration
    #[serde(default)]
    pub integrator: IntegratorConfig,
    /// damping / thermostat
    #[serde(default)]
    pub thermostat: ThermostatConfig,
    /// neighbour list
    #[serde(default)]
    pub neighbor: NeighborConfig,
    /// box control (stress servo)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<ControlConfig>,
    /// FIRE 2.0 settings of stages with `relax = "fire"` (LAMMPS `min_modify` defaults)
    #[serde(default)]
    pub fire: crate::integrate::fire::FireParams,
    /// run length and threads
    #[serde(default)]
    pub run: RunConfig,
    /// prescribed motion of chosen particles
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub motion: Vec<MotionConfig>,
    /// a schedule of loading stages (replaces `run.steps`)
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stage: Vec<StageConfig>,
    /// output files
    #[serde(default)]
    pub output: OutputConfig,
}

/// `[system]`: a LAMMPS data file or a lattice.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemConfig {
    /// LAMMPS data file (atom_style ellipsoid, units micro), relative to the config file
    pub data: Option<PathBuf>,
    /// simple-cubic lattice
    pub lattice: Option<LatticeConfig>,
    /// initial velocities (overrides those of a data file)
    pub velocity: Option<VelocityConfig>,
}

/// `[system.lattice]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeConfig {
    /// particles per axis [nx, ny, nz]
    pub n: [usize; 3],
    /// lattice spacing (µm)
    pub spacing: f64,
    /// full axes (diameters) of the ellipsoid along body x, y, z (µm), as LAMMPS `shape`
    #[serde(default = "default_diameters")]
    pub diameters: [f64; 3],
    /// density (pg/µm³; 2.6 = 2600 kg/m³)
    #[serde(default = "default_density")]
    pub density: f64,
    /// `random` (uniform) or `aligned`
    #[serde(default)]
    pub orientation: Orientation,
    /// seed of the orientation stream (Xoshiro256++)
    #[serde(default = "default_seed")]
    pub seed: u64,
}

/// `[system.velocity]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocityConfig {
    /// temperature of the Gaussian velocities (K)
    pub temperature: f64,
    /// seed of the velocity stream (Xoshiro256++)
    #[serde(default = "default_seed")]
    pub seed: u64,
}

/// Which pair interaction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum InteractionKind {
    /// LAMMPS `pair_style gayberne`
    #[serde(rename = "gay-berne")]
    GayBerne,
    /// the three-domain clay potential (docs/model.md#the-clay-potential)
    #[serde(rename = "clay")]
    Clay,
}

/// `[interaction]`. Which keys apply depends on `kind`; `validate` names any that do not.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionConfig {
    /// `gay-berne` or `clay`
    pub kind: InteractionKind,
    /// γ: shift of the radial function (gay-berne)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// υ: exponent of η
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upsilon: Option<f64>,
    /// μ: exponent of χ
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// centre–centre cut-off (µm)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cutoff: Option<f64>,
    /// `pair_coeff` lines (gay-berne)
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coeff: Vec<CoeffConfig>,
    /// built-in clay parameter set: `kaolinite-ph4` or `kaolinite-ph8` (clay)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// clay parameter file written by `claymd calibrate`, relative to this config (clay)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameters: Option<PathBuf>,
    /// where the clay tables came from (`preset kaolinite-ph8` or the parameter file); written
    /// into `run.toml` when a preset or file is resolved into tables, informational only
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// A: exponent of the face weights w = (cos²θ)^A (clay)
    #[serde(default, rename = "A", skip_serializing_if = "Option::is_none")]
    pub a_exp: Option<f64>,
    /// relative well depths per domain (clay)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wells: Option<WellsConfig>,
    /// radial functions per domain pair (clay)
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub domain_pair: Vec<DomainPairConfig>,
    /// `exact` (default) or `reference` forces and torques (clay)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forces: Option<crate::interaction::clay::ForceModel>,
    /// `berne-pechukas` (default) or `exact` gap (clay)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap: Option<crate::interaction::clay::GapModel>,
    /// `centre-line` (default, the paper's) or `closest-point` face weights (clay)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<crate::interaction::clay::WeightModel>,
    /// gap up to which a pair counts as associated (µm; default 0.02 = 20 nm) (clay)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub h_assoc: Option<f64>,
}

/// `[interaction.wells]`: relative well depths [ε_a, ε_b, ε_c] per domain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WellsConfig {
    /// silica face
    #[serde(rename = "Si", default = "unit3")]
    pub si: [f64; 3],
    /// alumina face (must equal `Si`)
    #[serde(rename = "Af", default = "unit3")]
    pub af: [f64; 3],
    /// edge (kept for the reference code's parameter layout; χ uses the face wells)
    #[serde(rename = "E", default = "unit3")]
    pub e: [f64; 3],
}

impl Default for WellsConfig {
    fn default() -> Self {
        WellsConfig { si: unit3(), af: unit3(), e: unit3() }
    }
}

pub(super) fn unit3() -> [f64; 3] {
    [1.0; 3]
}

/// `[[interaction.coeff]]`: LAMMPS `pair_coeff I J ε σ εia εib εic εja εjb εjc`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoeffConfig {
    /// the type pair [I, J] (LAMMPS types, from 1)
    pub types: [u32; 2],
    /// ε (energy)
    pub epsilon: f64,
    /// σ (µm)
    pub sigma: f64,
    /// relative well depths of type I
    pub well_i: [f64; 3],
    /// relative well depths of type J
    pub well_j: [f64; 3],
}

/// `[friction]`: the Coulomb spring–slider (docs/model.md#friction).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionConfig {
    /// Coulomb coefficient μ
    pub mu: f64,
    /// friction cut-off (µm; 0.2 = 200 nm): active while h ≤ h_f
    pub h_f: f64,
    /// tangential stiffness (1e-3 N/m; 1e5 = 100 N/m)
    #[serde(default = "default_k_t")]
    pub k_t: f64,
    /// tangential damping rate (1/µs)
    #[serde(default)]
    pub gamma_t: f64,
    /// `rotate-rescale` (default) or `project`
    #[serde(default)]
    pub tangent_update: crate::interaction::friction::TangentUpdate,
    /// include the affine part of the relative motion when the box deforms (default true)
    #[serde(default = "default_true")]
    pub affine_slip: bool,
    /// `midpoint` (default) or `reference`
    #[serde(default)]
    pub contact_point: crate::interaction::friction::ContactPoint,
    /// contact normal: `centre-line` (default, the reference code) or `gap-gradient`
    #[serde(default)]
    pub normal: crate::interaction::friction::FrictionNormal,
    /// Coulomb limit: `magnitude` (default, μ|F_n|) or `repulsive` (μ max(F_n, 0))
    #[serde(default)]
    pub cap: crate::interaction::friction::FrictionCap,
    /// per-type-pair overrides
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pair: Vec<FrictionPairConfig>,
}

/// `[[friction.pair]]`: overrides for one pair of particle types.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionPairConfig {
    /// particle types [I, J] (of the data file, from 1)
    pub types: [u32; 2],
    /// μ
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// h_f (µm)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub h_f: Option<f64>,
    /// k_t (1e-3 N/m)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_t: Option<f64>,
    /// γ_t (1/µs)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_t: Option<f64>,
}

pub(super) fn default_k_t() -> f64 {
    1e5
}

/// `[integrator]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorConfig {
    /// time step (µs)
    #[serde(default = "default_timestep")]
    pub timestep: f64,
    /// `no-squish` (default), `richardson` or `symmetric-top`
    #[serde(default)]
    pub rotation: Rotation,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        IntegratorConfig { timestep: default_timestep(), rotation: Rotation::default() }
    }
}

/// Thermostat kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ThermostatKind {
    /// plain NVE (default)
    #[default]
    None,
    /// Langevin damping on translation and rotation
    Langevin,
    /// Cundall's local (non-viscous) damping of the net force and torque, `coefficient`
    Local,
}

/// `[thermostat]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermostatConfig {
    /// `none`, `langevin` or `local`
    #[serde(default)]
    pub kind: ThermostatKind,
    /// bath temperature (K)
    #[serde(default = "default_temperature")]
    pub temperature: f64,
    /// translational damping time (µs)
    #[serde(default = "default_damp")]
    pub damp_trans: f64,
    /// rotational damping time (µs)
    #[serde(default = "default_damp")]
    pub damp_rot: f64,
    /// include the random force (false: drag only)
    #[serde(default = "default_true")]
    pub random: bool,
    /// seed of the counter-based random stream
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// `local`: the damping coefficient α (Yade's default 0.2)
    #[serde(default = "default_local_damping")]
    pub coefficient: f64,
}

fn default_local_damping() -> f64 {
    0.2
}

impl Default for ThermostatConfig {
    fn default() -> Self {
        ThermostatConfig {
            kind: ThermostatKind::None,
            temperature: default_temperature(),
            damp_trans: default_damp(),
            damp_rot: default_damp(),
            random: true,
            seed: default_seed(),
            coefficient: default_local_damping(),
        }
    }
}

/// `[neighbor]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeighborConfig {
    /// Verlet skin (µm)
    #[serde(default = "default_skin")]
    pub skin: f64,
    /// list only the pairs whose gap can come within the gap cut-off before the next rebuild
    /// (clay; no effect for Gay-Berne)
    #[serde(default = "default_true")]
    pub gap_aware: bool,
    /// reorder the particles in space (cell order) every this many list builds, for cache
    /// locality (LAMMPS `atom_modify sort`); 0: never
    #[serde(default = "default_sort_every")]
    pub sort_every: u64,
    /// only samples of at least this many particles are reordered (smaller ones fit in cache)
    #[serde(default = "default_sort_above")]
    pub sort_above: usize,
}

impl Default for NeighborConfig {
    fn default() -> Self {
        NeighborConfig { skin: default_skin(), gap_aware: true, sort_every: default_sort_every(), sort_above: default_sort_above() }
    }
}

fn default_sort_every() -> u64 {
    20
}
fn default_sort_above() -> usize {
    8192
}

/// `[run]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// number of MD steps of a plain run
    #[serde(default)]
    pub steps: u64,
    /// worker threads (0 or absent: all cores; the CLI's --threads wins)
    #[serde(default)]
    pub threads: usize,
}

pub(super) fn default_diameters() -> [f64; 3] {
    [2.0, 2.0, 0.2]
}
pub(super) fn default_density() -> f64 {
    2.6
}
pub(super) fn default_seed() -> u64 {
    20240812
}
pub(super) fn default_timestep() -> f64 {
    0.001
}
pub(super) fn default_temperature() -> f64 {
    300.0
}
pub(super) fn default_damp() -> f64 {
    1.0
}
pub(super) fn default_true() -> bool {
    true
}
pub(super) fn default_skin() -> f64 {
    0.3
}
pub(super) fn default_thermo_every() -> u64 {
    100
}
pub(super) fn default_checkpoint_every() -> u64 {
    10_000
}
pub(super) fn default_dump_every() -> u64 {
    1000
}
/// Default dump columns: `id type x y z quatw quati quatj quatk shapex shapey shapez`.
pub fn default_dump_columns() -> Vec<String> {
    crate::io::dump::DEFAULT_COLUMNS.iter().map(|s| s.to_string()).collect()
}
