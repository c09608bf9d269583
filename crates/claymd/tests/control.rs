//! Box control: one-dimensional and isotropic stress servo, lateral strain, void-ratio
//! bookkeeping and the energy ledger with box work.

use claymd::bench::clay_dense;
use claymd::protocol::Simulation;

fn servo(mode: &str, target: f64) -> Simulation {
    let o: Vec<String> = vec![
        format!("control.mode={mode}"),
        format!("control.target_kpa={target}"),
        "control.inertial_number=0.05".into(),
        "thermostat.kind=langevin".into(),
        "thermostat.random=false".into(),
        "thermostat.damp_trans=0.01".into(),
        "thermostat.damp_rot=0.01".into(),
        // the inertial number is the limit under test, not the viscous one
        "control.viscous_number=10".into(),
    ];
    clay_dense(3, 20, 300.0, &o).unwrap()
}

#[test]
fn oedometer_compresses_without_lateral_strain_and_books_the_box_work() {
    // target far above the columns' σ_zz = 0.142 kPa: the servo strains at its inertial-number cap
    let mut sim = servo("oedometer", 50.0);
    let (lx, ly, lz0) = (sim.system().domain.len.x, sim.system().domain.len.y, sim.system().domain.len.z);
    let p0 = sim.thermo().pressure.zz;
    let vs = sim.system().solids_volume();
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
    let l0 = sim.system().domain.len;
    for _ in 0..4000 {
        sim.step().unwrap();
    }
    let l = sim.system().domain.len;
    let s = l / l0;
    assert!(s.x < 1.0, "compressed");
    // the same strain is applied to every axis; the ratios differ only by the round-off of 4000
    // products on lengths of 6.15 and 5 µm
    assert!((s.x - s.y).abs() < 1e-12 && (s.x - s.z).abs() < 1e-12, "equal strains {s:?}");
    assert!(sim.thermo().inertial_number <= 0.05 * (1.0 + 1e-9));
}

fn staged_config(extra: &[&str]) -> (std::path::PathBuf, claymd::config::LoadedConfig) {
    staged_columns(20, extra)
}

/// The schedule on 3 × 3 columns of `per_col` platelets (L_z = 0.25 µm × per_col).
fn staged_columns(per_col: usize, extra: &[&str]) -> (std::path::PathBuf, claymd::config::LoadedConfig) {
    staged_grid(3, per_col, extra)
}

