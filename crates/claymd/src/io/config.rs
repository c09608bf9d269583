//! Run configuration: serde structs read straight from TOML (`deny_unknown_fields`), dotted
//! `--set` overrides, and one validation pass that reports every problem with its key path,
//! value and allowed range. Units are the internal ones (µm, pg, µs, K) unless a key says
//! otherwise. The reference is `docs/config.md`.

use crate::error::{ConfigProblem, Error, Result};
use crate::integrate::Rotation;
use crate::protocol::prepare::Orientation;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The built-in default run (`claymd run` without a config): also `examples/quickstart.toml`.
pub const DEFAULT_CONFIG: &str = include_str!("../presets/default.toml");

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
    /// the three-domain clay potential (SPEC §2)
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

fn unit3() -> [f64; 3] {
    [1.0; 3]
}

/// `[[interaction.domain_pair]]`: one radial function with the reference code's names
/// (`gammasb sigma cfa cfb cfc h_th a_q b_q c_q` → `gamma_sb sigma c12 c6 c3 h_th a_q b_q c_q`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainPairConfig {
    /// `Af-Af`, `Af-Si`, `Si-Si`, `Af-E`, `Si-E` or `E-E`
    pub pair: String,
    /// γ_sb
    pub gamma_sb: f64,
    /// σ (µm)
    pub sigma: f64,
    /// C12 (1e-15 J)
    pub c12: f64,
    /// C6 (1e-15 J)
    pub c6: f64,
    /// C3 (1e-15 J)
    pub c3: f64,
    /// start of the quadratic core (µm)
    pub h_th: f64,
    /// core a_q (1e-15 J/µm²)
    pub a_q: f64,
    /// core b_q (1e-15 J/µm)
    pub b_q: f64,
    /// core c_q (1e-15 J)
    pub c_q: f64,
}

impl DomainPairConfig {
    /// The radial function these coefficients describe.
    pub fn radial(&self) -> crate::dlvo::calibrate::RadialParams {
        crate::dlvo::calibrate::RadialParams {
            gamma_sb: self.gamma_sb,
            sigma: self.sigma,
            c12: self.c12,
            c6: self.c6,
            c3: self.c3,
            h_th: self.h_th,
            a_q: self.a_q,
            b_q: self.b_q,
            c_q: self.c_q,
        }
    }

    /// The table entry of a fitted radial function.
    pub fn from_radial(pair: crate::dlvo::DomainPair, p: &crate::dlvo::calibrate::RadialParams) -> Self {
        DomainPairConfig {
            pair: pair.label().into(),
            gamma_sb: p.gamma_sb,
            sigma: p.sigma,
            c12: p.c12,
            c6: p.c6,
            c3: p.c3,
            h_th: p.h_th,
            a_q: p.a_q,
            b_q: p.b_q,
            c_q: p.c_q,
        }
    }
}

/// A clay parameter file (`claymd calibrate` output, and the built-in presets).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClayParamFile {
    /// how the parameters were made (informational)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<toml::Table>,
    /// υ
    pub upsilon: f64,
    /// μ
    pub mu: f64,
    /// A
    #[serde(rename = "A")]
    pub a_exp: f64,
    /// centre–centre cut-off (µm)
    pub cutoff: f64,
    /// well depths
    #[serde(default)]
    pub wells: WellsConfig,
    /// radial functions
    pub domain_pair: Vec<DomainPairConfig>,
}

/// Built-in clay presets: (name, parameter-file text).
pub const CLAY_PRESETS: &[(&str, &str)] =
    &[("kaolinite-ph4", include_str!("../presets/kaolinite-ph4.toml")), ("kaolinite-ph8", include_str!("../presets/kaolinite-ph8.toml"))];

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

/// `[friction]`: the Coulomb spring–slider (SPEC §4).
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

fn default_k_t() -> f64 {
    1e5
}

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

/// `[integrator]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorConfig {
    /// time step (µs)
    #[serde(default = "default_timestep")]
    pub timestep: f64,
    /// `no-squish` (default) or `richardson`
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
}

/// `[thermostat]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermostatConfig {
    /// `none` or `langevin`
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
        }
    }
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

/// `[neighbor]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeighborConfig {
    /// Verlet skin (µm)
    #[serde(default = "default_skin")]
    pub skin: f64,
}

impl Default for NeighborConfig {
    fn default() -> Self {
        NeighborConfig { skin: default_skin() }
    }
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

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// steps between rows of thermo.csv (step 0 and the last step are always written)
    #[serde(default = "default_thermo_every")]
    pub thermo_every: u64,
    /// steps between checkpoints (0: only at the end and on interrupt)
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
    /// trajectory
    #[serde(default)]
    pub dump: DumpConfig,
    /// per-step trace of one particle's frictional contact (e.g. `slide.csv`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trace: Option<TraceConfig>,
}

