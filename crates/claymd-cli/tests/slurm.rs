//! `claymd sweep --slurm` against a real single-node Slurm (Debian's slurmctld, slurmd,
//! slurm-client and munge), started privately by `tests/slurm/cluster.sh`. Where those
//! cannot be run (not installed, not root) the test says so and passes without checking,
//! unless `CLAYMD_REQUIRE_SLURM=1` (set by `.ci/run` after installing them): then it fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn claymd(args: &[&str], cwd: &Path, conf: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_claymd")).args(args).current_dir(cwd).env("SLURM_CONF", conf).output().expect("run claymd")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// A running private cluster; stopped on drop.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/cluster.sh")
}

impl Cluster {
    fn start(dir: &Path) -> Option<Cluster> {
        let o = Command::new("bash").arg(script()).arg("start").arg(dir).output().expect("run cluster.sh");
        if o.status.code() == Some(77) {
            let why = String::from_utf8_lossy(&o.stderr).trim().to_string();
            assert!(std::env::var("CLAYMD_REQUIRE_SLURM").as_deref() != Ok("1"), "CLAYMD_REQUIRE_SLURM=1 but Slurm cannot run: {why}");
            eprintln!("SKIPPED: no single-node Slurm here ({why})");
            return None;
        }
        assert!(o.status.success(), "the test cluster did not start:\n{}", text(&o));
        Some(Cluster { dir: dir.to_path_buf(), conf: dir.join("slurm.conf") })
    }

    /// The queue, or None when squeue failed (a busy controller times out: that is not an
    /// empty queue).
    fn try_squeue(&self) -> Option<String> {
        let o = Command::new("squeue").args(["--noheader", "--format=%i %T"]).env("SLURM_CONF", &self.conf).output().expect("squeue");
        o.status.success().then(|| String::from_utf8_lossy(&o.stdout).to_string())
    }

    fn squeue(&self) -> String {
        self.try_squeue().unwrap_or_else(|| "(squeue failed)".to_string())
    }

