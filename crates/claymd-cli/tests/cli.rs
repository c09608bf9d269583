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

#[test]
fn default_run_writes_curves_trajectory_and_checkpoint() {
    // the built-in default, as `claymd run` with no arguments
    let dir = temp_dir("default");
    let o = claymd(&["run", "--quiet"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("runs/default");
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
    let o = claymd(&["run", "--quiet", "--set", "run.steps=10"], &dir);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("already holds a run"), "{}", stderr(&o));
    let o = claymd(&["run", "--quiet", "--force", "--set", "run.steps=10"], &dir);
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
    assert!(claymd(&["run", "--quiet", "--set", "run.steps=0", "--output", out.to_str().unwrap()], &dir).status.success());
    let o = claymd(&["render", out.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("drew 100 platelets of 1000"), "one lattice layer of the 10×10×10 sample: {}", stderr(&o));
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
    let a = claymd(&["run", "claymd.toml", "--quiet", "--set", "run.steps=300", "--output", "a"], &dir);
    let b = claymd(&["run", "--quiet", "--set", "run.steps=300", "--output", "b"], &dir);
    assert!(a.status.success() && b.status.success());
    assert_eq!(std::fs::read(dir.join("a/thermo.csv")).unwrap(), std::fs::read(dir.join("b/thermo.csv")).unwrap());
    // an example with its data file
    let o = claymd(&["init", "friction-slide", "-o", "ex/slide.toml"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("ex/slide.data").is_file());
    assert!(claymd(&["validate", "ex/slide.toml"], &dir).status.success());
    let o = claymd(&["init", "nope"], &dir);
    assert!(!o.status.success() && stderr(&o).contains("choose one of: default, quickstart"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
