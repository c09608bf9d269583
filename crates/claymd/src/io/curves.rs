//! `curves.csv`, one row per stage target: its columns declared once ([`COLUMNS`]), the
//! appending writer and the reader (by column name). `docs/outputs.md` documents the columns.

use crate::analysis::curves::CurveRow;
use crate::analysis::Thermo;
use crate::error::{Error, Result};
use crate::io::csv::{Cell, Column, TableWriter};
use std::path::Path;

/// What a row of `curves.csv` is made from: the observables when the target closed, the target
/// and the window means of its equilibrium criteria.
pub struct CurvePoint {
    /// observables at the step the target closed
    pub thermo: Thermo,
    /// stage index (from 0; written from 1)
    pub stage: usize,
    /// target stress (kPa)
    pub target: f64,
    /// steps spent on the target
    pub steps: u64,
    /// all criteria met (not stopped at the budget)
    pub converged: bool,
    /// window mean of the controlled stress (kPa)
    pub sigma_window: f64,
    /// window mean of Σ|F_k| over window mean of Σ|F_ij|
    pub force_ratio: f64,
    /// window mean of Σ|τ_k| over a · window mean of Σ|F_ij|
    pub torque_ratio: f64,
    /// window-mean excess kinetic energy over N σ_ref d³
    pub ke_ratio: f64,
    /// |Δe| across the window
    pub creep: f64,
    /// standard deviation of K0 over the window (0 for a relaxed `fire` state)
    pub k0_std: f64,
    /// the largest controlled stress of the states judged on the target (kPa)
    pub peak: f64,
    /// strain increments undone on the target because they overshot
    pub retries: u32,
    /// steps the reached target was held under its servo before this row (0: no hold)
    pub hold_steps: u64,
    /// the void ratio when the target was reached, if it was held
    pub e_reached: Option<f64>,
}

fn sigma_v(p: &CurvePoint) -> f64 {
    p.thermo.pressure.zz
}
fn sigma_h(p: &CurvePoint) -> f64 {
    0.5 * (p.thermo.pressure.xx + p.thermo.pressure.yy)
}
/// Association share of kind k: ff/(ff + ef + ee), …: flocculated (edge–face) vs dispersed (face–face).
/// The share of class `k`'s pairs with a barrier that are inside it (0 when none has one).
fn inside_share(p: &CurvePoint, k: usize) -> f64 {
    let m = &p.thermo.micro;
    if m.barrier[k] > 0 {
        m.inside[k] as f64 / m.barrier[k] as f64
    } else {
        0.0
    }
}

fn share(p: &CurvePoint, k: usize) -> f64 {
    let a = p.thermo.assoc;
    let total = a[0] + a[1] + a[2];
    if total > 0.0 {
        a[k] / total
    } else {
        0.0
    }
}

macro_rules! f {
    ($name:literal, $unit:literal, |$p:ident| $e:expr) => {
        Column { name: $name, unit: $unit, value: |$p: &CurvePoint| Cell::F($e) }
    };
}
macro_rules! u {
    ($name:literal, |$p:ident| $e:expr) => {
        Column { name: $name, unit: "", value: |$p: &CurvePoint| Cell::U($e) }
    };
}

