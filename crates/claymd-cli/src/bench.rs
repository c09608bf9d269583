//! `claymd bench`: particle-steps per second of the Gay-Berne disc benchmark and of the dense
//! clay column sample, with the memory, the neighbour build time and (with `--profile`) the
//! time per phase of a step.

use claymd::bench::{clay_dense_ordered, clay_layout, from_run, gb_disc, gb_side};
use claymd::protocol::Simulation;
use std::process::ExitCode;

/// Arguments of `claymd bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// print one JSON object per line per case
    #[arg(long)]
    json: bool,
    /// timed steps per case (after 20 warm-up steps)
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..))]
    steps: u64,
    /// Gay-Berne lattice edges n (N = n³); 10 → 1,000 and 22 → 10,648 particles
    #[arg(long, value_delimiter = ',', default_values_t = vec![10usize, 22])]
    sizes: Vec<usize>,
    /// thread counts to measure
    #[arg(long, value_delimiter = ',', default_values_t = vec![1usize, 2])]
    threads: Vec<usize>,
    /// write the Gay-Berne start configurations as LAMMPS data files into this folder
    #[arg(long)]
    write_data: Option<std::path::PathBuf>,
    /// which benchmark
    #[arg(long, value_enum, default_value_t = Case::All)]
    case: Case,
    /// --set overrides for the clay case (e.g. interaction.forces=reference)
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    set: Vec<String>,
    /// sample sizes in platelets for both cases, instead of --sizes and the two clay columns
    /// (each rounded to the nearest layout: n³ lattice, cols² × per-column columns);
    /// e.g. 288,1000,10648,100000,1000000
    #[arg(long, value_delimiter = ',')]
    particles: Vec<usize>,
    /// clay case: store the particles in a random order (the same sample), to see what an
    /// aged sample's scattered memory access costs
    #[arg(long)]
    shuffle: bool,
    /// `--case run`: the run folder whose last saved state is timed (its own configuration,
    /// stages left out; `--set` applies to it)
    #[arg(long, value_name = "DIR")]
    from: Option<std::path::PathBuf>,
    /// time each phase of a step (integration, box, neighbour list, sites, pair loop, gather,
    /// rest of the forces, checks) and print the split
    #[arg(long)]
    profile: bool,
    /// clay and run cases: time a second copy of the case with these overrides added to
    /// --set (e.g. friction.mu=0.5), stepped in turn with the first in blocks of --block
    /// steps, and print the cost of the overrides. The machine's speed drifts over seconds;
    /// alternating blocks see the same drift, so their ratio keeps only the cost
    #[arg(long = "paired-set", value_name = "KEY.PATH=VALUE")]
    paired_set: Vec<String>,
    /// steps per block with --paired-set
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..))]
    block: u64,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Case {
    /// Gay-Berne discs on a lattice (N = n³ for each of --sizes)
    GayBerne,
    /// dense clay columns, pH 8 (N = 1,000 and 10,752)
    Clay,
    /// both
    All,
    /// the last saved state of a run (`--from DIR`, e.g. the built-in default's end state)
    Run,
}

