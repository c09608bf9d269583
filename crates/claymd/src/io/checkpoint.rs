//! Checkpoint framing: how a run's saved state is laid out on disk, whatever it holds (the
//! state itself is the protocol's `RunState`).
//!
//! Layout: magic `CLAYMDCK`, format version (u32 LE), payload length (u64 LE), CRC-32 of the
//! payload (u32 LE), then the postcard-encoded payload. Written to a temporary file, synced and
//! renamed, so a crash never leaves a half-written checkpoint.

use crate::error::{Error, Result};
use serde::{de::DeserializeOwned, Serialize};
use std::path::Path;

const MAGIC: &[u8; 8] = b"CLAYMDCK";

/// Encode `payload` with its format `version` and write it atomically.
pub fn write<T: Serialize>(path: &Path, version: u32, payload: &T) -> Result<()> {
    let payload = postcard::to_allocvec(payload).map_err(|e| Error::Checkpoint { path: path.to_path_buf(), message: e.to_string() })?;
    let mut bytes = Vec::with_capacity(payload.len() + 24);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&version.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    bytes.extend_from_slice(&payload);
    crate::io::write_atomic(path, &bytes)
}

/// Read and verify a checkpoint of format `version`.
pub fn read<T: DeserializeOwned>(path: &Path, version: u32) -> Result<T> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = |m: String| Error::Checkpoint { path: path.to_path_buf(), message: m };
    if bytes.len() < 24 || &bytes[..8] != MAGIC {
        return Err(bad("not a claymd checkpoint (bad magic)".into()));
    }
    let found = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if found != version {
        return Err(bad(format!("format version {found}, this claymd reads version {version}")));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes")) as usize;
    let crc = u32::from_le_bytes(bytes[20..24].try_into().expect("4 bytes"));
    let payload = &bytes[24..];
    if payload.len() != len {
        return Err(bad(format!("truncated: {} payload bytes, header says {len}", payload.len())));
    }
    if crc32fast::hash(payload) != crc {
        return Err(bad("checksum mismatch (file corrupted)".into()));
    }
    postcard::from_bytes(payload).map_err(|e| bad(format!("cannot decode: {e}")))
}