/// The columns of `curves.csv`, in order.
pub const COLUMNS: &[Column<CurvePoint>] = &[
    u!("stage", |p| p.stage as u64 + 1),
    f!("target_kpa", "kPa", |p| p.target),
    f!("sigma_v_kpa", "kPa", |p| sigma_v(p)),
    f!("sigma_h_kpa", "kPa", |p| sigma_h(p)),
    f!("p_kpa", "kPa", |p| (p.thermo.pressure.xx + p.thermo.pressure.yy + p.thermo.pressure.zz) / 3.0),
    f!("q_kpa", "kPa", |p| sigma_v(p) - sigma_h(p)),
    f!("k0", "", |p| if sigma_v(p) != 0.0 { sigma_h(p) / sigma_v(p) } else { f64::NAN }),
    f!("e", "", |p| p.thermo.void_ratio),
    f!("phi_xx", "", |p| p.thermo.fabric.xx),
    f!("phi_yy", "", |p| p.thermo.fabric.yy),
    f!("phi_zz", "", |p| p.thermo.fabric.zz),
    f!("coordination", "", |p| p.thermo.coordination),
    f!("ff", "", |p| p.thermo.assoc[0]),
    f!("ef", "", |p| p.thermo.assoc[1]),
    f!("ee", "", |p| p.thermo.assoc[2]),
    f!("sliding_fraction", "", |p| p.thermo.sliding_fraction),
    f!("w_friction", "1e-15 J", |p| p.thermo.w_friction),
    f!("inertial_number", "", |p| p.thermo.inertial_number),
    u!("steps", |p| p.steps),
    u!("converged", |p| u64::from(p.converged)),
    f!("pxx", "kPa", |p| p.thermo.pressure.xx),
    f!("pyy", "kPa", |p| p.thermo.pressure.yy),
    f!("pzz", "kPa", |p| p.thermo.pressure.zz),
    f!("pxy", "kPa", |p| p.thermo.pressure.xy),
    f!("pxz", "kPa", |p| p.thermo.pressure.xz),
    f!("pyz", "kPa", |p| p.thermo.pressure.yz),
    f!("phi_xy", "", |p| p.thermo.fabric.xy),
    f!("phi_xz", "", |p| p.thermo.fabric.xz),
    f!("phi_yz", "", |p| p.thermo.fabric.yz),
    f!("phi_1", "", |p| p.thermo.fabric_eig[0]),
    f!("phi_2", "", |p| p.thermo.fabric_eig[1]),
    f!("phi_3", "", |p| p.thermo.fabric_eig[2]),
    f!("sigma_window_kpa", "kPa", |p| p.sigma_window),
    f!("force_ratio", "", |p| p.force_ratio),
    f!("ke_ratio", "", |p| p.ke_ratio),
    f!("torque_ratio", "", |p| p.torque_ratio),
    f!("creep", "", |p| p.creep),
    u!("step", |p| p.thermo.step),
    f!("ff_share", "", |p| share(p, 0)),
    f!("ef_share", "", |p| share(p, 1)),
    f!("ee_share", "", |p| share(p, 2)),
    f!("overlap_max_nm", "nm", |p| p.thermo.max_overlap * 1e3),
    f!("nematic_s", "", |p| p.thermo.micro.nematic_s),
    f!("p2_local", "", |p| p.thermo.micro.p2_local),
    u!("ff_cp", |p| p.thermo.micro.cp[0]),
    u!("ef_cp", |p| p.thermo.micro.cp[1]),
    u!("ee_cp", |p| p.thermo.micro.cp[2]),
    f!("stack_mean", "", |p| p.thermo.micro.stack_mean),
    u!("stack_max", |p| p.thermo.micro.stack_max),
    f!("overlap_p50_nm", "nm", |p| p.thermo.micro.overlap_p50 * 1e3),
    f!("overlap_p99_nm", "nm", |p| p.thermo.micro.overlap_p99 * 1e3),
    f!("overlap_true_max_nm", "nm", |p| p.thermo.micro.overlap_max * 1e3),
    f!("k0_std", "", |p| p.k0_std),
    u!("ff_barrier", |p| p.thermo.micro.barrier[0]),
    u!("ef_barrier", |p| p.thermo.micro.barrier[1]),
    u!("ee_barrier", |p| p.thermo.micro.barrier[2]),
    u!("ff_inside", |p| p.thermo.micro.inside[0]),
    u!("ef_inside", |p| p.thermo.micro.inside[1]),
    u!("ee_inside", |p| p.thermo.micro.inside[2]),
    f!("ff_inside_share", "", |p| inside_share(p, 0)),
    f!("ef_inside_share", "", |p| inside_share(p, 1)),
    f!("ee_inside_share", "", |p| inside_share(p, 2)),
    f!("ff_nearest_p50_nm", "nm", |p| p.thermo.micro.ff_nearest_p50 * 1e3),
    f!("judged_max_kpa", "kPa", |p| p.peak),
    u!("hold_steps", |p| p.hold_steps),
    f!("hold_creep", "", |p| p.e_reached.map_or(0.0, |e| p.thermo.void_ratio - e)),
    u!("overshoot_retries", |p| u64::from(p.retries)),
];

