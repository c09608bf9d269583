//! `claymd`: the command-line front end of the claymd library.

use clap::{Parser, Subcommand};
use claymd::config::LoadedConfig;
use claymd::io::provenance::Provenance;
use claymd::protocol::{Driver, Progress, StopReason};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

mod bench;
mod curves_plot;
mod dlvo_cmd;
mod gaps_plot;
mod init;
mod plot;
mod potential_cmd;
mod render;
mod slurm;
mod sweep;

/// The exit codes, as `--help` lists them.
const EXIT_CODES: &str = "Exit codes:
  0    finished
  1    an error: a bad configuration, a missing or unreadable file, a failed output
  2    a usage error: unknown command, flag or value (printed with the usage)
  3    a stage target spent its step budget without equilibrium (a checkpoint is kept)
  4    the run blew up: non-finite forces or a particle jumping (the last good checkpoint is kept)
  130  interrupted by Ctrl-C, SIGTERM or SIGHUP after writing a checkpoint";
/// Exit code of a run that blew up (see [`EXIT_CODES`]).
const EXIT_UNSTABLE: u8 = 4;
/// Exit code of a target that spent its budget.
const EXIT_BUDGET: u8 = 3;
/// Exit code of an interrupted run.
const EXIT_INTERRUPTED: u8 = 130;

/// Particle-scale molecular dynamics of clay platelets (rigid ellipsoids, Gay-Berne-type
/// potentials, LAMMPS `units micro`: µm, pg, µs, energy 1e-15 J, pressure kPa).
#[derive(Parser)]
#[command(name = "claymd", version, about, long_about = None, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a simulation (without CONFIG: the built-in default)
    Run {
        /// TOML configuration file
        config: Option<PathBuf>,
        /// output folder (default: runs/<config name>/)
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// override a configuration key, e.g. --set run.steps=2000 (repeatable)
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<String>,
        /// replace a run already in the output folder
        #[arg(long)]
        force: bool,
        /// no progress bar or summary
        #[arg(short, long)]
        quiet: bool,
        /// worker threads (default: run.threads, else all cores)
        #[arg(long)]
        threads: Option<usize>,
        /// checkpoint and stop when the parent process goes away (used by `claymd sweep`)
        #[arg(long, hide = true)]
        watch_parent: bool,
    },
    /// Check a configuration and report every problem
    Validate {
        /// TOML configuration file
        config: PathBuf,
        /// override a configuration key (repeatable)
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<String>,
    },
    /// Continue an interrupted or finished run from its checkpoint
    Resume {
        /// the run's output folder
        dir: PathBuf,
        /// new total step count (default: the run's run.steps)
        #[arg(long)]
        steps: Option<u64>,
        /// change a key of the saved configuration from here on (repeatable), e.g.
        /// --set 'stage[2].max_steps=400000' for a target that spent its budget
        #[arg(long, value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// no progress bar or summary
        #[arg(short, long)]
        quiet: bool,
        /// worker threads (use the run's count for a bitwise-identical continuation)
        #[arg(long)]
        threads: Option<usize>,
        /// checkpoint and stop when the parent process goes away (used by `claymd sweep`)
        #[arg(long, hide = true)]
        watch_parent: bool,
    },
    /// Measure particle-steps per second on the Gay-Berne disc benchmark
    Bench(bench::BenchArgs),
    /// Kaolinite DLVO pair energies of the six domain pairs: CSV, PNG and extrema table
    Dlvo(dlvo_cmd::DlvoArgs),
    /// Fit the clay potential's radial functions to DLVO and write a parameter file
    Calibrate(dlvo_cmd::CalibrateArgs),
    /// The clay potential against DLVO for offset and tilted platelets, per gap model and weights
    CheckPotential(potential_cmd::CheckPotentialArgs),
    /// Draw the microfabric: an x–z slab, platelets coloured by orientation
    Render(render::RenderArgs),
    /// Plot curves.csv of one or more runs: e–log σ'v, K0–σ'v, Φzz–log σ'v, unload–reload
    Plot(curves_plot::PlotArgs),
    /// Run a parameter grid of compression experiments, with summary.csv and overlay plots
    Sweep(sweep::SweepArgs),
    /// Print the summary figures of runs (K0 and e at the top target, C_c, C_s, loop area,
    /// converged targets) as CSV, the columns of a sweep's summary.csv
    Summary {
        /// run output folders (each with curves.csv)
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
    },
    /// Write the built-in default (or a named example) as a config file to edit
    Init(init::InitArgs),
}

