//! End-to-end tests of the `claymd` binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn claymd(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_claymd")).args(args).current_dir(cwd).output().expect("run claymd")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("claymd-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn help_lists_the_subcommands() {
    let o = claymd(&["--help"], &repo());
    let s = String::from_utf8_lossy(&o.stdout);
    for cmd in ["run", "validate", "resume", "bench"] {
        assert!(s.contains(cmd), "--help lacks {cmd}:\n{s}");
    }
}

/// The built-in default with small step budgets that go on when spent: the same path (prepare,
/// isotropic, the unload–reload loop) in seconds.
const SHORT: [&str; 7] = [
    "stage[1].max_steps=3000",
    "stage[1].on_budget=\"continue\"",
    "stage[1].relax_iterations=200",
    "stage[2].max_steps=800",
    "stage[2].on_budget=\"continue\"",
    "stage[2].relax_iterations=100",
    "output.dump.every=2000",
];

#[test]
fn default_run_is_a_compression_experiment_with_curves_figures_and_pictures() {
    // the built-in default (`claymd run` with no arguments), with small step budgets
    let dir = temp_dir("default");
    let mut args = vec!["run", "--quiet"];
    for s in SHORT {
        args.extend(["--set", s]);
    }
    let o = claymd(&args, &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("runs/default");
    for f in [
        "thermo.csv",
        "curves.csv",
        "dump.lammpstrj",
        "checkpoint.bin",
        "run.toml",
        "e_log_sigma_v.png",
        "k0_sigma_v.png",
        "phi_zz_log_sigma_v.png",
        "unload_reload.png",
        "fabric_stage2.png",
        "fabric_stage3.png",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let rows = claymd::io::curves::read(&out.join("curves.csv")).unwrap();
    let targets: Vec<f64> = rows.iter().map(|r| r.target).collect();
    assert_eq!(targets, vec![0.1, 10.0, 100.0, 200.0, 50.0, 10.0, 50.0, 200.0, 1000.0]);
    assert!(rows.iter().all(|r| r.e.is_finite() && r.k0.is_finite() && r.sigma_v.is_finite()));
    let b = claymd::analysis::curves::branches(&rows);
    assert_eq!((b.a(), b.b(), b.c()), (Some(3), Some(5), Some(8)), "A = 200 kPa, B = 10 kPa, C = 1000 kPa");
    assert!(rows.windows(2).all(|w| w[1].step > w[0].step) && rows[0].step > 0, "rows carry their step");
    // a frame at the end of each stage, for its picture
    let dump = std::fs::read_to_string(out.join("dump.lammpstrj")).unwrap();
    for r in [&rows[0], &rows[8]] {
        assert!(dump.contains(&format!("ITEM: TIMESTEP\n{}\n", r.step)), "no frame at step {}", r.step);
    }
    // its end state is a benchmark case: the run's own interaction and friction on its
    // compressed sample
    let o = claymd(&["bench", "--case", "run", "--from", "runs/default", "--steps", "5", "--threads", "1", "--json"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((j["name"].as_str(), j["particles"].as_u64(), j["steps"].as_u64()), (Some("run"), Some(288), Some(5)));
    assert!(j["pairs_per_particle"].as_f64().unwrap() > 1.0, "a compressed sample: {j}");
    let o = claymd(&["bench", "--case", "run", "--steps", "5"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("--from DIR"), "{}", stderr(&o));
    // the same case paired with itself less friction, stepped in alternating blocks
    let o = claymd(
        &[
            "bench",
            "--case",
            "run",
            "--from",
            "runs/default",
            "--steps",
            "6",
            "--block",
            "2",
            "--threads",
            "1",
            "--paired-set",
            "friction.mu=0.0",
            "--json",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (j["particles"].as_u64(), j["block"].as_u64(), j["paired_set"][0].as_str()),
        (Some(288), Some(2), Some("friction.mu=0.0")),
        "{j}"
    );
    let (a, b, cost) =
        (j["particle_steps_per_s"].as_f64().unwrap(), j["paired_particle_steps_per_s"].as_f64().unwrap(), j["cost"].as_f64().unwrap());
    assert!(a > 0.0 && b > 0.0 && (cost - (a / b - 1.0)).abs() < 1e-9 * (1.0 + cost.abs()), "{j}");
    let o = claymd(&["bench", "--case", "run", "--from", "runs/default", "--steps", "0", "--paired-set", "friction.mu=0.0"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("--steps"), "{}", stderr(&o));
    let o = claymd(&["bench", "--case", "gay-berne", "--paired-set", "friction.mu=0.5"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("--paired-set is for --case clay and --case run"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_built_in_default_reaches_every_target_in_equilibrium() {
    // the whole built-in default, as `claymd run` gives it (about 5 minutes on 2 cores): every
    // target converged, the isotropic stage at p' = 0.1 kPa, and friction holding the sample
    // on unloading: C_s ≈ 0 (−8.3e-5 since 2026-12-21's closed-form clay kernel, −7.4e-6
    // before it from round-off alone, −7.3e-6 with bounds a hundred times tighter, +8e-6
    // with the gap-gradient friction normal; its sign changes
    // with FIRE's path, −6e-5 … +5e-5 over the loading's numerics on one prepared sample and
    // −1.3e-4 … +1.0e-4 over whole runs with their own preparations, in
    // docs/model.md#numerical-convergence, so a sign is not what this sample resolves), far
    // below the loading's C_c and without the creep-driven compaction of
    // unconverged targets (C_s ≈ −1e-3 and below before the quasi-static issue)
    let dir = temp_dir("default-full");
    let o = claymd(&["run", "--quiet"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("runs/default");
    let rows = claymd::io::curves::read(&out.join("curves.csv")).unwrap();
    assert_eq!(rows.len(), 9);
    assert!(rows.iter().all(|r| r.converged), "every target converged");
    let text = std::fs::read_to_string(out.join("curves.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |line: &str, n: &str| -> f64 { line.split(',').nth(header.iter().position(|h| *h == n).unwrap()).unwrap().parse().unwrap() };
    let lines: Vec<&str> = text.lines().skip(1).collect();
    let p0 = col(lines[0], "p_kpa");
    assert!((p0 - 0.1).abs() <= 0.05 * 0.1, "isotropic stage at p' = {p0} kPa");
    for c in ["pxx", "pyy", "pzz"] {
        let s = col(lines[0], c);
        assert!((s - 0.1).abs() <= 0.05 * 0.1, "isotropic in every normal stress: {c} = {s} kPa");
    }
    for l in &lines {
        assert!(col(l, "force_ratio") <= 1e-3 && col(l, "torque_ratio") <= 1e-3, "{l}");
    }
    let b = claymd::analysis::curves::branches(&rows);
    let cs = claymd::analysis::curves::swelling_index(&rows, &b).unwrap();
    let cc = claymd::analysis::curves::compression_index(&rows, &b, 100.0, 1000.0).unwrap();
    assert!(cs > -1e-4 && cs.abs() < 0.05 * cc, "friction holds the sample on unloading: C_s = {cs}, C_c = {cc}");
    assert!(col(lines[8], "w_friction") > 0.0, "friction acted in the loading stage");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn quickstart_run_writes_thermo_trajectory_and_checkpoint() {
    // the engine's two-minute smoke run (the built-in default before the compression experiment)
    let dir = temp_dir("quickstart");
    let cfg = repo().join("examples/quickstart.toml");
    let cfg = cfg.to_str().unwrap();
    let o = claymd(&["run", cfg, "--quiet"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("runs/quickstart");
    for f in ["thermo.csv", "dump.lammpstrj", "checkpoint.bin", "run.toml", "provenance.toml"] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let thermo = std::fs::read_to_string(out.join("thermo.csv")).unwrap();
    let header: Vec<&str> = thermo.lines().next().unwrap().split(',').collect();
    for c in [
        "step",
        "time",
        "pe",
        "ke_trans",
        "ke_rot",
        "temperature",
        "pxx",
        "pyy",
        "pzz",
        "pxy",
        "pxz",
        "pyz",
        "volume",
        "void_ratio",
        "phi_zz",
    ] {
        assert!(header.contains(&c), "thermo.csv lacks column {c}");
    }
    let last = thermo.lines().last().unwrap();
    assert!(last.starts_with("20000,"), "last row {last}");
    let dump = std::fs::read_to_string(out.join("dump.lammpstrj")).unwrap();
    assert!(dump.starts_with("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1000\n"));
    assert!(dump.contains("ITEM: ATOMS id type x y z quatw quati quatj quatk shapex shapey shapez\n"));
    assert_eq!(dump.matches("ITEM: TIMESTEP").count(), 21, "frames at 0, 1000, …, 20000");
    let prov = std::fs::read_to_string(out.join("provenance.toml")).unwrap();
    for k in ["claymd_version", "command_line", "seeds", "threads", "start_time"] {
        assert!(prov.contains(k), "provenance lacks {k}");
    }
    // a second run into the same folder is refused, --force replaces it
    let o = claymd(&["run", cfg, "--quiet", "--set", "run.steps=10"], &dir);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("already holds a run"), "{}", stderr(&o));
    let o = claymd(&["run", cfg, "--quiet", "--force", "--set", "run.steps=10"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn parity_example_writes_forces_torques_and_pe() {
    let dir = temp_dir("parity");
    let out = dir.join("p");
    let o = claymd(&["run", "examples/lammps-parity/gayberne.toml", "--output", out.to_str().unwrap(), "--quiet"], &repo());
    assert!(o.status.success(), "{}", stderr(&o));
    let dump = std::fs::read_to_string(out.join("dump.lammpstrj")).unwrap();
    assert!(dump.contains("ITEM: ATOMS id type x y z quatw quati quatj quatk fx fy fz tqx tqy tqz\n"));
    let thermo = std::fs::read_to_string(out.join("thermo.csv")).unwrap();
    assert_eq!(thermo.lines().count(), 2, "header and the step-0 row");
    let pe: f64 = thermo.lines().nth(1).unwrap().split(',').nth(2).unwrap().parse().unwrap();
    // LAMMPS 29 Sep 2021: PotEng = -2.2454796824754828 for this start configuration
    assert!((pe + 2.245_479_682_475_483).abs() < 1e-12, "pe {pe}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn validate_reports_problems_and_accepts_good_configs() {
    let o = claymd(&["validate", "examples/lammps-parity/gayberne.toml"], &repo());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = claymd(
        &["validate", "examples/lammps-parity/gayberne.toml", "--set", "integrator.timestep=0", "--set", "neighbor.skin=-1"],
        &repo(),
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("integrator.timestep = 0: must be in (0, 1] µs") && e.contains("neighbor.skin = -1"), "{e}");
}

#[test]
fn resume_continues_bitwise_after_an_interrupt() {
    let dir = temp_dir("resume");
    let full = dir.join("full");
    let part = dir.join("part");
    let cfg = "examples/lammps-parity/gayberne.toml";
    let steps = "run.steps=30000";
    let common = ["--quiet", "--threads", "2", "--set", "output.thermo_every=100", "--set", "output.dump.every=1000", "--set", steps];
    let mut a = vec!["run", cfg, "--output", full.to_str().unwrap()];
    a.extend(common);
    assert!(claymd(&a, &repo()).status.success());
    // the same run, interrupted with SIGINT as Ctrl-C does, then resumed
    let mut b = vec!["run", cfg, "--output", part.to_str().unwrap()];
    b.extend(common);
    let mut child = Command::new(env!("CARGO_BIN_EXE_claymd")).args(&b).current_dir(repo()).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1000));
    let _ = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "the interrupted run stops early with exit code 130");
    let o = claymd(&["resume", part.to_str().unwrap(), "--quiet", "--threads", "2"], &repo());
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["thermo.csv", "dump.lammpstrj"] {
        assert!(
            std::fs::read(part.join(f)).unwrap() == std::fs::read(full.join(f)).unwrap(),
            "{f}: resumed run differs from the uninterrupted one"
        );
    }
    // a plain run (no stages) is recognised as a finished run of its own configuration, and
    // not of another (as a sweep asks before it skips or resumes a folder)
    let own = std::fs::read_to_string(full.join("run.toml")).unwrap();
    assert_eq!(claymd::config::checkpointed_run(&full, &own).unwrap(), Some(true));
    let other = own.replace("steps = 30000", "steps = 30001");
    assert_ne!(other, own);
    assert_eq!(claymd::config::checkpointed_run(&full, &other).unwrap(), None);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigterm_checkpoints_and_stops_like_ctrl_c() {
    // what `kill`, Slurm's time limit and `scancel --signal=TERM` send
    let dir = temp_dir("sigterm");
    let out = dir.join("run");
    let args = ["run", "examples/quickstart.toml", "-o", out.to_str().unwrap(), "--quiet", "--threads", "1"];
    let child = Command::new(env!("CARGO_BIN_EXE_claymd"))
        .args(args)
        .args(["--set", "run.steps=100000000", "--set", "output.checkpoint_every=1000"])
        .current_dir(repo())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t = std::time::Instant::now();
    // mid-run: some thousand steps done
    let rows = || std::fs::read_to_string(out.join("thermo.csv")).map_or(0, |t| t.lines().count());
    while rows() < 30 {
        assert!(t.elapsed().as_secs() < 120, "the run did not get going");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("continue with: claymd resume"), "{}", stderr(&o));
    let o = claymd(&["resume", out.to_str().unwrap(), "--steps", "5000", "--quiet"], &repo());
    assert!(o.status.success(), "the checkpoint written on SIGTERM resumes: {}", stderr(&o));
    assert!(rows() > 30, "the resumed run goes on");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dlvo_writes_curves_plot_and_extrema_table() {
    let dir = temp_dir("dlvo");
    let o = claymd(&["dlvo", "--ph", "8", "--out", dir.to_str().unwrap()], &repo());
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("dlvo_ph8.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "h_nm,Af-Af,Af-Si,Si-Si,Af-E,Si-E,E-E");
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert!(rows.len() >= 200);
    assert!((rows[0][0] - 0.3).abs() < 1e-12 && (rows.last().unwrap()[0] - 300.0).abs() < 1e-9);
    assert!(rows.windows(2).all(|w| w[1][0] / w[0][0] > 1.0), "log-spaced, increasing h");
    let png = std::fs::read(dir.join("dlvo_ph8.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("Si-Si") && table.contains("1.722e5 @   3.827 nm"), "{table}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_potential_tabulates_offset_and_tilted_pairs_against_dlvo() {
    let dir = temp_dir("check-potential");
    let out = dir.to_str().unwrap();
    let o = claymd(&["check-potential", "--ph", "8", "--offsets", "0,0.6", "--tilts-deg", "5", "--out", out], &repo());
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("potential_barriers.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|&c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
    // 3 arrangements × 2 face pairs × (DLVO + 4 variants)
    assert_eq!(rows.len(), 30);
    let barrier = |arr: &str, x: &str, faces: &str, variant: &str| -> f64 {
        let xcol = if arr == "offset" { col("offset_um") } else { col("tilt_deg") };
        let r = rows
            .iter()
            .find(|r| r[col("arrangement")] == arr && r[xcol] == x && r[col("faces")] == faces && r[col("variant")] == variant)
            .unwrap_or_else(|| panic!("no row {arr} {x} {faces} {variant}"));
        r[col("u_max_kt")].parse().unwrap()
    };
    for faces in ["Af-Si", "Si-Si"] {
        let dlvo = barrier("offset", "0", faces, "dlvo");
        for v in ["berne-pechukas/centre-line", "berne-pechukas/closest-point", "exact/centre-line", "exact/closest-point"] {
            // coaxial faces are the calibration's configuration: every variant has DLVO's barrier
            let b = barrier("offset", "0", faces, v);
            assert!((b - dlvo).abs() <= 1e-3 * dlvo, "{faces} {v}: coaxial barrier {b} vs DLVO {dlvo}");
        }
        // offset 0.6 µm: DLVO keeps its facing area (62 %), the centre-line weights a few per
        // cent, the closest-point weights the whole coaxial barrier
        let d = barrier("offset", "0.6", faces, "dlvo");
        assert!((d / dlvo - 0.62).abs() < 0.01, "DLVO scales with the facing area: {d} / {dlvo}");
        assert!(barrier("offset", "0.6", faces, "berne-pechukas/centre-line") < 0.05 * d);
        let cp = barrier("offset", "0.6", faces, "exact/closest-point");
        assert!(cp > d && cp < 1.7 * d, "{faces}: closest-point {cp} vs DLVO {d}");
        // a 5° tilt: the flat plates keep a strip at the near rim, the model its coaxial barrier
        assert!(barrier("tilt", "5", faces, "dlvo") < 0.1 * dlvo);
    }
    let png = std::fs::read(dir.join("potential_barriers_ph8.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(String::from_utf8_lossy(&o.stdout).contains("| offset 0.6 µm | 0.62 |"));
    // pH values without a preset are refused, by name
    let o = claymd(&["check-potential", "--ph", "6", "--out", out], &repo());
    assert!(!o.status.success() && stderr(&o).contains("--ph 6: must be 4 or 8"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn calibrate_writes_parameters_that_a_run_uses_like_the_preset() {
    let dir = temp_dir("calibrate");
    let o = claymd(&["calibrate", "--ph", "4", "--out", dir.to_str().unwrap()], &repo());
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("calibration_ph4.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for c in [
        "pair",
        "gamma_sb",
        "barrier_fit_kT",
        "barrier_target_kT",
        "barrier_fit_nm",
        "barrier_target_nm",
        "well_fit_kT",
        "core_stiffness_N_per_m",
    ] {
        assert!(header.split(',').any(|h| h == c), "calibration csv lacks {c}");
    }
    assert_eq!(csv.lines().count(), 7, "one row per domain pair");
    assert!(csv.lines().any(|l| l.starts_with("Af-Si,") && l.contains(",,")), "no barrier for pH 4 Af-Si: empty cells");
    assert!(dir.join("calibration_ph4.png").is_file());
    // a run with the parameter file equals a run with the built-in preset
    std::fs::copy(repo().join("examples/clay-pair/pair.data"), dir.join("pair.data")).unwrap();
    let cfg = std::fs::read_to_string(repo().join("examples/clay-pair/pair4.toml"))
        .unwrap()
        .replace("preset = \"kaolinite-ph4\"", "parameters = \"kaolinite-ph4.toml\"");
    std::fs::write(dir.join("mine.toml"), cfg).unwrap();
    let a = claymd(&["run", dir.join("mine.toml").to_str().unwrap(), "--output", dir.join("a").to_str().unwrap(), "--quiet"], &repo());
    assert!(a.status.success(), "{}", stderr(&a));
    let b = claymd(&["run", "examples/clay-pair/pair4.toml", "--output", dir.join("b").to_str().unwrap(), "--quiet"], &repo());
    assert!(b.status.success(), "{}", stderr(&b));
    let da = std::fs::read_to_string(dir.join("a/dump.lammpstrj")).unwrap();
    let db = std::fs::read_to_string(dir.join("b/dump.lammpstrj")).unwrap();
    assert_eq!(da, db, "forces from the calibrated file equal those of the preset");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn clay_pair_examples_write_pe_forces_torques_and_associations() {
    let dir = temp_dir("claypair");
    for (cfg, sign) in [("examples/clay-pair/pair.toml", 1.0), ("examples/clay-pair/pair4.toml", -1.0)] {
        let out = dir.join(if sign > 0.0 { "ph8" } else { "ph4" });
        let o = claymd(&["run", cfg, "--output", out.to_str().unwrap(), "--quiet"], &repo());
        assert!(o.status.success(), "{}", stderr(&o));
        let thermo = std::fs::read_to_string(out.join("thermo.csv")).unwrap();
        let header: Vec<&str> = thermo.lines().next().unwrap().split(',').collect();
        let row: Vec<&str> = thermo.lines().nth(1).unwrap().split(',').collect();
        let col = |n: &str| row[header.iter().position(|h| *h == n).unwrap()].parse::<f64>().unwrap();
        // pH 8: the facing Si and Af faces repel; pH 4: they attract
        assert!(col("pe") * sign > 0.0, "{cfg}: pe {}", col("pe"));
        for c in ["ff", "ef", "ee", "coordination"] {
            assert!(header.contains(&c), "thermo lacks {c}");
        }
        let dump = std::fs::read_to_string(out.join("dump.lammpstrj")).unwrap();
        assert!(dump.contains("fx fy fz tqx tqy tqz"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_draws_the_microfabric_of_a_run() {
    let dir = temp_dir("render");
    let out = dir.join("r");
    let cfg = repo().join("examples/quickstart.toml");
    let run = ["run", cfg.to_str().unwrap(), "--quiet", "--set", "run.steps=0", "--output", out.to_str().unwrap()];
    assert!(claymd(&run, &dir).status.success());
    // the slab of one platelet diameter about the particle nearest the middle: one lattice layer
    let o = claymd(&["render", out.to_str().unwrap(), "--slab-um", "2"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("drew 100 platelets of 1000"), "one lattice layer of the 10×10×10 sample: {}", stderr(&o));
    // the thin section (default) at the middle of the box cuts some platelets, not all
    let o = claymd(&["render", out.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let cut: usize = stderr(&o)
        .split("the section cuts ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{}", stderr(&o)));
    assert!(cut > 0 && cut < 1000, "{}", stderr(&o));
    let png = std::fs::read(out.join("fabric_step0.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // a dump without orientations is refused with the missing column named
    let o = claymd(&["render", out.to_str().unwrap(), "--step", "7"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("no frame at step 7"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn init_writes_a_config_that_runs_like_the_builtin_default() {
    let dir = temp_dir("init");
    let o = claymd(&["init"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("claymd.toml").is_file());
    assert!(!claymd(&["init"], &dir).status.success(), "refuses to overwrite");
    let mut a = vec!["run", "claymd.toml", "--quiet", "--output", "a"];
    let mut b = vec!["run", "--quiet", "--output", "b"];
    for s in SHORT {
        a.extend(["--set", s]);
        b.extend(["--set", s]);
    }
    let (a, b) = (claymd(&a, &dir), claymd(&b, &dir));
    assert!(a.status.success() && b.status.success(), "{}{}", stderr(&a), stderr(&b));
    for f in ["thermo.csv", "curves.csv"] {
        assert_eq!(std::fs::read(dir.join("a").join(f)).unwrap(), std::fs::read(dir.join("b").join(f)).unwrap(), "{f}");
    }
    // an example with its data file
    let o = claymd(&["init", "friction-slide", "-o", "ex/slide.toml"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("ex/slide.data").is_file());
    assert!(claymd(&["validate", "ex/slide.toml"], &dir).status.success());
    let o = claymd(&["init", "nope"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("choose one of: default, quickstart"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A tiny staged clay run (54 platelets) for sweep tests: a few seconds per run.
const TINY: &str = r#"
[system.lattice]
n = [3, 3, 6]
spacing = 2.05
diameters = [2.0, 2.0, 0.2]
orientation = "random"
seed = 1
[system.velocity]
temperature = 300.0
seed = 2
[interaction]
kind = "clay"
preset = "kaolinite-ph8"
[friction]
mu = 1.0
h_f = 0.2
[integrator]
timestep = 0.00002
[neighbor]
skin = 0.1
[thermostat]
kind = "langevin"
random = false
damp_trans = 0.08
damp_rot = 0.024
[control]
mode = "none"
target_kpa = 0.1
inertial_number = 0.1
viscous_number = 10
[[stage]]
kind = "prepare"
[[stage]]
kind = "isotropic"
p_kpa = 0.02
window = 200
max_steps = 4000
on_budget = "continue"
friction = { mu = 0.0, h_f = 0.2 }
[[stage]]
kind = "oedometer"
targets_kpa = [0.05, 0.1, 0.03, 0.1, 0.2]
window = 200
max_steps = 2500
on_budget = "continue"
[output]
thermo_every = 100
checkpoint_every = 500
[output.dump]
every = 1000
"#;

fn tiny_sweep(dir: &Path, out: &str) -> PathBuf {
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    let f = dir.join(format!("{out}.toml"));
    std::fs::write(
        &f,
        format!(
            "config = \"tiny.toml\"\noutput = \"{out}\"\njobs = 2\nthreads = 1\nshared_stages = 2\n[axes]\n\"friction.mu\" = [0.0, 1.0]\n\"system.velocity.seed\" = [2, 3]\n"
        ),
    )
    .unwrap();
    f
}

#[test]
fn a_kept_preparation_without_its_checkpoint_is_run_again_for_a_missing_branch() {
    // a study's committed results in a fresh clone: no checkpoints anywhere, one branch not
    // done yet. Its preparation is run again (bitwise the same) and the branch from it
    let dir = temp_dir("sweep-fresh-clone");
    let f = tiny_sweep(&dir, "out");
    let o = claymd(&["sweep", f.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("out");
    let missing = out.join("mu=1.0_seed=2");
    let before = std::fs::read(missing.join("curves.csv")).unwrap();
    std::fs::remove_dir_all(&missing).unwrap();
    let removed = remove_checkpoints(&out);
    assert_eq!(removed, 5, "two preparations and three branches");
    let o = claymd(&["sweep", f.to_str().unwrap()], &dir);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("started").count(), 2, "the missing branch and its preparation only: {err}");
    assert!(err.lines().any(|l| l.starts_with("started") && l.contains("prepared-")), "the preparation is one of them: {err}");
    assert!(err.lines().any(|l| l.starts_with("started") && l.ends_with("mu=1.0_seed=2")), "and the branch: {err}");
    assert_eq!(std::fs::read(missing.join("curves.csv")).unwrap(), before, "the branch as it was");
    // with every branch complete, a preparation without its checkpoint is left alone
    let removed = remove_checkpoints(&out);
    assert!(removed >= 2, "{removed}");
    let o = claymd(&["sweep", f.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o).matches("started").count(), 0, "{}", stderr(&o));
}

#[test]
fn a_failed_preparation_skips_only_its_own_branches() {
    // two preparations that differ in what a spent budget does: `stop` ends that preparation
    // unfinished (its isotropic target is not met in 4000 steps), `continue` finishes; the
    // branches of the finished one still run
    let dir = temp_dir("sweep-prep-fails");
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    std::fs::write(
        dir.join("s.toml"),
        "config = \"tiny.toml\"\noutput = \"out\"\njobs = 2\nthreads = 1\nshared_stages = 2\n[axes]\n\"friction.mu\" = [0.0, 1.0]\n[axes.budget]\ngoes_on = ['stage[1].on_budget=\"continue\"']\nstops = ['stage[1].on_budget=\"stop\"']\n",
    )
    .unwrap();
    let o = claymd(&["sweep", "s.toml"], &dir);
    let err = stderr(&o);
    assert!(!o.status.success(), "{err}");
    assert_eq!(err.matches("skipped ").count(), 2, "the two branches of the stopped preparation: {err}");
    assert!(err.contains("1 run(s) failed"), "{err}");
    for mu in ["0.0", "1.0"] {
        let (on, stop) = (dir.join(format!("out/budget=goes_on_mu={mu}")), dir.join(format!("out/budget=stops_mu={mu}")));
        assert!(claymd::config::run_complete(&on).unwrap(), "{} finished", on.display());
        assert!(!stop.join("checkpoint.bin").exists(), "{} never started", stop.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Whether a `checkpoint.bin` lies anywhere under `root`, tolerating folders that appear or
/// vanish while the sweep runs.
fn has_checkpoint(root: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(root) else { return false };
    entries.flatten().any(|e| {
        let p = e.path();
        if p.is_dir() {
            has_checkpoint(&p)
        } else {
            p.file_name().is_some_and(|n| n == "checkpoint.bin")
        }
    })
}

/// Delete every `checkpoint.bin` under `root` (a study's results as committed); returns how many.
fn remove_checkpoints(root: &Path) -> usize {
    let found: Vec<PathBuf> = files_under(root).into_iter().filter(|p| p.file_name().is_some_and(|n| n == "checkpoint.bin")).collect();
    for p in &found {
        std::fs::remove_file(root.join(p)).unwrap();
    }
    found.len()
}

fn files_under(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

#[test]
fn sweep_branches_from_shared_preparations_and_summarises() {
    let dir = temp_dir("sweep");
    let f = tiny_sweep(&dir, "out");
    let o = claymd(&["sweep", f.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("out");
    // one preparation per seed (μ only acts after it), four branches
    let preps: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir() && p.file_name().unwrap().to_string_lossy().starts_with("prepared-"))
        .collect();
    assert_eq!(preps.len(), 2, "{preps:?}");
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    assert_eq!(lines[0], "kind,run,friction.mu,system.velocity.seed,k0_1000,e_1000,cc,cs,loop_area,targets,converged_targets,swelling_ab,ratchet,cc_last_decade,cr,k0_b");
    assert_eq!(lines.iter().filter(|l| l.starts_with("run,")).count(), 4);
    assert_eq!(lines.iter().filter(|l| l.starts_with("mean,")).count(), 2, "mean over seeds per μ");
    assert_eq!(lines.iter().filter(|l| l.starts_with("std,")).count(), 2);
    for l in lines.iter().filter(|l| l.starts_with("run,")) {
        let c: Vec<&str> = l.split(',').collect();
        assert_eq!(c[9], "5", "five oedometer targets: {l}");
        assert!(c[8].parse::<f64>().is_ok(), "a loop area: {l}");
    }
    // branches start where their preparation ended
    let run = out.join("mu=1.0_seed=2");
    let toml = std::fs::read_to_string(run.join("run.toml")).unwrap();
    assert!(toml.contains("from = \"../prepared-"), "the preparation relative to the run folder: {toml}");
    for p in ["e_log_sigma_v.png", "unload_reload.png"] {
        assert!(out.join("plots").join(p).is_file(), "missing overlay {p}");
    }
    // two axes: the same figures with one panel per μ, a line per seed
    for p in ["e_log_sigma_v_by_mu.png", "k0_sigma_v_by_mu.png", "unload_reload_by_mu.png"] {
        assert!(out.join("plots").join(p).is_file(), "missing panel figure {p}");
    }
    // `claymd summary` prints a finished run's row of summary.csv, and fails on a folder
    // without curves
    let o = claymd(&["summary", run.to_str().unwrap(), out.join("nothing").to_str().unwrap()], &dir);
    assert!(!o.status.success() && stderr(&o).contains("nothing"), "{}", stderr(&o));
    let printed = String::from_utf8_lossy(&o.stdout).to_string();
    let rows: Vec<&str> = printed.lines().collect();
    assert_eq!(rows[0], "run,k0_1000,e_1000,cc,cs,loop_area,targets,converged_targets,swelling_ab,ratchet,cc_last_decade,cr,k0_b");
    let in_summary = lines.iter().find(|l| l.starts_with("run,mu=1.0_seed=2,")).unwrap();
    let tail = |l: &str| l.split(',').rev().take(12).collect::<Vec<_>>().join(",");
    assert_eq!(tail(rows[1]), tail(in_summary), "the same figures as summary.csv");
    // a second invocation repeats nothing
    let o = claymd(&["sweep", f.to_str().unwrap()], &dir);
    assert!(o.status.success());
    assert_eq!(stderr(&o).matches("started").count(), 0, "{}", stderr(&o));
    // a changed sweep finds runs of another configuration in its folders: it says so and
    // touches none of them
    let before = std::fs::read(run.join("curves.csv")).unwrap();
    let o = claymd(&["sweep", f.to_str().unwrap(), "--set", "friction.k_t=200000.0"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("holds a run of another configuration"), "{}", stderr(&o));
    assert_eq!(stderr(&o).matches("started").count(), 0, "{}", stderr(&o));
    assert_eq!(std::fs::read(run.join("curves.csv")).unwrap(), before);
    // the runs' command lines name no machine's paths (they go into committed results)
    let prov = std::fs::read_to_string(run.join("provenance.toml")).unwrap();
    let dir_text = dir.canonicalize().unwrap().display().to_string();
    assert!(prov.contains("command_line = [\"claymd\", \"run\", \"out/configs/"), "{prov}");
    assert!(!prov.contains(&dir_text), "{prov}");

    // kept results, as a study commits them: no checkpoints, trajectories or preparations,
    // and the tree moved elsewhere; a sweep writing there runs nothing again
    let moved = dir.join("moved");
    std::fs::rename(&out, &moved).unwrap();
    for f in files_under(&moved) {
        let name = f.to_string_lossy();
        if ["checkpoint.bin", "dump.lammpstrj", "thermo.csv"].iter().any(|d| name.ends_with(d)) || name.starts_with("prepared-") {
            std::fs::remove_file(moved.join(&f)).unwrap();
        }
    }
    let summary_before = std::fs::read(moved.join("summary.csv")).unwrap();
    let g = tiny_sweep(&dir, "moved");
    let o = claymd(&["sweep", g.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o).matches("started").count(), 0, "kept results are complete: {}", stderr(&o));
    assert_eq!(std::fs::read(moved.join("summary.csv")).unwrap(), summary_before, "the summary of the kept results");
    let o = claymd(&["sweep", g.to_str().unwrap(), "--summarize"], &dir);
    assert!(o.status.success() && stderr(&o).contains("every run of the sweep is complete"), "{}", stderr(&o));
    // the comparison behind it: a budget that no target reached does not change a run, a
    // physical setting does
    let kept = moved.join("mu=0.0_seed=2");
    let job = std::fs::read_to_string(moved.join("configs/mu=0.0_seed=2.toml")).unwrap();
    let saved = std::fs::read_to_string(kept.join("run.toml")).unwrap();
    assert!(claymd::config::results_kept(&kept, &job).unwrap());
    let rows = claymd::io::curves::read(&kept.join("curves.csv")).unwrap();
    // a branch's rows are all its oedometer stage's (budget 2500)
    let (most, all_converged) = (rows.iter().map(|r| r.steps).max().unwrap(), rows.iter().all(|r| r.converged));
    assert!(saved.contains("max_steps = 2500"), "{saved}");
    for (budget, same_run) in [(most, all_converged), (most.saturating_sub(1), false), (1_000_000, all_converged)] {
        std::fs::write(kept.join("run.toml"), saved.replace("max_steps = 2500", &format!("max_steps = {budget}"))).unwrap();
        let job_budget = job.replace("max_steps = 2500", &format!("max_steps = {budget}"));
        // the kept run.toml with another budget against the job's 2500
        assert_eq!(claymd::config::results_kept(&kept, &job).unwrap(), all_converged || budget == 2500, "kept budget {budget}");
        // the kept run (2500) against a job with that budget
        std::fs::write(kept.join("run.toml"), &saved).unwrap();
        assert_eq!(claymd::config::results_kept(&kept, &job_budget).unwrap(), same_run || budget == 2500, "job budget {budget}");
    }
    // the same with every target converged (the curves rewritten so): budgets that every
    // target stayed within do not matter, one that a target exceeded does
    let text = std::fs::read_to_string(kept.join("curves.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let c = header.iter().position(|h| *h == "converged").unwrap();
    let converged: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(n, l)| {
            if n == 0 {
                l.to_string()
            } else {
                l.split(',').enumerate().map(|(k, f)| if k == c { "1" } else { f }).collect::<Vec<_>>().join(",")
            }
        })
        .collect();
    std::fs::write(kept.join("curves.csv"), converged.join("\n") + "\n").unwrap();
    for (budget, same_run) in [(most, true), (most - 1, false), (1_000_000, true)] {
        std::fs::write(kept.join("run.toml"), saved.replace("max_steps = 2500", &format!("max_steps = {budget}"))).unwrap();
        assert!(claymd::config::results_kept(&kept, &job).unwrap(), "converged within 2500: kept budget {budget}");
        std::fs::write(kept.join("run.toml"), &saved).unwrap();
        let job_budget = job.replace("max_steps = 2500", &format!("max_steps = {budget}"));
        assert_eq!(claymd::config::results_kept(&kept, &job_budget).unwrap(), same_run, "converged: job budget {budget}");
    }
    std::fs::write(kept.join("curves.csv"), &text).unwrap();
    std::fs::write(kept.join("run.toml"), saved.replace("k_t = 100000.0", "k_t = 200000.0")).unwrap();
    assert!(!claymd::config::results_kept(&kept, &job).unwrap(), "another tangential stiffness is another run");
    std::fs::write(kept.join("run.toml"), &saved).unwrap();
    // a run whose curves lack a target is not complete: it runs again, from its preparation
    let curves = moved.join("mu=1.0_seed=2/curves.csv");
    let text = std::fs::read_to_string(&curves).unwrap();
    let cut: Vec<&str> = text.lines().collect();
    std::fs::write(&curves, cut[..cut.len() - 1].join("\n") + "\n").unwrap();
    let o = claymd(&["sweep", g.to_str().unwrap()], &dir);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("started").count(), 2, "the cut run and its preparation only: {err}");
    let cut_run = moved.canonicalize().unwrap().join("mu=1.0_seed=2");
    assert!(err.contains(&format!("started {}\n", cut_run.display())), "the cut run is the one started: {err}");
    assert_eq!(std::fs::read_to_string(&curves).unwrap(), text, "the rerun gives the same curves");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_survives_sigkill_and_completes_without_repeating_a_run() {
    let dir = temp_dir("sweep-kill");
    let clean = tiny_sweep(&dir, "clean");
    assert!(claymd(&["sweep", clean.to_str().unwrap()], &dir).status.success());
    let killed = tiny_sweep(&dir, "killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_claymd"))
        .args(["sweep", killed.to_str().unwrap()])
        .current_dir(&dir)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // kill as soon as a run has started (its first checkpoint is on disk), whatever the
    // machine's speed: a fixed delay let a fast machine finish the sweep first
    let started = std::time::Instant::now();
    while !has_checkpoint(&dir.join("killed")) {
        assert!(started.elapsed().as_secs() < 120, "no run of the sweep started");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(!dir.join("killed/summary.csv").exists(), "killed before the end");
    std::thread::sleep(std::time::Duration::from_millis(1000)); // orphans checkpoint and stop
    let o = claymd(&["sweep", killed.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    // every data file equals the uninterrupted sweep's: nothing lost, nothing twice
    let (a, b) = (dir.join("clean"), dir.join("killed"));
    let fa = files_under(&a);
    for f in &fa {
        let name = f.to_string_lossy();
        let data = ["curves.csv", "thermo.csv", "dump.lammpstrj", "summary.csv"];
        if data.iter().any(|d| name.ends_with(d)) {
            assert!(std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(), "{name} differs after the kill");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_tasks_run_one_job_each_and_slurm_scripts_are_written_without_slurm() {
    let dir = temp_dir("sweep-task");
    let f = tiny_sweep(&dir, "out");
    let f = f.to_str().unwrap();
    // bad options: every problem named with what is accepted
    let o = claymd(&["sweep", f, "--slurm", "--dry-run", "--time", "1h", "--partition", "a b", "--max-parallel", "0"], &dir);
    assert!(!o.status.success(), "{}", stderr(&o));
    for m in ["--time \"1h\": one of MM, MM:SS, HH:MM:SS", "--partition \"a b\": a Slurm name", "--max-parallel 0: at least 1"] {
        assert!(stderr(&o).contains(m), "missing {m:?} in: {}", stderr(&o));
    }
    // the scripts, not submitted
    let o =
        claymd(&["sweep", f, "--slurm", "--dry-run", "--time", "01:00:00", "--max-parallel", "2", "--set", "output.thermo_every=50"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let slurm = dir.join("out/slurm");
    for s in ["sweep.sbatch", "summarize.sbatch", "submit.sh"] {
        let syntax = Command::new("bash").arg("-n").arg(slurm.join(s)).output().unwrap();
        assert!(syntax.status.success(), "{s}: {}", stderr(&syntax));
    }
    let script = std::fs::read_to_string(slurm.join("sweep.sbatch")).unwrap();
    assert!(
        script.contains("#SBATCH --time=01:00:00") && script.contains("--task \"$SLURM_ARRAY_TASK_ID\" --set output.thermo_every=50"),
        "{script}"
    );
    let submit = std::fs::read_to_string(slurm.join("submit.sh")).unwrap();
    assert!(submit.contains("--array=0-1%2 sweep.sbatch") && submit.contains("--array=2-5%2 --dependency=afterok:$prep"), "{submit}");
    // a task runs exactly its job: task 0 is the first preparation; one run by hand where
    // nothing was submitted writes its configuration itself
    for e in std::fs::read_dir(dir.join("out")).unwrap() {
        let p = e.unwrap().path();
        if p.file_name().unwrap().to_string_lossy().starts_with("prepared-") && p.extension().is_some_and(|x| x == "toml") {
            std::fs::remove_file(p).unwrap();
        }
    }
    let o = claymd(&["sweep", f, "--task", "9"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("the sweep has tasks 0 to 5 (2 preparation(s), then 4 run(s))"), "{}", stderr(&o));
    let o = claymd(&["sweep", f, "--task", "0", "--set", "output.thermo_every=50"], &dir);
    assert!(o.status.success() && stderr(&o).contains("wrote "), "{}", stderr(&o));
    let preps = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("prepared-"))
        .count();
    assert!(preps >= 1, "task 0 made a preparation");
    // a task whose configuration no longer matches the submitted one refuses to run
    let o = claymd(&["sweep", f, "--task", "2"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("was the sweep file or --set changed?"), "{}", stderr(&o));
    // the summary lists what is missing
    let o = claymd(&["sweep", f, "--summarize", "--set", "output.thermo_every=50"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("5 of 6 run(s) not complete yet"), "{}", stderr(&o));
    assert!(dir.join("out/summary.csv").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_example_configuration_validates() {
    // the run configurations under examples/ (sweep files, with their `[axes]`, are expanded
    // by the sweep tests' own files); a renamed key or a tightened range shows up here
    let mut stack = vec![repo().join("examples")];
    let mut checked = 0;
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                let text = std::fs::read_to_string(&p).unwrap();
                let table: toml::Table = text.parse().unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                if table.contains_key("axes") {
                    continue;
                }
                let o = claymd(&["validate", p.to_str().unwrap()], &repo());
                assert!(o.status.success(), "{}: {}", p.display(), stderr(&o));
                checked += 1;
            }
        }
    }
    assert!(checked >= 12, "only {checked} example configurations found");
}

#[test]
fn every_example_run_config_validates() {
    // sweep files (a `config = ` line, no sample of their own) are checked by the sweep tests
    let root = repo().join("examples");
    let mut checked = 0;
    for rel in files_under(&root) {
        let path = root.join(&rel);
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        if !text.lines().any(|l| l.starts_with("[system") || l.starts_with("[interaction]")) {
            continue;
        }
        let o = claymd(&["validate", path.to_str().unwrap()], &repo());
        assert!(o.status.success(), "{}: {}", rel.display(), stderr(&o));
        checked += 1;
    }
    assert!(checked >= 15, "only {checked} example run configs");
}

#[test]
fn help_lists_the_exit_codes_and_dlvo_refuses_a_ph_outside_its_table() {
    let o = claymd(&["--help"], &repo());
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    for code in ["Exit codes:", "  3 ", "  4 ", "  130 "] {
        assert!(out.contains(code), "--help lacks `{code}`:\n{out}");
    }
    let dir = temp_dir("dlvo-ph");
    let o = claymd(&["dlvo", "--ph", "12", "--out", dir.to_str().unwrap()], &dir);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--ph 12: the built-in kaolinite surface potentials cover pH 4–8"), "{}", stderr(&o));
    // with every surface potential given, any pH in [0, 14] is accepted
    let o = claymd(&["dlvo", "--ph", "12", "--psi-si-mV=-70", "--psi-af-mV=-40", "--psi-e-mV=-50", "--out", dir.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `claymd ARGS` with stderr piped (so the bar is hidden) and a plain progress line at every
/// report; its stderr, after checking that it succeeded.
fn plain_progress(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_claymd")).args(args).env("CLAYMD_PROGRESS_EVERY_S", "0").current_dir(repo()).output().unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    err
}

#[test]
fn a_run_whose_stderr_is_a_file_prints_plain_progress_lines() {
    // output() pipes stderr, so the bar is hidden and the plain lines stand in for it
    let dir = temp_dir("plain-progress");
    let out = dir.join("out");
    let err = plain_progress(&["run", "examples/quickstart.toml", "-o", out.to_str().unwrap(), "--threads", "1", "--set", "run.steps=400"]);
    assert!(err.contains(", 400 steps, "), "the header gives the run's steps: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.contains(" of at most 400 (")).collect();
    assert!(lines.len() >= 10, "a progress line per report: {err}");
    assert!(lines.last().unwrap().contains("step 400 of at most 400 (100.0 %)"), "{err}");
    // a plain run says its pressure and void ratio
    let e0: f64 = lines[0].rsplit(", e ").next().unwrap().parse().unwrap();
    assert!(lines[0].contains("; p ") && e0 > 0.0, "{}", lines[0]);
    // a staged run says its stage, target, controlled stress and void ratio
    let staged = dir.join("staged");
    let err = plain_progress(&[
        "run",
        "-o",
        staged.to_str().unwrap(),
        "--threads",
        "1",
        "--set",
        "stage[1].max_steps=300",
        "--set",
        "stage[1].on_budget=\"continue\"",
        "--set",
        "stage[2].max_steps=60",
        "--set",
        "stage[2].on_budget=\"continue\"",
    ]);
    assert!(err.contains("; stage 2, target 0.1 kPa: σ "), "the isotropic stage: {err}");
    assert!(err.contains("; stage 3, target 1000 kPa: σ "), "the last oedometer target: {err}");
    assert!(err.contains("trajectory.gsd, trajectory.pvd"), "the default's trajectories are named: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}
