//! claymd: particle-scale molecular dynamics of clay platelets.
//!
//! Rigid ellipsoids interacting through Gay-Berne-type pair potentials, integrated with
//! rigid-body velocity Verlet in LAMMPS `units micro` (µm, pg, µs). See the README and
//! `docs/` for the user guide, and the physics specification for the equations.

pub mod analysis;
pub mod bench;
pub mod config;
pub mod control;
pub mod dlvo;
pub mod error;
pub mod integrate;
pub mod interaction;
pub mod io;
pub mod math;
pub mod neighbor;
pub mod protocol;
pub mod system;
pub mod units;

pub use error::{Error, Result};

/// The smallest number of particles a parallel per-particle pass gives one task: a pass over
/// fewer runs on the calling thread. Small samples (a few hundred platelets) then pay no
/// fork–join and wake-up per pass, while 10⁴ platelets still make about 20 tasks. Results do
/// not depend on it (each particle's update is independent; sums are chunked in fixed order).
pub(crate) const PARTICLES_PER_TASK: usize = 128;
