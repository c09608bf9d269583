//! Internal units: LAMMPS `units micro` (docs/model.md#units-and-constants).
//!
//! length µm, mass pg, time µs, energy pg·µm²/µs² = 1e-15 J, force 1e-9 N,
//! pressure 1 kPa, stiffness 1e-3 N/m, velocity m/s, density pg/µm³ = 1000 kg/m³.

/// Boltzmann constant in energy units per kelvin (CODATA 2018 value 1.380649e-23 J/K).
///
/// LAMMPS `units micro` uses 1.3806504e-8 (CODATA 2006): temperatures differ by 3e-7
/// relative when compared with LAMMPS output.
pub const KB: f64 = 1.380649e-8;

/// One internal energy unit in joules.
pub const ENERGY_J: f64 = 1e-15;
/// One internal length unit in metres.
pub const LENGTH_M: f64 = 1e-6;
/// One internal force unit in newtons.
pub const FORCE_N: f64 = 1e-9;
/// One internal pressure unit in pascals.
pub const PRESSURE_PA: f64 = 1e3;
/// One internal stiffness unit in N/m.
pub const STIFFNESS_N_PER_M: f64 = 1e-3;

/// Thermal energy k_B T in internal units.
pub fn kt(temperature_k: f64) -> f64 {
    KB * temperature_k
}
