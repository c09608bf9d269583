//! `claymd bench`: particle-steps per second of the Gay-Berne disc benchmark and of the dense
//! clay column sample.

use claymd::bench::{clay_dense, gb_disc};
use claymd::protocol::Simulation;
use std::process::ExitCode;

/// Arguments of `claymd bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// print one JSON object per line per case
    #[arg(long)]
    json: bool,
    /// timed steps per case (after 20 warm-up steps)
    #[arg(long, default_value_t = 200)]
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
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Case {
    /// Gay-Berne discs on a lattice (N = n³ for each of --sizes)
    GayBerne,
    /// dense clay columns, pH 8 (N = 1,000 and 10,752)
    Clay,
    /// both
    All,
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
    if a.case != Case::Clay {
        for &n in &a.sizes {
            for &t in &a.threads {
                measure(&a, "gay-berne-discs-nve", t, || gb_disc(n))?;
            }
        }
    }
    if a.case != Case::GayBerne {
        for &(cols, per_col) in &[(5usize, 40usize), (16, 42)] {
            for &t in &a.threads {
                measure(&a, "clay-columns-ph8", t, || clay_dense(cols, per_col, 300.0, &a.set))?;
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn measure(
    a: &BenchArgs,
    name: &str,
    threads: usize,
    make: impl FnOnce() -> Result<Simulation, claymd::Error> + Send,
) -> Result<(), claymd::Error> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    let (np, wall, evaluated, screened, listed, builds) = pool.install(|| -> Result<_, claymd::Error> {
        let mut sim = make()?;
        for _ in 0..20 {
            sim.step()?;
        }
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
        let t0 = std::time::Instant::now();
        for _ in 0..a.steps {
            sim.step()?;
        }
        let wall = t0.elapsed().as_secs_f64();
        let n = sim.system().len() as f64;
        Ok((
            sim.system().len(),
            wall,
            sim.last().interacting as f64 / n,
            screened as f64 / n,
            sim.neighbor_list().pairs() as f64 / n,
            sim.neighbor_list().builds - builds0,
        ))
    })?;
    let rate = (np as f64 * a.steps as f64) / wall;
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "name": name,
                "particles": np,
                "threads": threads,
                "steps": a.steps,
                "wall_s": wall,
                "particle_steps_per_s": rate,
                "pairs_per_particle": evaluated,
                "screened_pairs_per_particle": screened,
                "listed_pairs_per_particle": listed,
                "neighbor_builds": builds,
            })
        );
    } else {
        println!(
            "{name:<20} N={np:>6}  threads={threads}  steps={}  wall={wall:.3} s  {rate:.3e} particle-steps/s  pairs/particle: {evaluated:.2} interacting, {screened:.2} in centre cut-off, {listed:.2} listed; {builds} rebuilds",
            a.steps
        );
    }
    Ok(())
}
