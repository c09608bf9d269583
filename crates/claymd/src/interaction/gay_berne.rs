//! The Gay-Berne potential for biaxial ellipsoids with LAMMPS `pair_style gayberne` semantics
//! (docs/model.md#berne-pechukas-geometry, §2.4, §2.10; Berardi, Fava & Zannoni; Brown et al., "pair_gayberne_extra").
//!
//! U = U_r(h) η₁₂ χ₁₂ with
//! * U_r = 4ε(ϱ¹² − ϱ⁶), ϱ = σ/(h + γσ), h = r − σ₁₂, σ₁₂ = [½ r̂ᵀ G⁻¹ r̂]^(−1/2),
//!   G = A₁ᵀS₁²A₁ + A₂ᵀS₂²A₂ (S = radii);
//! * η₁₂ = [2 s₁ s₂ / det G]^(υ/2), s = (ab + c²)√(ab);
//! * χ₁₂ = [2 r̂ᵀ B⁻¹ r̂]^μ, B = A₁ᵀE₁A₁ + A₂ᵀE₂A₂, E = diag(ε_a^(−1/μ), ε_b^(−1/μ), ε_c^(−1/μ)).
//!
//! Forces and torques are the exact analytic derivatives (docs/model.md#forces-and-torques with frozen weights), so
//! F = −∇U; they agree with LAMMPS to round-off. Energies are not shifted at the cut-off
//! (LAMMPS default `pair_modify shift no`).

use super::geometry::BpGeometry;
use super::{PairInteraction, PairTerms};
use crate::error::{Error, Result};
use crate::math::{DVec3, Quat, Sym3};

/// Per-type-pair coefficients, as `pair_coeff I J ε σ` (cut-off from the pair style).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GbPairCoeff {
    /// well depth prefactor ε (energy)
    pub epsilon: f64,
    /// length σ (µm)
    pub sigma: f64,
}

/// Per-type shape and relative well depths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GbType {
    /// semi-axes (µm)
    pub radii: DVec3,
    /// relative well depths (ε_a, ε_b, ε_c)
    pub wells: DVec3,
}

/// Gay-Berne interaction table for `ntypes` particle types.
#[derive(Clone, Debug)]
pub struct GayBerne {
    gamma: f64,
    upsilon: f64,
    mu: f64,
    cutoff: f64,
    cutsq: f64,
    ntypes: usize,
    coeff: Vec<GbPairCoeff>,
    shape2: Vec<DVec3>,
    lshape: Vec<f64>,
    well: Vec<DVec3>,
}

/// Rotated shape and well matrices of one particle: G_k = A_kᵀS_k²A_k, B_k = A_kᵀE_kA_k.
#[derive(Clone, Copy, Debug, Default)]
pub struct GbSite {
    /// shape matrix G_k (µm²)
    pub g: Sym3,
    /// well matrix B_k
    pub b: Sym3,
}

impl GayBerne {
    /// A Gay-Berne table: `pair_style gayberne gamma upsilon mu cutoff`, per-type shapes and
    /// wells, and a full symmetric `ntypes × ntypes` table of (ε, σ).
    pub fn new(gamma: f64, upsilon: f64, mu: f64, cutoff: f64, types: &[GbType], coeff: Vec<GbPairCoeff>) -> Result<Self> {
        let ntypes = types.len();
        if coeff.len() != ntypes * ntypes {
            return Err(Error::Unsupported(format!("Gay-Berne needs {} pair coefficients, got {}", ntypes * ntypes, coeff.len())));
        }
        for (t, ty) in types.iter().enumerate() {
            let r = ty.radii;
            if r.x == r.y && r.y == r.z {
                return Err(Error::Unsupported(format!(
                    "type {} is a sphere (all radii {}); LAMMPS evaluates spheres with separate \
                     Lennard-Jones branches that claymd does not implement: use a non-spherical shape",
                    t + 1,
                    r.x
                )));
            }
        }
        Ok(GayBerne::new_general(gamma, upsilon, mu, cutoff, types, coeff))
    }

    /// Same as [`GayBerne::new`] but accepting spheres: the general ellipsoid formula, not
    /// LAMMPS's separate sphere branch (used for the analytic sphere-limit test).
    pub fn new_general(gamma: f64, upsilon: f64, mu: f64, cutoff: f64, types: &[GbType], coeff: Vec<GbPairCoeff>) -> Self {
        let ntypes = types.len();
        assert_eq!(coeff.len(), ntypes * ntypes, "full symmetric coefficient table");
        GayBerne {
            gamma,
            upsilon,
            mu,
            cutoff,
            cutsq: cutoff * cutoff,
            ntypes,
            coeff,
            shape2: types.iter().map(|t| t.radii * t.radii).collect(),
            lshape: types.iter().map(|t| (t.radii.x * t.radii.y + t.radii.z * t.radii.z) * (t.radii.x * t.radii.y).sqrt()).collect(),
            well: types
                .iter()
                .map(|t| DVec3::new(t.wells.x.powf(-1.0 / mu), t.wells.y.powf(-1.0 / mu), t.wells.z.powf(-1.0 / mu)))
                .collect(),
        }
    }