/// `[output.trace]`: the frictional contact of one particle, one row per `every` steps, columns
/// `time, disp_x, disp_y, fn, mu_fn, ft_x, ft_y, ft_z, ft, sliding`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TraceConfig {
    /// file name in the output folder
    #[serde(default = "default_trace_file")]
    pub file: String,
    /// id of the traced particle
    pub id: u64,
    /// steps between rows
    #[serde(default = "default_one")]
    pub every: u64,
}

fn default_trace_file() -> String {
    "slide.csv".into()
}

fn default_one() -> u64 {
    1
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            thermo_every: default_thermo_every(),
            checkpoint_every: default_checkpoint_every(),
            dump: DumpConfig::default(),
            trace: None,
        }
    }
}

/// `[output.dump]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DumpConfig {
    /// steps between frames (0: only step 0); step 0 is always written
    #[serde(default = "default_dump_every")]
    pub every: u64,
    /// LAMMPS `dump custom` columns
    #[serde(default = "default_dump_columns")]
    pub columns: Vec<String>,
}

impl Default for DumpConfig {
    fn default() -> Self {
        DumpConfig { every: default_dump_every(), columns: default_dump_columns() }
    }
}

fn default_diameters() -> [f64; 3] {
    [2.0, 2.0, 0.2]
}
fn default_density() -> f64 {
    2.6
}
fn default_seed() -> u64 {
    20240812
}
fn default_timestep() -> f64 {
    0.001
}
fn default_temperature() -> f64 {
    300.0
}
fn default_damp() -> f64 {
    1.0
}
fn default_true() -> bool {
    true
}
fn default_skin() -> f64 {
    0.3
}
fn default_thermo_every() -> u64 {
    100
}
fn default_checkpoint_every() -> u64 {
    10_000
}
fn default_dump_every() -> u64 {
    1000
}
/// Default dump columns: `id type x y z quatw quati quatj quatk shapex shapey shapez`.
pub fn default_dump_columns() -> Vec<String> {
    crate::io::dump::DEFAULT_COLUMNS.iter().map(|s| s.to_string()).collect()
}

/// Apply a `key.path=value` override to a TOML table. The value is read as TOML
/// (`2000`, `0.5`, `"text"`, `[1, 2]`, `true`); a bare word that is not TOML is a string.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> std::result::Result<(), String> {
    let (path, value) = assignment.split_once('=').ok_or_else(|| format!("--set {assignment}: expected key.path=value"))?;
    let path = path.trim();
    let value = value.trim();
    if path.is_empty() || path.split('.').any(|k| k.is_empty()) {
        return Err(format!("--set {assignment}: empty key in path"));
    }
    let parsed: toml::Value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("key v"),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let keys: Vec<&str> = path.split('.').collect();
    let mut cur = table;
    for (n, k) in keys.iter().enumerate() {
        // `name[i]` selects table i of an array of tables (e.g. `stage[2].friction.mu`)
        let (name, index) = match k.strip_suffix(']').and_then(|x| x.split_once('[')) {
            Some((name, i)) => {
                (name, Some(i.parse::<usize>().map_err(|_| format!("--set {assignment}: `{k}`: the index must be a number"))?))
            }
            None => (*k, None),
        };
        let last = n + 1 == keys.len();
        if last && index.is_none() {
            cur.insert(name.to_string(), parsed);
            return Ok(());
        }
        let whole = keys[..=n].join(".");
        let entry = match index {
            Some(i) => {
                let arr = cur
                    .get_mut(name)
                    .and_then(|v| v.as_array_mut())
                    .ok_or_else(|| format!("--set {assignment}: `{name}` is not an array of tables"))?;
                let len = arr.len();
                let v = arr.get_mut(i).ok_or_else(|| format!("--set {assignment}: `{whole}`: index out of range (it has {len})"))?;
                if last {
                    *v = parsed;
                    return Ok(());
                }
                v
            }
            None => cur.entry(name.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new())),
        };
        cur = entry.as_table_mut().ok_or_else(|| format!("--set {assignment}: `{whole}` is not a table"))?;
    }
    Ok(())
}

/// A configuration read from text, with the folder that relative paths are taken from.
#[derive(Clone, Debug)]
pub struct LoadedConfig {
    /// the parsed configuration
    pub config: Config,
    /// folder of the config file (relative `system.data` is resolved against it)
    pub base_dir: PathBuf,
    /// name for messages (file path or `<built-in default>`)
    pub origin: String,
    /// stem used for the default output folder `runs/<name>/`
    pub name: String,
}

