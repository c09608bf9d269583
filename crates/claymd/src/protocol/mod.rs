//! Protocols: sample preparation and the run loop.

pub mod prepare;
pub mod runner;
