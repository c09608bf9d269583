//! LAMMPS `dump custom` text trajectories, readable by OVITO, VMD and LAMMPS `rerun`.
//! Shapes are written as diameters (as LAMMPS writes `shapex` …); floats in shortest
//! round-trip form.

use crate::error::{Error, Result};
use crate::io::fmt_f64;
use crate::system::System;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Default columns: `id type x y z quatw quati quatj quatk shapex shapey shapez`.
pub const DEFAULT_COLUMNS: &[&str] = &["id", "type", "x", "y", "z", "quatw", "quati", "quatj", "quatk", "shapex", "shapey", "shapez"];

/// Appending dump writer; each frame is flushed when written.
pub struct DumpWriter {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
    columns: Vec<String>,
    line: String,
}

impl DumpWriter {
    /// Open for appending (the file is created when missing).
    pub fn open(path: &Path, columns: &[String]) -> Result<Self> {
        let f = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| Error::io(path, e))?;
        Ok(DumpWriter { path: path.to_path_buf(), file: std::io::BufWriter::new(f), columns: columns.to_vec(), line: String::new() })
    }

    /// Write one frame and flush it.
    pub fn write_frame(&mut self, sys: &System) -> Result<()> {
        let p = &sys.particles;
        let mut head = String::new();
        head.push_str(&format!("ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS pp pp pp\n", sys.step, p.len()));
        for a in 0..3 {
            fmt_f64(sys.domain.lo[a], &mut head);
            head.push(' ');
            fmt_f64(sys.domain.hi()[a], &mut head);
            head.push('\n');
        }
        head.push_str("ITEM: ATOMS ");
        head.push_str(&self.columns.join(" "));
        head.push('\n');
        let path = self.path.clone();
        let io = |e| Error::io(&path, e);
        self.file.write_all(head.as_bytes()).map_err(io)?;
        for k in 0..p.len() {
            let s = &sys.species[p.kind[k] as usize];
            self.line.clear();
            for (c, col) in self.columns.iter().enumerate() {
                if c > 0 {
                    self.line.push(' ');
                }
                let l = &mut self.line;
                let unwrapped = |a: usize| p.x[k][a] + p.image[k][a] as f64 * sys.domain.len[a];
                match col.as_str() {
                    "id" => l.push_str(&p.id[k].to_string()),
                    "type" => l.push_str(&(p.kind[k] + 1).to_string()),
                    "x" => fmt_f64(p.x[k].x, l),
                    "y" => fmt_f64(p.x[k].y, l),
                    "z" => fmt_f64(p.x[k].z, l),
                    "xu" => fmt_f64(unwrapped(0), l),
                    "yu" => fmt_f64(unwrapped(1), l),
                    "zu" => fmt_f64(unwrapped(2), l),
                    "ix" => l.push_str(&p.image[k][0].to_string()),
                    "iy" => l.push_str(&p.image[k][1].to_string()),
                    "iz" => l.push_str(&p.image[k][2].to_string()),
                    "quatw" => fmt_f64(p.q[k].w, l),
                    "quati" => fmt_f64(p.q[k].x, l),
                    "quatj" => fmt_f64(p.q[k].y, l),
                    "quatk" => fmt_f64(p.q[k].z, l),
                    "shapex" => fmt_f64(2.0 * s.radii.x, l),
                    "shapey" => fmt_f64(2.0 * s.radii.y, l),
                    "shapez" => fmt_f64(2.0 * s.radii.z, l),
                    "vx" => fmt_f64(p.v[k].x, l),
                    "vy" => fmt_f64(p.v[k].y, l),
                    "vz" => fmt_f64(p.v[k].z, l),
                    "fx" => fmt_f64(p.f[k].x, l),
                    "fy" => fmt_f64(p.f[k].y, l),
                    "fz" => fmt_f64(p.f[k].z, l),
                    "tqx" => fmt_f64(p.torque[k].x, l),
                    "tqy" => fmt_f64(p.torque[k].y, l),
                    "tqz" => fmt_f64(p.torque[k].z, l),
                    "angmomx" => fmt_f64(p.angmom[k].x, l),
                    "angmomy" => fmt_f64(p.angmom[k].y, l),
                    "angmomz" => fmt_f64(p.angmom[k].z, l),
                    "mass" => fmt_f64(s.mass, l),
                    other => unreachable!("dump column {other} passed validation"),
                }
            }
            self.line.push('\n');
            self.file.write_all(self.line.as_bytes()).map_err(io)?;
        }
        self.file.flush().map_err(io)
    }
}