/// Appending writer of `curves.csv`: `CurvesWriter::open(path, COLUMNS)`.
pub type CurvesWriter = TableWriter<CurvePoint>;

/// Read the rows of a `curves.csv` by column name.
pub fn read(path: &Path) -> Result<Vec<CurveRow>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text).map_err(|message| Error::DataFile { path: path.to_path_buf(), line: message.0, message: message.1 })
}

/// Parse the text of a `curves.csv`; errors carry (line, message).
pub fn parse(text: &str) -> std::result::Result<Vec<CurveRow>, (usize, String)> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or((1, "empty file".to_string()))?.split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).ok_or((1, format!("no column {name}")));
    let (cs, ct, cv, ck, ce, cp, cc) =
        (col("stage")?, col("target_kpa")?, col("sigma_v_kpa")?, col("k0")?, col("e")?, col("phi_zz")?, col("converged")?);
    let c_step = header.iter().position(|h| *h == "step");
    let c_steps = header.iter().position(|h| *h == "steps");
    let mut rows = Vec::new();
    for (n, l) in lines.enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = l.split(',').collect();
        let num = |k: usize| -> std::result::Result<f64, (usize, String)> {
            f.get(k).and_then(|s| s.parse::<f64>().ok()).ok_or((n + 2, format!("column {} is not a number", header[k])))
        };
        rows.push(CurveRow {
            stage: num(cs)? as usize,
            target: num(ct)?,
            sigma_v: num(cv)?,
            k0: num(ck)?,
            e: num(ce)?,
            phi_zz: num(cp)?,
            converged: num(cc)? != 0.0,
            step: match c_step {
                Some(k) => num(k)? as u64,
                None => 0,
            },
            steps: match c_steps {
                Some(k) => num(k)? as u64,
                None => 0,
            },
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_names_a_bad_cell() {
        let e = parse("stage,target_kpa,sigma_v_kpa,k0,e,phi_zz,converged\n1,2,x,1,1,1,1\n").unwrap_err();
        assert_eq!(e.0, 2);
        assert!(e.1.contains("sigma_v_kpa"));
    }

    #[test]
    fn rows_written_are_read_back_with_one_field_per_column() {
        let dir = std::env::temp_dir().join(format!("claymd-curves-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("curves.csv");
        let _ = std::fs::remove_file(&path);
        let mut t = Thermo { step: 1234, void_ratio: 1.25, ..Default::default() };
        t.pressure.xx = 40.0;
        t.pressure.yy = 60.0;
        t.pressure.zz = 100.0;
        let mut w = CurvesWriter::open(&path, COLUMNS).unwrap();
        let p = CurvePoint {
            thermo: t,
            stage: 2,
            target: 100.0,
            steps: 77,
            converged: true,
            sigma_window: 99.5,
            force_ratio: 1e-4,
            torque_ratio: 1e-4,
            ke_ratio: 0.0,
            creep: 0.0,
            k0_std: 0.0,
            peak: 100.2,
            retries: 0,
            hold_steps: 0,
            e_reached: None,
        };
        w.write(&p).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header, COLUMNS.iter().map(|c| c.name).collect::<Vec<_>>());
        assert_eq!(lines.next().unwrap().split(',').count(), header.len());
        let rows = read(&path).unwrap();
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!((r.stage, r.target, r.sigma_v, r.e, r.converged, r.step), (3, 100.0, 100.0, 1.25, true, 1234));
        assert_eq!(r.k0, 0.5, "K0 = σ'_h/σ'_v = 50/100");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
