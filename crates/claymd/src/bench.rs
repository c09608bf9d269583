//! Benchmark systems shared by `claymd bench` and `cargo bench`.
//!
//! Gay-Berne discs (shape 2.0 2.0 0.2, ε = 1, σ = 0.2, ε_a = ε_b = 0.2, ε_c = 1, γ = υ = μ = 1,
//! r_c = 2.5, skin 0.3) on a simple-cubic lattice of spacing 2.05 µm with random orientations,
//! NVE with the Richardson integrator (as LAMMPS `fix nve/asphere`), Δt = 0.001 µs.

use crate::io::config::LoadedConfig;
use crate::protocol::runner::{initial_system, Simulation};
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
    let sys = initial_system(&lc)?;
    let mut sim = Simulation::new(&lc.config, sys)?;
    sim.setup()?;
    Ok(sim)
}