pub fn run(a: BenchArgs) -> Result<ExitCode, claymd::Error> {
    if let Some(dir) = &a.write_data {
        std::fs::create_dir_all(dir).map_err(|e| claymd::Error::io(dir, e))?;
        for &n in &a.sizes {
            let sim = gb_disc(n)?;
            let p = dir.join(format!("gb_disc_{}.data", n * n * n));
            claymd::io::write_atomic(&p, claymd::io::lammps_data::write(sim.system(), "claymd Gay-Berne disc benchmark").as_bytes())?;
            eprintln!("wrote {}", p.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    if a.case == Case::Run {
        let Some(dir) = &a.from else {
            return Err(claymd::Error::Protocol("bench --case run needs --from DIR (a run folder with a checkpoint)".into()));
        };
        for &t in &a.threads {
            if a.paired_set.is_empty() {
                measure(&a, "run", t, || from_run(dir, &a.set))?;
            } else {
                measure_paired(&a, "run", t, |b| from_run(dir, &b))?;
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    if a.from.is_some() {
        return Err(claymd::Error::Protocol("--from is for --case run".into()));
    }
    let (sides, columns): (Vec<usize>, Vec<(usize, usize)>) = if a.particles.is_empty() {
        (a.sizes.clone(), vec![(5, 40), (16, 42)])
    } else {
        (a.particles.iter().map(|&n| gb_side(n)).collect(), a.particles.iter().map(|&n| clay_layout(n)).collect())
    };
    if !a.paired_set.is_empty() && a.case != Case::Clay {
        return Err(claymd::Error::Protocol("--paired-set is for --case clay and --case run".into()));
    }
    if a.case != Case::Clay {
        for &n in &sides {
            for &t in &a.threads {
                measure(&a, "gay-berne-discs-nve", t, || gb_disc(n))?;
            }
        }
    }
    if a.case != Case::GayBerne {
        for &(cols, per_col) in &columns {
            for &t in &a.threads {
                if a.paired_set.is_empty() {
                    measure(&a, "clay-columns-ph8", t, || clay_dense_ordered(cols, per_col, 300.0, &a.set, a.shuffle))?;
                } else {
                    measure_paired(&a, "clay-columns-ph8", t, |b| clay_dense_ordered(cols, per_col, 300.0, &b, a.shuffle))?;
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Resident and peak resident memory of this process (bytes), from /proc/self/status
/// (Linux; `None` elsewhere).
fn memory() -> Option<(u64, u64)> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb = |key: &str| -> Option<u64> { s.lines().find(|l| l.starts_with(key))?.split_whitespace().nth(1)?.parse().ok() };
    Some((kb("VmRSS:")? * 1024, kb("VmHWM:")? * 1024))
}

fn measure(
    a: &BenchArgs,
    name: &str,
    threads: usize,
    make: impl FnOnce() -> Result<Simulation, claymd::Error> + Send,
) -> Result<(), claymd::Error> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    let m = pool.install(|| -> Result<Measured, claymd::Error> {
        let t_setup = std::time::Instant::now();
        let mut sim = make()?;
        let setup_s = t_setup.elapsed().as_secs_f64();
        for _ in 0..20 {
            sim.step()?;
        }
        // one rebuild, timed (the contact history is carried over as in a run)
        let t_build = std::time::Instant::now();
        sim.rebuild_now()?;
        let build_s = t_build.elapsed().as_secs_f64();
        let builds0 = sim.neighbor_list().builds;
        // pairs inside the centre cut-off (screened) at the start of the timed steps
        let rc2 = sim.model().cutoff().powi(2);
        let p = &sim.system().particles;
        let screened = (0..sim.neighbor_list().pairs())
            .filter(|&k| {
                let (i, j) = (sim.neighbor_list().first[k] as usize, sim.neighbor_list().partner[k] as usize);
                sim.system().domain.minimum_image(p.x[j] - p.x[i]).length_squared() < rc2
            })
            .count();
        if a.profile {
            sim.enable_profile();
        }
        let t0 = std::time::Instant::now();
        for _ in 0..a.steps {
            sim.step()?;
        }
        let wall = t0.elapsed().as_secs_f64();
        let profile = sim.take_profile();
        let n = sim.system().len() as f64;
        Ok(Measured {
            np: sim.system().len(),
            wall,
            setup_s,
            build_s,
            evaluated: sim.last().interacting as f64 / n,
            screened: screened as f64 / n,
            listed: sim.neighbor_list().pairs() as f64 / n,
            builds: sim.neighbor_list().builds - builds0,
            memory: memory(),
            profile,
        })
    })?;
    let Measured { np, wall, setup_s, build_s, evaluated, screened, listed, builds, memory, profile } = m;
    let rate = (np as f64 * a.steps as f64) / wall;
    let per_step_us = |t: f64| 1e6 * t / a.steps as f64;
    let phases = profile.map(|p| {
        let mut m: serde_json::Map<String, serde_json::Value> =
            p.phases().iter().map(|&(key, _, t)| (format!("{key}_us"), serde_json::json!(per_step_us(t)))).collect();
        m.insert("rebuilds".into(), serde_json::json!(p.rebuilds));
        serde_json::Value::Object(m)
    });
    if a.json {
        let fields = serde_json::json!({
            "wall_s": wall,
            "particle_steps_per_s": rate,
            "ns_per_particle_step": 1e9 / rate,
            "pairs_per_particle": evaluated,
            "screened_pairs_per_particle": screened,
            "listed_pairs_per_particle": listed,
            "neighbor_builds": builds,
            "neighbor_build_s": build_s,
            "setup_s": setup_s,
            "rss_bytes": memory.map(|m| m.0),
            "peak_rss_bytes": memory.map(|m| m.1),
            "phases_per_step": phases,
        });
        out(with_case(name, np, threads, a.steps, fields));
    } else {
        out(format!(
            "{name:<20} N={np:>7}  threads={threads}  steps={}  wall={wall:.3} s  {rate:.3e} particle-steps/s  pairs/particle: {evaluated:.2} interacting, {screened:.2} in centre cut-off, {listed:.2} listed; {builds} rebuilds; one build {:.2} ms{}",
            a.steps,
            1e3 * build_s,
            memory.map(|m| format!("; memory {:.1} MiB (peak {:.1} MiB)", m.0 as f64 / 1048576.0, m.1 as f64 / 1048576.0)).unwrap_or_default()
        ));
        if let Some(p) = profile {
            let total = p.total();
            let share = |t: f64| if total > 0.0 { 100.0 * t / total } else { 0.0 };
            let parts: Vec<String> =
                p.phases().iter().map(|&(_, label, t)| format!("{label} {:.1} ({:.0})", per_step_us(t), share(t))).collect();
            out(format!("  per step (µs, %): {}; {} rebuilds", parts.join(", "), p.rebuilds));
        }
    }
    Ok(())
}

/// `--paired-set`: the case built twice, with `--set` (A) and with `--set` and `--paired-set`
/// (B), warmed up, then stepped in turn, `--block` steps of A and `--block` steps of B, until
/// each has done `--steps`. Prints both rates, the cost B/A − 1 from the total times, and the
/// median and quartiles of the cost over the block pairs.
fn measure_paired(
    a: &BenchArgs,
    name: &str,
    threads: usize,
    make: impl Fn(Vec<String>) -> Result<Simulation, claymd::Error> + Send + Sync,
) -> Result<(), claymd::Error> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    let (np, ta, tb, mut costs) = pool.install(|| -> Result<(usize, f64, f64, Vec<f64>), claymd::Error> {
        let mut sa = make(a.set.clone())?;
        let mut sb = make(a.set.iter().chain(&a.paired_set).cloned().collect())?;
        for _ in 0..20 {
            sa.step()?;
            sb.step()?;
        }
        let (mut ta, mut tb, mut costs) = (0.0, 0.0, Vec::new());
        let mut done = 0;
        while done < a.steps {
            let k = a.block.min(a.steps - done);
            let time = |sim: &mut Simulation| -> Result<f64, claymd::Error> {
                let t0 = std::time::Instant::now();
                for _ in 0..k {
                    sim.step()?;
                }
                Ok(t0.elapsed().as_secs_f64())
            };
            let (da, db) = (time(&mut sa)?, time(&mut sb)?);
            ta += da;
            tb += db;
            costs.push(db / da - 1.0);
            done += k;
        }
        Ok((sa.system().len(), ta, tb, costs))
    })?;
    costs.sort_by(f64::total_cmp);
    let q = |f: f64| costs[((costs.len() - 1) as f64 * f).round() as usize];
    let rate = |t: f64| np as f64 * a.steps as f64 / t;
    let pct = |c: f64| format!("{:+.1} %", 100.0 * c);
    if a.json {
        let fields = serde_json::json!({
            "block": a.block,
            "paired_set": a.paired_set,
            "particle_steps_per_s": rate(ta),
            "paired_particle_steps_per_s": rate(tb),
            "cost": tb / ta - 1.0,
            "cost_block_median": q(0.5),
            "cost_block_quartiles": [q(0.25), q(0.75)],
        });
        out(with_case(name, np, threads, a.steps, fields));
    } else {
        out(format!(
            "{name:<20} N={np:>7}  threads={threads}  steps={} in blocks of {}: {:.3e} particle-steps/s, with {} {:.3e}; cost {} (block pairs: median {}, quartiles {} … {})",
            a.steps,
            a.block,
            rate(ta),
            a.paired_set.join(" "),
            rate(tb),
            pct(tb / ta - 1.0),
            pct(q(0.5)),
            pct(q(0.25)),
            pct(q(0.75)),
        ));
    }
    Ok(())
}

/// One JSON line of a measured case: its name, size, threads and steps, then `fields`.
fn with_case(name: &str, np: usize, threads: usize, steps: u64, fields: serde_json::Value) -> String {
    let mut m = serde_json::Map::new();
    m.insert("name".into(), name.into());
    m.insert("particles".into(), np.into());
    m.insert("threads".into(), threads.into());
    m.insert("steps".into(), steps.into());
    if let serde_json::Value::Object(f) = fields {
        m.extend(f);
    }
    serde_json::Value::Object(m).to_string()
}

/// Print one line of results. A reader that closed the pipe (`claymd bench --json | head -1`)
/// ends the benchmark quietly, as SIGPIPE would end a C program, instead of a panic.
fn out(line: String) {
    use std::io::Write;
    if let Err(e) = writeln!(std::io::stdout().lock(), "{line}") {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing the results to stdout: {e}");
        std::process::exit(1);
    }
}

/// What one measured case left.
struct Measured {
    np: usize,
    wall: f64,
    setup_s: f64,
    build_s: f64,
    evaluated: f64,
    screened: f64,
    listed: f64,
    builds: u64,
    memory: Option<(u64, u64)>,
    profile: Option<claymd::protocol::StepProfile>,
}
