//! Checkpoints: the complete state needed to continue a run bit for bit.
//!
//! File layout: magic `CLAYMDCK`, format version (u32 LE), payload length (u64 LE), CRC-32 of
//! the payload (u32 LE), then the postcard-encoded [`Checkpoint`]. Written to a temporary
//! file, synced and renamed, so a crash never leaves a half-written checkpoint.

use crate::error::{Error, Result};
use crate::neighbor::ListReference;
use crate::system::System;
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 8] = b"CLAYMDCK";
/// Checkpoint format version; bumped whenever [`Checkpoint`] changes.
pub const VERSION: u32 = 5;

/// Everything a resumed run needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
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
    /// byte length of thermo.csv at this step
    pub thermo_bytes: u64,
    /// byte length of dump.lammpstrj at this step
    pub dump_bytes: u64,
    /// energy removed by the thermostat so far (1e-15 J)
    pub w_damping: f64,
    /// energy dissipated by friction so far (1e-15 J)
    pub w_friction: f64,
    /// work done on the system by the box so far (1e-15 J)
    pub w_box: f64,
    /// friction contacts (i, j, ξ) in neighbour-list order
    pub contacts: Vec<(u32, u32, crate::math::DVec3)>,
    /// byte length of the trace file at this step (0 without a trace)
    pub trace_bytes: u64,
    /// start position of the traced particle
    pub trace_x0: crate::math::DVec3,
    /// progress through the stage schedule
    pub stage: Option<crate::protocol::runner::StageState>,
    /// byte length of curves.csv at this step
    pub curves_bytes: u64,
    /// configurational virial of the last force evaluation (the box servo's input)
    pub last_virial: [f64; 9],
}

/// Encode and write atomically.
pub fn write(path: &Path, ck: &Checkpoint) -> Result<()> {
    let payload = postcard::to_allocvec(ck).map_err(|e| Error::Checkpoint { path: path.to_path_buf(), message: e.to_string() })?;
    let mut bytes = Vec::with_capacity(payload.len() + 24);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    bytes.extend_from_slice(&payload);
    crate::io::write_atomic(path, &bytes)
}

/// Read and verify a checkpoint.
pub fn read(path: &Path) -> Result<Checkpoint> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = |m: String| Error::Checkpoint { path: path.to_path_buf(), message: m };
    if bytes.len() < 24 || &bytes[..8] != MAGIC {
        return Err(bad("not a claymd checkpoint (bad magic)".into()));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if version != VERSION {
        return Err(bad(format!("format version {version}, this claymd reads version {VERSION}")));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize;
    let crc = u32::from_le_bytes(bytes[20..24].try_into().unwrap());
    let payload = &bytes[24..];
    if payload.len() != len {
        return Err(bad(format!("truncated: {} payload bytes, header says {len}", payload.len())));
    }
    if crc32fast::hash(payload) != crc {
        return Err(bad("checksum mismatch (file corrupted)".into()));
    }
    postcard::from_bytes(payload).map_err(|e| bad(format!("cannot decode: {e}")))
}