pub(crate) fn set_threads(n: usize) {
    if n > 0 {
        // fails only if the pool was already built, which does not happen here
        let _ = rayon::ThreadPoolBuilder::new().num_threads(n).build_global();
    }
}

/// A flag set by Ctrl-C (SIGINT), SIGTERM (what `kill` and Slurm's time limit or `scancel`
/// send) or SIGHUP: the run writes a checkpoint and stops. A second signal exits at once.
fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let _ = ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            eprintln!("\nsecond interrupt: exiting without a checkpoint");
            std::process::exit(EXIT_INTERRUPTED.into());
        }
        eprintln!("\ninterrupt (Ctrl-C or SIGTERM): writing a checkpoint and stopping (again to abort)");
    });
    flag
}

fn progress_bar(quiet: bool, total: u64, start: u64) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps  {per_sec}  ETA {eta}  {msg}")
            .expect("template")
            .progress_chars("=> "),
    );
    pb.set_position(start);
    pb.reset_eta();
    pb
}

/// Progress as plain lines, for a stderr that is not a terminal: at most one line per
/// interval, with the step, the upper bound of the run's steps and the rate.
struct PlainProgress {
    t0: std::time::Instant,
    last: std::time::Instant,
    every: std::time::Duration,
    first_step: u64,
}

impl PlainProgress {
    fn new(first_step: u64) -> Self {
        let secs = std::env::var("CLAYMD_PROGRESS_EVERY_S").ok().and_then(|v| v.parse::<f64>().ok()).filter(|v| v.is_finite() && *v >= 0.0);
        let now = std::time::Instant::now();
        PlainProgress { t0: now, last: now, every: std::time::Duration::from_secs_f64(secs.unwrap_or(30.0)), first_step }
    }

    fn tick(&mut self, p: &Progress) {
        let now = std::time::Instant::now();
        if now - self.last < self.every {
            return;
        }
        self.last = now;
        let el = (now - self.t0).as_secs_f64();
        let (step, total) = (p.step, p.total);
        let rate = (step - self.first_step) as f64 / el.max(1e-9);
        let (h, m, sec) = ((el / 3600.0) as u64, (el / 60.0) as u64 % 60, el as u64 % 60);
        eprintln!(
            "[{h:02}:{m:02}:{sec:02}] step {step} of at most {total} ({:.1} %), {rate:.0} steps/s; {}",
            100.0 * step as f64 / total.max(1) as f64,
            where_it_is(p)
        );
    }
}

/// The stage, target, stress and void ratio of a run, for its progress.
fn where_it_is(p: &Progress) -> String {
    match p.target {
        Some((stage, target)) => format!("stage {stage}, target {target} kPa: σ {:.4} kPa, e {:.4}", p.stress, p.void_ratio),
        None => format!("p {:.4} kPa, e {:.4}", p.stress, p.void_ratio),
    }
}

/// Set `flag` when this process's parent exits (it is re-parented), so that a run started by
/// a sweep that was killed checkpoints and stops instead of racing a re-run of the sweep.
fn watch_parent(flag: &Arc<AtomicBool>) {
    #[cfg(unix)]
    {
        let parent = std::os::unix::process::parent_id();
        let f = flag.clone();
        std::thread::spawn(move || loop {
            std::thread::sleep(std::time::Duration::from_millis(250));
            if std::os::unix::process::parent_id() != parent {
                f.store(true, Ordering::SeqCst);
                return;
            }
        });
    }
}

