//! `thermo.csv`: one row of observables per output step, flushed as the run goes. The
//! columns are declared once in [`COLUMNS`]; `docs/outputs.md` documents them.

use crate::analysis::Thermo;
use crate::io::csv::{Cell, Column, TableWriter};

macro_rules! f {
    ($name:literal, $unit:literal, |$t:ident| $e:expr) => {
        Column { name: $name, unit: $unit, value: |$t: &Thermo| Cell::F($e) }
    };
}
macro_rules! u {
    ($name:literal, |$t:ident| $e:expr) => {
        Column { name: $name, unit: "", value: |$t: &Thermo| Cell::U($e) }
    };
}

/// The columns of `thermo.csv`, in order.
pub const COLUMNS: &[Column<Thermo>] = &[
    u!("step", |t| t.step),
    f!("time", "µs", |t| t.time),
    f!("pe", "1e-15 J", |t| t.pe),
    f!("ke_trans", "1e-15 J", |t| t.ke_trans),
    f!("ke_rot", "1e-15 J", |t| t.ke_rot),
    f!("etotal", "1e-15 J", |t| t.pe + t.ke_trans + t.ke_rot),
    f!("temperature", "K", |t| t.temperature),
    f!("press", "kPa", |t| (t.pressure.xx + t.pressure.yy + t.pressure.zz) / 3.0),
    f!("pxx", "kPa", |t| t.pressure.xx),
    f!("pyy", "kPa", |t| t.pressure.yy),
    f!("pzz", "kPa", |t| t.pressure.zz),
    f!("pxy", "kPa", |t| t.pressure.xy),
    f!("pxz", "kPa", |t| t.pressure.xz),
    f!("pyz", "kPa", |t| t.pressure.yz),
    f!("p_asym", "kPa", |t| t.p_asym),
    f!("lx", "µm", |t| t.len.x),
    f!("ly", "µm", |t| t.len.y),
    f!("lz", "µm", |t| t.len.z),
    f!("volume", "µm³", |t| t.volume),
    f!("void_ratio", "", |t| t.void_ratio),
    f!("phi_xx", "", |t| t.fabric.xx),
    f!("phi_yy", "", |t| t.fabric.yy),
    f!("phi_zz", "", |t| t.fabric.zz),
    f!("phi_xy", "", |t| t.fabric.xy),
    f!("phi_xz", "", |t| t.fabric.xz),
    f!("phi_yz", "", |t| t.fabric.yz),
    f!("phi_1", "", |t| t.fabric_eig[0]),
    f!("phi_2", "", |t| t.fabric_eig[1]),
    f!("phi_3", "", |t| t.fabric_eig[2]),
    f!("ff", "", |t| t.assoc[0]),
    f!("ef", "", |t| t.assoc[1]),
    f!("ee", "", |t| t.assoc[2]),
    f!("coordination", "", |t| t.coordination),
    u!("contacts", |t| t.contacts),
    f!("sliding_fraction", "", |t| t.sliding_fraction),
    f!("mobilised", "", |t| t.mobilised),
    f!("e_spring", "1e-15 J", |t| t.e_spring),
    f!("w_friction", "1e-15 J", |t| t.w_friction),
    f!("w_damping", "1e-15 J", |t| t.w_damping),
    f!("w_box", "1e-15 J", |t| t.w_box),
    // kinetic + potential + spring + dissipated (friction, damping) − box work
    f!("econserved", "1e-15 J", |t| t.pe + t.ke_trans + t.ke_rot + t.e_spring + t.w_friction + t.w_damping - t.w_box),
    f!("inertial_number", "", |t| t.inertial_number),
    u!("pairs", |t| t.pairs),
    u!("neigh_builds", |t| t.neigh_builds),
    f!("nematic_s", "", |t| t.micro.nematic_s),
    f!("p2_local", "", |t| t.micro.p2_local),
    u!("ff_cp", |t| t.micro.cp[0]),
    u!("ef_cp", |t| t.micro.cp[1]),
    u!("ee_cp", |t| t.micro.cp[2]),
    f!("stack_mean", "", |t| t.micro.stack_mean),
    u!("stack_max", |t| t.micro.stack_max),
    f!("overlap_p50_nm", "nm", |t| t.micro.overlap_p50 * 1e3),
    f!("overlap_p99_nm", "nm", |t| t.micro.overlap_p99 * 1e3),
    f!("overlap_true_max_nm", "nm", |t| t.micro.overlap_max * 1e3),
];

/// Appending writer of `thermo.csv`: `ThermoWriter::open(path, COLUMNS)`.
pub type ThermoWriter = TableWriter<Thermo>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_has_one_field_per_column() {
        let dir = std::env::temp_dir().join(format!("claymd-thermo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("thermo.csv");
        let _ = std::fs::remove_file(&path);
        let mut w = ThermoWriter::open(&path, COLUMNS).unwrap();
        w.write(&Thermo { neigh_builds: 3, ..Thermo::default() }).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header, COLUMNS.iter().map(|c| c.name).collect::<Vec<_>>());
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(row.len(), header.len(), "row and header differ in length");
        assert_eq!(row[header.iter().position(|&h| h == "neigh_builds").unwrap()], "3");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
