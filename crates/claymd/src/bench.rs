//! Benchmark systems shared by `claymd bench` and `cargo bench`.
//!
//! Gay-Berne discs (shape 2.0 2.0 0.2, ε = 1, σ = 0.2, ε_a = ε_b = 0.2, ε_c = 1, γ = υ = μ = 1,
//! r_c = 2.5, skin 0.3) on a simple-cubic lattice of spacing 2.05 µm with random orientations,
//! NVE with the Richardson integrator (as LAMMPS `fix nve/asphere`), Δt = 0.001 µs.

use crate::config::LoadedConfig;
use crate::protocol::Simulation;
use crate::Result;

/// Configuration text of the Gay-Berne disc benchmark for an n×n×n lattice.
pub fn gb_disc_config(n: usize) -> String {
    format!(
        r#"
[system.lattice]
n = [{n}, {n}, {n}]
spacing = 2.05
diameters = [2.0, 2.0, 0.2]
density = 2.6
seed = 12345
[interaction]
kind = "gay-berne"
gamma = 1.0
upsilon = 1.0
mu = 1.0
cutoff = 2.5
[[interaction.coeff]]
types = [1, 1]
epsilon = 1.0
sigma = 0.2
well_i = [0.2, 0.2, 1.0]
well_j = [0.2, 0.2, 1.0]
[integrator]
timestep = 0.001
rotation = "richardson"
[neighbor]
skin = 0.3
"#
    )
}

/// A set-up simulation of the Gay-Berne disc benchmark (n³ particles).
pub fn gb_disc(n: usize) -> Result<Simulation> {
    let lc = LoadedConfig::from_str(&gb_disc_config(n), "<bench>", std::path::Path::new("."), "bench", &[])?;
    let (plan, sys) = lc.prepare()?;
    let mut sim = Simulation::new(&plan, sys);
    sim.setup()?;
    Ok(sim)
}

/// Configuration text of the dense clay benchmark: `cols × cols` columns of `per_col`
/// platelets (2.0 × 2.0 × 0.2 µm), lateral spacing 2.05 µm, vertical spacing 0.25 µm
/// (void ratio ≈ 1.5), tilts ≤ 3°, adjacent columns shifted by half a spacing, pH 8 preset,
/// centre cut-off 2.25 µm, skin 0.1 µm, Δt = 1e-5 µs. Written as a data file by
/// [`clay_columns`]; `temperature` sets Gaussian velocities (K).
pub fn clay_config(temperature: f64) -> String {
    format!(
        r#"
[system]
data = "columns.data"
[system.velocity]
temperature = {temperature}
seed = 7
[interaction]
kind = "clay"
preset = "kaolinite-ph8"
[integrator]
timestep = 0.00001
[neighbor]
skin = 0.1
"#
    )
}

/// The column sample of the dense clay benchmark (see [`clay_config`]).
pub fn clay_columns(cols: usize, per_col: usize, seed: u64) -> crate::system::System {
    use crate::math::{DVec3, Quat};
    use crate::system::{Domain, Particles, Species, System};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let (dxy, dz) = (2.05, 0.25);
    let mut p = Particles::default();
    let mut id = 1;
    for i in 0..cols {
        for j in 0..cols {
            let shift = if (i + j) % 2 == 1 { 0.5 * dz } else { 0.0 };
            for k in 0..per_col {
                let x = DVec3::new((i as f64 + 0.5) * dxy, (j as f64 + 0.5) * dxy, (k as f64 + 0.5) * dz + shift);
                let phi: f64 = rng.gen::<f64>() * std::f64::consts::TAU;
                let tilt = rng.gen::<f64>() * 3f64.to_radians();
                let spin = rng.gen::<f64>() * std::f64::consts::TAU;
                let q = Quat::from_axis_angle(DVec3::new(phi.cos(), phi.sin(), 0.0), tilt) * Quat::from_axis_angle(DVec3::Z, spin);
                p.push(id, 0, x, q);
                id += 1;
            }
        }
    }
    let len = DVec3::new(cols as f64 * dxy, cols as f64 * dxy, per_col as f64 * dz);
    System {
        particles: p,
        species: vec![Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)],
        domain: Domain::new(DVec3::ZERO, len),
        step: 0,
        time: 0.0,
    }
}