impl LoadedConfig {
    /// Parse TOML text, apply overrides, deserialise and validate.
    pub fn from_str(text: &str, origin: &str, base_dir: &Path, name: &str, overrides: &[String]) -> Result<Self> {
        let parse_err = |message: String| Error::ConfigParse { path: origin.to_string(), message };
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| parse_err(e.to_string()))?;
        for o in overrides {
            apply_override(&mut table, o).map_err(parse_err)?;
        }
        let config: Config = if overrides.is_empty() {
            toml::from_str(text).map_err(|e: toml::de::Error| parse_err(e.to_string()))?
        } else {
            Config::deserialize(toml::Value::Table(table)).map_err(|e| parse_err(format!("after --set: {e}")))?
        };
        let mut config = config;
        let problems = validate(&config);
        if !problems.is_empty() {
            return Err(Error::ConfigInvalid { path: origin.to_string(), problems });
        }
        if config.interaction.kind == InteractionKind::Clay {
            resolve_clay_source(&mut config.interaction, base_dir)?;
            let problems = validate_clay_tables(&config.interaction);
            if !problems.is_empty() {
                return Err(Error::ConfigInvalid { path: origin.to_string(), problems });
            }
        }
        Ok(LoadedConfig { config, base_dir: base_dir.to_path_buf(), origin: origin.to_string(), name: name.to_string() })
    }

    /// Read a config file.
    pub fn from_file(path: &Path, overrides: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("run").to_string();
        Self::from_str(&text, &path.display().to_string(), &base, &name, overrides)
    }

    /// The built-in default configuration.
    pub fn builtin(overrides: &[String]) -> Result<Self> {
        Self::from_str(DEFAULT_CONFIG, "<built-in default>", Path::new("."), "default", overrides)
    }

    /// Absolute path of the data file, if any.
    pub fn data_path(&self) -> Option<PathBuf> {
        self.config.system.data.as_ref().map(|d| {
            let p = if d.is_absolute() { d.clone() } else { self.base_dir.join(d) };
            std::path::absolute(&p).unwrap_or(p)
        })
    }

    /// The run folder a `prepare` stage takes its sample from (`stage[0].from`), resolved
    /// against the config's folder.
    pub fn from_path(&self) -> Option<PathBuf> {
        self.config.stage.first().and_then(|s| s.from.as_ref()).map(|d| {
            let p = if d.is_absolute() { d.clone() } else { self.base_dir.join(d) };
            std::path::absolute(&p).unwrap_or(p)
        })
    }

    /// The fully resolved configuration as TOML (data and `from` paths made absolute), for
    /// `run.toml`.
    pub fn resolved_toml(&self) -> String {
        let mut c = self.config.clone();
        c.system.data = self.data_path();
        if let Some(s) = c.stage.first_mut() {
            s.from = self.from_path();
        }
        toml::to_string(&c).expect("config serialises")
    }
}

struct Problems(Vec<ConfigProblem>);

impl Problems {
    fn push(&mut self, path: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) {
        self.0.push(ConfigProblem { path: path.into(), value: value.to_string(), allowed: allowed.into() });
    }
    fn positive(&mut self, path: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.push(path, v, "must be a finite number > 0");
        }
    }
    fn range(&mut self, path: &str, v: f64, lo: f64, hi: f64) {
        if !(v.is_finite() && v >= lo && v <= hi) {
            self.push(path, v, format!("must be in [{lo}, {hi}]"));
        }
    }
}

/// Dump columns claymd can write.
pub const DUMP_COLUMNS: &[&str] = &[
    "id", "type", "x", "y", "z", "xu", "yu", "zu", "ix", "iy", "iz", "quatw", "quati", "quatj", "quatk", "shapex", "shapey", "shapez",
    "vx", "vy", "vz", "fx", "fy", "fz", "tqx", "tqy", "tqz", "angmomx", "angmomy", "angmomz", "mass",
];