    /// Wait until no job is queued or running.
    fn wait_idle(&self, what: &str) {
        let t = Instant::now();
        loop {
            let q = self.squeue();
            if q.trim().is_empty() {
                return;
            }
            assert!(t.elapsed() < Duration::from_secs(600), "{what}: jobs still queued after 600 s:\n{q}\n{}", self.logs());
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    fn logs(&self) -> String {
        ["slurmctld.log", "slurmd.log"]
            .iter()
            .map(|f| {
                let t = std::fs::read_to_string(self.dir.join(f)).unwrap_or_default();
                let tail: Vec<&str> = t.lines().rev().take(15).collect();
                format!("--- {f}\n{}", tail.into_iter().rev().collect::<Vec<_>>().join("\n"))
            })
            .collect::<Vec<_>>()
            .join("\n")
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash").arg(script()).arg("stop").arg(&self.dir).output();
    }
}

/// The tiny staged clay run of the sweep tests (54 platelets), from `tests/cli.rs`.
fn tiny() -> String {
    let s = include_str!("cli.rs");
    let start = s.find("const TINY: &str = r#\"").expect("TINY in cli.rs") + "const TINY: &str = r#\"".len();
    let len = s[start..].find("\"#;").expect("end of TINY");
    s[start..start + len].to_string()
}

fn sweep_file(dir: &Path, name: &str, axes: &str, set: &str) -> PathBuf {
    let f = dir.join(format!("{name}.toml"));
    let body =
        format!("config = \"tiny.toml\"\noutput = \"{name}\"\njobs = 2\nthreads = 1\nshared_stages = 2\nset = [{set}]\n[axes]\n{axes}");
    std::fs::write(&f, body).unwrap();
    f
}

/// `summary.csv`, every `curves.csv` and every `thermo.csv` of `b` equal those of `a`.
fn assert_same(a: &Path, b: &Path, what: &str) {
    let mut n = 0;
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        for e in std::fs::read_dir(a.join(&rel)).unwrap() {
            let e = e.unwrap();
            let r = rel.join(e.file_name());
            if e.path().is_dir() {
                stack.push(r);
            } else if ["summary.csv", "curves.csv", "thermo.csv"].iter().any(|f| e.file_name() == *f) {
                let (x, y) = (std::fs::read(a.join(&r)).unwrap(), std::fs::read(b.join(&r)));
                assert!(y.as_ref().is_ok_and(|y| *y == x), "{what}: {} differs from the local sweep's", r.display());
                n += 1;
            }
        }
    }
    assert!(n > 0, "{what}: no data files under {}", a.display());
}

fn job_of(out: &str, label: &str) -> String {
    out.lines()
        .find_map(|l| l.strip_prefix(&format!("{label}: job ")))
        .unwrap_or_else(|| panic!("no '{label}: job' in:\n{out}"))
        .trim()
        .to_string()
}

#[test]
fn slurm_sweep_equals_the_local_sweep_and_a_cancelled_task_resumes_bitwise() {
    let dir = std::env::temp_dir().join(format!("claymd-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let Some(cluster) = Cluster::start(&dir.join("cluster")) else { return };
    let conf = cluster.conf.clone();
    std::fs::write(dir.join("tiny.toml"), tiny()).unwrap();

    // 1. two preparations (one per seed) and four branches, through Slurm and locally
    let axes = "\"friction.mu\" = [0.0, 1.0]\n\"system.velocity.seed\" = [2, 3]\n";
    let local = sweep_file(&dir, "local", axes, "");
    let o = claymd(&["sweep", local.to_str().unwrap()], &dir, &conf);
    assert!(o.status.success(), "{}", text(&o));
    let remote = sweep_file(&dir, "remote", axes, "");
    let o = claymd(&["sweep", remote.to_str().unwrap(), "--slurm", "--max-parallel", "2", "--time", "00:10:00"], &dir, &conf);
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    job_of(&out, "preparations");
    job_of(&out, "runs");
    for s in ["sweep.sbatch", "summarize.sbatch", "submit.sh"] {
        let p = dir.join("remote/slurm").join(s);
        let syntax = Command::new("bash").arg("-n").arg(&p).output().unwrap();
        assert!(syntax.status.success(), "{s} does not pass bash -n: {}", text(&syntax));
    }
    cluster.wait_idle("the sweep");
    assert_same(&dir.join("local"), &dir.join("remote"), "Slurm sweep");
    // submitting a complete sweep again runs no task
    let o = claymd(&["sweep", remote.to_str().unwrap(), "--slurm"], &dir, &conf);
    assert!(o.status.success() && text(&o).contains("0 of 6 task(s) to run"), "{}", text(&o));
    cluster.wait_idle("the summary of a complete sweep");

    // 2. a run long enough to be caught: SIGTERM through scancel mid-run, then resubmitted
    let axes = "\"friction.mu\" = [1.0]\n";
    let set = "\"stage[2].max_steps=12000\", \"output.checkpoint_every=2000\"";
    let local = sweep_file(&dir, "local-long", axes, set);
    let o = claymd(&["sweep", local.to_str().unwrap()], &dir, &conf);
    assert!(o.status.success(), "{}", text(&o));
    let remote = sweep_file(&dir, "remote-long", axes, set);
    let o = claymd(&["sweep", remote.to_str().unwrap(), "--slurm"], &dir, &conf);
    assert!(o.status.success(), "{}", text(&o));
    let runs = job_of(&String::from_utf8_lossy(&o.stdout), "runs");
    let task = format!("{runs}_1");
    let run_dir = dir.join("remote-long/mu=1.0");
    let t = Instant::now();
    while !(cluster.squeue().contains(&format!("{task} RUNNING")) && run_dir.join("checkpoint.bin").exists()) {
        assert!(t.elapsed() < Duration::from_secs(300), "the run task never started:\n{}\n{}", cluster.squeue(), cluster.logs());
        std::thread::sleep(Duration::from_millis(20));
    }
    let c = Command::new("scancel").args(["--signal=TERM", &task]).env("SLURM_CONF", &conf).output().unwrap();
    assert!(c.status.success(), "scancel: {}", text(&c));
    cluster.wait_idle("the cancelled sweep");
    let log = std::fs::read_to_string(dir.join(format!("remote-long/slurm/logs/claymd-remote-long-{runs}_1.out"))).unwrap();
    assert!(log.contains("interrupted at step"), "the task was not interrupted mid-run:\n{log}");
    let o = claymd(&["sweep", remote.to_str().unwrap(), "--slurm"], &dir, &conf);
    assert!(o.status.success() && text(&o).contains("1 of 2 task(s) to run"), "{}", text(&o));
    cluster.wait_idle("the resubmitted sweep");
    assert_same(&dir.join("local-long"), &dir.join("remote-long"), "cancelled and resubmitted Slurm sweep");
    drop(cluster);
    let _ = std::fs::remove_dir_all(&dir);
}
