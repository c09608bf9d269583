//! DLVO theory for kaolinite platelets (docs/model.md#dlvo-theory): electrolyte and Debye length, surface
//! potentials per domain and pH, interaction energies per unit area (double layer, van der
//! Waals, Born) and pair energies in the three reference geometries face–face, edge–face and
//! edge–edge, with their extrema (primary minimum, barrier, secondary minimum).
//!
//! This module works in SI units (m, J, V) and reports h in nm and U in kT where noted.

pub mod calibrate;
pub mod energy;
pub mod surfaces;

pub use energy::{DlvoModel, EdlModel, Extrema, Geometry};
pub use surfaces::{Domain, DomainPair, SurfacePotentials};

/// Elementary charge (C), CODATA 2018.
pub const E_CHARGE: f64 = 1.602176634e-19;
/// Avogadro constant (1/mol).
pub const N_A: f64 = 6.02214076e23;
/// Vacuum permittivity (F/m).
pub const EPS0: f64 = 8.8541878128e-12;
/// Boltzmann constant (J/K).
pub const KB_SI: f64 = 1.380649e-23;

/// A 1:1 (z = 1) electrolyte in water.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Electrolyte {
    /// salt concentration (mol/L)
    pub concentration_molar: f64,
    /// temperature (K)
    pub temperature: f64,
    /// relative permittivity of the solvent
    pub epsilon_r: f64,
}

impl Default for Electrolyte {
    /// docs/model.md#dlvo-theory: 1 mM, 300 K, ε_r = 78.5.
    fn default() -> Self {
        Electrolyte { concentration_molar: 1e-3, temperature: 300.0, epsilon_r: 78.5 }
    }
}

impl Electrolyte {
    /// Thermal energy kT (J).
    pub fn kt(&self) -> f64 {
        KB_SI * self.temperature
    }
    /// Ion number density of each sign, n∞ = 1000 N_A c (1/m³).
    pub fn n_inf(&self) -> f64 {
        1000.0 * N_A * self.concentration_molar
    }
    /// Inverse Debye length κ = [2 n∞ e² / (ε_r ε0 kT)]^(1/2) (1/m).
    pub fn kappa(&self) -> f64 {
        (2.0 * self.n_inf() * E_CHARGE * E_CHARGE / (self.epsilon_r * EPS0 * self.kt())).sqrt()
    }
    /// Debye length λ_D = 1/κ (m).
    pub fn debye_length(&self) -> f64 {
        1.0 / self.kappa()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn debye_lengths_match_spec() {
        // docs/model.md#dlvo-theory: 30.52 nm (0.1 mM), 9.650 nm (1 mM), 3.051 nm (10 mM), 0.965 nm (100 mM)
        for (c, l) in [(1e-4, 30.52), (1e-3, 9.650), (1e-2, 3.051), (1e-1, 0.965)] {
            let e = Electrolyte { concentration_molar: c, ..Default::default() };
            let nm = e.debye_length() * 1e9;
            assert!((nm - l).abs() / l < 5e-4, "{c} M: {nm} nm vs {l}");
        }
        // 64 n∞ kT = 1.5964e5 Pa at 1 mM
        let e = Electrolyte::default();
        assert!((64.0 * e.n_inf() * e.kt() - 1.5964e5).abs() < 20.0);
    }
}
