//! `thermo.csv`: one row of observables per output step, flushed as the run goes.
//! Column units are documented in `docs/outputs.md`.

use crate::analysis::Thermo;
use crate::error::{Error, Result};
use crate::io::fmt_f64;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Column names of `thermo.csv`, in order.
pub const COLUMNS: &[&str] = &[
    "step",
    "time",
    "pe",
    "ke_trans",
    "ke_rot",
    "etotal",
    "temperature",
    "press",
    "pxx",
    "pyy",
    "pzz",
    "pxy",
    "pxz",
    "pyz",
    "p_asym",
    "lx",
    "ly",
    "lz",
    "volume",
    "void_ratio",
    "phi_xx",
    "phi_yy",
    "phi_zz",
    "phi_xy",
    "phi_xz",
    "phi_yz",
    "phi_1",
    "phi_2",
    "phi_3",
    "ff",
    "ef",
    "ee",
    "coordination",
    "contacts",
    "sliding_fraction",
    "mobilised",
    "e_spring",
    "w_friction",
    "w_damping",
    "w_box",
    "econserved",
    "inertial_number",
    "pairs",
    "neigh_builds",
];

/// Appending CSV writer for thermo rows.
pub struct ThermoWriter {
    path: PathBuf,
    file: std::fs::File,
    line: String,
}

impl ThermoWriter {
    /// Open for appending, writing the header when the file is new or empty.
    pub fn open(path: &Path) -> Result<Self> {
        let mut file = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| Error::io(path, e))?;
        let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        if len == 0 {
            writeln!(file, "{}", COLUMNS.join(",")).map_err(|e| Error::io(path, e))?;
        }
        Ok(ThermoWriter { path: path.to_path_buf(), file, line: String::new() })
    }

    /// Append one row (written with a single system call, so a kill leaves whole rows).
    pub fn write(&mut self, t: &Thermo, neigh_builds: u64) -> Result<()> {
        let l = &mut self.line;
        l.clear();
        l.push_str(&t.step.to_string());
        let p = &t.pressure;
        let vals = [
            t.time,
            t.pe,
            t.ke_trans,
            t.ke_rot,
            t.pe + t.ke_trans + t.ke_rot,
            t.temperature,
            (p.xx + p.yy + p.zz) / 3.0,
            p.xx,
            p.yy,
            p.zz,
            p.xy,
            p.xz,
            p.yz,
            t.p_asym,
            t.len.x,
            t.len.y,
            t.len.z,
            t.volume,
            t.void_ratio,
            t.fabric.xx,
            t.fabric.yy,
            t.fabric.zz,
            t.fabric.xy,
            t.fabric.xz,
            t.fabric.yz,
            t.fabric_eig[0],
            t.fabric_eig[1],
            t.fabric_eig[2],
            t.assoc[0],
            t.assoc[1],
            t.assoc[2],
            t.coordination,
        ];
        for v in vals {
            l.push(',');
            fmt_f64(v, l);
        }
        l.push(',');
        l.push_str(&t.contacts.to_string());
        let ledger = [
            t.sliding_fraction,
            t.mobilised,
            t.e_spring,
            t.w_friction,
            t.w_damping,
            t.w_box,
            // kinetic + potential + spring + dissipated (friction, damping) − box work
            t.pe + t.ke_trans + t.ke_rot + t.e_spring + t.w_friction + t.w_damping - t.w_box,
            t.inertial_number,
        ];
        let vals = ledger;
        for v in vals {
            l.push(',');
            fmt_f64(v, l);
        }
        l.push_str(&format!(",{},{}\n", t.pairs, neigh_builds));
        self.file.write_all(l.as_bytes()).map_err(|e| Error::io(&self.path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_has_one_field_per_column() {
        let dir = std::env::temp_dir().join(format!("claymd-thermo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("thermo.csv");
        let _ = std::fs::remove_file(&path);
        let mut w = ThermoWriter::open(&path).unwrap();
        w.write(&Thermo::default(), 3).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header, COLUMNS);
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(row.len(), header.len(), "row and header differ in length");
        assert_eq!(row[header.iter().position(|&h| h == "neigh_builds").unwrap()], "3");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