    /// Full evaluation of one pair (no cut-off test).
    #[inline(always)]
    pub fn evaluate(&self, ki: u32, kj: u32, si: &GbSite, sj: &GbSite, r: DVec3) -> PairTerms {
        let c = self.coeff[ki as usize * self.ntypes + kj as usize];
        // distance of closest approach
        let BpGeometry { rsq, r: _, rinv, rhat, ginv, det_g, kappa, sigma12 } = BpGeometry::new(&si.g, &sj.g, r);
        let h = rsq.sqrt() - sigma12;

        // radial part
        let varrho = c.sigma / (h + self.gamma * c.sigma);
        let v3 = varrho * varrho * varrho;
        let v6 = v3 * v3;
        let v12 = v6 * v6;
        let u_r = 4.0 * c.epsilon * (v12 - v6);
        let minus_dur_dh = 24.0 * c.epsilon * (2.0 * v12 - v6) * varrho / c.sigma;

        // η (no r dependence)
        let eta_base = 2.0 * self.lshape[ki as usize] * self.lshape[kj as usize] / det_g;
        let eta = if self.upsilon == 0.0 {
            1.0
        } else if self.upsilon == 1.0 {
            eta_base.sqrt()
        } else if self.upsilon == 2.0 {
            eta_base
        } else {
            eta_base.powf(0.5 * self.upsilon)
        };

        // χ
        let b12 = si.b.add(&sj.b);
        let (binv, _) = b12.inverse_det();
        let iota = binv.mul_vec(r);
        let chi_base = 2.0 * iota.dot(rhat) * rinv;
        let (chi, dchi_pref) = if self.mu == 1.0 {
            (chi_base, 4.0 / rsq)
        } else {
            let chi = chi_base.powf(self.mu);
            (chi, 4.0 * self.mu * chi_base.powf(self.mu - 1.0) / rsq)
        };

        // ∂h/∂r = r̂ + (σ12³/2r²)(κ − (κ·r̂)r̂), ∂χ/∂r = (4μχ^((μ−1)/μ)/r²)(ι − (ι·r̂)r̂)
        let hs = sigma12 * sigma12 * sigma12 * 0.5 / rsq;
        let dh_dr = rhat + hs * (kappa - kappa.dot(rhat) * rhat);
        let dchi_dr = dchi_pref * (iota - iota.dot(rhat) * rhat);
        let ec = eta * chi;
        let force_i = -ec * minus_dur_dh * dh_dr + eta * u_r * dchi_dr;

        // torques τ_k = −[ηχ U_r' ∂h/∂θ_k + U_r χ ∂η/∂θ_k + U_r η ∂χ/∂θ_k]
        let torque = |sk: &GbSite| -> DVec3 {
            let dh = hs * kappa.cross(sk.g.mul_vec(kappa));
            let dchi = dchi_pref * iota.cross(sk.b.mul_vec(iota));
            let mut t = ec * minus_dur_dh * dh - u_r * eta * dchi;
            if self.upsilon != 0.0 {
                let deta = self.upsilon * eta * sk.g.commutator_axial(&ginv);
                t -= u_r * chi * deta;
            }
            t
        };
        PairTerms { energy: u_r * ec, force_i, torque_i: torque(si), torque_j: torque(sj), assoc: [0.0; 3], contact: None }
    }

    /// Centre–centre cut-off (µm).
    pub fn cutoff_distance(&self) -> f64 {
        self.cutoff
    }
}

impl PairInteraction for GayBerne {
    type Site = GbSite;

    fn cutoff(&self) -> f64 {
        self.cutoff
    }

    #[inline]
    fn site(&self, kind: u32, q: Quat) -> GbSite {
        let r = q.to_mat();
        GbSite { g: Sym3::rotate_diag(&r, self.shape2[kind as usize]), b: Sym3::rotate_diag(&r, self.well[kind as usize]) }
    }

    #[inline]
    fn pair(&self, ki: u32, kj: u32, si: &GbSite, sj: &GbSite, r: DVec3) -> Option<PairTerms> {
        if r.length_squared() >= self.cutsq {
            return None;
        }
        Some(self.evaluate(ki, kj, si, sj, r))
    }
}

/// Berne–Pechukas gap h = r − σ₁₂ between two ellipsoids (docs/model.md#berne-pechukas-geometry), µm.
pub fn bp_gap(gi: &Sym3, gj: &Sym3, r: DVec3) -> f64 {
    BpGeometry::new(gi, gj, r).gap()
}