/// The schedule on `cols` × `cols` columns of `per_col` platelets.
fn staged_grid(cols: usize, per_col: usize, extra: &[&str]) -> (std::path::PathBuf, claymd::config::LoadedConfig) {
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("claymd-stages-{}-{call}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sys = claymd::bench::clay_columns(cols, per_col, 99);
    std::fs::write(dir.join("columns.data"), claymd::io::lammps_data::write(&sys, "columns")).unwrap();
    let cfg = format!(
        "{}\n[control]\nmode = \"none\"\ntarget_kpa = 1.0\ninertial_number = 0.05\n[thermostat]\nkind = \"langevin\"\nrandom = false\ndamp_trans = 0.01\ndamp_rot = 0.01\n{}",
        claymd::bench::clay_config(300.0).replace("[system.velocity]\ntemperature = 300\nseed = 7\n", ""),
        r#"
[[stage]]
kind = "prepare"
[[stage]]
kind = "isotropic"
p_kpa = 0.047
window = 200
max_steps = 3000
force_ratio = 0.0
torque_ratio = 0.0
ke_ratio = 0.0
creep = 0.0
on_budget = "continue"
[[stage]]
kind = "oedometer"
targets_kpa = [0.14, 0.3]
window = 200
max_steps = 1500
force_ratio = 0.0
torque_ratio = 0.0
ke_ratio = 0.0
creep = 0.0
on_budget = "continue"
friction = { mu = 0.5, h_f = 0.2 }
[output]
thermo_every = 100
checkpoint_every = 500
[output.dump]
every = 1000
"#
    );
    let o: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    let lc = claymd::config::LoadedConfig::from_str(&cfg, "<stages>", &dir, "stages", &o).unwrap();
    (dir, lc)
}

/// Start `lc` again in `dir/b`, interrupt it at step `at`, resume it from its checkpoint, and
/// check that its end state and `files` equal those of the uninterrupted run `a` (in `dir/a`).
/// Returns the state it was interrupted in.
fn assert_resumes_bitwise(
    lc: &claymd::config::LoadedConfig,
    dir: &std::path::Path,
    a: &claymd::protocol::Driver,
    at: u64,
    files: &[&str],
) -> claymd::protocol::RunState {
    use claymd::protocol::StopReason;
    use std::sync::atomic::{AtomicBool, Ordering};
    let prov = claymd::io::provenance::Provenance::default();
    let stop = AtomicBool::new(false);
    let mut b = lc.start(&dir.join("b"), false, &prov).unwrap();
    let s = b
        .run(&stop, &mut |step, _| {
            if step >= at {
                stop.store(true, Ordering::Relaxed)
            }
        })
        .unwrap();
    assert_eq!(s.reason, StopReason::Interrupted);
    drop(b);
    let interrupted = claymd::protocol::RunState::read(&dir.join("b/checkpoint.bin")).unwrap();
    let mut b = claymd::config::resume(&dir.join("b"), None, &[]).unwrap();
    b.run(&AtomicBool::new(false), &mut |_, _| {}).unwrap();
    assert!(a.sim().system() == b.sim().system(), "state differs after resume");
    for f in files {
        assert!(std::fs::read(dir.join("a").join(f)).unwrap() == std::fs::read(dir.join("b").join(f)).unwrap(), "{f} differs after resume");
    }
    interrupted
}

#[test]
fn a_schedule_writes_one_curve_row_per_target_and_resumes_bitwise() {
    use std::sync::atomic::AtomicBool;
    let (dir, lc) = staged_config(&["output.vtu.every=1000", "output.gsd.every=200"]);
    let prov = claymd::io::provenance::Provenance::default();
    let never = AtomicBool::new(false);
    let mut a = lc.start(&dir.join("a"), false, &prov).unwrap();
    a.run(&never, &mut |_, _| {}).unwrap();
    let curves = std::fs::read_to_string(dir.join("a/curves.csv")).unwrap();
    let mut lines = curves.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "stage",
        "target_kpa",
        "sigma_v_kpa",
        "sigma_h_kpa",
        "p_kpa",
        "q_kpa",
        "k0",
        "e",
        "phi_xx",
        "phi_yy",
        "phi_zz",
        "coordination",
        "ff",
        "ef",
        "ee",
        "sliding_fraction",
        "w_friction",
        "inertial_number",
        "steps",
        "converged",
    ] {
        assert!(header.contains(&c), "curves.csv lacks {c}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3, "one row per target: {curves}");
    assert!(rows.iter().all(|r| r.len() == header.len()), "every row has a value per column");
    let col = |r: &Vec<&str>, n: &str| r[header.iter().position(|h| *h == n).unwrap()].parse::<f64>().unwrap();
    assert_eq!(rows.iter().map(|r| col(r, "target_kpa")).collect::<Vec<_>>(), vec![0.047, 0.14, 0.3]);
    for (r, budget) in rows.iter().zip([3000.0, 1500.0, 1500.0]) {
        let steps = col(r, "steps");
        let conv = col(r, "converged");
        assert!(steps <= budget && (conv == 0.0 || conv == 1.0));
        if conv == 1.0 {
            // converged: a full window, and the reported stress (p' for the isotropic stage,
            // σ'v for the oedometer) within 1 % of the target
            assert!(steps >= 200.0);
            let (t, m) = (col(r, "target_kpa"), if col(r, "stage") == 2.0 { col(r, "p_kpa") } else { col(r, "sigma_v_kpa") });
            assert!((m - t).abs() <= 0.01 * t, "converged at {m} kPa for a target of {t}");
        } else {
            assert_eq!(steps, budget, "not converged only at the budget");
        }
        let k0 = col(r, "k0");
        assert!((k0 - col(r, "sigma_h_kpa") / col(r, "sigma_v_kpa")).abs() <= 1e-12 * k0.abs());
        let (ff, ef, ee) = (col(r, "ff"), col(r, "ef"), col(r, "ee"));
        let ov = col(r, "overlap_max_nm");
        assert!((0.0..20.0).contains(&ov), "overlaps stay within the core: {ov} nm");
        let shares = col(r, "ff_share") + col(r, "ef_share") + col(r, "ee_share");
        if ff + ef + ee > 0.0 {
            assert!((col(r, "ef_share") - ef / (ff + ef + ee)).abs() < 1e-12);
            assert!((shares - 1.0).abs() < 1e-12);
        } else {
            assert_eq!(shares, 0.0, "no associations, no shares");
        }
    }
    assert!(col(&rows[2], "w_friction") > 0.0, "the oedometer stage switched friction on");
    // targets near the sample's stress converge; 0.3 kPa needs more strain than 1500 steps give
    assert_eq!(rows.iter().map(|r| col(r, "converged")).collect::<Vec<_>>(), vec![1.0, 1.0, 0.0]);
    // the same schedule interrupted inside the second stage and resumed ends identically
    let at = a.sim().system().step - 700;
    // the VTK frames and the GSD trajectory too: the VTK frames every 1000 steps and at each
    // stage's end, listed once each
    let frames: Vec<String> =
        std::fs::read_dir(dir.join("a/vtu")).unwrap().map(|e| format!("vtu/{}", e.unwrap().file_name().to_str().unwrap())).collect();
    let pvd = std::fs::read_to_string(dir.join("a/trajectory.pvd")).unwrap();
    assert!(frames.len() >= 5 && frames.iter().all(|f| pvd.matches(f.as_str()).count() == 1), "{frames:?} in {pvd}");
    let mut files: Vec<&str> = vec!["curves.csv", "thermo.csv", "dump.lammpstrj", "trajectory.pvd", "trajectory.gsd"];
    files.extend(frames.iter().map(String::as_str));
    assert_resumes_bitwise(&lc, &dir, &a, at, &files);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The rows of a curves.csv by column name.
fn curve_rows(path: &std::path::Path) -> Vec<std::collections::HashMap<String, f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines.map(|l| header.iter().zip(l.split(',')).map(|(h, v)| (h.to_string(), v.parse::<f64>().unwrap_or(f64::NAN))).collect()).collect()
}

#[test]
fn a_held_target_is_reached_as_without_hold_then_held_and_resumes_bitwise() {
    use std::sync::atomic::AtomicBool;
    let prov = claymd::io::provenance::Provenance::default();
    let never = AtomicBool::new(false);
    let (dir0, lc0) = staged_config(&["stage[2].targets_kpa=[0.14]"]);
    let mut free = lc0.start(&dir0.join("a"), false, &prov).unwrap();
    free.run(&never, &mut |_, _| {}).unwrap();
    let (dir, lc) = staged_config(&["stage[2].targets_kpa=[0.14]", "stage[1].hold=400", "stage[2].hold=300"]);
    let mut a = lc.start(&dir.join("a"), false, &prov).unwrap();
    a.run(&never, &mut |_, _| {}).unwrap();
    let (r0, r) = (curve_rows(&dir0.join("a/curves.csv")), curve_rows(&dir.join("a/curves.csv")));
    assert_eq!((r0.len(), r.len()), (2, 2));
    // both targets converge without a hold (the schedule's first test)
    assert_eq!((r0[0]["converged"], r0[1]["converged"]), (1.0, 1.0));
    assert_eq!((r0[0]["hold_steps"], r0[0]["hold_creep"]), (0.0, 0.0));
    // the isotropic target is reached in the same steps at the same void ratio as without a
    // hold; its row is written 400 steps later, with the creep over the hold
    assert_eq!(r[0]["steps"], r0[0]["steps"]);
    assert_eq!(r[0]["hold_steps"], 400.0);
    let e_reached = r[0]["e"] - r[0]["hold_creep"];
    assert!((e_reached - r0[0]["e"]).abs() <= 1e-12 * r0[0]["e"], "reached at e = {e_reached}, without hold {}", r0[0]["e"]);
    assert!(r[0]["hold_creep"] != 0.0, "the servo keeps straining the box over the hold");
    eprintln!(
        "isotropic: reached at e = {e_reached}, creep {:e} over the hold; oedometer creep {:e}",
        r[0]["hold_creep"], r[1]["hold_creep"]
    );
    // every step is a target's or a hold's
    let held: f64 = r.iter().map(|x| if x["converged"] == 1.0 { x["hold_steps"] } else { 0.0 }).sum();
    let steps: f64 = r.iter().map(|x| x["steps"]).sum();
    assert_eq!(a.sim().system().step as f64, steps + held, "steps {steps} + held {held}");
    // interrupted inside the first hold, or inside the last target's, and resumed, the run
    // ends identically
    let at = r[0]["steps"] as u64 + 150;
    assert_resumes_bitwise(&lc, &dir, &a, at, &["curves.csv", "thermo.csv", "dump.lammpstrj"]);
    std::fs::remove_dir_all(dir.join("b")).unwrap();
    assert_eq!(r[1]["converged"], 1.0, "the last target is held too");
    let at = a.sim().system().step - 100;
    assert_resumes_bitwise(&lc, &dir, &a, at, &["curves.csv", "thermo.csv", "dump.lammpstrj"]);
    assert!(claymd::config::run_complete(&dir.join("a")).unwrap(), "the finished run is complete");
    // a run stopped inside its last target's hold is not complete (a sweep resumes it)
    let stop = std::sync::atomic::AtomicBool::new(false);
    let mut c = lc.start(&dir.join("c"), false, &prov).unwrap();
    c.run(&stop, &mut |step, _| {
        if step >= at {
            stop.store(true, std::sync::atomic::Ordering::Relaxed)
        }
    })
    .unwrap();
    drop(c);
    assert!(!claymd::config::run_complete(&dir.join("c")).unwrap(), "stopped inside the last hold");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&dir0);
}

#[test]
fn the_equilibrium_criteria_hold_a_target_open() {
    // the isotropic target of the schedule above converges on stress alone (previous test);
    // with an unbalanced-force limit no sample can meet it stays open to the budget
    use std::sync::atomic::AtomicBool;
    let (dir, lc) = staged_config(&["stage[1].force_ratio=1e-12", "stage[2].targets_kpa=[0.14]", "stage[2].ke_ratio=1e-12"]);
    let prov = claymd::io::provenance::Provenance::default();
    let mut a = lc.start(&dir.join("a"), false, &prov).unwrap();
    a.run(&AtomicBool::new(false), &mut |_, _| {}).unwrap();
    let curves = std::fs::read_to_string(dir.join("a/curves.csv")).unwrap();
    let mut lines = curves.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let col = |r: &Vec<&str>, n: &str| r[header.iter().position(|h| *h == n).unwrap()].parse::<f64>().unwrap();
    assert_eq!(rows.len(), 2);
    for (r, budget) in rows.iter().zip([3000.0, 1500.0]) {
        assert_eq!((col(r, "converged"), col(r, "steps")), (0.0, budget), "held open to the budget");
        assert!(col(r, "sigma_window_kpa").is_finite());
    }
    let (fr, ke) = (col(&rows[0], "force_ratio"), col(&rows[1], "ke_ratio"));
    eprintln!("unbalanced-force ratio {fr:e}, kinetic-energy ratio {ke:e}");
    assert!(fr > 1e-12 && fr < 1.0 && ke > 1e-12, "window means are reported");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_spent_budget_stops_the_run_and_a_larger_budget_continues_the_same_target() {
    use claymd::protocol::StopReason;
    use std::sync::atomic::AtomicBool;
    // the 0.3 kPa target needs more than its 1500 steps (first test); by default that stops the run
    let (dir, lc) = staged_config(&["stage[2].on_budget=\"stop\""]);
    let prov = claymd::io::provenance::Provenance::default();
    let never = AtomicBool::new(false);
    let out = dir.join("a");
    let mut a = lc.start(&out, false, &prov).unwrap();
    let s = a.run(&never, &mut |_, _| {}).unwrap();
    assert_eq!(s.reason, StopReason::BudgetSpent);
    let msg = s.message.unwrap();
    eprintln!("{msg}");
    assert!(msg.contains("stage 3, target 0.3 kPa (target 3 of 3): the step budget of 1500 steps is spent"), "{msg}");
    assert!(msg.contains("force_ratio = ") && msg.contains("torque_ratio = ") && msg.contains("creep = "), "{msg}");
    assert!(msg.contains(&format!("claymd resume {} --set 'stage[2].max_steps=3000'", out.display())), "{msg}");
    drop(a);
    let rows = |d: &std::path::Path| claymd::io::curves::read(&d.join("curves.csv")).unwrap();
    assert_eq!(rows(&out).len(), 2, "the open target has no row");
    assert!(!claymd::config::run_complete(&out).unwrap());
    // resumed with the same budget it stops again at once
    let mut b = claymd::config::resume(&out, None, &[]).unwrap();
    let s = b.run(&never, &mut |_, _| {}).unwrap();
    assert_eq!((s.reason, s.steps_done), (StopReason::BudgetSpent, 0));
    assert!(s.message.unwrap().contains("stage 3, target 0.3 kPa"));
    drop(b);
    // with a larger budget (and going on at its end) the same target continues
    let set = ["stage[2].max_steps=2500".to_string(), "stage[2].on_budget=\"continue\"".to_string()];
    let mut b = claymd::config::resume(&out, None, &set).unwrap();
    let s = b.run(&never, &mut |_, _| {}).unwrap();
    assert_eq!(s.reason, StopReason::Completed);
    let r = rows(&out);
    assert_eq!(r.len(), 3);
    let text = std::fs::read_to_string(out.join("curves.csv")).unwrap();
    let last: Vec<&str> = text.lines().last().unwrap().split(',').collect();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let steps: u64 = last[header.iter().position(|h| *h == "steps").unwrap()].parse().unwrap();
    assert!(steps > 1500 && steps <= 2500, "the target went on from its 1500 steps: {steps}");
    assert!(std::fs::read_to_string(out.join("run.toml")).unwrap().contains("max_steps = 2500"), "run.toml has the new budget");
    assert!(claymd::config::run_complete(&out).unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Overrides that reach both stages' targets by `relax` with ratios ≤ 1e-3 within
/// `max_steps` iterations each, stopping at a spent budget, FIRE's largest step 1000 Δt.
fn fire_overrides(relax: &str, max_steps: u64, extra: &[&str]) -> Vec<String> {
    let mut o = Vec::new();
    for st in [1, 2] {
        o.push(format!("stage[{st}].relax=\"{relax}\""));
        o.push(format!("stage[{st}].force_ratio=1e-3"));
        o.push(format!("stage[{st}].torque_ratio=1e-3"));
        o.push(format!("stage[{st}].max_steps={max_steps}"));
        o.push(format!("stage[{st}].on_budget=\"stop\""));
    }
    o.push("fire.dt_max=1000".into());
    o.extend(extra.iter().map(|s| s.to_string()));
    o
}

/// The rows of a staged FIRE run's curves.csv (column → value), each checked to be a relaxed
/// target: converged, the reported stress within 1 % of the target and the one it was judged
/// on, both ratios ≤ 1e-3, at rest (`ke_ratio = creep = 0`); with the iterations of all.
fn relaxed_targets(path: &std::path::Path) -> (Vec<std::collections::HashMap<String, f64>>, f64) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<std::collections::HashMap<String, f64>> = lines
        .map(|l| header.iter().zip(l.split(',')).map(|(h, v)| (h.to_string(), v.parse::<f64>().unwrap_or(f64::NAN))).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    let mut total = 0.0;
    for r in &rows {
        let (t, m) = (r["target_kpa"], if r["stage"] == 2.0 { r["p_kpa"] } else { r["sigma_v_kpa"] });
        eprintln!(
            "target {t}: {m} kPa, e {}, {} iterations, force ratio {:e}, torque ratio {:e}",
            r["e"], r["steps"], r["force_ratio"], r["torque_ratio"]
        );
        assert_eq!(r["converged"], 1.0);
        assert!((m - t).abs() <= 0.01 * t, "the reported stress {m} is within 1 % of {t}");
        assert_eq!(r["sigma_window_kpa"], m, "judged at rest on the stress reported");
        assert!(r["force_ratio"] <= 1e-3 && r["torque_ratio"] <= 1e-3);
        assert_eq!((r["ke_ratio"], r["creep"]), (0.0, 0.0), "at rest, judged on one state");
        total += r["steps"];
    }
    (rows, total)
}

#[test]
fn fire_stages_reach_every_target_relaxed_and_resume_bitwise() {
    use claymd::protocol::StopReason;
    use std::sync::atomic::AtomicBool;
    let fire = fire_overrides("fire", 200_000, &[]);
    // 24 platelets per column: L_z = 6 µm leaves room to compress above 2 × (cut-off + skin)
    let fire: Vec<&str> = fire.iter().map(String::as_str).collect();
    let (dir, lc) = staged_columns(24, &fire);
    let prov = claymd::io::provenance::Provenance::default();
    let never = AtomicBool::new(false);
    let mut a = lc.start(&dir.join("a"), false, &prov).unwrap();
    let s = a.run(&never, &mut |_, _| {}).unwrap();
    assert_eq!(s.reason, StopReason::Completed, "{:?}", s.message);
    let (rows, total) = relaxed_targets(&dir.join("a/curves.csv"));
    let col = |r: &std::collections::HashMap<String, f64>, n: &str| r[n];
    // the targets are taken in order and every stage ends at rest
    assert_eq!(a.sim().thermo().ke_trans + a.sim().thermo().ke_rot, 0.0);
    assert!(col(&rows[2], "e") < col(&rows[1], "e"), "compressed to the higher target");
    assert!(col(&rows[2], "w_friction") > 0.0, "friction acts in the oedometer stage");
    // interrupted inside the relaxations and resumed, the run ends bit for bit the same
    assert_resumes_bitwise(&lc, &dir, &a, (0.8 * total) as u64, &["curves.csv", "thermo.csv"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fire_box_stages_relax_the_box_with_the_particles_and_resume_bitwise() {
    use claymd::protocol::StopReason;
    use std::sync::atomic::AtomicBool;
    // one relaxation per target, the box strain of the controlled axes a coordinate of FIRE;
    // the oedometer loads to 0.3 kPa and unloads to 0.14 kPa: the box moves both ways
    let fire = fire_overrides("fire-box", 300_000, &["stage[2].targets_kpa=[0.3, 0.14]"]);
    let fire: Vec<&str> = fire.iter().map(String::as_str).collect();
    let (dir, lc) = staged_columns(24, &fire);
    let prov = claymd::io::provenance::Provenance::default();
    let never = AtomicBool::new(false);
    let mut a = lc.start(&dir.join("a"), false, &prov).unwrap();
    let l0 = a.sim().system().domain.len;
    let s = a.run(&never, &mut |_, _| {}).unwrap();
    assert_eq!(s.reason, StopReason::Completed, "{:?}", s.message);
    let (rows, total) = relaxed_targets(&dir.join("a/curves.csv"));
    let col = |r: &std::collections::HashMap<String, f64>, n: &str| r[n];
    assert!(col(&rows[1], "e") < col(&rows[0], "e"), "loaded: compressed");
    assert!(col(&rows[2], "e") > col(&rows[1], "e"), "unloaded: the box expanded");
    // the isotropic stage strains every axis alike, the oedometer only z: the lateral
    // lengths at the end are those the isotropic stage left, in the ratios of the start
    let l = a.sim().system().domain.len;
    assert!(((l.x / l0.x) - (l.y / l0.y)).abs() < 1e-12, "lateral strains equal: {l:?} from {l0:?}");
    assert!(l.x < l0.x && (l.z / l0.z - l.x / l0.x).abs() > 1e-6, "compressed isotropically, then along z only");
    assert!(col(&rows[2], "w_friction") > 0.0, "friction acts in the oedometer stage");
    assert_eq!(a.sim().thermo().ke_trans + a.sim().thermo().ke_rot, 0.0, "left at rest");
    // interrupted inside the relaxations (the box moving) and resumed: bit for bit the same
    assert_resumes_bitwise(&lc, &dir, &a, (0.6 * total) as u64, &["curves.csv", "thermo.csv"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fire_target_under_tension_is_handed_to_fire_box() {
    use claymd::protocol::{RunState, StopReason};
    use std::sync::atomic::AtomicBool;
    // pH 4 columns: attracting stacks pull on the box at the isotropic target; with
    // `on_tension = "fire-box"` the target goes on as one relaxation with the box, with
    // `"increment"` it keeps taking increments at a fixed box
    let run_at = |preset: &str, mode: &str| {
        let o = fire_overrides("fire", 4000, &[&format!("interaction.preset=\"{preset}\""), &format!("stage[1].on_tension=\"{mode}\"")]);
        let o: Vec<&str> = o.iter().map(String::as_str).collect();
        let (dir, lc) = staged_columns(24, &o);
        let prov = claymd::io::provenance::Provenance::default();
        let mut d = lc.start(&dir.join("a"), false, &prov).unwrap();
        let s = d.run(&AtomicBool::new(false), &mut |_, _| {}).unwrap();
        let st = RunState::read(&dir.join("a/checkpoint.bin")).unwrap().stage.unwrap();
        let sigma = d.sim().stress_diag();
        let _ = std::fs::remove_dir_all(&dir);
        (s.reason, st, sigma)
    };
    let run = |mode: &str| run_at("kaolinite-ph4", mode);
    let (reason, st, sigma) = run("fire-box");
    assert_eq!(reason, StopReason::BudgetSpent, "a small budget: the run stops inside the first target");
    assert_eq!(st.target, 0, "still on the isotropic target");
    // handed over at the first judged state under tension (measured: after one increment
    // with the curvature-core presets, before any with the vertex-core ones)
    assert!(st.quasi_static.boxed, "handed over: {:?}", st.quasi_static);
    let boxed_after = st.quasi_static.increments;
    let (reason, st, sigma_i) = run("increment");
    assert_eq!(reason, StopReason::BudgetSpent);
    assert!(!st.quasi_static.boxed && st.quasi_static.increments > boxed_after, "increments go on: {:?}", st.quasi_static);
    // the compressive increments do not find the target: the last state they judged (relaxed
    // after an increment) is more than ten tolerances from it, under tension or squeezed past
    // it (the stress at the stop is mid-relaxation, a point of FIRE's path: not judged)
    eprintln!("stress at the stop: {sigma:?} (fire-box), {sigma_i:?} (increments); {:?}", st.quasi_static);
    let (_, judged) = st.quasi_static.last.expect("an increment was judged");
    assert!((judged - 0.047).abs() > 10.0 * 0.01 * 0.047, "judged {judged} kPa, the target 0.047 kPa");
    // the repulsive pH 8 columns never pull on the box: increments, no hand-over
    let (reason, st, _) = run_at("kaolinite-ph8", "fire-box");
    assert_eq!((reason, st.target), (StopReason::BudgetSpent, 0), "stopped inside the isotropic target");
    assert!(!st.quasi_static.boxed && st.quasi_static.increments > 0, "pH 8 handed over: {:?}", st.quasi_static);
}

/// The normal stresses (pxx, pyy, pzz) and `converged` of the isotropic target's row
/// (stage 2 in `curves.csv`).
fn isotropic_row(path: &std::path::Path) -> ([f64; 3], f64) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|&h| h == name).unwrap();
    let row: Vec<f64> = lines.next().unwrap().split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
    assert_eq!(row[col("stage")], 2.0);
    ([row[col("pxx")], row[col("pyy")], row[col("pzz")]], row[col("converged")])
}

#[test]
fn an_each_axis_isotropic_target_ends_with_every_normal_stress_at_the_target() {
    use std::sync::atomic::AtomicBool;
    // 4 × 4 columns of stacked platelets: σ_zz = 0.14 kPa, σ_xx, σ_yy ≈ 0.001 kPa at the
    // start. Servoed on the mean, the relaxed state at p' = 0.047 kPa keeps normal stresses
    // more than twice the tolerance from it; servoed on each axis, every one comes within the 1 % tolerance (the
    // columns tilt and interleave as x, y close in by ≈ 25 %, so the sample is 8.2 µm wide)
    let target = 0.047;
    let run = |relax: &str, servo: &str| {
        let mut o = fire_overrides(relax, 300_000, &[&format!("stage[1].servo=\"{servo}\""), "stage[2].targets_kpa=[0.1]"]);
        // the oedometer stage as the columns' schedule has it (a short dynamics stage)
        o.retain(|s| !s.starts_with("stage[2]") || s.contains("targets"));
        let o: Vec<&str> = o.iter().map(String::as_str).collect();
        let t0 = std::time::Instant::now();
        let (dir, lc) = staged_grid(4, 24, &o);
        let prov = claymd::io::provenance::Provenance::default();
        let mut d = lc.start(&dir.join("a"), false, &prov).unwrap();
        let l0 = d.sim().system().domain.len;
        d.run(&AtomicBool::new(false), &mut |_, _| {}).unwrap();
        let (p, converged) = isotropic_row(&dir.join("a/curves.csv"));
        let l = RunState::read(&dir.join("a/checkpoint.bin")).unwrap().system.domain.len;
        let _ = std::fs::remove_dir_all(&dir);
        eprintln!(
            "{relax}, servo {servo}: σ_aa = {p:?} kPa, converged {converged}, L/L0 = {:?}, {:.0} s",
            l / l0,
            t0.elapsed().as_secs_f64()
        );
        (p, converged, l / l0)
    };
    use claymd::protocol::RunState;
    let off = |p: [f64; 3]| p.iter().map(|s| (s - target).abs() / target).fold(0.0, f64::max);
    for relax in ["fire-box", "fire"] {
        let (p, converged, strain) = run(relax, "each-axis");
        assert_eq!(converged, 1.0, "{relax}: converged");
        assert!(off(p) <= 0.01, "{relax}, each axis: σ_aa = {p:?}");
        assert!((strain.x - strain.z).abs() > 1e-4, "{relax}: the axes strained differently ({strain:?})");
    }
    // the mean servo, by fire-box (measured: 3–4 % off; only the mean is at the target)
    let (p, converged, _) = run("fire-box", "mean");
    assert_eq!(converged, 1.0, "converged on the mean");
    assert!(off(p) > 0.02, "mean: σ_aa = {p:?} should be anisotropic");
}

/// The steps of thermo.csv and their void ratios.
fn thermo_e(path: &std::path::Path) -> Vec<(u64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (s, e) = (header.iter().position(|&h| h == "step").unwrap(), header.iter().position(|&h| h == "void_ratio").unwrap());
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (v[s].parse().unwrap(), v[e].parse().unwrap())
        })
        .collect()
}

#[test]
fn an_increment_that_overshoots_is_undone_and_halved_and_resumes_bitwise() {
    use claymd::protocol::StopReason;
    use std::sync::atomic::AtomicBool;
    // the stacked columns loaded along z from 0.14 to 0.3 kPa by increments of up to 10 %:
    // the secant's step from the first target jumps far past the second
    // (measured without the retry: judged at 0.47 kPa on the way to 0.3 kPa)
    let o = fire_overrides("fire", 200_000, &["stage[2].strain_increment=0.1", "stage[2].overshoot=1.1"]);
    let o: Vec<&str> = o.iter().map(String::as_str).collect();
    let (dir, lc) = staged_columns(24, &o);
    let prov = claymd::io::provenance::Provenance::default();
    let mut a = lc.start(&dir.join("a"), false, &prov).unwrap();
    let s = a.run(&AtomicBool::new(false), &mut |_, _| {}).unwrap();
    assert_eq!(s.reason, StopReason::Completed, "{:?}", s.message);
    let on = curve_rows(&dir.join("a/curves.csv"));
    let r = &on[2];
    eprintln!(
        "0.3 kPa: judged max {} kPa, e {}, {} iterations, {} retries",
        r["judged_max_kpa"], r["e"], r["steps"], r["overshoot_retries"]
    );
    assert!(on.iter().all(|r| r["converged"] == 1.0));
    // with the retry, never judged above 1.1 × the target; the undone increments are counted
    assert!(on[2]["judged_max_kpa"] <= 1.1 * 0.3, "judged at {} kPa", on[2]["judged_max_kpa"]);
    assert!(on[2]["overshoot_retries"] >= 1.0);
    assert!((on[2]["sigma_v_kpa"] - 0.3).abs() <= 0.01 * 0.3, "the target is met: {}", on[2]["sigma_v_kpa"]);
    // an undone increment puts the box back: e rises during loading. Interrupted between
    // the increment that overshoots and its undoing, the resumed run undoes it from the
    // checkpoint's snapshot and ends bit for bit the same
    let e = thermo_e(&dir.join("a/thermo.csv"));
    let loading_from = on[1]["step"] as u64;
    let k = (1..e.len()).find(|&k| e[k - 1].0 >= loading_from && e[k].1 > e[k - 1].1).expect("the box went back");
    let st = assert_resumes_bitwise(&lc, &dir, &a, e[k - 1].0, &["curves.csv", "thermo.csv"]).stage.unwrap();
    assert_eq!(st.target, 2, "interrupted on the 0.3 kPa target");
    assert!(st.quasi_static.undo.is_some(), "with an increment to undo");
    assert!(
        f64::from(st.quasi_static.retries) < on[2]["overshoot_retries"],
        "an undo was left to do after the resume: {}",
        st.quasi_static.retries
    );
    let _ = std::fs::remove_dir_all(&dir);
}