fn drive(mut d: Driver, flag: Arc<AtomicBool>, dir: &Path, quiet: bool, watch: bool) -> Result<ExitCode, claymd::Error> {
    if watch {
        watch_parent(&flag);
    }
    let pb = progress_bar(quiet, d.total_steps(), d.sim().system().step);
    // the run loop itself goes on a worker of the pool: every parallel loop of a step then runs
    // inline or on the pool's own workers, instead of being handed over from the main thread
    // and waited for (two context switches per loop, a dozen loops per step; at 288 platelets
    // that was most of the one-thread run's time)
    // when stderr is not a terminal (Slurm, nohup, a log file) the bar is hidden: a plain
    // line every `CLAYMD_PROGRESS_EVERY_S` seconds (default 30) says where the run is
    let plain = (!quiet && !std::io::stderr().is_terminal()).then(|| PlainProgress::new(d.sim().system().step));
    let mut plain = plain;
    let res = rayon::scope(|_| {
        d.run_with(&flag, &mut |p| {
            pb.set_length(p.total);
            pb.set_position(p.step);
            if p.step % 1024 == 0 {
                pb.set_message(where_it_is(p));
            }
            if let Some(plain) = &mut plain {
                plain.tick(p);
            }
        })
    });
    pb.finish_and_clear();
    let summary = match res {
        Ok(s) => s,
        Err(e @ claymd::Error::Unstable { .. }) => {
            eprintln!("error: {e}");
            eprintln!("the last good checkpoint is kept in {}", dir.join("checkpoint.bin").display());
            return Ok(ExitCode::from(EXIT_UNSTABLE));
        }
        Err(e) => return Err(e),
    };
    if !quiet {
        let t = &summary.last;
        eprintln!(
            "step {}: pe {:.9e}  etotal {:.9e}  T {:.4} K  p {:.6e} kPa  ({} steps in {:.2} s, {:.0} steps/s)",
            summary.step,
            t.pe,
            t.pe + t.ke_trans + t.ke_rot,
            t.temperature,
            (t.pressure.xx + t.pressure.yy + t.pressure.zz) / 3.0,
            summary.steps_done,
            summary.wall_s,
            summary.steps_done as f64 / summary.wall_s.max(1e-9)
        );
        if let Some(p) = summary.profile.filter(|p| p.steps > 0) {
            eprintln!("{}", phase_line(&p));
        }
        let trajectories: String = [claymd::protocol::files::GSD, claymd::protocol::files::VTU]
            .iter()
            .filter(|f| dir.join(f).exists())
            .map(|f| format!(", {f}"))
            .collect();
        eprintln!("outputs in {}: thermo.csv, dump.lammpstrj{trajectories}, checkpoint.bin, run.toml, provenance.toml", dir.display());
    }
    if summary.reason == StopReason::Completed && dir.join("curves.csv").exists() {
        for f in stage_figures(dir) {
            if !quiet {
                eprintln!("wrote {}", f.display());
            }
        }
    }
    if summary.reason == StopReason::Interrupted {
        eprintln!("interrupted at step {}; continue with: claymd resume {}", summary.step, dir.display());
        return Ok(ExitCode::from(EXIT_INTERRUPTED));
    }
    if summary.reason == StopReason::BudgetSpent {
        eprintln!("error: {}", summary.message.as_deref().unwrap_or("a target spent its step budget"));
        return Ok(ExitCode::from(EXIT_BUDGET));
    }
    Ok(ExitCode::SUCCESS)
}

/// The figures of a finished staged run (curves, the gap histograms and one microfabric picture per stage, from
/// the frame written at its end). A figure that cannot be drawn is a warning, not a failure:
/// the run's data are already safe.
fn stage_figures(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let rows = match claymd::io::curves::read(&dir.join("curves.csv")) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("warning: no figures: {e}");
            return out;
        }
    };
    let name = dir.file_name().map_or_else(|| dir.display().to_string(), |s| s.to_string_lossy().into_owned());
    let run = curves_plot::RunCurve { label: name, rows: rows.clone(), color: None, context: curves_plot::context(dir) };
    match curves_plot::figures(dir, &[run]) {
        Ok(f) => out.extend(f),
        Err(e) => eprintln!("warning: no curve figures: {e}"),
    }
    if dir.join("gaps.csv").exists() {
        match gaps_plot::figures(dir) {
            Ok(f) => out.extend(f),
            Err(e) => eprintln!("warning: no gap histograms: {e}"),
        }
    }
    let mut stages: Vec<(usize, u64)> = Vec::new();
    for r in &rows {
        match stages.last_mut() {
            Some(l) if l.0 == r.stage => l.1 = r.step,
            _ => stages.push((r.stage, r.step)),
        }
    }
    if dir.join("dump.lammpstrj").exists() {
        for (stage, step) in stages {
            match render::picture(dir, Some(step), Some(dir.join(format!("fabric_stage{stage}.png")))) {
                Ok(p) => out.push(p),
                Err(e) => eprintln!("warning: no picture of stage {stage}: {e}"),
            }
        }
    }
    out
}

