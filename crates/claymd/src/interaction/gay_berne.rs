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
use super::{PairInteraction, PairTerms, LANES};
use crate::error::{Error, Result};
use crate::math::{DVec3, F64x4, Quat, Real, Sym3, V3};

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
    /// per type (a², c² − a², β, γ) with G_k = a²I + (c² − a²) n nᵀ and B_k = βI + γ n nᵀ
    /// when every type is a body of revolution about body z in shape and wells (a = b,
    /// ε_a = ε_b), for the closed-form kernel; `None` otherwise
    axial: Option<Vec<[f64; 4]>>,
    /// per type pair (row-major), what the closed form needs, when `axial` is set
    axial_pairs: Vec<AxialLanes<f64>>,
}

/// Constants of one type pair for the closed form of bodies of revolution (`T = f64`), or of
/// one type pair per lane: (ε, σ), α and 1/α of G and B, the η prefactor 2 s_i s_j, and δ, γ
/// of both types (see [`GayBerne::evaluate`]). 1/α is the same quotient the kernel would
/// form, so the results are bitwise those of computing it per pair.
#[derive(Clone, Copy, Debug)]
struct AxialLanes<T> {
    epsilon: T,
    sigma: T,
    alpha_g: T,
    inv_alpha_g: T,
    alpha_b: T,
    inv_alpha_b: T,
    eta_pref: T,
    di: T,
    dj: T,
    gi: T,
    gj: T,
}

impl AxialLanes<F64x4> {
    #[inline(always)]
    fn of(t: [&AxialLanes<f64>; 4]) -> Self {
        let g = |f: &dyn Fn(&AxialLanes<f64>) -> f64| F64x4::new([f(t[0]), f(t[1]), f(t[2]), f(t[3])]);
        AxialLanes {
            epsilon: g(&|t| t.epsilon),
            sigma: g(&|t| t.sigma),
            alpha_g: g(&|t| t.alpha_g),
            inv_alpha_g: g(&|t| t.inv_alpha_g),
            alpha_b: g(&|t| t.alpha_b),
            inv_alpha_b: g(&|t| t.inv_alpha_b),
            eta_pref: g(&|t| t.eta_pref),
            di: g(&|t| t.di),
            dj: g(&|t| t.dj),
            gi: g(&|t| t.gi),
            gj: g(&|t| t.gj),
        }
    }
}

/// What the closed form returns per lane: U, F_i, τ_i, τ_j.
struct AxialOut<T> {
    energy: T,
    force_i: V3<T>,
    torque_i: V3<T>,
    torque_j: V3<T>,
}

