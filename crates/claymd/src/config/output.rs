//! Output keys: `[output]`, `[output.dump]`, `[output.trace]`.

use super::schema::{default_checkpoint_every, default_dump_columns, default_dump_every, default_thermo_every};
use serde::{Deserialize, Serialize};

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
    /// VTK XML frames for ParaView (`vtu/frame_<step>.vtu` and `trajectory.pvd`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vtu: Option<VtuConfig>,
    /// a GSD trajectory for HOOMD-blue, OVITO and freud (`trajectory.gsd`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gsd: Option<GsdConfig>,
}

/// `[output.gsd]`: frames of `trajectory.gsd` (HOOMD's schema; docs/outputs.md#gsd).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GsdConfig {
    /// steps between frames; step 0 and the end of each stage are always written
    pub every: u64,
}

/// `[output.vtu]`: one `.vtu` file per frame and the `trajectory.pvd` collection
/// (docs/outputs.md#vtu).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VtuConfig {
    /// steps between frames; step 0 and the end of each stage are always written
    pub every: u64,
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
            vtu: None,
            gsd: None,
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