fn provenance(seeds: Vec<u64>) -> Provenance {
    Provenance::now(option_env!("CLAYMD_GIT_COMMIT").map(str::to_string), std::env::args().collect(), seeds, rayon::current_num_threads())
}

/// `claymd run`: start the run of `lc` in `dir` and drive it to its end (or an interrupt).
pub(crate) fn start_run(lc: &LoadedConfig, dir: &Path, force: bool, quiet: bool, watch: bool) -> Result<ExitCode, claymd::Error> {
    // before anything is written, so that a signal from now on leaves a checkpoint
    let flag = interrupt_flag();
    let c = &lc.config;
    let d = lc.start(dir, force, &provenance(lc.seeds()))?;
    for w in d.sim().model().warnings(&d.sim().system().species, d.sim().dt()) {
        eprintln!("warning: {w}");
    }
    if !quiet {
        eprintln!(
            "claymd {}: {} particles, {} pairs in the list, Δt = {} µs, {}, {} thread(s) → {}",
            env!("CARGO_PKG_VERSION"),
            d.sim().system().len(),
            d.sim().neighbor_list().pairs(),
            d.sim().dt(),
            // a staged run ends when its last target closes, usually long before its budgets
            if c.stage.is_empty() {
                format!("{} steps", d.total_steps())
            } else {
                format!("at most {} steps (the targets' budgets)", d.total_steps())
            },
            rayon::current_num_threads(),
            dir.display()
        );
    }
    drive(d, flag, dir, quiet, watch)
}

/// `claymd resume`: continue the run in `dir` from its checkpoint.
pub(crate) fn resume_run(dir: &Path, steps: Option<u64>, set: &[String], quiet: bool, watch: bool) -> Result<ExitCode, claymd::Error> {
    let flag = interrupt_flag();
    let d = claymd::config::resume(dir, steps, set)?;
    if !quiet {
        eprintln!("resuming {} at step {} of {}", dir.display(), d.sim().system().step, d.total_steps());
    }
    drive(d, flag, dir, quiet, watch)
}

fn real_main() -> Result<ExitCode, claymd::Error> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run { config, output, set, force, quiet, threads, watch_parent } => {
            let lc = match &config {
                Some(p) => LoadedConfig::from_file(p, &set)?,
                None => LoadedConfig::builtin(&set)?,
            };
            set_threads(threads.unwrap_or(lc.config.run.threads));
            let dir = output.unwrap_or_else(|| PathBuf::from("runs").join(&lc.name));
            start_run(&lc, &dir, force, quiet, watch_parent)
        }
        Command::Validate { config, set } => {
            let lc = LoadedConfig::from_file(&config, &set)?;
            // every check a run makes before its first step: the file, every stage override,
            // the particles (data file, lattice or branched run), the plan, overlaps
            let (plan, system) = lc.check()?;
            for w in plan.model.warnings(&system.species, plan.dt) {
                println!("warning: {w}");
            }
            println!("{}: valid ({} particles, {} stage target(s))", config.display(), system.len(), plan.targets.len());
            Ok(ExitCode::SUCCESS)
        }
        Command::Resume { dir, steps, set, quiet, threads, watch_parent } => {
            set_threads(threads.unwrap_or(0));
            resume_run(&dir, steps, &set, quiet, watch_parent)
        }
        Command::Bench(args) => bench::run(args),
        Command::Dlvo(args) => dlvo_cmd::dlvo(args),
        Command::Calibrate(args) => dlvo_cmd::calibrate_cmd(args),
        Command::CheckPotential(args) => potential_cmd::run(args),
        Command::Render(args) => render::run(args),
        Command::Init(args) => init::run(args),
        Command::Plot(args) => curves_plot::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Summary { dirs } => Ok(sweep::summary_cmd(&dirs)),
    }
}

fn main() -> ExitCode {
    match real_main() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The loop's time per phase, as LAMMPS prints its timing breakdown at the end of a run.
fn phase_line(p: &claymd::protocol::StepProfile) -> String {
    let total = p.total().max(1e-12);
    let parts: Vec<String> = p.phases().iter().map(|&(_, label, t)| format!("{label} {t:.1} s ({:.0} %)", 100.0 * t / total)).collect();
    format!("time per phase: {}; {} list rebuilds; {:.0} µs per step", parts.join(", "), p.rebuilds, 1e6 * total / p.steps as f64)
}
