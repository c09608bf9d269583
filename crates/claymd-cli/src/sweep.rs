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
use crate::slurm;
use claymd::analysis::curves;
use claymd::config::LoadedConfig;
use claymd::config::{checkpointed_run, results_kept};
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
    /// list the runs and exit (with --slurm: write the batch scripts, do not submit)
    #[arg(long)]
    dry_run: bool,
    /// write a Slurm job array (one task per run) and submit it with sbatch; docs/sweep.md
    #[arg(long, conflicts_with_all = ["task", "summarize"])]
    slurm: bool,
    /// Slurm partition of the array tasks
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// Slurm time limit of one array task (minutes, HH:MM:SS or D-HH:MM:SS)
    #[arg(long, requires = "slurm", value_name = "HH:MM:SS")]
    time: Option<String>,
    /// cores (threads) of one array task (default: --threads, else the file's `threads`)
    #[arg(long, requires = "slurm", value_name = "N")]
    cpus_per_task: Option<usize>,
    /// at most K array tasks at a time (default: no limit)
    #[arg(long, requires = "slurm", value_name = "K")]
    max_parallel: Option<usize>,
    /// Slurm account to charge
    #[arg(long, requires = "slurm")]
    account: Option<String>,
    /// run task ID only (0…P−1: the shared preparations, then the runs), as a Slurm array
    /// task does; threads from SLURM_CPUS_PER_TASK unless --threads
    #[arg(long, value_name = "ID", conflicts_with = "summarize")]
    task: Option<usize>,
    /// write summary.csv and the overlay plots from the runs done so far and list those missing
    #[arg(long)]
    summarize: bool,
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
pub(crate) struct Job {
    dir: PathBuf,
    config: PathBuf,
    /// the resolved configuration written to `config`
    text: String,
    /// a shared preparation: its branches start from its checkpoint, so its kept results
    /// alone (a fresh clone of a study) do not make it done
    start_point: bool,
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

impl Job {
    /// Finished: by its checkpoint (a run of this job's configuration, [`checkpointed_run`]),
    /// or, unless it is a preparation, by its kept results without a checkpoint
    /// ([`results_kept`]).
    pub(crate) fn complete(&self) -> bool {
        matches!(state(self), Ok(State::Done))
    }
}

fn state(job: &Job) -> Result<State, String> {
    let dir = &job.dir;
    let e = |e: claymd::Error| e.to_string();
    if dir.join("checkpoint.bin").exists() {
        // a folder holding a run of another configuration (a changed sweep file or --set) is
        // neither counted as done nor resumed: its results are the user's, so say so and stop
        return match checkpointed_run(dir, &job.text).map_err(e)? {
            Some(true) => Ok(State::Done),
            Some(false) => Ok(State::Resume),
            None => Err(format!(
                "{}: holds a run of another configuration than the sweep now gives it (was the sweep file or --set changed?); \
                 move the folder away, or delete it, to run it again",
                dir.display()
            )),
        };
    }
    // a preparation without its checkpoint is run again (bitwise the same) for its branches;
    // [`Expanded::pending`] keeps it from running when they are all complete
    Ok(if !job.start_point && results_kept(dir, &job.text).map_err(e)? { State::Done } else { State::Start })
}

fn spawn(job: &Job, threads: usize) -> Result<Option<std::process::Child>, String> {
    // a rebuilt binary shows as "PATH (deleted)" on Linux: run the file now at PATH
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let exe = match exe.to_str().and_then(|s| s.strip_suffix(" (deleted)")) {
        Some(s) => PathBuf::from(s),
        None => exe,
    };
    let mut cmd = std::process::Command::new(exe);
    // the child's command line goes into its provenance.toml: the program by its name and
    // the folders relative to the working folder where they lie under it, so that kept
    // results name no machine's paths
    #[cfg(unix)]
    std::os::unix::process::CommandExt::arg0(&mut cmd, "claymd");
    let here = std::env::current_dir().ok();
    let rel = |p: &Path| here.as_deref().and_then(|h| p.strip_prefix(h).ok()).unwrap_or(p).to_path_buf();
    match state(job)? {
        State::Done => return Ok(None),
        State::Resume => {
            cmd.arg("resume").arg(rel(&job.dir));
        }
        State::Start => {
            cmd.arg("run").arg(rel(&job.config)).arg("-o").arg(rel(&job.dir)).arg("--force");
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
                if status.success() && j.complete() {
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
fn indices(dir: &Path) -> Result<[f64; NSUM], String> {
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
    let li = curves::loop_indices(&rows, &b);
    let of = |f: fn(&curves::LoopIndices) -> f64| li.as_ref().map_or(nan, f);
    let cc_last = curves::compression_index_last_decade(&rows, &b).unwrap_or(nan);
    Ok([k0, e, cc, cs, area, rows.len() as f64, conv, of(|l| l.swelling), of(|l| l.ratchet), cc_last, of(|l| l.c_r), of(|l| l.k0_b)])
}

/// `claymd summary DIR...`: the summary figures of finished runs, one CSV row per folder on
/// stdout, with the columns of `summary.csv` (docs/outputs.md#summarycsv-claymd-sweep).
pub fn summary_cmd(dirs: &[PathBuf]) -> ExitCode {
    let mut ok = true;
    println!("run,{}", SUMMARY.join(","));
    for d in dirs {
        match indices(d) {
            Ok(v) => println!("{},{}", d.display(), v.iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(",")),
            Err(e) => {
                eprintln!("error: {}: {e}", d.display());
                ok = false;
            }
        }
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// The number of summary figures.
const NSUM: usize = 12;

const SUMMARY: [&str; NSUM] = [
    "k0_1000",
    "e_1000",
    "cc",
    "cs",
    "loop_area",
    "targets",
    "converged_targets",
    "swelling_ab",
    "ratchet",
    "cc_last_decade",
    "cr",
    "k0_b",
];

fn fmt(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// `summary.csv`: one row per run (empty figures for a run not complete yet, so that no
/// partial result reads as one), and per seed group the mean and spread of the complete runs.
fn summary(out: &Path, runs: &[Run], dirs: &[PathBuf], complete: &[bool]) -> Result<PathBuf, String> {
    let axes: Vec<String> = runs.first().map(|r| r.params.iter().map(|p| p.0.clone()).collect()).unwrap_or_default();
    let mut w = String::new();
    w.push_str(&format!("kind,run,{},{}\n", axes.join(","), SUMMARY.join(",")));
    let mut vals = Vec::new();
    for ((r, d), done) in runs.iter().zip(dirs).zip(complete) {
        let v = if *done { indices(d).unwrap_or([f64::NAN; NSUM]) } else { [f64::NAN; NSUM] };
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
            let mut mean = [0.0; NSUM];
            let mut sd = [0.0; NSUM];
            for c in 0..NSUM {
                let xs: Vec<f64> = members.iter().map(|&m| vals[m][c]).filter(|x| x.is_finite()).collect();
                let n = xs.len() as f64;
                mean[c] = if xs.is_empty() { f64::NAN } else { xs.iter().sum::<f64>() / n };
                sd[c] = if xs.len() < 2 { f64::NAN } else { (xs.iter().map(|x| (x - mean[c]).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() };
            }
            for (kind, v) in [("mean", mean), ("std", sd)] {
                w.push_str(&format!(
                    "{kind},{} runs,{},{}\n",
                    members.iter().filter(|&&m| complete[m]).count(),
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

/// A problem of the sweep itself (its file, its grid, a task number), or of the library.
pub(crate) enum SweepError {
    Lib(claymd::Error),
    Msg(String),
}

impl From<claymd::Error> for SweepError {
    fn from(e: claymd::Error) -> Self {
        SweepError::Lib(e)
    }
}

impl From<String> for SweepError {
    fn from(e: String) -> Self {
        SweepError::Msg(e)
    }
}

/// The sweep expanded: every run's folder and configuration, and the shared preparations.
pub(crate) struct Expanded {
    /// the sweep file, as given
    pub(crate) file: PathBuf,
    /// the root folder of the runs (absolute)
    pub(crate) out: PathBuf,
    sf: SweepFile,
    runs: Vec<Run>,
    /// the shared preparations (array tasks 0…P−1), with their configuration text
    pub(crate) preps: Vec<(Job, String)>,
    /// the runs (array tasks P…P+R−1), with their configuration text
    pub(crate) jobs: Vec<(Job, String)>,
}

impl Expanded {
    /// Every job in task order: the preparations, then the runs.
    pub(crate) fn tasks(&self) -> impl Iterator<Item = &Job> {
        self.preps.iter().chain(&self.jobs).map(|(j, _)| j)
    }

    /// Whether a job still has work: it is not complete, and if it is a preparation, one of
    /// its branches is not complete either (a preparation whose branches are all complete,
    /// for example the kept results of a study, is not run again; one with a branch left and
    /// no checkpoint is, since the branch starts from its end state).
    pub(crate) fn pending(&self, job: &Job) -> bool {
        let prep = self.preps.iter().any(|(p, _)| p.dir == job.dir);
        !job.complete() && (!prep || self.jobs.iter().any(|(j, t)| branch_source(t).as_deref() == Some(job.dir.as_path()) && !j.complete()))
    }

    fn dirs(&self) -> Vec<PathBuf> {
        self.jobs.iter().map(|(j, _)| j.dir.clone()).collect()
    }

    /// Write every generated configuration (the runs' and the preparations').
    fn write_configs(&self) -> Result<(), claymd::Error> {
        std::fs::create_dir_all(self.out.join("configs")).map_err(|e| claymd::Error::io(&self.out, e))?;
        for (j, text) in self.preps.iter().chain(&self.jobs) {
            write_atomic(&j.config, text.as_bytes())?;
        }
        Ok(())
    }
}

/// Expand the sweep of `args`: the grid, each run's resolved (validated) configuration and
/// the shared preparations. Creates the output folder, writes nothing else.
fn expand(args: &SweepArgs) -> Result<Expanded, SweepError> {
    let text = std::fs::read_to_string(&args.file).map_err(|e| claymd::Error::io(&args.file, e))?;
    let sf: SweepFile = toml::from_str(&text).map_err(|e| format!("{}: {e}", args.file.display()))?;
    // paths are taken as given, relative to the working folder (a Slurm task runs in the
    // folder the sweep was submitted from), so that a task resolves exactly what was submitted
    let file = args.file.clone();
    let base = file.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let out = base.join(&sf.output);
    std::fs::create_dir_all(&out).map_err(|e| claymd::Error::io(&out, e))?;
    let out = out.canonicalize().map_err(|e| claymd::Error::io(&out, e))?;
    let runs = grid(&sf.axes).map_err(|e| format!("{}: {e}", args.file.display()))?;
    // resolve every run's config (validated now, before anything runs)
    let mut preps: BTreeMap<String, (PathBuf, String)> = BTreeMap::new();
    let mut jobs = Vec::new();
    for r in &runs {
        let mut o = sf.set.clone();
        o.extend(args.set.iter().cloned());
        o.extend(r.overrides.iter().cloned());
        let lc = LoadedConfig::from_file(&base.join(&sf.config), &o)?;
        let resolved = lc.resolved_toml();
        let dir = out.join(&r.name);
        let config = out.join("configs").join(format!("{}.toml", r.name));
        let text = if sf.shared_stages > 0 {
            // the preparation's folder is named by its content, so equal preparations are shared
            let probe = split(&resolved, sf.shared_stages, Path::new("")).map_err(|e| format!("{}: {e}", args.file.display()))?.0;
            let prep_dir = out.join(format!("prepared-{:016x}", fnv(&probe)));
            let (prep, branch) = split(&resolved, sf.shared_stages, &prep_dir)?;
            preps.entry(probe).or_insert((prep_dir, prep));
            branch
        } else {
            resolved
        };
        jobs.push((Job { dir, config, text: text.clone(), start_point: false }, text));
    }
    let preps = preps
        .into_values()
        .map(|(dir, text)| {
            (Job { config: PathBuf::from(format!("{}.toml", dir.display())), dir, text: text.clone(), start_point: true }, text)
        })
        .collect();
    Ok(Expanded { file, out, sf, runs, preps, jobs })
}

fn fail(msg: String) -> Result<ExitCode, claymd::Error> {
    eprintln!("error: {msg}");
    Ok(ExitCode::FAILURE)
}

/// `claymd sweep`.
pub fn run(args: SweepArgs) -> Result<ExitCode, claymd::Error> {
    match sweep(&args) {
        Ok(c) => Ok(c),
        Err(SweepError::Lib(e)) => Err(e),
        Err(SweepError::Msg(m)) => fail(m),
    }
}

fn sweep(args: &SweepArgs) -> Result<ExitCode, SweepError> {
    let ex = expand(args)?;
    if let Some(id) = args.task {
        return task(args, &ex, id);
    }
    if args.summarize {
        return summarize(&ex);
    }
    let slurm_opts = if args.slurm {
        let opts = slurm::Options {
            partition: args.partition.clone(),
            time: args.time.clone(),
            cpus_per_task: args.cpus_per_task.or(args.threads).unwrap_or(ex.sf.threads),
            max_parallel: args.max_parallel,
            account: args.account.clone(),
        };
        // before anything is written
        opts.check().map_err(|e| format!("--slurm:\n  {e}"))?;
        Some(opts)
    } else {
        None
    };
    ex.write_configs()?;
    let out = &ex.out;
    eprintln!("sweep {}: {} run(s), {} shared preparation(s) → {}", args.file.display(), ex.jobs.len(), ex.preps.len(), out.display());
    if let Some(opts) = slurm_opts {
        return slurm::submit(&ex, &args.set, &opts, args.dry_run);
    }
    if args.dry_run {
        for j in ex.tasks() {
            println!("{}\t{}", j.dir.display(), j.config.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let (parallel, threads) = (args.jobs.unwrap_or(ex.sf.jobs), args.threads.unwrap_or(ex.sf.threads));
    let prep_jobs: Vec<Job> = ex.preps.iter().map(|p| p.0.clone()).filter(|p| ex.pending(p)).collect();
    let mut failed = execute(&prep_jobs, parallel, threads)?;
    // the runs whose preparation finished; those of a failed one are skipped, not started
    let mut jobs = Vec::new();
    for (job, text) in &ex.jobs {
        match branch_source(text) {
            Some(prep) if failed.contains(&prep) => eprintln!("skipped {} (its preparation {} failed)", job.dir.display(), prep.display()),
            _ => jobs.push(job.clone()),
        }
    }
    failed.extend(execute(&jobs, parallel, threads)?);
    write_summary(&ex)?;
    if failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        Err(format!("{} run(s) failed: {}", failed.len(), failed.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", "))
            .into())
    }
}

/// The preparation folder a branch's configuration starts from (`stage[0].from`), if any.
fn branch_source(text: &str) -> Option<PathBuf> {
    let t: toml::Table = text.parse().ok()?;
    t.get("stage")?.as_array()?.first()?.get("from")?.as_str().map(PathBuf::from)
}

/// `summary.csv` and the overlay plots of every complete run.
fn write_summary(ex: &Expanded) -> Result<(), SweepError> {
    let dirs = ex.dirs();
    let complete: Vec<bool> = ex.jobs.iter().map(|(j, _)| j.complete()).collect();
    let s = summary(&ex.out, &ex.runs, &dirs, &complete)?;
    eprintln!("wrote {}", s.display());
    let done: Vec<PathBuf> = dirs.iter().zip(&complete).filter(|(_, c)| **c).map(|(d, _)| d.clone()).collect();
    if !done.is_empty() {
        match curves_plot::load(&done).and_then(|r| curves_plot::figures(&ex.out.join("plots"), &r)) {
            Ok(files) => files.iter().for_each(|f| eprintln!("wrote {}", f.display())),
            Err(e) => eprintln!("warning: no overlay plots: {e}"),
        }
    }
    if let Some((groups, rows, suffix)) = panel_groups(&ex.runs, &dirs, &complete) {
        let loaded: Result<Vec<curves_plot::PanelGroup>, String> = groups
            .into_iter()
            .map(|(title, runs)| curves_plot::load_labelled(&runs).map(|runs| curves_plot::PanelGroup { title, runs }))
            .collect();
        match loaded.and_then(|g| curves_plot::panel_figures(&ex.out.join("plots"), &g, rows, &suffix)) {
            Ok(files) => files.iter().for_each(|f| eprintln!("wrote {}", f.display())),
            Err(e) => eprintln!("warning: no panel plots: {e}"),
        }
    }
    Ok(())
}

/// A panel's title and its complete runs: (folder, legend label, palette index), the label
/// and colour those of the values of the axes the panels do not split (the same in every panel).
type PanelRuns = (String, Vec<PanelLine>);

/// One line of a panel: (run folder, legend label, palette index).
type PanelLine = (PathBuf, String, usize);

/// The complete runs grouped for the panel figures (docs/sweep.md#outputs): with two
/// axes, one panel per value of the first, side by side; with three or more, rows by the
/// first axis and columns by the second; the lines of a panel are its runs. Returns the groups (panel
/// title, run folders) in grid order, the number of panel rows and the file-name suffix, or
/// `None` when fewer than two panels would have a run.
fn panel_groups(runs: &[Run], dirs: &[PathBuf], complete: &[bool]) -> Option<(Vec<PanelRuns>, usize, String)> {
    let axes: Vec<&str> = runs.first()?.params.iter().map(|p| p.0.as_str()).collect();
    let by = match axes.len() {
        0 | 1 => return None,
        2 => 1,
        _ => 2,
    };
    let short = |a: &str| a.rsplit('.').next().unwrap_or(a).to_string();
    // every panel of the grid, in grid order, so that a missing run leaves its panel empty
    // instead of moving the others
    let mut groups: Vec<(Vec<String>, Vec<PanelLine>)> = Vec::new();
    let mut firsts: Vec<String> = Vec::new();
    // the lines: one per combination of the other axes' values, in grid order
    let mut lines: Vec<Vec<String>> = Vec::new();
    for ((r, d), done) in runs.iter().zip(dirs).zip(complete) {
        let key: Vec<String> = r.params[..by].iter().map(|p| p.1.clone()).collect();
        let rest: Vec<String> = r.params[by..].iter().map(|p| p.1.clone()).collect();
        let line = lines.iter().position(|l| *l == rest).unwrap_or_else(|| {
            lines.push(rest);
            lines.len() - 1
        });
        // a line's label: the other axes as the legends of `claymd plot` name them (`μ = 1.0`)
        let label = r.params[by..].iter().map(|(a, v)| curves_plot::pretty(a, v)).collect::<Vec<_>>().join(", ");
        if !firsts.contains(&key[0]) {
            firsts.push(key[0].clone());
        }
        let g = match groups.iter().position(|g| g.0 == key) {
            Some(k) => &mut groups[k],
            None => {
                groups.push((key, Vec::new()));
                groups.last_mut()?
            }
        };
        if *done {
            g.1.push((d.clone(), label, line));
        }
    }
    if groups.iter().filter(|g| !g.1.is_empty()).count() < 2 {
        return None;
    }
    let titled = groups
        .into_iter()
        .map(|(key, dirs)| (axes.iter().zip(&key).map(|(a, v)| curves_plot::pretty(a, v)).collect::<Vec<_>>().join(", "), dirs))
        .collect();
    let rows = if by == 2 { firsts.len() } else { 1 };
    Some((titled, rows, axes[..by].iter().map(|a| short(a)).collect::<Vec<_>>().join("_")))
}

/// `--summarize`: the summary of what is done, and the runs still missing.
fn summarize(ex: &Expanded) -> Result<ExitCode, SweepError> {
    write_summary(ex)?;
    let missing: Vec<&Job> = ex.tasks().filter(|j| ex.pending(j)).collect();
    if missing.is_empty() {
        eprintln!("every run of the sweep is complete");
        return Ok(ExitCode::SUCCESS);
    }
    eprintln!("{} of {} run(s) not complete yet:", missing.len(), ex.preps.len() + ex.jobs.len());
    for j in missing {
        eprintln!("  {}", j.dir.display());
    }
    Ok(ExitCode::FAILURE)
}

/// `--task ID`: bring one job to completion in this process (start, resume, or nothing if it
/// is complete), as one Slurm array task. SIGTERM checkpoints and stops, like Ctrl-C.
fn task(args: &SweepArgs, ex: &Expanded, id: usize) -> Result<ExitCode, SweepError> {
    let all: Vec<(&Job, &String)> = ex.preps.iter().chain(&ex.jobs).map(|(j, t)| (j, t)).collect();
    let n = all.len();
    let Some(&(job, text)) = all.get(id) else {
        return Err(format!(
            "--task {id}: the sweep has tasks 0 to {} ({} preparation(s), then {} run(s))",
            n - 1,
            ex.preps.len(),
            ex.jobs.len()
        )
        .into());
    };
    // the configuration was written when the sweep was submitted; a changed sweep file or
    // --set list would make this task run something else than its neighbours. A task run by
    // hand in a fresh clone (no submission) writes its own.
    match std::fs::read_to_string(&job.config) {
        Ok(t) if t == *text => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if let Some(d) = job.config.parent() {
                std::fs::create_dir_all(d).map_err(|e| claymd::Error::io(d, e))?;
            }
            write_atomic(&job.config, text.as_bytes())?;
            eprintln!("wrote {}", job.config.display());
        }
        Ok(_) => {
            return Err(format!(
                "{}: differs from what {} now gives (was the sweep file or --set changed?); submit the sweep again",
                job.config.display(),
                ex.file.display()
            )
            .into())
        }
        Err(e) => return Err(claymd::Error::io(&job.config, e).into()),
    }
    let threads = match args.threads {
        Some(t) => t,
        None => std::env::var("SLURM_CPUS_PER_TASK").ok().and_then(|v| v.trim().parse().ok()).unwrap_or(ex.sf.threads),
    };
    crate::set_threads(threads);
    eprintln!("task {id} of {n}: {} ({} thread(s))", job.dir.display(), rayon::current_num_threads());
    if !ex.pending(job) {
        eprintln!("complete {} (nothing left to run)", job.dir.display());
        return Ok(ExitCode::SUCCESS);
    }
    match state(job)? {
        State::Done => {
            eprintln!("complete {}", job.dir.display());
            Ok(ExitCode::SUCCESS)
        }
        State::Resume => Ok(crate::resume_run(&job.dir, None, &[], true, false)?),
        State::Start => {
            let lc = LoadedConfig::from_file(&job.config, &[])?;
            Ok(crate::start_run(&lc, &job.dir, true, true, false)?)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(params: &[(&str, &str)]) -> Run {
        let params: Vec<(String, String)> = params.iter().map(|(a, v)| (a.to_string(), v.to_string())).collect();
        Run { name: params.iter().map(|(a, v)| format!("{a}={v}")).collect::<Vec<_>>().join("_"), params, overrides: Vec::new() }
    }

    #[test]
    fn panels_follow_the_grid_and_keep_a_missing_run_in_its_place() {
        // preset × h_f × μ: rows by preset, columns by h_f, a line per μ
        let mut runs = Vec::new();
        for ph in ["ph4", "ph8"] {
            for h in ["0.02", "0.2"] {
                for mu in ["0.0", "1.0"] {
                    runs.push(run(&[("preset", ph), ("friction.h_f", h), ("friction.mu", mu)]));
                }
            }
        }
        let dirs: Vec<PathBuf> = runs.iter().map(|r| PathBuf::from(&r.name)).collect();
        // the runs of the panel ph4, h_f = 0.2 are not done yet
        let complete: Vec<bool> = runs.iter().map(|r| !(r.params[0].1 == "ph4" && r.params[1].1 == "0.2")).collect();
        let (groups, rows, suffix) = panel_groups(&runs, &dirs, &complete).unwrap();
        assert_eq!((rows, suffix.as_str()), (2, "preset_h_f"));
        let titles: Vec<&str> = groups.iter().map(|g| g.0.as_str()).collect();
        assert_eq!(
            titles,
            ["preset = ph4, h_f = 20 nm", "preset = ph4, h_f = 200 nm", "preset = ph8, h_f = 20 nm", "preset = ph8, h_f = 200 nm"]
        );
        let counts: Vec<usize> = groups.iter().map(|g| g.1.len()).collect();
        assert_eq!(counts, [2, 0, 2, 2]);
        assert_eq!(
            groups[2].1,
            [
                (PathBuf::from("preset=ph8_friction.h_f=0.02_friction.mu=0.0"), "μ = 0.0".to_string(), 0),
                (PathBuf::from("preset=ph8_friction.h_f=0.02_friction.mu=1.0"), "μ = 1.0".to_string(), 1)
            ]
        );
    }

    #[test]
    fn two_axes_give_one_row_of_panels_and_one_axis_none() {
        let runs: Vec<Run> =
            ["0.02", "0.2"].iter().flat_map(|h| ["0.0", "0.5"].map(|mu| run(&[("friction.h_f", h), ("friction.mu", mu)]))).collect();
        let dirs: Vec<PathBuf> = runs.iter().map(|r| PathBuf::from(&r.name)).collect();
        let (groups, rows, suffix) = panel_groups(&runs, &dirs, &[true; 4]).unwrap();
        assert_eq!((groups.len(), rows, suffix.as_str()), (2, 1, "h_f"));
        // a value of μ keeps its label and colour in every panel, even where it is alone
        let (done, _, _) = panel_groups(&runs, &dirs, &[true, true, false, true]).unwrap();
        assert_eq!(done[1].1, [(dirs[3].clone(), "μ = 0.5".to_string(), 1)]);
        // only one panel with a finished run: no panel figure
        assert!(panel_groups(&runs, &dirs, &[true, true, false, false]).is_none());
        let one: Vec<Run> = ["0.0", "0.5"].iter().map(|mu| run(&[("friction.mu", mu)])).collect();
        assert!(panel_groups(&one, &dirs[..2], &[true; 2]).is_none());
    }
}
