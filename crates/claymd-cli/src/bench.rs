//! `claymd bench`: particle-steps per second of the Gay-Berne disc benchmark.

use claymd::bench::gb_disc;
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
    /// lattice edges n (N = n³); 10 → 1,000 and 22 → 10,648 particles
    #[arg(long, value_delimiter = ',', default_values_t = vec![10usize, 22])]
    sizes: Vec<usize>,
    /// thread counts to measure
    #[arg(long, value_delimiter = ',', default_values_t = vec![1usize, 2])]
    threads: Vec<usize>,
    /// write the benchmark start configurations as LAMMPS data files into this folder
    #[arg(long)]
    write_data: Option<std::path::PathBuf>,
}

pub fn run(a: BenchArgs) -> Result<ExitCode, claymd::Error> {
    if let Some(dir) = &a.write_data {
        std::fs::create_dir_all(dir).map_err(|e| claymd::Error::io(dir, e))?;
        for &n in &a.sizes {
            let sim = gb_disc(n)?;
            let p = dir.join(format!("gb_disc_{}.data", n * n * n));
            claymd::io::write_atomic(&p, claymd::io::lammps_data::write(&sim.system, "claymd Gay-Berne disc benchmark").as_bytes())?;
            eprintln!("wrote {}", p.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    for &n in &a.sizes {
        for &t in &a.threads {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build().expect("thread pool");
            let r = pool.install(|| -> Result<_, claymd::Error> {
                let mut sim = gb_disc(n)?;
                for _ in 0..20 {
                    sim.step()?;
                }
                let builds0 = sim.nl.builds;
                let t0 = std::time::Instant::now();
                for _ in 0..a.steps {
                    sim.step()?;
                }
                let wall = t0.elapsed().as_secs_f64();
                Ok((
                    sim.system.len(),
                    wall,
                    sim.last.interacting as f64 / sim.system.len() as f64,
                    sim.nl.pairs() as f64 / sim.system.len() as f64,
                    sim.nl.builds - builds0,
                ))
            })?;
            let (np, wall, ppp, listed, builds) = r;
            let rate = (np as f64 * a.steps as f64) / wall;
            if a.json {
                println!(
                    "{}",
                    serde_json::json!({
                        "name": "gay-berne-discs-nve",
                        "particles": np,
                        "threads": t,
                        "steps": a.steps,
                        "wall_s": wall,
                        "particle_steps_per_s": rate,
                        "pairs_per_particle": ppp,
                        "listed_pairs_per_particle": listed,
                        "neighbor_builds": builds,
                    })
                );
            } else {
                println!(
                    "gay-berne-discs-nve  N={np:>6}  threads={t}  steps={}  wall={wall:.3} s  {rate:.3e} particle-steps/s  {ppp:.2} pairs/particle in cut-off ({listed:.2} listed), {builds} rebuilds",
                    a.steps
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