fn validate_gay_berne(i: &InteractionConfig, p: &mut Problems) {
    for (key, v) in [("gamma", i.gamma), ("upsilon", i.upsilon), ("mu", i.mu), ("cutoff", i.cutoff)] {
        if v.is_none() {
            p.push(format!("interaction.{key}"), "(missing)", "required for kind = \"gay-berne\"");
        }
    }
    let clay_only = [
        ("preset", i.preset.is_some()),
        ("parameters", i.parameters.is_some()),
        ("A", i.a_exp.is_some()),
        ("wells", i.wells.is_some()),
        ("domain_pair", !i.domain_pair.is_empty()),
        ("forces", i.forces.is_some()),
        ("gap", i.gap.is_some()),
        ("h_assoc", i.h_assoc.is_some()),
    ];
    for (key, given) in clay_only {
        if given {
            p.push(format!("interaction.{key}"), "(given)", "only for kind = \"clay\"");
        }
    }
    if let Some(g) = i.gamma {
        p.range("interaction.gamma", g, 0.0, 100.0);
    }
    if let Some(u) = i.upsilon {
        p.range("interaction.upsilon", u, 0.0, 100.0);
    }
    if let Some(mu) = i.mu {
        if !(mu.is_finite() && mu > 0.0 && mu <= 100.0) {
            p.push("interaction.mu", mu, "must be in (0, 100]");
        }
    }
    if let Some(c) = i.cutoff {
        p.positive("interaction.cutoff", c);
    }
    if i.coeff.is_empty() {
        p.push("interaction.coeff", "[]", "give at least one [[interaction.coeff]] table (LAMMPS pair_coeff)");
    }
    for (n, cf) in i.coeff.iter().enumerate() {
        let base = format!("interaction.coeff[{n}]");
        for (k, &t) in cf.types.iter().enumerate() {
            if t == 0 {
                p.push(format!("{base}.types[{k}]"), t, "types count from 1");
            }
        }
        p.positive(&format!("{base}.epsilon"), cf.epsilon);
        p.positive(&format!("{base}.sigma"), cf.sigma);
        for (name, w) in [("well_i", cf.well_i), ("well_j", cf.well_j)] {
            for (k, &e) in w.iter().enumerate() {
                p.positive(&format!("{base}.{name}[{k}]"), e);
            }
        }
        for (m, other) in i.coeff.iter().enumerate().take(n) {
            let same = other.types == cf.types || (other.types[0] == cf.types[1] && other.types[1] == cf.types[0]);
            if same {
                p.push(format!("{base}.types"), format!("{:?}", cf.types), format!("duplicates interaction.coeff[{m}]"));
            }
        }
    }
    // per-type wells must agree across lines (LAMMPS would silently take the last)
    let mut wells: Vec<(u32, [f64; 3], String)> = Vec::new();
    for (n, cf) in i.coeff.iter().enumerate() {
        for (t, w, name) in [(cf.types[0], cf.well_i, "well_i"), (cf.types[1], cf.well_j, "well_j")] {
            let path = format!("interaction.coeff[{n}].{name}");
            match wells.iter().find(|(tt, _, _)| *tt == t) {
                Some((_, w0, p0)) if *w0 != w => {
                    p.push(path, format!("{w:?}"), format!("type {t} already has wells {w0:?} from {p0}; a type has one set of wells"))
                }
                Some(_) => {}
                None => wells.push((t, w, path)),
            }
        }
    }
}