/// Rotated shape and well matrices of one particle: G_k = A_kᵀS_k²A_k, B_k = A_kᵀE_kA_k.
#[derive(Clone, Copy, Debug, Default)]
pub struct GbSite {
    /// shape matrix G_k (µm²); zero in the sites of [`PairInteraction::site`] where the
    /// closed form for bodies of revolution applies (it reads only `n`): use
    /// [`GayBerne::full_site`] for the matrices
    pub g: Sym3,
    /// well matrix B_k (zero likewise)
    pub b: Sym3,
    /// body z axis in the lab frame (the symmetry axis of a body of revolution)
    pub n: DVec3,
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
        let well: Vec<DVec3> =
            types.iter().map(|t| DVec3::new(t.wells.x.powf(-1.0 / mu), t.wells.y.powf(-1.0 / mu), t.wells.z.powf(-1.0 / mu))).collect();
        let axial: Option<Vec<[f64; 4]>> = types.iter().zip(&well).all(|(t, w)| t.radii.x == t.radii.y && w.x == w.y).then(|| {
            types
                .iter()
                .zip(&well)
                .map(|(t, w)| {
                    let a2 = t.radii.x * t.radii.x;
                    [a2, t.radii.z * t.radii.z - a2, w.x, w.z - w.x]
                })
                .collect()
        });
        let lshape: Vec<f64> =
            types.iter().map(|t| (t.radii.x * t.radii.y + t.radii.z * t.radii.z) * (t.radii.x * t.radii.y).sqrt()).collect();
        let axial_pairs = match &axial {
            Some(ax) => (0..ntypes * ntypes)
                .map(|m| {
                    let (ki, kj) = (m / ntypes, m % ntypes);
                    let (ai, aj) = (ax[ki], ax[kj]);
                    let (alpha_g, alpha_b) = (ai[0] + aj[0], ai[2] + aj[2]);
                    AxialLanes {
                        epsilon: coeff[m].epsilon,
                        sigma: coeff[m].sigma,
                        alpha_g,
                        inv_alpha_g: 1.0 / alpha_g,
                        alpha_b,
                        inv_alpha_b: 1.0 / alpha_b,
                        eta_pref: 2.0 * lshape[ki] * lshape[kj],
                        di: ai[1],
                        dj: aj[1],
                        gi: ai[3],
                        gj: aj[3],
                    }
                })
                .collect(),
            None => Vec::new(),
        };
        GayBerne {
            gamma,
            upsilon,
            mu,
            cutoff,
            cutsq: cutoff * cutoff,
            ntypes,
            coeff,
            shape2: types.iter().map(|t| t.radii * t.radii).collect(),
            lshape,
            well,
            axial,
            axial_pairs,
        }
    }

    /// U_r = 4ε(ϱ¹² − ϱ⁶) and −dU_r/dh at gap h, ϱ = σ/(h + γσ).
    #[inline(always)]
    fn radial<T: Real>(&self, epsilon: T, sigma: T, h: T) -> (T, T) {
        let varrho = sigma / (h + T::splat(self.gamma) * sigma);
        let v3 = varrho * varrho * varrho;
        let v6 = v3 * v3;
        let v12 = v6 * v6;
        (T::splat(4.0) * epsilon * (v12 - v6), T::splat(24.0) * epsilon * (T::splat(2.0) * v12 - v6) * varrho / sigma)
    }

    /// η = base^(υ/2), with the exponents of the common cases exact.
    #[inline(always)]
    fn eta<T: Real>(&self, base: T) -> T {
        if self.upsilon == 0.0 {
            T::splat(1.0)
        } else if self.upsilon == 1.0 {
            base.sqrt()
        } else if self.upsilon == 2.0 {
            base
        } else {
            base.powf(0.5 * self.upsilon)
        }
    }

    /// χ = base^μ and 4μ base^(μ−1) (the factor of ∂χ/∂r before 1/r²).
    #[inline(always)]
    fn chi<T: Real>(&self, base: T) -> (T, T) {
        if self.mu == 1.0 {
            (base, T::splat(4.0))
        } else {
            (base.powf(self.mu), T::splat(4.0 * self.mu) * base.powf(self.mu - 1.0))
        }
    }

    /// Full evaluation of one pair (no cut-off test): the closed form for bodies of
    /// revolution (docs/model.md#gay-berne) where it applies, else the general matrices.
    #[inline(always)]
    pub fn evaluate(&self, ki: u32, kj: u32, si: &GbSite, sj: &GbSite, r: DVec3) -> PairTerms {
        if self.axial.is_some() {
            self.evaluate_axial(ki, kj, si.n, sj.n, r)
        } else {
            self.evaluate_general(ki, kj, si, sj, r)
        }
    }

    /// The pair for bodies of revolution, in closed form (docs/model.md#gay-berne): with
    /// G = αI + δ_i n_in_iᵀ + δ_j n_jn_jᵀ (α = a_i² + a_j², δ = c² − a²), c = n_i·n_j and
    /// E = (α + δ_i)(α + δ_j) − δ_iδ_j c², det G = αE and, for any v with p = n_i·v, q = n_j·v,
    /// G⁻¹v = (v − λ_i n_i − λ_j n_j)/α, λ_i = δ_i((α + δ_j)p − cδ_j q)/E,
    /// λ_j = δ_j((α + δ_i)q − cδ_i p)/E; B likewise with β, γ. Then
    /// κ × G_kκ = δ_k(n_k·κ) κ × n_k, ι × B_kι = γ_k(n_k·ι) ι × n_k and the η torque's
    /// ax(G_kG⁻¹ − G⁻¹G_k) = ±δ_iδ_j c (n_i × n_j)/E (+ for i, − for j). Equal to
    /// [`GayBerne::evaluate_general`] to round-off (tested).
    #[inline(always)]
    fn evaluate_axial(&self, ki: u32, kj: u32, ni: DVec3, nj: DVec3, r: DVec3) -> PairTerms {
        let tp = &self.axial_pairs[ki as usize * self.ntypes + kj as usize];
        let o = self.axial_kernel(tp, ni.into(), nj.into(), r.into());
        PairTerms {
            energy: o.energy,
            force_i: o.force_i.into(),
            torque_i: o.torque_i.into(),
            torque_j: o.torque_j.into(),
            assoc: [0.0; 3],
            contact: None,
        }
    }

    /// The closed form over lanes: one pair (`T = f64`) or a batch of pairs, each lane the
    /// scalar result bit for bit (every lane takes the same operations in the same order).
    #[inline(always)]
    fn axial_kernel<T: Real>(&self, tp: &AxialLanes<T>, ni: V3<T>, nj: V3<T>, r: V3<T>) -> AxialOut<T> {
        let one = T::splat(1.0);
        let rsq = r.dot(r);
        let rl = rsq.sqrt();
        let rinv = one / rl;
        let rhat = r.scale(rinv);
        let cij = ni.dot(nj);
        // (M⁻¹v, 1/det M) for M = αI + d_i n_in_iᵀ + d_j n_jn_jᵀ
        let solve = |alpha: T, ia: T, di: T, dj: T, v: V3<T>| -> (V3<T>, T) {
            let (ei, ej, dd) = (alpha + di, alpha + dj, di * dj);
            let e = ei * ej - dd * cij * cij;
            let (p, q) = (ni.dot(v), nj.dot(v));
            let ie = one / e;
            let li = di * (ej * p - cij * dj * q) * ie;
            let lj = dj * (ei * q - cij * di * p) * ie;
            ((v - ni.scale(li) - nj.scale(lj)).scale(ia), ie * ia)
        };
        let (kappa, inv_det_g) = solve(tp.alpha_g, tp.inv_alpha_g, tp.di, tp.dj, r);
        let sigma12 = one / (T::splat(0.5) * kappa.dot(rhat) * rinv).sqrt();
        let h = rl - sigma12;

        // radial part: U_r = 4ε(ϱ¹² − ϱ⁶), −dU_r/dh = 24ε(2ϱ¹² − ϱ⁶)ϱ/σ, ϱ = σ/(h + γσ)
        let (u_r, minus_dur_dh) = self.radial(tp.epsilon, tp.sigma, h);

        // η (no r dependence)
        let eta_base = tp.eta_pref * inv_det_g;
        let eta = self.eta(eta_base);

        // χ
        let (iota, _) = solve(tp.alpha_b, tp.inv_alpha_b, tp.gi, tp.gj, r);
        let chi_base = T::splat(2.0) * iota.dot(rhat) * rinv;
        let rinv2 = rinv * rinv;
        let (chi, dchi) = self.chi(chi_base);
        let dchi_pref = dchi * rinv2;

        let hs = sigma12 * sigma12 * sigma12 * T::splat(0.5) * rinv2;
        let dh_dr = rhat + (kappa - rhat.scale(kappa.dot(rhat))).scale(hs);
        let dchi_dr = (iota - rhat.scale(iota.dot(rhat))).scale(dchi_pref);
        let ec = eta * chi;
        let force_i = dh_dr.scale(ec.neg() * minus_dur_dh) + dchi_dr.scale(eta * u_r);

        // the η torque's axial vectors ±δ_iδ_j c (n_i × n_j)/E (1/E = α/det G), scaled by υη
        let deta = if self.upsilon == 0.0 {
            V3::splat(DVec3::ZERO)
        } else {
            ni.cross(nj).scale(T::splat(self.upsilon) * eta * tp.di * tp.dj * cij * tp.alpha_g * inv_det_g)
        };
        let torque = |n: V3<T>, delta: T, gamma: T, deta: V3<T>| -> V3<T> {
            let dh = kappa.cross(n).scale(hs * delta * n.dot(kappa));
            let dchi = iota.cross(n).scale(dchi_pref * gamma * n.dot(iota));
            dh.scale(ec * minus_dur_dh) - dchi.scale(u_r * eta) - deta.scale(u_r * chi)
        };
        AxialOut { energy: u_r * ec, force_i, torque_i: torque(ni, tp.di, tp.gi, deta), torque_j: torque(nj, tp.dj, tp.gj, -deta) }
    }

    /// Full evaluation of one pair with the general shape and well matrices (no cut-off test).
    #[inline(always)]
    pub fn evaluate_general(&self, ki: u32, kj: u32, si: &GbSite, sj: &GbSite, r: DVec3) -> PairTerms {
        let c = self.coeff[ki as usize * self.ntypes + kj as usize];
        // distance of closest approach
        let BpGeometry { rsq, r: _, rinv, rhat, ginv, det_g, kappa, sigma12 } = BpGeometry::new(&si.g, &sj.g, r);
        let h = rsq.sqrt() - sigma12;

        // radial part
        let (u_r, minus_dur_dh) = self.radial(c.epsilon, c.sigma, h);

        // η (no r dependence)
        let eta_base = 2.0 * self.lshape[ki as usize] * self.lshape[kj as usize] / det_g;
        let eta = self.eta(eta_base);

        // χ
        let b12 = si.b.add(&sj.b);
        let (binv, _) = b12.inverse_det();
        let iota = binv.mul_vec(r);
        let chi_base = 2.0 * iota.dot(rhat) * rinv;
        let (chi, dchi) = self.chi(chi_base);
        let dchi_pref = dchi / rsq;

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

    /// The site with its matrices G_k, B_k and axis n_k, whichever kernel applies.
    pub fn full_site(&self, kind: u32, q: Quat) -> GbSite {
        let r = q.to_mat();
        GbSite { g: Sym3::rotate_diag(&r, self.shape2[kind as usize]), b: Sym3::rotate_diag(&r, self.well[kind as usize]), n: r.z_axis }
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

    /// The rotated matrices and axis; with the closed form only the axis n, which is all it
    /// reads (the matrices are left zero).
    #[inline]
    fn site(&self, kind: u32, q: Quat) -> GbSite {
        if self.axial.is_some() {
            return GbSite { n: q.to_mat().z_axis, ..GbSite::default() };
        }
        self.full_site(kind, q)
    }

    #[inline(always)]
    fn pair(&self, ki: u32, kj: u32, si: &GbSite, sj: &GbSite, r: DVec3) -> Option<PairTerms> {
        if r.length_squared() >= self.cutsq {
            return None;
        }
        Some(self.evaluate(ki, kj, si, sj, r))
    }
}

impl GayBerne {
    /// The closed form's view of this table where every type is a body of revolution (see
    /// [`GayBerne::evaluate`]), else `None`.
    pub fn axial_view(&self) -> Option<GayBerneAxial<'_>> {
        self.axial.as_ref().map(|_| GayBerneAxial(self))
    }
}

