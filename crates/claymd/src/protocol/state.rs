//! The saved state of a run: everything a resumed run needs to continue bit for bit, written
//! as a checkpoint (framing in [`crate::io::checkpoint`]).

use super::simulation::Ledger;
use super::stage::StageState;
use crate::error::Result;
use crate::math::DVec3;
use crate::neighbor::ListReference;
use crate::system::{ContactRecord, System};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Format version of [`RunState`]; bumped whenever it changes.
pub const VERSION: u32 = 16;

/// Byte lengths of the appended outputs at the checkpoint's step; a resumed run cuts them back
/// to these so that no row appears twice.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OutputLengths {
    /// thermo.csv
    pub thermo: u64,
    /// dump.lammpstrj
    pub dump: u64,
    /// the trace file (0 without a trace)
    pub trace: u64,
    /// curves.csv (0 without stages)
    pub curves: u64,
    /// gaps.csv (0 without stages)
    pub gaps: u64,
}

/// Everything a resumed run needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// claymd version that wrote it
    pub claymd_version: String,
    /// the fully resolved run configuration (TOML)
    pub config_toml: String,
    /// particles (with forces and torques of the last step), box, clock
    pub system: System,
    /// neighbour-list reference state (positions and box at the last build)
    pub neighbor: ListReference,
    /// neighbour builds so far
    pub neighbor_builds: u64,
    /// the build count right after the last spatial reordering of the particles
    pub neighbor_sorted_at: u64,
    /// energy ledger
    pub ledger: Ledger,
    /// active friction contacts in neighbour-list order
    pub contacts: Vec<ContactRecord>,
    /// totals of the last force evaluation (its virial is the box servo's input)
    pub last: crate::interaction::PairSums,
    /// progress through the stage schedule
    pub stage: Option<StageState>,
    /// lengths of the appended outputs
    pub outputs: OutputLengths,
    /// start position of the traced particle (unwrapped)
    pub trace_x0: DVec3,
}

impl RunState {
    /// Write atomically to `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::io::checkpoint::write(path, VERSION, self)
    }

    /// Read and verify.
    pub fn read(path: &Path) -> Result<RunState> {
        crate::io::checkpoint::read(path, VERSION)
    }
}