fn validate_clay_keys(i: &InteractionConfig, p: &mut Problems) {
    if i.gamma.is_some() {
        p.push("interaction.gamma", "(given)", "only for kind = \"gay-berne\" (the clay potential has γ_sb per domain pair)");
    }
    if !i.coeff.is_empty() {
        p.push("interaction.coeff", "(given)", "only for kind = \"gay-berne\"; the clay potential takes [[interaction.domain_pair]]");
    }
    let explicit =
        i.upsilon.is_some() || i.mu.is_some() || i.a_exp.is_some() || i.cutoff.is_some() || i.wells.is_some() || !i.domain_pair.is_empty();
    match (&i.preset, &i.parameters, explicit) {
        (Some(_), Some(_), _) => {
            p.push("interaction.parameters", "(given with preset)", "give one of preset, parameters or explicit tables")
        }
        (Some(_), None, true) | (None, Some(_), true) => p.push(
            "interaction",
            "(preset or parameters with explicit upsilon/mu/A/cutoff/wells/domain_pair)",
            "give one of preset, parameters or explicit tables",
        ),
        (None, None, false) => p.push(
            "interaction.preset",
            "(missing)",
            "give preset = \"kaolinite-ph4\" | \"kaolinite-ph8\", parameters = FILE, or explicit tables",
        ),
        _ => {}
    }
    if let Some(name) = &i.preset {
        if !CLAY_PRESETS.iter().any(|(n, _)| n == name) {
            p.push(
                "interaction.preset",
                format!("\"{name}\""),
                format!("must be one of {}", CLAY_PRESETS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")),
            );
        }
    }
    if let Some(h) = i.h_assoc {
        p.range("interaction.h_assoc", h, 0.0, 10.0);
    }
}

/// Replace `preset` / `parameters` by the explicit tables they hold.
fn resolve_clay_source(i: &mut InteractionConfig, base_dir: &Path) -> Result<()> {
    let (text, origin) = if let Some(name) = &i.preset {
        let text = CLAY_PRESETS.iter().find(|(n, _)| n == name).map(|(_, t)| t.to_string()).expect("validated preset");
        (text, format!("<preset {name}>"))
    } else if let Some(path) = &i.parameters {
        let full = if path.is_absolute() { path.clone() } else { base_dir.join(path) };
        (std::fs::read_to_string(&full).map_err(|e| Error::io(&full, e))?, full.display().to_string())
    } else {
        return Ok(());
    };
    let f: ClayParamFile =
        toml::from_str(&text).map_err(|e: toml::de::Error| Error::ConfigParse { path: origin.clone(), message: e.to_string() })?;
    // the parameter file records the gap it was calibrated for; using it with the other gap
    // would misplace edge-to-face contacts by 0.32 µm
    let tagged = f.calibration.as_ref().and_then(|c| c.get("gap")).and_then(|g| g.as_str()).map(str::to_string);
    let wanted = match i.gap.unwrap_or_default() {
        crate::interaction::clay::GapModel::BernePechukas => "berne-pechukas",
        crate::interaction::clay::GapModel::Exact => "exact",
    };
    if let Some(t) = tagged.filter(|t| t != wanted) {
        return Err(Error::ConfigInvalid {
            path: origin,
            problems: vec![ConfigProblem {
                path: "interaction.gap".into(),
                value: format!("\"{wanted}\""),
                allowed: format!("the parameters were calibrated for gap = \"{t}\"; use that gap or `claymd calibrate --gap {wanted}`"),
            }],
        });
    }
    i.source = Some(match &i.preset {
        Some(name) => format!("preset {name}"),
        None => origin.clone(),
    });
    i.preset = None;
    i.parameters = None;
    i.upsilon = Some(f.upsilon);
    i.mu = Some(f.mu);
    i.a_exp = Some(f.a_exp);
    i.cutoff = Some(f.cutoff);
    i.wells = Some(f.wells);
    i.domain_pair = f.domain_pair;
    Ok(())
}

/// Check the explicit clay tables (after presets and parameter files are resolved).
pub fn validate_clay_tables(i: &InteractionConfig) -> Vec<ConfigProblem> {
    let mut p = Problems(Vec::new());
    match i.upsilon {
        Some(u) => p.range("interaction.upsilon", u, 0.0, 100.0),
        None => p.push("interaction.upsilon", "(missing)", "required"),
    }
    match i.mu {
        Some(mu) if !(mu.is_finite() && mu > 0.0 && mu <= 100.0) => p.push("interaction.mu", mu, "must be in (0, 100]"),
        None => p.push("interaction.mu", "(missing)", "required"),
        _ => {}
    }
    match i.a_exp {
        Some(a) => p.range("interaction.A", a, 0.5, 100.0),
        None => p.push("interaction.A", "(missing)", "required (A ≥ ½ keeps the weight gradient finite edge-on)"),
    }
    match i.cutoff {
        Some(c) => p.positive("interaction.cutoff", c),
        None => p.push("interaction.cutoff", "(missing)", "required"),
    }
    let w = i.wells.clone().unwrap_or_default();
    for (name, v) in [("Si", w.si), ("Af", w.af), ("E", w.e)] {
        for (k, &e) in v.iter().enumerate() {
            p.positive(&format!("interaction.wells.{name}[{k}]"), e);
        }
    }
    if w.si != w.af {
        p.push(
            "interaction.wells.Af",
            format!("{:?}", w.af),
            format!("must equal interaction.wells.Si = {:?}: the face type switches as a platelet turns edge-on, and different wells would make U jump (SPEC §2.3)", w.si),
        );
    }
    let mut seen = Vec::new();
    for (n, d) in i.domain_pair.iter().enumerate() {
        let base = format!("interaction.domain_pair[{n}]");
        match crate::dlvo::DomainPair::from_label(&d.pair) {
            None => p.push(format!("{base}.pair"), format!("\"{}\"", d.pair), "must be one of Af-Af, Af-Si, Si-Si, Af-E, Si-E, E-E"),
            Some(dp) if seen.contains(&dp) => p.push(format!("{base}.pair"), format!("\"{}\"", d.pair), "given twice"),
            Some(dp) => seen.push(dp),
        }
        p.positive(&format!("{base}.sigma"), d.sigma);
        p.range(&format!("{base}.gamma_sb"), d.gamma_sb, 0.0, 1e6);
        p.range(&format!("{base}.h_th"), d.h_th, -10.0, 10.0);
        for (k, v) in [("c12", d.c12), ("c6", d.c6), ("c3", d.c3), ("a_q", d.a_q), ("b_q", d.b_q), ("c_q", d.c_q)] {
            if !v.is_finite() {
                p.push(format!("{base}.{k}"), v, "must be finite");
            }
        }
        if d.h_th + d.gamma_sb * d.sigma <= 0.0 {
            p.push(format!("{base}.h_th"), d.h_th, "h_th + γ_sb σ must be > 0 so that ϱ stays finite above the core");
        }
    }
    for dp in crate::dlvo::DomainPair::ALL {
        if !seen.contains(&dp) {
            p.push("interaction.domain_pair", format!("(no {})", dp.label()), "all six domain pairs are needed");
        }
    }
    p.0
}

/// Check every value of a parsed configuration; returns all problems found.
pub fn validate(c: &Config) -> Vec<ConfigProblem> {
    let mut p = Problems(Vec::new());
    let s = &c.system;
    match (&s.data, &s.lattice) {
        (None, None) if c.stage.first().is_some_and(|s| s.from.is_some()) => {}
        (None, None) => p.push("system", "(neither)", "give `data` (a LAMMPS data file) or `[system.lattice]`"),
        (Some(_), Some(_)) => p.push("system", "(both)", "give either `data` or `[system.lattice]`, not both"),
        _ => {}
    }
    if let Some(l) = &s.lattice {
        for (k, &n) in l.n.iter().enumerate() {
            if !(1..=1000).contains(&n) {
                p.push(format!("system.lattice.n[{k}]"), n, "must be in [1, 1000]");
            }
        }
        p.positive("system.lattice.spacing", l.spacing);
        for (k, &d) in l.diameters.iter().enumerate() {
            p.positive(&format!("system.lattice.diameters[{k}]"), d);
        }
        p.positive("system.lattice.density", l.density);
        let dmax = l.diameters.iter().cloned().fold(0.0, f64::max);
        if l.spacing.is_finite() && l.spacing > 0.0 && l.spacing <= dmax && l.orientation == Orientation::Random {
            p.push(
                "system.lattice.spacing",
                l.spacing,
                format!("must exceed the largest diameter {dmax} µm so randomly oriented particles cannot overlap"),
            );
        }
    }
    if let Some(v) = &s.velocity {
        p.range("system.velocity.temperature", v.temperature, 0.0, 1e6);
    }
    let i = &c.interaction;
    match i.kind {
        InteractionKind::GayBerne => validate_gay_berne(i, &mut p),
        InteractionKind::Clay => validate_clay_keys(i, &mut p),
    }
    if let Some(f) = &c.friction {
        if c.interaction.kind != InteractionKind::Clay {
            p.push("friction", "(given)", "friction needs the surface gap of kind = \"clay\"");
        }
        let law = |p: &mut Problems, base: &str, mu: Option<f64>, h_f: Option<f64>, k_t: Option<f64>, g: Option<f64>| {
            if let Some(mu) = mu {
                p.range(&format!("{base}.mu"), mu, 0.0, 100.0);
            }
            if let Some(h) = h_f {
                if !(h.is_finite() && h > 0.0 && h <= 10.0) {
                    p.push(format!("{base}.h_f"), h, "must be in (0, 10] µm (0.2 = 200 nm)");
                }
            }
            if let Some(k) = k_t {
                p.positive(&format!("{base}.k_t"), k);
            }
            if let Some(g) = g {
                p.range(&format!("{base}.gamma_t"), g, 0.0, 1e12);
            }
        };
        law(&mut p, "friction", Some(f.mu), Some(f.h_f), Some(f.k_t), Some(f.gamma_t));
        for (n, fp) in f.pair.iter().enumerate() {
            let base = format!("friction.pair[{n}]");
            for (k, &t) in fp.types.iter().enumerate() {
                if t == 0 {
                    p.push(format!("{base}.types[{k}]"), t, "types count from 1");
                }
            }
            law(&mut p, &base, fp.mu, fp.h_f, fp.k_t, fp.gamma_t);
        }
    }
    for (n, st) in c.stage.iter().enumerate() {
        let base = format!("stage[{n}]");
        match st.kind {
            StageKind::Prepare => {
                if n > 0 {
                    p.push(format!("{base}.kind"), "\"prepare\"", "only the first stage can prepare the sample");
                }
            }
            StageKind::Isotropic => match st.p_kpa {
                Some(v) if v.is_finite() && v > 0.0 => {}
                v => p.push(format!("{base}.p_kpa"), format!("{v:?}"), "an isotropic stage needs p_kpa > 0"),
            },
            StageKind::Oedometer => {
                if st.targets_kpa.is_empty() && st.log_steps.is_empty() {
                    p.push(format!("{base}.targets_kpa"), "[]", "an oedometer stage needs targets (targets_kpa or log_steps)");
                }
                for (k, seg) in st.log_steps.iter().enumerate() {
                    let [a, b, n] = *seg;
                    if !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0 && a != b) {
                        p.push(format!("{base}.log_steps[{k}]"), format!("{seg:?}"), "from and to must be > 0 kPa and differ");
                    }
                    if !(n.is_finite() && (1.0..=1000.0).contains(&n) && n.fract() == 0.0) {
                        p.push(format!("{base}.log_steps[{k}][2]"), n, "per_decade must be a whole number in [1, 1000]");
                    }
                }
                for (k, v) in st.targets_kpa.iter().enumerate() {
                    if !(v.is_finite() && *v > 0.0) {
                        p.push(format!("{base}.targets_kpa[{k}]"), v, "must be > 0 kPa");
                    }
                }
            }
        }
        if !(st.tolerance.is_finite() && st.tolerance > 0.0 && st.tolerance < 1.0) {
            p.push(format!("{base}.tolerance"), st.tolerance, "must be in (0, 1)");
        }
        if st.window == 0 || st.max_steps < st.window {
            p.push(format!("{base}.window"), st.window, "must be ≥ 1 and ≤ max_steps");
        }
        if !(st.force_ratio.is_finite() && (0.0..1.0).contains(&st.force_ratio)) {
            p.push(format!("{base}.force_ratio"), st.force_ratio, "must be in [0, 1) (0: off)");
        }
        if !(st.ke_ratio.is_finite() && (0.0..1.0).contains(&st.ke_ratio)) {
            p.push(format!("{base}.ke_ratio"), st.ke_ratio, "must be in [0, 1) (0: off)");
        }
        if let Some(i) = st.inertial_number {
            if !(i.is_finite() && i > 0.0 && i <= 1.0) {
                p.push(format!("{base}.inertial_number"), i, "must be in (0, 1]");
            }
        }
        if st.from.is_some() && st.kind != StageKind::Prepare {
            p.push(format!("{base}.from"), "(given)", "only a prepare stage takes its sample from another run");
        }
        if st.friction.is_some() && c.interaction.kind != InteractionKind::Clay {
            p.push(format!("{base}.friction"), "(given)", "friction needs kind = \"clay\"");
        }
    }
    if !c.stage.is_empty() && c.control.is_none() {
        p.push("control", "(missing)", "stages need [control] for the servo settings (mode and target come from each stage)");
    }
    if let Some(k) = &c.control {
        if !(k.target_kpa.is_finite() && k.target_kpa > 0.0 && k.target_kpa <= 1e7) {
            p.push("control.target_kpa", k.target_kpa, "must be in (0, 1e7] kPa");
        }
        if !(k.inertial_number.is_finite() && k.inertial_number > 0.0 && k.inertial_number <= 1.0) {
            p.push("control.inertial_number", k.inertial_number, "must be in (0, 1]");
        }
        if !(k.max_strain_per_step.is_finite() && k.max_strain_per_step > 0.0 && k.max_strain_per_step <= 0.01) {
            p.push("control.max_strain_per_step", k.max_strain_per_step, "must be in (0, 0.01]");
        }
        p.positive("control.stress_floor_kpa", k.stress_floor_kpa);
        if !(k.proportional_band.is_finite() && k.proportional_band > 0.0 && k.proportional_band <= 10.0) {
            p.push("control.proportional_band", k.proportional_band, "must be in (0, 10]");
        }
    }
    for (n, m) in c.motion.iter().enumerate() {
        if m.ids.is_empty() {
            p.push(format!("motion[{n}].ids"), "[]", "give at least one particle id");
        }
        for (k, comp) in m.prescribe.iter().enumerate() {
            if !["x", "y", "z"].contains(&comp.as_str()) {
                p.push(format!("motion[{n}].prescribe[{k}]"), format!("\"{comp}\""), "must be \"x\", \"y\" or \"z\"");
            }
        }
        for (k, seg) in m.segment.iter().enumerate() {
            p.positive(&format!("motion[{n}].segment[{k}].duration"), seg.duration);
            for (a, v) in seg.velocity.iter().enumerate() {
                if !v.is_finite() {
                    p.push(format!("motion[{n}].segment[{k}].velocity[{a}]"), v, "must be finite");
                }
            }
        }
        for (a, v) in m.add_force.iter().enumerate() {
            if !v.is_finite() {
                p.push(format!("motion[{n}].add_force[{a}]"), v, "must be finite");
            }
        }
    }
    if let Some(t) = &c.output.trace {
        if c.friction.is_none() {
            p.push("output.trace", "(given)", "traces a frictional contact: needs [friction]");
        }
        if t.every == 0 {
            p.push("output.trace.every", 0, "must be ≥ 1");
        }
        if t.file.is_empty() || t.file.contains('/') {
            p.push("output.trace.file", format!("\"{}\"", t.file), "a plain file name in the output folder");
        }
    }
    let dt = c.integrator.timestep;
    if !(dt.is_finite() && dt > 0.0 && dt <= 1.0) {
        p.push("integrator.timestep", dt, "must be in (0, 1] µs");
    }
    let t = &c.thermostat;
    if t.kind == ThermostatKind::Langevin {
        p.range("thermostat.temperature", t.temperature, 0.0, 1e6);
        p.positive("thermostat.damp_trans", t.damp_trans);
        p.positive("thermostat.damp_rot", t.damp_rot);
    }
    if !(c.neighbor.skin.is_finite() && c.neighbor.skin >= 0.0 && c.neighbor.skin <= 10.0) {
        p.push("neighbor.skin", c.neighbor.skin, "must be in [0, 10] µm");
    }
    if c.run.threads > 1024 {
        p.push("run.threads", c.run.threads, "must be in [0, 1024] (0 = all cores)");
    }
    if c.output.thermo_every == 0 {
        p.push("output.thermo_every", 0, "must be ≥ 1");
    }
    if c.output.dump.columns.is_empty() {
        p.push("output.dump.columns", "[]", "give at least one column");
    }
    for (k, col) in c.output.dump.columns.iter().enumerate() {
        if !DUMP_COLUMNS.contains(&col.as_str()) {
            p.push(format!("output.dump.columns[{k}]"), format!("\"{col}\""), format!("must be one of {}", DUMP_COLUMNS.join(" ")));
        }
    }
    p.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_default_is_valid() {
        LoadedConfig::builtin(&[]).unwrap();
    }

    #[test]
    fn builtin_default_is_the_small_compression_experiment() {
        let c = LoadedConfig::builtin(&[]).unwrap().config;
        let kinds: Vec<StageKind> = c.stage.iter().map(|s| s.kind).collect();
        assert_eq!(kinds, vec![StageKind::Prepare, StageKind::Isotropic, StageKind::Oedometer]);
        assert_eq!(c.stage[1].p_kpa, Some(0.1));
        // μ = 1.0, h_f = 200 nm at the top level; the isotropic stage prepares without friction
        let f = c.friction.as_ref().unwrap();
        assert_eq!((f.mu, f.h_f), (1.0, 0.2));
        assert_eq!(c.stage[1].friction.as_ref().map(|f| f.mu), Some(0.0));
        assert!(c.stage[2].friction.is_none());
        let raw: toml::Table = DEFAULT_CONFIG.parse().unwrap();
        assert_eq!(raw["interaction"]["preset"].as_str(), Some("kaolinite-ph8"), "pH 8");
        // an unload–reload loop through 200 (A), 10 (B) and 1000 (C) kPa
        let t = c.stage[2].targets();
        let a = t.iter().position(|&x| x == 200.0).unwrap();
        assert!(t[a + 1] < 200.0 && t.contains(&10.0) && *t.last().unwrap() == 1000.0, "{t:?}");
        let l = c.system.lattice.as_ref().unwrap();
        assert!(l.n.iter().product::<usize>() < 1000, "a few hundred platelets");
        // examples/default.toml is the same file, for sweeps and editing
        let copy = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/default.toml");
        assert_eq!(std::fs::read_to_string(copy).unwrap(), DEFAULT_CONFIG, "examples/default.toml differs from the built-in default");
        // the engine's smoke run is kept as an example
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/quickstart.toml");
        assert!(LoadedConfig::from_file(&path, &[]).unwrap().config.stage.is_empty());
    }

    #[test]
    fn overrides_set_nested_keys_and_typed_values() {
        let c = LoadedConfig::builtin(&["run.steps=2000".into(), "integrator.rotation=richardson".into()]).unwrap();
        assert_eq!(c.config.run.steps, 2000);
        assert_eq!(c.config.integrator.rotation, Rotation::Richardson);
        let e = LoadedConfig::builtin(&["run.stepz=3".into()]).unwrap_err().to_string();
        assert!(e.contains("unknown field `stepz`"), "{e}");
    }

    #[test]
    fn overrides_index_arrays_of_tables() {
        let st = StageConfig {
            kind: StageKind::Oedometer,
            p_kpa: None,
            targets_kpa: vec![0.1],
            log_steps: vec![[0.1, 200.0, 10.0], [200.0, 10.0, 10.0], [10.0, 1000.0, 10.0]],
            tolerance: 0.01,
            window: 1,
            max_steps: 1,
            force_ratio: 0.0,
            ke_ratio: 0.0,
            inertial_number: None,
            from: None,
            friction: None,
        };
        let t = st.targets();
        // 0.1 → 200: 3.30 decades at ≥ 10 per decade = 34 even steps; 200 → 10: 14; 10 → 1000: 20
        assert_eq!(t.len(), 1 + 34 + 14 + 20);
        assert_eq!((t[0], t[34], t[34 + 14], t[68]), (0.1, 200.0, 10.0, 1000.0));
        assert_eq!(t[10], 0.1 * 10f64.powf(2000f64.log10() * 10.0 / 34.0));
        assert!(t[35] < 200.0 && t[35] > 150.0, "the way down: {}", t[35]);
        let mut t: toml::Table = "[[stage]]\nkind = \"prepare\"\n[[stage]]\nkind = \"isotropic\"\np_kpa = 0.1\n".parse().unwrap();
        apply_override(&mut t, "stage[1].p_kpa=0.5").unwrap();
        apply_override(&mut t, "stage[1].friction.mu=0.25").unwrap();
        let st = t["stage"].as_array().unwrap();
        assert_eq!(st[1]["p_kpa"].as_float(), Some(0.5));
        assert_eq!(st[1]["friction"]["mu"].as_float(), Some(0.25));
        let e = apply_override(&mut t, "stage[2].p_kpa=1").unwrap_err();
        assert!(e.contains("index out of range (it has 2)"), "{e}");
        let e = apply_override(&mut t, "stage[x].p_kpa=1").unwrap_err();
        assert!(e.contains("the index must be a number"), "{e}");
    }

    #[test]
    fn all_problems_are_reported_at_once() {
        let e = LoadedConfig::builtin(&["integrator.timestep=-1".into(), "neighbor.skin=-0.1".into()]).unwrap_err().to_string();
        assert!(e.contains("integrator.timestep = -1: must be in (0, 1] µs"), "{e}");
        assert!(e.contains("neighbor.skin = -0.1: must be in [0, 10] µm"), "{e}");
    }
}
