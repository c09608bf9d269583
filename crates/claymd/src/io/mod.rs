//! File formats: LAMMPS data and dump files, the CSV outputs (thermo, curves, gaps, trace), the
//! checkpoint framing, provenance records and atomic writes.

pub mod checkpoint;
pub mod csv;
pub mod curves;
pub mod dump;
pub mod gaps;
pub mod gsd;
pub mod lammps_data;
pub mod provenance;
pub mod thermo;
pub mod trace;
pub mod vtu;

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Shortest round-trip decimal form of a float (ryu), so that what is read back is
/// bit-identical to what was computed. Non-finite values are written as `nan`/`inf`.
pub fn fmt_f64(x: f64, out: &mut String) {
    if x.is_finite() {
        let mut b = ryu::Buffer::new();
        let s = b.format_finite(x);
        // ryu writes "1.0"; keep it, it round-trips and reads as a float everywhere
        out.push_str(s);
    } else if x.is_nan() {
        out.push_str("nan");
    } else if x > 0.0 {
        out.push_str("inf");
    } else {
        out.push_str("-inf");
    }
}

/// Write a whole file atomically: to `path.tmp`, flushed and synced, then renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("{}.tmp", path.extension().and_then(|e| e.to_str()).unwrap_or("")));
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        f.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}