/// One frame of a LAMMPS `dump custom` text file.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// time step
    pub step: u64,
    /// lower box corner
    pub lo: crate::math::DVec3,
    /// upper box corner
    pub hi: crate::math::DVec3,
    /// column names
    pub columns: Vec<String>,
    /// one row of values per particle, in column order
    pub rows: Vec<Vec<f64>>,
}

impl Frame {
    /// Index of a column, or an error naming what is missing.
    pub fn column(&self, name: &str) -> Result<usize> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| Error::Unsupported(format!("the dump has no column `{name}` (it has: {})", self.columns.join(" "))))
    }
}

/// Read the frame at `step` (the last one when `None`) of a dump written by claymd or LAMMPS.
pub fn read_frame(path: &Path, step: Option<u64>) -> Result<Frame> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let bad = |line: usize, m: &str| Error::DataFile { path: path.to_path_buf(), line, message: m.to_string() };
    let lines: Vec<&str> = text.lines().collect();
    let mut k = 0;
    let mut found: Option<Frame> = None;
    while k < lines.len() {
        if lines[k] != "ITEM: TIMESTEP" {
            return Err(bad(k + 1, "expected `ITEM: TIMESTEP`"));
        }
        let s: u64 = lines.get(k + 1).and_then(|l| l.trim().parse().ok()).ok_or_else(|| bad(k + 2, "bad time step"))?;
        let n: usize = lines.get(k + 3).and_then(|l| l.trim().parse().ok()).ok_or_else(|| bad(k + 4, "bad atom count"))?;
        let mut lo = crate::math::DVec3::ZERO;
        let mut hi = crate::math::DVec3::ZERO;
        for a in 0..3 {
            let w: Vec<f64> =
                lines.get(k + 5 + a).map(|l| l.split_whitespace().filter_map(|v| v.parse().ok()).collect()).unwrap_or_default();
            if w.len() < 2 {
                return Err(bad(k + 6 + a, "bad box bounds"));
            }
            lo[a] = w[0];
            hi[a] = w[1];
        }
        let head = lines.get(k + 8).ok_or_else(|| bad(k + 9, "missing ITEM: ATOMS"))?;
        let columns: Vec<String> = head
            .strip_prefix("ITEM: ATOMS")
            .ok_or_else(|| bad(k + 9, "expected `ITEM: ATOMS`"))?
            .split_whitespace()
            .map(str::to_string)
            .collect();
        let body = k + 9;
        if body + n > lines.len() {
            return Err(bad(lines.len(), "the last frame is truncated"));
        }
        if step.is_none() || step == Some(s) {
            let mut rows = Vec::with_capacity(n);
            for (j, l) in lines[body..body + n].iter().enumerate() {
                let r: Vec<f64> = l
                    .split_whitespace()
                    .map(|v| v.parse::<f64>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| bad(body + j + 1, "not a number"))?;
                if r.len() != columns.len() {
                    return Err(bad(body + j + 1, "wrong number of values"));
                }
                rows.push(r);
            }
            found = Some(Frame { step: s, lo, hi, columns, rows });
            if step.is_some() {
                break;
            }
        }
        k = body + n;
    }
    found.ok_or_else(|| {
        Error::Unsupported(match step {
            Some(s) => format!("{}: no frame at step {s}", path.display()),
            None => format!("{}: no frames", path.display()),
        })
    })
}