/// The same interaction as [`GayBerne`] for a table of bodies of revolution (from
/// [`GayBerne::axial_view`]), with a site of the symmetry axis alone: 24 bytes per particle
/// instead of [`GbSite`]'s 120, so the partners' sites a pair loop reads stay in cache. Its
/// pairs are bitwise those of [`GayBerne`] (tested).
#[derive(Clone, Copy, Debug)]
pub struct GayBerneAxial<'a>(&'a GayBerne);

impl PairInteraction for GayBerneAxial<'_> {
    /// the body z axis n in the lab frame
    type Site = DVec3;

    fn cutoff(&self) -> f64 {
        self.0.cutoff
    }

    #[inline]
    fn site(&self, _kind: u32, q: Quat) -> DVec3 {
        q.to_mat().z_axis
    }

    #[inline(always)]
    fn pair(&self, ki: u32, kj: u32, ni: &DVec3, nj: &DVec3, r: DVec3) -> Option<PairTerms> {
        if r.length_squared() >= self.0.cutsq {
            return None;
        }
        Some(self.0.evaluate_axial(ki, kj, *ni, *nj, r))
    }

    const LANES: usize = LANES;

    /// Four pairs through the closed form at once, in [`F64x4`] lanes.
    #[inline(always)]
    fn pair_lanes(
        &self,
        ki: u32,
        ni: &DVec3,
        kj: [u32; LANES],
        nj: [&DVec3; LANES],
        r: [DVec3; LANES],
        m: usize,
    ) -> [Option<PairTerms>; LANES] {
        let gb = self.0;
        let tp = AxialLanes::<F64x4>::of(kj.map(|kj| &gb.axial_pairs[ki as usize * gb.ntypes + kj as usize]));
        let o = gb.axial_kernel(&tp, V3::splat(*ni), V3::gather(nj.map(|n| *n)), V3::gather(r));
        let mut out = [None; LANES];
        for l in 0..m {
            if r[l].length_squared() < gb.cutsq {
                out[l] = Some(PairTerms {
                    energy: o.energy.as_array_ref()[l],
                    force_i: o.force_i.lane(l),
                    torque_i: o.torque_i.lane(l),
                    torque_j: o.torque_j.lane(l),
                    assoc: [0.0; 3],
                    contact: None,
                });
            }
        }
        out
    }
}

