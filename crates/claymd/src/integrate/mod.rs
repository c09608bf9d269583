//! Time integration: rigid-body velocity Verlet (translation + rotation) and damping.

pub mod fire;
pub mod langevin;
pub mod local;
pub mod rigid_body;

pub use langevin::Langevin;
pub use local::LocalDamping;

/// The damping or thermostat of a run (`[thermostat]`).
#[derive(Clone, Debug, PartialEq)]
pub enum Damping {
    /// Langevin drag (and random force)
    Langevin(Langevin),
    /// Cundall's local damping
    Local(LocalDamping),
}
pub use rigid_body::{final_integrate, initial_integrate, Rotation};
