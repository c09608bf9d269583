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
