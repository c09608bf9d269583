//! The three-term radial (gap) function of one domain pair with its quadratic core
//! ([model: radial functions](../../../../docs/model.md#radial-functions)).

use serde::{Deserialize, Serialize};

/// Parameters of one domain pair's radial function, named as the reference code's
/// `pair_coeff` (`gammasb sigma cfa cfb cfc h_th a_q b_q c_q`): µm and 1e-15 J.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RadialParams {
    /// γ_sb: offset δ = γ_sb σ
    pub gamma_sb: f64,
    /// σ (µm)
    pub sigma: f64,
    /// C12 (1e-15 J)
    pub c12: f64,
    /// C6 (1e-15 J)
    pub c6: f64,
    /// C3 (1e-15 J)
    pub c3: f64,
    /// start of the quadratic core (µm)
    pub h_th: f64,
    /// core a_q (1e-15 J/µm²)
    pub a_q: f64,
    /// core b_q (1e-15 J/µm)
    pub b_q: f64,
    /// core c_q (1e-15 J)
    pub c_q: f64,
}

impl RadialParams {
    /// U(h) and dU/dh (1e-15 J, 1e-15 J/µm) at gap h (µm): C12ϱ¹² − C6ϱ⁶ + C3ϱ³,
    /// ϱ = σ/(h + γσ), or a_q h² + b_q h + c_q below h_th (docs/model.md#radial-functions).
    #[inline(always)]
    pub fn eval(&self, h: f64) -> (f64, f64) {
        if h < self.h_th {
            return (self.a_q * h * h + self.b_q * h + self.c_q, 2.0 * self.a_q * h + self.b_q);
        }
        let rho = self.sigma / (h + self.gamma_sb * self.sigma);
        let r3 = rho * rho * rho;
        let r6 = r3 * r3;
        let r12 = r6 * r6;
        let u = self.c12 * r12 - self.c6 * r6 + self.c3 * r3;
        let du = -(12.0 * self.c12 * r12 - 6.0 * self.c6 * r6 + 3.0 * self.c3 * r3) * rho / self.sigma;
        (u, du)
    }

    /// Core stiffness 2 a_q in N/m.
    pub fn core_stiffness_n_per_m(&self) -> f64 {
        2.0 * self.a_q * crate::units::STIFFNESS_N_PER_M
    }
}
