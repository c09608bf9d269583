//! `claymd sweep SWEEP.toml`: expand a parameter grid into runs, each in its own folder,
//! branching from shared prepared samples, run them with a number of parallel jobs, skip runs
//! already complete, resume interrupted ones, and write `summary.csv` and overlay plots.
//!
//! Runs are child processes of this one (`claymd run` / `claymd resume`, with the hidden
//! `--watch-parent`: a child whose parent goes away checkpoints and stops), so a killed
//! sweep leaves no orphan that a re-run could race with.
//! Every run writes its outputs atomically and checkpoints as it goes, so re-running a
//! killed sweep resumes each unfinished run from its last checkpoint and repeats none.

use crate::curves_plot;
use claymd::analysis::curves;
use claymd::config::run_complete;
use claymd::config::LoadedConfig;
use claymd::io::write_atomic;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `claymd sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// sweep file (TOML; see docs/sweep.md)
    file: PathBuf,
    /// parallel runs (default: the file's `jobs`)
    #[arg(long)]
    jobs: Option<usize>,
    /// threads per run (default: the file's `threads`)
    #[arg(long)]
    threads: Option<usize>,
    /// override a key of the base configuration in every run (repeatable)
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    set: Vec<String>,
    /// list the runs and exit
    #[arg(long)]
    dry_run: bool,
}

/// An axis: a list of values for one key, or named sets of overrides.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
enum Axis {
    Values(Vec<toml::Value>),
    Named(BTreeMap<String, Vec<String>>),
}

/// The sweep file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    /// the run configuration every run starts from (relative to the sweep file)
    config: PathBuf,
    /// root folder of the runs (relative to the sweep file)
    output: PathBuf,
    /// parallel runs
    #[serde(default = "one")]
    jobs: usize,
    /// threads per run
    #[serde(default = "one")]
    threads: usize,
    /// the first `shared_stages` stages are run once per distinct preparation and every run
    /// branches from their end state (0: no sharing)
    #[serde(default)]
    shared_stages: usize,
    /// extra overrides applied to every run
    #[serde(default)]
    set: Vec<String>,
    /// the grid: key → values, or name → { value name → [overrides] }
    axes: toml::Table,
}

fn one() -> usize {
    1
}

/// One run of the grid.
#[derive(Clone, Debug)]
struct Run {
    name: String,
    /// (axis, value label)
    params: Vec<(String, String)>,
    overrides: Vec<String>,
}

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn sanitize(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || "._-=".contains(c) { c } else { '_' }).collect()
}

fn grid(axes: &toml::Table) -> Result<Vec<Run>, String> {
    let mut runs = vec![Run { name: String::new(), params: Vec::new(), overrides: Vec::new() }];
    for (key, v) in axes {
        let axis: Axis = v.clone().try_into().map_err(|e| format!("axes.{key}: {e}"))?;
        let choices: Vec<(String, Vec<String>)> = match axis {
            Axis::Values(vals) => {
                if vals.is_empty() {
                    return Err(format!("axes.{key}: needs at least one value"));
                }
                vals.iter().map(|x| (value_text(x), vec![format!("{key}={x}")])).collect()
            }
            Axis::Named(m) => m.into_iter().collect(),
        };
        let short = key.rsplit('.').next().unwrap_or(key).to_string();
        let mut next = Vec::new();
        for r in &runs {
            for (label, sets) in &choices {
                let mut n = r.clone();
                n.params.push((key.clone(), label.clone()));
                n.overrides.extend(sets.iter().cloned());
                let part = sanitize(&format!("{short}={label}"));
                n.name = if n.name.is_empty() { part } else { format!("{}_{part}", n.name) };
                next.push(n);
            }
        }
        runs = next;
    }
    Ok(runs)
}

/// FNV-1a, for stable names of shared preparations.
fn fnv(s: &str) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// A job: a folder to bring to completion from a config.
#[derive(Clone, Debug)]
struct Job {
    dir: PathBuf,
    config: PathBuf,
}

/// Split a run's resolved configuration into a shared preparation (the first `shared`
/// stages) and the branch that starts from it. Returns (prep TOML, branch TOML).
fn split(resolved: &str, shared: usize, prep_dir: &Path) -> Result<(String, String), String> {
    let table: toml::Table = resolved.parse().map_err(|e| format!("{e}"))?;
    let stages = table.get("stage").and_then(|v| v.as_array()).cloned().unwrap_or_default();
    if shared == 0 || stages.len() <= shared {
        return Err(format!("shared_stages = {shared} needs a config with more stages (it has {})", stages.len()));
    }
    // the preparation keeps only what its stages use: the top-level friction moves into each
    // shared stage that has no override, so that runs differing only in the friction of later
    // stages share one preparation
    let mut prep = table.clone();
    let top_friction = prep.remove("friction");
    let mut shared_list = stages[..shared].to_vec();
    for st in &mut shared_list {
        if let (Some(t), Some(f)) = (st.as_table_mut(), &top_friction) {
            let loads = t.get("kind").and_then(|k| k.as_str()) != Some("prepare");
            if loads && !t.contains_key("friction") {
                t.insert("friction".into(), f.clone());
            }
        }
    }
    prep.insert("stage".into(), toml::Value::Array(shared_list));
    let mut branch = table;
    let mut first = toml::Table::new();
    first.insert("kind".into(), toml::Value::String("prepare".into()));
    first.insert("from".into(), toml::Value::String(prep_dir.display().to_string()));
    let mut list = vec![toml::Value::Table(first)];
    list.extend(stages[shared..].iter().cloned());
    branch.insert("stage".into(), toml::Value::Array(list));
    Ok((toml::to_string(&prep).map_err(|e| e.to_string())?, toml::to_string(&branch).map_err(|e| e.to_string())?))
}

/// `DIR.log` next to the run folder (names may contain dots, so no `with_extension`).
fn log_path(dir: &Path) -> PathBuf {
    PathBuf::from(format!("{}.log", dir.display()))
}

enum State {
    Done,
    Resume,
    Start,
}

fn state(dir: &Path) -> Result<State, String> {
    if run_complete(dir).map_err(|e| e.to_string())? {
        Ok(State::Done)
    } else if dir.join("checkpoint.bin").exists() {
        Ok(State::Resume)
    } else {
        Ok(State::Start)
    }
}

fn spawn(job: &Job, threads: usize) -> Result<Option<std::process::Child>, String> {
    // a rebuilt binary shows as "PATH (deleted)" on Linux: run the file now at PATH
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let exe = match exe.to_str().and_then(|s| s.strip_suffix(" (deleted)")) {
        Some(s) => PathBuf::from(s),
        None => exe,
    };
    let mut cmd = std::process::Command::new(exe);
    match state(&job.dir)? {
        State::Done => return Ok(None),
        State::Resume => {
            cmd.arg("resume").arg(&job.dir);
        }
        State::Start => {
            cmd.arg("run").arg(&job.config).arg("-o").arg(&job.dir).arg("--force");
        }
    }
    cmd.arg("--quiet").arg("--watch-parent").arg("--threads").arg(threads.to_string());
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log_path(&job.dir))
        .map_err(|e| format!("{}: {e}", job.dir.display()))?;
    cmd.stdout(log.try_clone().map_err(|e| e.to_string())?).stderr(log);
    cmd.spawn().map(Some).map_err(|e| format!("cannot start a run: {e}"))
}

/// Run `jobs` to completion, `parallel` at a time; returns the failed folders.
fn execute(jobs: &[Job], parallel: usize, threads: usize) -> Result<Vec<PathBuf>, String> {
    let mut queue: std::collections::VecDeque<&Job> = jobs.iter().collect();
    let mut running: Vec<(std::process::Child, &Job)> = Vec::new();
    let mut failed = Vec::new();
    loop {
        while running.len() < parallel.max(1) {
            let Some(j) = queue.pop_front() else { break };
            match spawn(j, threads)? {
                Some(c) => {
                    eprintln!("started {}", j.dir.display());
                    running.push((c, j));
                }
                None => eprintln!("complete {}", j.dir.display()),
            }
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
        let mut k = 0;
        while k < running.len() {
            if let Some(status) = running[k].0.try_wait().map_err(|e| e.to_string())? {
                let (_, j) = running.swap_remove(k);
                if status.success() && run_complete(&j.dir).unwrap_or(false) {
                    eprintln!("finished {}", j.dir.display());
                } else {
                    eprintln!("FAILED {} ({status}); see {}", j.dir.display(), log_path(&j.dir).display());
                    failed.push(j.dir.clone());
                }
            } else {
                k += 1;
            }
        }
    }
    Ok(failed)
}

/// Summary figures of one run.
fn indices(dir: &Path) -> Result<[f64; 7], String> {
    let rows = claymd::io::curves::read(&dir.join("curves.csv")).map_err(|e| e.to_string())?;
    let b = curves::branches(&rows);
    let nan = f64::NAN;
    let max_target = rows.iter().map(|r| r.target).fold(f64::NEG_INFINITY, f64::max);
    let at_max = rows.iter().rposition(|r| r.target == max_target);
    let (k0, e) = at_max.map_or((nan, nan), |k| (rows[k].k0, rows[k].e));
    let cc = curves::compression_index(&rows, &b, 100.0, 1000.0).unwrap_or(nan);
    let cs = curves::swelling_index(&rows, &b).unwrap_or(nan);
    let area = curves::loop_area(&rows, &b).unwrap_or(nan);
    let conv = rows.iter().filter(|r| r.converged).count() as f64;
    Ok([k0, e, cc, cs, area, rows.len() as f64, conv])
}

const SUMMARY: [&str; 7] = ["k0_1000", "e_1000", "cc", "cs", "loop_area", "targets", "converged_targets"];

fn fmt(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

fn summary(out: &Path, runs: &[Run], dirs: &[PathBuf]) -> Result<PathBuf, String> {
    let axes: Vec<String> = runs.first().map(|r| r.params.iter().map(|p| p.0.clone()).collect()).unwrap_or_default();
    let mut w = String::new();
    w.push_str(&format!("kind,run,{},{}\n", axes.join(","), SUMMARY.join(",")));
    let mut vals = Vec::new();
    for (r, d) in runs.iter().zip(dirs) {
        let v = indices(d).unwrap_or([f64::NAN; 7]);
        let params: Vec<String> = r.params.iter().map(|p| p.1.clone()).collect();
        w.push_str(&format!("run,{},{},{}\n", r.name, params.join(","), v.iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(",")));
        vals.push(v);
    }
    // mean and spread over seed axes
    let seed_axes: Vec<usize> = axes.iter().enumerate().filter(|(_, a)| a.contains("seed")).map(|(k, _)| k).collect();
    if !seed_axes.is_empty() {
        let mut groups: BTreeMap<Vec<String>, Vec<usize>> = BTreeMap::new();
        for (k, r) in runs.iter().enumerate() {
            let key: Vec<String> =
                r.params.iter().enumerate().map(|(a, p)| if seed_axes.contains(&a) { "*".to_string() } else { p.1.clone() }).collect();
            groups.entry(key).or_default().push(k);
        }
        for (key, members) in groups {
            let mut mean = [0.0; 7];
            let mut sd = [0.0; 7];
            for c in 0..7 {
                let xs: Vec<f64> = members.iter().map(|&m| vals[m][c]).filter(|x| x.is_finite()).collect();
                let n = xs.len() as f64;
                mean[c] = if xs.is_empty() { f64::NAN } else { xs.iter().sum::<f64>() / n };
                sd[c] = if xs.len() < 2 { f64::NAN } else { (xs.iter().map(|x| (x - mean[c]).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() };
            }
            for (kind, v) in [("mean", mean), ("std", sd)] {
                w.push_str(&format!(
                    "{kind},{} runs,{},{}\n",
                    members.len(),
                    key.join(","),
                    v.iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(",")
                ));
            }
        }
    }
    let path = out.join("summary.csv");
    write_atomic(&path, w.as_bytes()).map_err(|e| e.to_string())?;
    Ok(path)
}

fn fail(msg: String) -> Result<ExitCode, claymd::Error> {
    eprintln!("error: {msg}");
    Ok(ExitCode::FAILURE)
}

/// `claymd sweep`.
pub fn run(args: SweepArgs) -> Result<ExitCode, claymd::Error> {
    let text = std::fs::read_to_string(&args.file).map_err(|e| claymd::Error::io(&args.file, e))?;
    let sf: SweepFile = match toml::from_str(&text) {
        Ok(s) => s,
        Err(e) => return fail(format!("{}: {e}", args.file.display())),
    };
    let base = args.file.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let out = std::path::absolute(base.join(&sf.output)).unwrap_or_else(|_| base.join(&sf.output));
    let runs = match grid(&sf.axes) {
        Ok(r) => r,
        Err(e) => return fail(format!("{}: {e}", args.file.display())),
    };
    std::fs::create_dir_all(out.join("configs")).map_err(|e| claymd::Error::io(&out, e))?;
    let out = out.canonicalize().map_err(|e| claymd::Error::io(&out, e))?;
    // resolve every run's config (validated now, before anything runs)
    let mut preps: BTreeMap<String, (PathBuf, String)> = BTreeMap::new();
    let mut jobs = Vec::new();
    let mut dirs = Vec::new();
    for r in &runs {
        let mut o = sf.set.clone();
        o.extend(args.set.iter().cloned());
        o.extend(r.overrides.iter().cloned());
        let lc = LoadedConfig::from_file(&base.join(&sf.config), &o)?;
        let resolved = lc.resolved_toml();
        let dir = out.join(&r.name);
        let cfg = out.join("configs").join(format!("{}.toml", r.name));
        if sf.shared_stages > 0 {
            // the preparation's folder is named by its content, so equal preparations are shared
            let probe = match split(&resolved, sf.shared_stages, Path::new("")) {
                Ok(p) => p.0,
                Err(e) => return fail(format!("{}: {e}", args.file.display())),
            };
            let prep_dir = out.join(format!("prepared-{:016x}", fnv(&probe)));
            let (prep, branch) = split(&resolved, sf.shared_stages, &prep_dir).expect("checked above");
            preps.entry(probe).or_insert((prep_dir, prep));
            write_atomic(&cfg, branch.as_bytes())?;
        } else {
            write_atomic(&cfg, resolved.as_bytes())?;
        }
        jobs.push(Job { dir: dir.clone(), config: cfg });
        dirs.push(dir);
    }
    let mut prep_jobs = Vec::new();
    for (dir, text) in preps.values() {
        let cfg = PathBuf::from(format!("{}.toml", dir.display()));
        write_atomic(&cfg, text.as_bytes())?;
        prep_jobs.push(Job { dir: dir.clone(), config: cfg });
    }
    eprintln!("sweep {}: {} run(s), {} shared preparation(s) → {}", args.file.display(), runs.len(), prep_jobs.len(), out.display());
    if args.dry_run {
        for j in prep_jobs.iter().chain(&jobs) {
            println!("{}\t{}", j.dir.display(), j.config.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let (parallel, threads) = (args.jobs.unwrap_or(sf.jobs), args.threads.unwrap_or(sf.threads));
    let mut failed = execute(&prep_jobs, parallel, threads).map_err(claymd::Error::Protocol)?;
    if failed.is_empty() {
        failed.extend(execute(&jobs, parallel, threads).map_err(claymd::Error::Protocol)?);
    }
    let s = summary(&out, &runs, &dirs).map_err(claymd::Error::Protocol)?;
    eprintln!("wrote {}", s.display());
    let done: Vec<PathBuf> = dirs.iter().filter(|d| d.join("curves.csv").exists()).cloned().collect();
    if !done.is_empty() {
        match curves_plot::load(&done).and_then(|r| curves_plot::figures(&out.join("plots"), &r)) {
            Ok(files) => files.iter().for_each(|f| eprintln!("wrote {}", f.display())),
            Err(e) => eprintln!("warning: no overlay plots: {e}"),
        }
    }
    if failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        fail(format!("{} run(s) failed: {}", failed.len(), failed.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")))
    }
}
