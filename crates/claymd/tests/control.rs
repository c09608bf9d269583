//! Box control: one-dimensional and isotropic stress servo, lateral strain, void-ratio
//! bookkeeping and the energy ledger with box work.

use claymd::bench::clay_dense;
use claymd::protocol::runner::Simulation;

fn servo(mode: &str, target: f64) -> Simulation {
    let o: Vec<String> = vec![
        format!("control.mode={mode}"),
        format!("control.target_kpa={target}"),
        "control.inertial_number=0.05".into(),
        "thermostat.kind=langevin".into(),
        "thermostat.random=false".into(),
        "thermostat.damp_trans=0.01".into(),
        "thermostat.damp_rot=0.01".into(),
    ];
    clay_dense(3, 20, 300.0, &o).unwrap()
}

#[test]
fn oedometer_compresses_without_lateral_strain_and_books_the_box_work() {
    // target far above the columns' σ_zz = 0.142 kPa: the servo strains at its inertial-number cap
    let mut sim = servo("oedometer", 50.0);
    let (lx, ly, lz0) = (sim.system.domain.len.x, sim.system.domain.len.y, sim.system.domain.len.z);
    let p0 = sim.thermo().pressure.zz;
    let vs = sim.system.solids_volume();
    let (mut e_lo, mut e_hi, mut pe) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    let steps = 8000;
    for n in 1..=steps {
        sim.step().unwrap();
        let t = sim.thermo();
        assert_eq!((t.len.x, t.len.y), (lx, ly), "lateral lengths change at step {n}");
        // volume–void-ratio bookkeeping is exact
        assert_eq!(t.void_ratio, t.len.x * t.len.y * t.len.z / vs - 1.0);
        assert!(t.inertial_number <= 0.05 * (1.0 + 1e-9), "inertial number {}", t.inertial_number);
        let e = t.pe + t.ke_trans + t.ke_rot + t.w_damping - t.w_box;
        e_lo = e_lo.min(e);
        e_hi = e_hi.max(e);
        pe += t.pe.abs();
    }
    let t = sim.thermo();
    eprintln!("σ_zz {p0} → {} kPa, L_z {lz0} → {}; w_box {:e}", t.pressure.zz, t.len.z, t.w_box);
    assert!(t.len.z < lz0 * 0.97 && t.pressure.zz > 1.5 * p0, "compressed and stiffer");
    assert!(t.w_box > 0.0, "compression against repulsion does work on the sample");
    // the energy ledger closes with the box work (no friction here)
    let err = (e_hi - e_lo) / (pe / steps as f64);
    eprintln!("ledger error {err:e}");
    assert!(err <= 1e-3, "ledger error {err:e}");
}

#[test]
fn isotropic_servo_strains_all_axes_equally() {
    let target = 0.1; // kPa; p' starts at 0.048 kPa
    let mut sim = servo("isotropic", target);
    let l0 = sim.system.domain.len;
    for _ in 0..4000 {
        sim.step().unwrap();
    }
    let l = sim.system.domain.len;
    let s = l / l0;
    assert!(s.x < 1.0, "compressed");
    // the same strain is applied to every axis; the ratios differ only by the round-off of 4000
    // products on lengths of 6.15 and 5 µm
    assert!((s.x - s.y).abs() < 1e-12 && (s.x - s.z).abs() < 1e-12, "equal strains {s:?}");
    assert!(sim.thermo().inertial_number <= 0.05 * (1.0 + 1e-9));
}
