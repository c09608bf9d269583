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

/// A `dump custom` column claymd writes, named as LAMMPS names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DumpColumn {
    /// particle id
    Id,
    /// particle type (from 1)
    Type,
    /// wrapped position component (µm)
    X(usize),
    /// unwrapped position component (µm)
    Unwrapped(usize),
    /// image count
    Image(usize),
    /// quaternion component w, i, j, k
    Quat(usize),
    /// full axis (diameter) along body x, y, z (µm), as LAMMPS writes `shapex` …
    Shape(usize),
    /// velocity component (µm/µs)
    V(usize),
    /// force component (1e-9 N)
    F(usize),
    /// torque component (1e-15 J)
    Torque(usize),
    /// angular momentum component (pg µm²/µs)
    Angmom(usize),
    /// mass (pg)
    Mass,
}

impl DumpColumn {
    /// Every column, in the order `docs/outputs.md` lists them.
    pub const ALL: [DumpColumn; 31] = {
        use DumpColumn::*;
        [
            Id,
            Type,
            X(0),
            X(1),
            X(2),
            Unwrapped(0),
            Unwrapped(1),
            Unwrapped(2),
            Image(0),
            Image(1),
            Image(2),
            Quat(0),
            Quat(1),
            Quat(2),
            Quat(3),
            Shape(0),
            Shape(1),
            Shape(2),
            V(0),
            V(1),
            V(2),
            F(0),
            F(1),
            F(2),
            Torque(0),
            Torque(1),
            Torque(2),
            Angmom(0),
            Angmom(1),
            Angmom(2),
            Mass,
        ]
    };

    /// The LAMMPS name (`id`, `xu`, `quatw`, `tqx`, …).
    pub fn name(self) -> &'static str {
        const XYZ: [[&str; 3]; 8] = [
            ["x", "y", "z"],
            ["xu", "yu", "zu"],
            ["ix", "iy", "iz"],
            ["shapex", "shapey", "shapez"],
            ["vx", "vy", "vz"],
            ["fx", "fy", "fz"],
            ["tqx", "tqy", "tqz"],
            ["angmomx", "angmomy", "angmomz"],
        ];
        match self {
            DumpColumn::Id => "id",
            DumpColumn::Type => "type",
            DumpColumn::X(a) => XYZ[0][a],
            DumpColumn::Unwrapped(a) => XYZ[1][a],
            DumpColumn::Image(a) => XYZ[2][a],
            DumpColumn::Quat(a) => ["quatw", "quati", "quatj", "quatk"][a],
            DumpColumn::Shape(a) => XYZ[3][a],
            DumpColumn::V(a) => XYZ[4][a],
            DumpColumn::F(a) => XYZ[5][a],
            DumpColumn::Torque(a) => XYZ[6][a],
            DumpColumn::Angmom(a) => XYZ[7][a],
            DumpColumn::Mass => "mass",
        }
    }

    /// The column of a LAMMPS name, if claymd writes it.
    pub fn parse(name: &str) -> Option<DumpColumn> {
        DumpColumn::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Append the value of particle `k` to `out`.
    fn write(self, sys: &System, k: usize, out: &mut String) {
        let p = &sys.particles;
        match self {
            DumpColumn::Id => out.push_str(&p.id[k].to_string()),
            DumpColumn::Type => out.push_str(&(p.kind[k] + 1).to_string()),
            DumpColumn::X(a) => fmt_f64(p.x[k][a], out),
            DumpColumn::Unwrapped(a) => fmt_f64(sys.unwrapped(k)[a], out),
            DumpColumn::Image(a) => out.push_str(&p.image[k][a].to_string()),
            DumpColumn::Quat(a) => fmt_f64([p.q[k].w, p.q[k].x, p.q[k].y, p.q[k].z][a], out),
            DumpColumn::Shape(a) => fmt_f64(2.0 * sys.species[p.kind[k] as usize].radii[a], out),
            DumpColumn::V(a) => fmt_f64(p.v[k][a], out),
            DumpColumn::F(a) => fmt_f64(p.f[k][a], out),
            DumpColumn::Torque(a) => fmt_f64(p.torque[k][a], out),
            DumpColumn::Angmom(a) => fmt_f64(p.angmom[k][a], out),
            DumpColumn::Mass => fmt_f64(sys.species[p.kind[k] as usize].mass, out),
        }
    }
}

/// Appending dump writer; each frame is flushed when written.
pub struct DumpWriter {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
    columns: Vec<DumpColumn>,
    line: String,
}

impl DumpWriter {
    /// Open for appending (the file is created when missing).
    pub fn open(path: &Path, columns: &[DumpColumn]) -> Result<Self> {
        let f = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| Error::io(path, e))?;
        Ok(DumpWriter { path: path.to_path_buf(), file: std::io::BufWriter::new(f), columns: columns.to_vec(), line: String::new() })
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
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
        head.push_str(&self.columns.iter().map(|c| c.name()).collect::<Vec<_>>().join(" "));
        head.push('\n');
        let path = self.path.clone();
        let io = |e| Error::io(&path, e);
        self.file.write_all(head.as_bytes()).map_err(io)?;
        // in id order, as the particles were numbered (they may be stored in space order)
        let order = p.id_order();
        for k in (0..p.len()).map(|k| order.as_ref().map_or(k, |o| o[k])) {
            self.line.clear();
            for (c, col) in self.columns.iter().enumerate() {
                if c > 0 {
                    self.line.push(' ');
                }
                col.write(sys, k, &mut self.line);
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