/// A set-up simulation of the dense clay benchmark, with optional friction-free overrides.
pub fn clay_dense(cols: usize, per_col: usize, temperature: f64, overrides: &[String]) -> Result<Simulation> {
    clay_dense_ordered(cols, per_col, temperature, overrides, false)
}

/// [`clay_dense`] with the particles stored in a random order when `shuffle` is set (the same
/// sample, indices no longer following space): what the memory access of an aged sample,
/// whose particles have moved away from their lattice neighbours, costs.
pub fn clay_dense_ordered(cols: usize, per_col: usize, temperature: f64, overrides: &[String], shuffle: bool) -> Result<Simulation> {
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("claymd-bench-{}-{call}-{cols}-{per_col}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| crate::Error::io(&dir, e))?;
    let mut sys = clay_columns(cols, per_col, 99);
    if shuffle {
        use rand::seq::SliceRandom;
        use rand::SeedableRng;
        let mut order: Vec<usize> = (0..sys.len()).collect();
        order.shuffle(&mut rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5));
        let p = &sys.particles;
        let mut q = crate::system::Particles::default();
        for &k in &order {
            q.push(p.id[k], p.kind[k], p.x[k], p.q[k]);
        }
        sys.particles = q;
    }
    let data = dir.join("columns.data");
    crate::io::write_atomic(&data, crate::io::lammps_data::write(&sys, "claymd dense clay benchmark").as_bytes())?;
    let lc = LoadedConfig::from_str(&clay_config(temperature), "<clay bench>", &dir, "clay-bench", overrides)?;
    let (plan, sys) = lc.prepare()?;
    let _ = std::fs::remove_dir_all(&dir);
    let mut sim = Simulation::new(&plan, sys);
    sim.setup()?;
    Ok(sim)
}

/// The column layout of the dense clay benchmark closest to `n` platelets: `cols × cols`
/// columns of `per_col` (42 per column as in the 10,752 case; at least 3 × 3 columns and
/// 20 per column, so that every box length exceeds twice the list cut-off).
pub fn clay_layout(n: usize) -> (usize, usize) {
    let cols = ((n as f64 / 42.0).sqrt().round() as usize).max(3);
    let per_col = ((n as f64 / (cols * cols) as f64).round() as usize).max(20);
    (cols, per_col)
}

/// The Gay-Berne lattice edge closest to `n` particles (N = side³, at least 3).
pub fn gb_side(n: usize) -> usize {
    ((n as f64).cbrt().round() as usize).max(3)
}

/// A set-up simulation of the last saved state of the run in `dir` (its checkpoint), for
/// timing steps on a loaded sample as the run has it rather than on the benchmark columns:
/// the run's own configuration (interaction, friction, integrator, thermostat, neighbour
/// list) with `overrides` applied, its stages left out, its springs starting afresh. The
/// sample of a FIRE run is at rest, so the steps cost what its force evaluations cost.
pub fn from_run(dir: &std::path::Path, overrides: &[String]) -> Result<Simulation> {
    use crate::protocol::{files, RunState};
    let path = dir.join(files::CHECKPOINT);
    if !path.is_file() {
        return Err(crate::Error::Protocol(format!("{}: no run there (no {})", dir.display(), files::CHECKPOINT)));
    }
    let saved = RunState::read(&path)?;
    let mut lc = LoadedConfig::from_str(&saved.config_toml, &path.display().to_string(), dir, "bench", overrides)?;
    lc.config.stage.clear();
    let mut sys = saved.system;
    (sys.step, sys.time) = (0, 0.0);
    let plan = lc.plan(&sys)?;
    let mut sim = Simulation::new(&plan, sys);
    sim.setup()?;
    Ok(sim)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_match_the_documented_cases() {
        assert_eq!(clay_layout(288), (3, 32));
        assert_eq!(clay_layout(1000), (5, 40));
        assert_eq!(clay_layout(10_648), (16, 42));
        assert_eq!(clay_layout(1_000_000), (154, 42));
        assert_eq!(gb_side(1000), 10);
        assert_eq!(gb_side(10_648), 22);
        assert_eq!(gb_side(1_000_000), 100);
    }
}