/// Berne–Pechukas gap h = r − σ₁₂ between two ellipsoids (docs/model.md#berne-pechukas-geometry), µm.
pub fn bp_gap(gi: &Sym3, gj: &Sym3, r: DVec3) -> f64 {
    BpGeometry::new(gi, gj, r).gap()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn closed_form_for_bodies_of_revolution_equals_the_general_matrices() {
        // two types of different size and wells (discs and a thicker lens), several η and χ
        // exponents; every pair inside the cut-off at random separations and orientations
        let types = [
            GbType { radii: DVec3::new(1.0, 1.0, 0.1), wells: DVec3::new(0.2, 0.2, 1.0) },
            GbType { radii: DVec3::new(0.6, 0.6, 0.25), wells: DVec3::new(0.5, 0.5, 1.3) },
        ];
        let coeff = vec![
            GbPairCoeff { epsilon: 1.0, sigma: 0.2 },
            GbPairCoeff { epsilon: 0.8, sigma: 0.25 },
            GbPairCoeff { epsilon: 0.8, sigma: 0.25 },
            GbPairCoeff { epsilon: 1.2, sigma: 0.3 },
        ];
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let q = |rng: &mut rand_xoshiro::Xoshiro256PlusPlus| crate::math::random_orientation(rng);
        let mut compared = 0;
        for (upsilon, mu) in [(1.0, 1.0), (2.0, 1.7), (1.3, 0.8), (0.0, 1.0)] {
            let gb = GayBerne::new(1.0, upsilon, mu, 2.5, &types, coeff.clone()).unwrap();
            assert!(gb.axial.is_some(), "bodies of revolution");
            for _ in 0..2000 {
                let (ki, kj) = (rng.gen_range(0..2u32), rng.gen_range(0..2u32));
                let (qi, qj) = (q(&mut rng), q(&mut rng));
                let (si, sj) = (gb.full_site(ki, qi), gb.full_site(kj, qj));
                let r = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize()
                    * (0.3 + 2.0 * rng.gen::<f64>());
                // what the force loop evaluates (the axis-only sites of `site`, the closed form)
                // against the matrices
                let a = gb.evaluate(ki, kj, &gb.site(ki, qi), &gb.site(kj, qj), r);
                let g = gb.evaluate_general(ki, kj, &si, &sj, r);
                // away from the pole of ϱ = σ/(h + γσ), where round-off is amplified without bound
                let sigma = coeff[(ki * 2 + kj) as usize].sigma;
                if bp_gap(&si.g, &sj.g, r) < -0.5 * sigma {
                    continue;
                }
                let scale = g.force_i.length().max(g.torque_i.length()).max(g.torque_j.length()).max(1e-300);
                assert!((a.energy - g.energy).abs() <= 1e-11 * g.energy.abs().max(1e-300), "energy {} vs {}", a.energy, g.energy);
                for (x, y) in [(a.force_i, g.force_i), (a.torque_i, g.torque_i), (a.torque_j, g.torque_j)] {
                    assert!((x - y).length() <= 1e-11 * scale, "{x:?} vs {y:?} (υ {upsilon}, μ {mu}, types {ki} {kj})");
                }
                compared += 1;
            }
        }
        assert!(compared > 4000, "{compared} pairs compared");
        // the compact-site view the force loop uses gives the same pairs, bit for bit, and
        // the same cut-off
        let gb = GayBerne::new(1.0, 1.0, 1.0, 2.5, &types, coeff.clone()).unwrap();
        let ax = gb.axial_view().expect("bodies of revolution");
        let mut evaluated = 0;
        for _ in 0..2000 {
            let (ki, kj) = (rng.gen_range(0..2u32), rng.gen_range(0..2u32));
            let (qi, qj) = (q(&mut rng), q(&mut rng));
            let r = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize()
                * (0.3 + 2.6 * rng.gen::<f64>());
            let a = ax.pair(ki, kj, &ax.site(ki, qi), &ax.site(kj, qj), r);
            assert_eq!(a, gb.pair(ki, kj, &gb.site(ki, qi), &gb.site(kj, qj), r));
            evaluated += usize::from(a.is_some());
        }
        assert!(evaluated > 1000 && evaluated < 2000, "{evaluated} of 2000 inside the cut-off");
        // and four pairs in lanes (mixed type pairs, short batches) are the pairs one by one
        for _ in 0..500 {
            let ki = rng.gen_range(0..2u32);
            let ni = ax.site(ki, q(&mut rng));
            let kj: [u32; LANES] = std::array::from_fn(|_| rng.gen_range(0..2u32));
            let nj: [DVec3; LANES] = std::array::from_fn(|l| ax.site(kj[l], q(&mut rng)));
            let r: [DVec3; LANES] = std::array::from_fn(|_| {
                DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize()
                    * (0.3 + 2.6 * rng.gen::<f64>())
            });
            let m = rng.gen_range(1..=LANES);
            let lanes = ax.pair_lanes(ki, &ni, kj, nj.each_ref(), r, m);
            for l in 0..LANES {
                let one = if l < m { ax.pair(ki, kj[l], &ni, &nj[l], r[l]) } else { None };
                assert_eq!(lanes[l], one, "lane {l} of {m}");
            }
        }
        // a biaxial type (or unequal in-plane wells) keeps the general matrices
        let tri = [GbType { radii: DVec3::new(1.0, 0.6, 0.1), wells: DVec3::new(0.2, 0.2, 1.0) }];
        assert!(GayBerne::new(1.0, 1.0, 1.0, 2.5, &tri, vec![coeff[0]]).unwrap().axial_view().is_none());
        let wells = [GbType { radii: DVec3::new(1.0, 1.0, 0.1), wells: DVec3::new(0.2, 0.3, 1.0) }];
        assert!(GayBerne::new(1.0, 1.0, 1.0, 2.5, &wells, vec![coeff[0]]).unwrap().axial.is_none());
    }
}
