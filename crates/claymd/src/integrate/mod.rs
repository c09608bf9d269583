//! Time integration: rigid-body velocity Verlet (translation + rotation) and damping.

pub mod fire;
pub mod langevin;
pub mod rigid_body;

pub use langevin::Langevin;
pub use rigid_body::{final_integrate, initial_integrate, Rotation};
