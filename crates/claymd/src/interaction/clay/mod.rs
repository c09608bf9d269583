//! The three-domain clay potential (Nakamichi model, docs/model.md#the-clay-potential; reference code
//! `yn521/LAMMPS_ASPHERE_YN@ver3.7`): a Gay-Berne-based pair energy
//!
//! U = η₁₂ χ₁₂ u_gb,  u_gb = w_i w_j U_{αβ}(h) + w_i(1−w_j) U_{αE}(h) + (1−w_i)w_j U_{Eβ}(h)
//!                          + (1−w_i)(1−w_j) U_{EE}(h),
//!
//! with the Berne–Pechukas gap h = r − σ₁₂ (§2.1), face weights w = (cos²θ)^A of the angle
//! between each platelet normal and the centre line (§2.3), the face type switched by the sign
//! of n·r̂ (body +z = silica, −z = alumina: α is Si for c_i ≥ 0, β is Af for c_j ≥ 0), the
//! per-domain-pair radial functions of [`RadialParams`] with their quadratic core (§2.2), and
//! the η, χ orientation factors of Gay-Berne (§2.4). The pair is skipped beyond the centre
//! cut-off r_c or when h > r_c − d_e, d_e = (a_i + b_i + a_j + b_j)/2 (§2.7).
//!
//! Forces: `exact` gives F = −∇U and τ = −∂U/∂θ (docs/model.md#forces-and-torques, conservative); `reference`
//! reproduces the reference code, whose weight terms are F_w = −ηχV/r² and
//! τ_k,w = (ηχ/r³) V × (G_k κ) with V = Σ_k (∂u/∂w_k) w'(c_k)(n_k − c_k r̂) (non-conservative).

use super::geometry::{exact_gap, BpGeometry};
use super::{PairInteraction, PairTerms};
use crate::math::{DVec3, Quat, Sym3};
use serde::{Deserialize, Serialize};

pub mod domain;
pub mod radial;

pub use domain::{Domain, DomainPair};
pub use radial::RadialParams;

/// Force and torque model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ForceModel {
    /// exact derivatives of U (conservative; default)
    #[default]
    Exact,
    /// the reference implementation's weight-term forces and torques (docs/model.md#forces-and-torques fidelity model)
    Reference,
}

/// Definition of the gap h.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GapModel {
    /// Berne–Pechukas h = r − σ₁₂ (as the paper; default)
    #[default]
    BernePechukas,
    /// exact signed surface gap of the two ellipsoids (docs/model.md#exact-gap; weights stay the centre-line
    /// weights, so U stays continuous); every pair inside the centre cut-off is solved for
    Exact,
}

/// Direction that decides each platelet's face weight and face domain
/// (docs/model.md#face-weights).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WeightModel {
    /// c_k = n_k·r̂, the centre line (the paper's and the reference code's; default)
    #[default]
    CentreLine,
    /// c_k = n_k·κ̂, κ = G⁻¹r: the common normal of the Berne–Pechukas contact points, along
    /// which the closest points of the two platelets face each other, so that facing
    /// platelets weigh as faces at any sideways offset
    ClosestPoint,
}

/// All parameters of the clay potential, in internal units.
#[derive(Clone, Debug, PartialEq)]
pub struct ClayParams {
    /// υ (η exponent)
    pub upsilon: f64,
    /// μ (χ exponent)
    pub mu: f64,
    /// A, exponent of the face weights w = (c²)^A (≥ ½)
    pub a_exp: f64,
    /// centre–centre cut-off r_c (µm)
    pub cutoff: f64,
    /// relative well depths (ε_a, ε_b, ε_c) of the faces (Si = Af)
    pub face_wells: DVec3,
    /// radial functions, indexed as [`DomainPair::ALL`]
    pub radial: [RadialParams; 6],
    /// force model
    pub forces: ForceModel,
    /// gap definition
    pub gap: GapModel,
    /// direction of the face weights
    pub weights: WeightModel,
    /// gap below which a pair counts as associated (µm)
    pub h_assoc: f64,
}

/// The clay pair interaction for platelets of one or more types (semi-axes per type).
#[derive(Clone, Debug)]
pub struct Clay {
    p: ClayParams,
    cutsq: f64,
    ntypes: usize,
    shape2: Vec<DVec3>,
    lshape: Vec<f64>,
    /// gap cut-off r_c − d_e per type pair
    gap_cut: Vec<f64>,
    /// (a², c² − a²) per type when every type is a body of revolution about its normal
    /// (semi-axes a = b), for the screen's closed form; `None` otherwise
    axial: Option<Vec<(f64, f64)>>,
    /// (w_a, w_c − w_a) when the pair is evaluated in closed form: bodies of revolution with
    /// equal in-plane wells and the Berne–Pechukas gap; the sites then hold only the normal
    axial_wells: Option<(f64, f64)>,
    /// 1/(a_i² + a_j²) per type pair (the closed form's 1/α)
    inv_alpha: Vec<f64>,
    /// the radial functions by the domains of the two platelets ([`Domain`] as index)
    radial_of: [[RadialParams; 3]; 3],
    well: DVec3,
}

/// Per-particle data: shape and well matrices and the normal (the normal alone, the matrices
/// left zero, where the pair is evaluated in closed form: see [`Clay::full_site`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct ClaySite {
    /// G_k = A_kᵀ S_k² A_k
    pub g: Sym3,
    /// B_k = A_kᵀ E A_k (face wells)
    pub b: Sym3,
    /// platelet normal n_k = R ê_z
    pub n: DVec3,
}

/// The domain blend w_i w_j U_αβ + w_i(1−w_j) U_αE + (1−w_i) w_j U_Eβ + (1−w_i)(1−w_j) U_EE of
/// the four radial values `[αβ, αE, Eβ, EE]` (or of their derivatives) at the face weights
/// (w_i, w_j).
#[inline(always)]
fn blend(wi: f64, wj: f64, v: [f64; 4]) -> f64 {
    let (fi, fj) = (1.0 - wi, 1.0 - wj);
    wi * wj * v[0] + wi * fj * v[1] + fi * wj * v[2] + fi * fj * v[3]
}

/// Points per e-fold of the gap in the barrier search of [`Clay::barrier_gap`] (a grid ratio
/// of 1.02: the barrier's place to 2 %).
const BARRIER_POINTS_PER_E: f64 = 50.0;
/// Smallest gap of the barrier search (µm): 0.05 nm.
const BARRIER_H_MIN: f64 = 5e-5;

fn index(p: DomainPair) -> usize {
    DomainPair::ALL.iter().position(|&q| q == p).expect("listed")
}

/// Details of one evaluated pair, for analysis and tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClayPairInfo {
    /// Berne–Pechukas gap (µm)
    pub h: f64,
    /// σ₁₂ (µm)
    pub sigma12: f64,
    /// η₁₂
    pub eta: f64,
    /// χ₁₂
    pub chi: f64,
    /// face weights (w_i, w_j)
    pub w: (f64, f64),
    /// face domains (α_i, β_j)
    pub faces: (Domain, Domain),
    /// u_gb
    pub u_gb: f64,
}

impl Clay {
    /// The potential for particle types with the given semi-axes (each an oblate platelet whose
    /// normal is body z).
    pub fn new(p: ClayParams, radii: &[DVec3]) -> Self {
        let ntypes = radii.len();
        let mut gap_cut = vec![0.0; ntypes * ntypes];
        for i in 0..ntypes {
            for j in 0..ntypes {
                gap_cut[i * ntypes + j] = p.cutoff - 0.5 * (radii[i].x + radii[i].y + radii[j].x + radii[j].y);
            }
        }
        let mu = p.mu;
        let axial: Option<Vec<(f64, f64)>> =
            radii.iter().all(|r| r.x == r.y).then(|| radii.iter().map(|r| (r.x * r.x, r.z * r.z - r.x * r.x)).collect());
        let well = DVec3::new(p.face_wells.x.powf(-1.0 / mu), p.face_wells.y.powf(-1.0 / mu), p.face_wells.z.powf(-1.0 / mu));
        let closed_form = axial.is_some() && well.x == well.y && p.gap == GapModel::BernePechukas;
        let inv_alpha = (0..ntypes * ntypes)
            .map(|k| {
                let (a, b) = (radii[k / ntypes], radii[k % ntypes]);
                1.0 / (a.x * a.x + b.x * b.x)
            })
            .collect();
        let domains = [Domain::Af, Domain::Si, Domain::E];
        let radial_of = domains.map(|a| domains.map(|b| p.radial[index(DomainPair::of(a, b))]));
        Clay {
            cutsq: p.cutoff * p.cutoff,
            ntypes,
            shape2: radii.iter().map(|r| *r * *r).collect(),
            lshape: radii.iter().map(|r| (r.x * r.y + r.z * r.z) * (r.x * r.y).sqrt()).collect(),
            gap_cut,
            axial,
            axial_wells: closed_form.then_some((well.x, well.z - well.x)),
            inv_alpha,
            radial_of,
            well,
            p,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ClayParams {
        &self.p
    }

    /// The energy of an evaluated pair along its line of centres, per η₁₂χ₁₂, at the gap `h`
    /// (µm) of the potential's own gap coordinate: the domain blend of the radial functions
    /// with the pair's face weights and faces ([`ClayPairInfo`]). With the orientations fixed,
    /// moving the pair along r̂ changes only h (both weight models take their directions from
    /// r̂ or from G⁻¹r̂, and η₁₂χ₁₂ > 0 from r̂), so this is the pair's energy profile up to a
    /// positive factor.
    pub fn line_energy(&self, info: &ClayPairInfo, h: f64) -> f64 {
        let (alpha, beta) = info.faces;
        let rad = |a: Domain, b: Domain| self.radial_of[a as usize][b as usize].eval(h).0;
        blend(info.w.0, info.w.1, [rad(alpha, beta), rad(alpha, Domain::E), rad(Domain::E, beta), rad(Domain::E, Domain::E)])
    }

    /// The gap (µm) of the barrier on an evaluated pair's line of centres: the highest local
    /// maximum of [`Clay::line_energy`] on a log grid from 0.05 nm to `h_max`, or `None` when
    /// the profile has no interior maximum there (a pair attracted into contact, or repelled
    /// at every gap). A pair whose gap is below it has crossed its barrier.
    pub fn barrier_gap(&self, info: &ClayPairInfo, h_max: f64) -> Option<f64> {
        if h_max <= BARRIER_H_MIN || h_max.is_nan() {
            return None;
        }
        let n = ((h_max / BARRIER_H_MIN).ln() * BARRIER_POINTS_PER_E).ceil() as usize;
        let ratio = (h_max / BARRIER_H_MIN).powf(1.0 / n as f64);
        let (mut best, mut prev2, mut prev) = (None::<(f64, f64)>, f64::NAN, (f64::NAN, f64::NAN));
        let mut h = BARRIER_H_MIN;
        for _ in 0..=n {
            let u = self.line_energy(info, h);
            // prev is a local maximum when it rises from prev2 and does not rise to u
            if prev.1 > prev2 && prev.1 >= u && best.is_none_or(|b| prev.1 > b.1) {
                best = Some(prev);
            }
            (prev2, prev) = (prev.1, (h, u));
            h *= ratio;
        }
        best.map(|b| b.0)
    }

    /// The largest gap cut-off r_c − d_e over the type pairs (µm).
    pub fn max_gap_cutoff(&self) -> f64 {
        self.gap_cut.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// Gap cut-off r_c − d_e for a type pair (µm).
    pub fn gap_cutoff(&self, ki: u32, kj: u32) -> f64 {
        self.gap_cut[ki as usize * self.ntypes + kj as usize]
    }

    #[inline(always)]
    fn weight(&self, c: f64) -> (f64, f64) {
        if self.p.a_exp == 1.0 {
            (c * c, 2.0 * c)
        } else {
            let a = self.p.a_exp;
            let ac = c.abs();
            ((c * c).powf(a), 2.0 * a * ac.powf(2.0 * a - 1.0) * c.signum())
        }
    }

    /// Full evaluation with the pair's details, or `None` when the gap exceeds `gap_cut`.
    /// The gap is computed first, so pairs beyond the gap cut-off cost little. Bodies of
    /// revolution with axial wells take the closed form (docs/model.md#orientation-factors), any
    /// other shape (or the exact gap) the matrices of [`Clay::evaluate_general`]; the rest is common.
    #[inline(always)]
    pub fn evaluate(&self, ki: u32, kj: u32, si: &ClaySite, sj: &ClaySite, r: DVec3, gap_cut: f64) -> Option<(PairTerms, ClayPairInfo)> {
        let closest = self.p.weights == WeightModel::ClosestPoint;
        let o = match (self.axial_wells, closest) {
            (Some(wells), false) => self.axial_terms::<false>(ki, kj, si, sj, r, gap_cut, wells, &self.axial_pre(ki, kj, si, sj, r))?,
            (Some(wells), true) => self.axial_terms::<true>(ki, kj, si, sj, r, gap_cut, wells, &self.axial_pre(ki, kj, si, sj, r))?,
            (None, false) => self.general_terms::<false>(ki, kj, si, sj, r, gap_cut)?,
            (None, true) => self.general_terms::<true>(ki, kj, si, sj, r, gap_cut)?,
        };
        Some(if closest { self.assemble::<true>(si, sj, &o) } else { self.assemble::<false>(si, sj, &o) })
    }

    /// The same pair with the 3×3 matrices of the sites (built by [`Clay::full_site`]),
    /// whatever the shape: the reference the closed form is tested against.
    pub fn evaluate_general(
        &self,
        ki: u32,
        kj: u32,
        si: &ClaySite,
        sj: &ClaySite,
        r: DVec3,
        gap_cut: f64,
    ) -> Option<(PairTerms, ClayPairInfo)> {
        if self.p.weights == WeightModel::ClosestPoint {
            let o = self.general_terms::<true>(ki, kj, si, sj, r, gap_cut)?;
            Some(self.assemble::<true>(si, sj, &o))
        } else {
            let o = self.general_terms::<false>(ki, kj, si, sj, r, gap_cut)?;
            Some(self.assemble::<false>(si, sj, &o))
        }
    }

    /// The site with its matrices G_k, B_k and normal n_k, whichever kernel applies.
    pub fn full_site(&self, kind: u32, q: Quat) -> ClaySite {
        let r = q.to_mat();
        ClaySite { g: Sym3::rotate_diag(&r, self.shape2[kind as usize]), b: Sym3::rotate_diag(&r, self.well), n: r.z_axis }
    }

    /// Gap, its derivatives and the η, χ factors from the matrices G = G_i + G_j and
    /// B = B_i + B_j (Berne–Pechukas or exact gap, any shape).
    #[inline(always)]
    fn general_terms<const CLOSEST: bool>(
        &self,
        ki: u32,
        kj: u32,
        si: &ClaySite,
        sj: &ClaySite,
        r: DVec3,
        gap_cut: f64,
    ) -> Option<Orientation> {
        let BpGeometry { rsq, r: rlen, rinv, rhat, ginv, det_g, kappa, sigma12 } = BpGeometry::new(&si.g, &sj.g, r);
        let hs = sigma12 * sigma12 * sigma12 * 0.5 / rsq;
        // G_iκ and G_jκ: the Berne–Pechukas contact arms (x_c − x_i = G_iκ, x_c − x_j = −G_jκ)
        let (gik, gjk) = (si.g.mul_vec(kappa), sj.g.mul_vec(kappa));
        // the gap, its derivatives ∂h/∂r, ∂h/∂θ_i, ∂h/∂θ_j, and the arms to x_a (on i) and x_b (on j)
        let (h, dh_dr, dh_i, dh_j, arm_a, arm_b) = match self.p.gap {
            GapModel::BernePechukas => {
                let h = rlen - sigma12;
                if h > gap_cut {
                    return None;
                }
                let s = sigma12 * rinv;
                (h, rhat + hs * (kappa - kappa.dot(rhat) * rhat), hs * kappa.cross(gik), hs * kappa.cross(gjk), gik * s, -gjk * s)
            }
            GapModel::Exact => {
                let e = exact_gap(&si.g, &sj.g, r, rhat);
                if e.d > gap_cut {
                    return None;
                }
                let (pi, pj) = (si.g.mul_vec(e.n) / e.h.0, sj.g.mul_vec(e.n) / e.h.1);
                (e.d, e.n, e.n.cross(pi), e.n.cross(pj), pi, -pj)
            }
        };
        let eta_base = 2.0 * self.lshape[ki as usize] * self.lshape[kj as usize] / det_g;
        let eta = if self.p.upsilon == 0.0 { 1.0 } else { eta_base.powf(0.5 * self.p.upsilon) };
        let (binv, _) = si.b.add(&sj.b).inverse_det();
        let iota = binv.mul_vec(r);
        let chi_base = 2.0 * iota.dot(rhat) * rinv;
        let (chi, dchi_pref) = self.chi(chi_base, rsq);
        let (deta_i, deta_j) = if self.p.upsilon == 0.0 {
            (DVec3::ZERO, DVec3::ZERO)
        } else {
            (self.p.upsilon * eta * si.g.commutator_axial(&ginv), self.p.upsilon * eta * sj.g.commutator_axial(&ginv))
        };
        let wdir =
            CLOSEST.then(|| WeightDir::new(kappa, (si.n, sj.n), (gik, gjk), |v| ginv.mul_vec(v), |v| si.g.mul_vec(v), |v| sj.g.mul_vec(v)));
        Some(Orientation {
            rinv,
            rhat,
            h,
            sigma12,
            dh_dr,
            dh_i,
            dh_j,
            arm_a,
            arm_b,
            gik,
            gjk,
            eta,
            chi,
            dchi_dr: dchi_pref * (iota - iota.dot(rhat) * rhat),
            dchi_i: dchi_pref * iota.cross(si.b.mul_vec(iota)),
            dchi_j: dchi_pref * iota.cross(sj.b.mul_vec(iota)),
            deta_i,
            deta_j,
            wdir,
        })
    }

    /// The dot products and E the closed form and the screen share (bodies of revolution).
    #[inline(always)]
    fn axial_pre(&self, ki: u32, kj: u32, si: &ClaySite, sj: &ClaySite, r: DVec3) -> AxialPre {
        let ax = self.axial.as_deref().unwrap_or_default();
        let ((ai2, di), (aj2, dj)) = (ax[ki as usize], ax[kj as usize]);
        let alpha = ai2 + aj2;
        let rsq = r.length_squared();
        let (p, q, c) = (si.n.dot(r), sj.n.dot(r), si.n.dot(sj.n));
        let (ei, ej, dd) = (alpha + di, alpha + dj, di * dj);
        AxialPre { ai2, di, aj2, dj, alpha, rsq, rlen: rsq.sqrt(), c, p, q, e: ei * ej - dd * c * c }
    }

    /// The same in closed form for bodies of revolution with axial wells
    /// (docs/model.md#orientation-factors, as [Gay-Berne](super::gay_berne::GayBerne)'s): with
    /// G = αI + δ_i n_in_iᵀ + δ_j n_jn_jᵀ (α = a_i² + a_j², δ = c² − a²), c = n_i·n_j,
    /// E = (α + δ_i)(α + δ_j) − δ_iδ_j c², p = n_i·r, q = n_j·r: det G = αE and
    /// κ = G⁻¹r = (r − λ_in_i − λ_jn_j)/α, λ_i = δ_i((α + δ_j)p − cδ_jq)/E,
    /// λ_j = δ_j((α + δ_i)q − cδ_ip)/E; G_kκ = a_k²κ + δ_k(n_k·κ)n_k,
    /// κ × G_kκ = δ_k(n_k·κ) κ × n_k; B = βI + γ(n_in_iᵀ + n_jn_jᵀ) (β = 2w_a, γ = w_c − w_a)
    /// likewise, ι × B_kι = γ(n_k·ι) ι × n_k, and with γ = 0 (equal wells, the default)
    /// χ = (2/β)^μ exactly, with no derivative; the η torque's axial vector of
    /// G_kG⁻¹ − G⁻¹G_k is ±δ_iδ_j c (n_i × n_j)/E (+ for i, − for j).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn axial_terms<const CLOSEST: bool>(
        &self,
        ki: u32,
        kj: u32,
        si: &ClaySite,
        sj: &ClaySite,
        r: DVec3,
        gap_cut: f64,
        (w_a, gamma): (f64, f64),
        pre: &AxialPre,
    ) -> Option<Orientation> {
        let AxialPre { ai2, di, aj2, dj, alpha, rsq, rlen, c, p, q, e } = *pre;
        let (ni, nj) = (si.n, sj.n);
        let rinv = 1.0 / rlen;
        let rhat = r * rinv;
        // (M⁻¹r, 1/E) for M = αI + d_i n_in_iᵀ + d_j n_jn_jᵀ with E = (α + d_i)(α + d_j) − d_id_jc²,
        // from the screen's p = n_i·r, q = n_j·r
        // M⁻¹v for M = αI + d_i n_in_iᵀ + d_j n_jn_jᵀ, given n_i·v, n_j·v and 1/E
        let rank_two = |v: DVec3, pv: f64, qv: f64, alpha: f64, inv_alpha: f64, d_i: f64, d_j: f64, ie: f64| -> DVec3 {
            let (ei, ej) = (alpha + d_i, alpha + d_j);
            let li = d_i * (ej * pv - c * d_j * qv) * ie;
            let lj = d_j * (ei * qv - c * d_i * pv) * ie;
            (v - li * ni - lj * nj) * inv_alpha
        };
        let solve = |alpha: f64, inv_alpha: f64, d_i: f64, d_j: f64, e: f64| -> (DVec3, f64) {
            let ie = 1.0 / e;
            (rank_two(r, p, q, alpha, inv_alpha, d_i, d_j, ie), ie)
        };
        // κ = G⁻¹r with the screen's E
        let inv_alpha = self.inv_alpha[ki as usize * self.ntypes + kj as usize];
        let (kappa, inv_e) = solve(alpha, inv_alpha, di, dj, e);
        let sigma12 = 1.0 / (0.5 * kappa.dot(rhat) * rinv).sqrt();
        let h = rlen - sigma12;
        if h > gap_cut {
            return None;
        }
        let hs = sigma12 * sigma12 * sigma12 * 0.5 / rsq;
        let (nik, njk) = (ni.dot(kappa), nj.dot(kappa));
        let (gik, gjk) = (ai2 * kappa + (di * nik) * ni, aj2 * kappa + (dj * njk) * nj);
        let s = sigma12 * rinv;
        let (eta, deta_i) = if self.p.upsilon == 0.0 {
            (1.0, DVec3::ZERO)
        } else {
            let eta = (2.0 * self.lshape[ki as usize] * self.lshape[kj as usize] * inv_e * inv_alpha).powf(0.5 * self.p.upsilon);
            (eta, (self.p.upsilon * eta * di * dj * c * inv_e) * ni.cross(nj))
        };
        let (chi, dchi_dr, dchi_i, dchi_j) = if gamma == 0.0 {
            (self.chi(2.0 / (2.0 * w_a), rsq).0, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO)
        } else {
            let (b, b_dd) = (2.0 * w_a + gamma, gamma * gamma);
            let (iota, _) = solve(2.0 * w_a, 0.5 / w_a, gamma, gamma, b * b - b_dd * c * c);
            let (chi, dchi_pref) = self.chi(2.0 * iota.dot(rhat) * rinv, rsq);
            let g = dchi_pref * gamma;
            (chi, dchi_pref * (iota - iota.dot(rhat) * rhat), (g * ni.dot(iota)) * iota.cross(ni), (g * nj.dot(iota)) * iota.cross(nj))
        };
        let wdir = CLOSEST.then(|| {
            // G⁻¹v by the same rank-two solve as κ
            let ginv = |v: DVec3| rank_two(v, ni.dot(v), nj.dot(v), alpha, inv_alpha, di, dj, inv_e);
            WeightDir::new(kappa, (ni, nj), (gik, gjk), ginv, |v| ai2 * v + (di * ni.dot(v)) * ni, |v| aj2 * v + (dj * nj.dot(v)) * nj)
        });
        Some(Orientation {
            rinv,
            rhat,
            h,
            sigma12,
            dh_dr: rhat + hs * (kappa - kappa.dot(rhat) * rhat),
            dh_i: (hs * di * nik) * kappa.cross(ni),
            dh_j: (hs * dj * njk) * kappa.cross(nj),
            arm_a: gik * s,
            arm_b: -gjk * s,
            gik,
            gjk,
            eta,
            chi,
            dchi_dr,
            dchi_i,
            dchi_j,
            deta_i,
            deta_j: -deta_i,
            wdir,
        })
    }

    /// χ = base^μ and the factor 4μ base^(μ−1)/r² of its derivatives.
    #[inline(always)]
    fn chi(&self, base: f64, rsq: f64) -> (f64, f64) {
        if self.p.mu == 1.0 {
            (base, 4.0 / rsq)
        } else {
            (base.powf(self.p.mu), 4.0 * self.p.mu * base.powf(self.p.mu - 1.0) / rsq)
        }
    }

    /// The pair's energy, force and torques from its gap and orientation factors: the face
    /// weights and domains, the four radial functions and the chain rule through h, w, η, χ.
    #[inline(always)]
    fn assemble<const CLOSEST: bool>(&self, si: &ClaySite, sj: &ClaySite, o: &Orientation) -> (PairTerms, ClayPairInfo) {
        let Orientation {
            rinv,
            rhat,
            h,
            sigma12,
            dh_dr,
            dh_i,
            dh_j,
            arm_a,
            arm_b,
            gik,
            gjk,
            eta,
            chi,
            dchi_dr,
            dchi_i,
            dchi_j,
            deta_i,
            deta_j,
            wdir,
        } = *o;
        // face weights and domains
        // the closest-point weights' directions (`CLOSEST` is the weight model, so the centre
        // line's kernel carries no trace of them)
        let wdir = if CLOSEST { wdir } else { None };
        let (ci, cj) = match wdir {
            None => (si.n.dot(rhat), sj.n.dot(rhat)),
            Some(d) => (d.ci, d.cj),
        };
        let (wi, wpi) = self.weight(ci);
        let (wj, wpj) = self.weight(cj);
        let alpha = if ci >= 0.0 { Domain::Si } else { Domain::Af };
        let beta = if cj >= 0.0 { Domain::Af } else { Domain::Si };
        let rad = |a: Domain, b: Domain| self.radial_of[a as usize][b as usize].eval(h);
        let (u_ab, d_ab) = rad(alpha, beta);
        let (u_ae, d_ae) = rad(alpha, Domain::E);
        let (u_eb, d_eb) = rad(Domain::E, beta);
        let (u_ee, d_ee) = rad(Domain::E, Domain::E);
        let (fi, fj) = (1.0 - wi, 1.0 - wj);
        let u = blend(wi, wj, [u_ab, u_ae, u_eb, u_ee]);
        let du = blend(wi, wj, [d_ab, d_ae, d_eb, d_ee]);
        let du_dwi = wj * u_ab + fj * u_ae - wj * u_eb - fj * u_ee;
        let du_dwj = wi * u_ab - wi * u_ae + fi * u_eb - fi * u_ee;

        let ec = eta * chi;
        // the weight terms of the force and of the two torques
        let (weight_force, weight_torque_i, weight_torque_j) = match wdir {
            None => {
                let vi = du_dwi * wpi * (si.n - ci * rhat);
                let vj = du_dwj * wpj * (sj.n - cj * rhat);
                let v = vi + vj;
                match self.p.forces {
                    ForceModel::Exact => (ec * rinv * v, -ec * du_dwi * wpi * si.n.cross(rhat), -ec * du_dwj * wpj * sj.n.cross(rhat)),
                    ForceModel::Reference => {
                        let t3 = ec * rinv * rinv * rinv;
                        (-ec * rinv * rinv * v, t3 * v.cross(gik), t3 * v.cross(gjk))
                    }
                }
            }
            // exact derivatives only (the reference force model is the centre line's; checked
            // when the plan is built)
            Some(d) => {
                let (gi, gj) = (ec * du_dwi * wpi, ec * du_dwj * wpj);
                (gi * d.dci_dr + gj * d.dcj_dr, -(gi * d.dci.0 + gj * d.dcj.0), -(gi * d.dci.1 + gj * d.dcj.1))
            }
        };
        let force_i = ec * du * dh_dr + weight_force + u * eta * dchi_dr;

        let torque = |dh: DVec3, dchi: DVec3, deta: DVec3, weight: DVec3| -> DVec3 {
            let mut t = -ec * du * dh - u * eta * dchi;
            t += weight;
            if self.p.upsilon != 0.0 {
                t -= u * chi * deta;
            }
            t
        };
        let assoc = if h <= self.p.h_assoc { [wi * wj, wi * fj + fi * wj, fi * fj] } else { [0.0; 3] };
        let contact = Some(super::Contact { h, normal: rhat, gap_gradient: dh_dr, arm_a, arm_b, arm_c_i: gik, arm_c_j: -gjk });
        let terms = PairTerms {
            energy: u * ec,
            force_i,
            torque_i: torque(dh_i, dchi_i, deta_i, weight_torque_i),
            torque_j: torque(dh_j, dchi_j, deta_j, weight_torque_j),
            assoc,
            contact,
        };
        (terms, ClayPairInfo { h, sigma12, eta, chi, w: (wi, wj), faces: (alpha, beta), u_gb: u })
    }
}

/// What the two evaluation paths hand to [`Clay::assemble`]: the gap h with ∂h/∂r and
/// ∂h/∂θ_k, the contact arms, η with υη times the axial vector of its derivative, and χ with
/// ∂χ/∂r and ∂χ/∂θ_k.
#[derive(Clone, Copy, Debug)]
struct Orientation {
    rinv: f64,
    rhat: DVec3,
    h: f64,
    sigma12: f64,
    dh_dr: DVec3,
    dh_i: DVec3,
    dh_j: DVec3,
    arm_a: DVec3,
    arm_b: DVec3,
    gik: DVec3,
    gjk: DVec3,
    eta: f64,
    chi: f64,
    dchi_dr: DVec3,
    dchi_i: DVec3,
    dchi_j: DVec3,
    deta_i: DVec3,
    deta_j: DVec3,
    /// the closest-point weights' cosines and their derivatives; `None` for the centre line
    wdir: Option<WeightDir>,
}

/// Closest-point face weights (docs/model.md#face-weights): with κ = G⁻¹r, κ̂ = κ/|κ| and
/// c_k = n_k·κ̂, the derivatives with u_k = G⁻¹(n_k − c_kκ̂)/|κ| are ∂c_k/∂r = u_k and, for a
/// lab-frame rotation of platelet l (δG_l = [δθ]×G_l − G_l[δθ]×),
/// ∂c_k/∂θ_l = κ × G_l u_k + u_k × G_lκ, plus n_k × κ̂ when l = k.
#[derive(Clone, Copy, Debug)]
struct WeightDir {
    ci: f64,
    cj: f64,
    dci_dr: DVec3,
    dcj_dr: DVec3,
    /// ∂c_i/∂θ_i, ∂c_i/∂θ_j
    dci: (DVec3, DVec3),
    /// ∂c_j/∂θ_i, ∂c_j/∂θ_j
    dcj: (DVec3, DVec3),
}

impl WeightDir {
    /// From κ, the normals, the arms G_iκ, G_jκ and the maps v ↦ G⁻¹v, v ↦ G_iv, v ↦ G_jv.
    #[inline(always)]
    fn new(
        kappa: DVec3,
        (ni, nj): (DVec3, DVec3),
        (gik, gjk): (DVec3, DVec3),
        ginv: impl Fn(DVec3) -> DVec3,
        gi: impl Fn(DVec3) -> DVec3,
        gj: impl Fn(DVec3) -> DVec3,
    ) -> Self {
        let kinv = 1.0 / kappa.length();
        let khat = kappa * kinv;
        let (ci, cj) = (ni.dot(khat), nj.dot(khat));
        let (ui, uj) = (ginv(ni - ci * khat) * kinv, ginv(nj - cj * khat) * kinv);
        let via_kappa = |u: DVec3, gl: &dyn Fn(DVec3) -> DVec3, glk: DVec3| kappa.cross(gl(u)) + u.cross(glk);
        WeightDir {
            ci,
            cj,
            dci_dr: ui,
            dcj_dr: uj,
            dci: (via_kappa(ui, &gi, gik) + ni.cross(khat), via_kappa(ui, &gj, gjk)),
            dcj: (via_kappa(uj, &gi, gik), via_kappa(uj, &gj, gjk) + nj.cross(khat)),
        }
    }
}

/// The screen of [`Clay::may_interact`] for bodies of revolution: kept where r ≤ h_c or
/// (r − h_c)² rᵀadj(G)r ≤ 2r² det G, with det G = αE and
/// rᵀadj(G)r = E r² − δ_i(α + δ_j)p² − δ_j(α + δ_i)q² + 2cδ_iδ_j pq (a NaN is left out).
#[inline(always)]
fn axial_kept(pre: &AxialPre, gc: f64) -> bool {
    if pre.rlen <= gc {
        return true;
    }
    let AxialPre { di, dj, alpha, rsq, rlen, c, p, q, e, .. } = *pre;
    let (ei, ej, dd) = (alpha + di, alpha + dj, di * dj);
    let adj = e * rsq - di * ej * p * p - dj * ei * q * q + 2.0 * c * dd * p * q;
    let d = rlen - gc;
    d * d * adj <= 2.0 * rsq * (alpha * e)
}

/// For bodies of revolution: a_i², δ_i, a_j², δ_j, α = a_i² + a_j², |r|², |r|, c = n_i·n_j,
/// p = n_i·r, q = n_j·r and E = (α + δ_i)(α + δ_j) − δ_iδ_j c², computed once per listed pair
/// for the screen and the evaluation.
#[derive(Clone, Copy, Debug)]
struct AxialPre {
    ai2: f64,
    di: f64,
    aj2: f64,
    dj: f64,
    alpha: f64,
    rsq: f64,
    rlen: f64,
    c: f64,
    p: f64,
    q: f64,
    e: f64,
}

impl PairInteraction for Clay {
    type Site = ClaySite;

    fn cutoff(&self) -> f64 {
        self.p.cutoff
    }

    /// The normal alone for the closed form, else with the matrices ([`Clay::full_site`]).
    #[inline]
    fn site(&self, kind: u32, q: Quat) -> ClaySite {
        if self.axial_wells.is_some() {
            ClaySite { n: q.to_mat().z_axis, ..ClaySite::default() }
        } else {
            self.full_site(kind, q)
        }
    }

    #[inline]
    fn pair(&self, ki: u32, kj: u32, si: &ClaySite, sj: &ClaySite, r: DVec3) -> Option<PairTerms> {
        if !self.may_interact(ki, kj, si, sj, r, r.length_squared()) {
            return None;
        }
        self.pair_screened(ki, kj, si, sj, r)
    }

    /// The centre cut-off, then the exact Berne–Pechukas gap without divisions: with
    /// κ·r = rᵀadj(G)r / det G and σ₁₂² = 2r²/(κ·r),
    /// h = r − σ₁₂ > h_c ⟺ (r − h_c)² rᵀadj(G)r > 2r² det G (r > h_c).
    /// Exact (not a heuristic bound), so no interacting pair is ever skipped. For bodies of
    /// revolution, G = αI + δ_i n_i n_iᵀ + δ_j n_j n_jᵀ (α = a_i² + a_j², δ = c² − a²) and,
    /// with p = n_i·r, q = n_j·r, c = n_i·n_j and E = (α + δ_i)(α + δ_j) − δ_iδ_j c²,
    /// det G = αE and rᵀadj(G)r = E r² − δ_i(α + δ_j)p² − δ_j(α + δ_i)q² + 2cδ_iδ_j pq
    /// (docs/model.md#neighbour-list): three dot products instead of the 3×3 cofactors.
    #[inline(always)]
    fn may_interact(&self, ki: u32, kj: u32, si: &ClaySite, sj: &ClaySite, r: DVec3, rsq: f64) -> bool {
        if rsq >= self.cutsq {
            return false;
        }
        if self.p.gap != GapModel::BernePechukas {
            return true;
        }
        let gc = self.gap_cutoff(ki, kj);
        if self.axial.is_some() {
            return axial_kept(&self.axial_pre(ki, kj, si, sj, r), gc);
        }
        let rl = rsq.sqrt();
        if rl <= gc {
            return true;
        }
        let (q, det) = si.g.add(&sj.g).adj_form_det(r);
        let d = rl - gc;
        d * d * q <= 2.0 * rsq * det
    }

    #[inline]
    fn pair_screened(&self, ki: u32, kj: u32, si: &ClaySite, sj: &ClaySite, r: DVec3) -> Option<PairTerms> {
        self.evaluate(ki, kj, si, sj, r, self.gap_cutoff(ki, kj)).map(|(t, _)| t)
    }

    /// The screen and the closed form share the pair's dot products, E and |r| (bit for bit
    /// what [`PairInteraction::may_interact`] then [`PairInteraction::pair_screened`] give);
    /// other shapes and gaps take the two calls.
    #[inline(always)]
    fn pair_checked(&self, ki: u32, kj: u32, si: &ClaySite, sj: &ClaySite, r: DVec3, rsq: f64) -> Option<PairTerms> {
        let Some(wells) = self.axial_wells else {
            return if self.may_interact(ki, kj, si, sj, r, rsq) { self.pair_screened(ki, kj, si, sj, r) } else { None };
        };
        if rsq >= self.cutsq {
            return None;
        }
        let pre = self.axial_pre(ki, kj, si, sj, r);
        let gc = self.gap_cutoff(ki, kj);
        if !axial_kept(&pre, gc) {
            return None;
        }
        if self.p.weights == WeightModel::ClosestPoint {
            let o = self.axial_terms::<true>(ki, kj, si, sj, r, gc, wells, &pre)?;
            Some(self.assemble::<true>(si, sj, &o).0)
        } else {
            let o = self.axial_terms::<false>(ki, kj, si, sj, r, gc, wells, &pre)?;
            Some(self.assemble::<false>(si, sj, &o).0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;
    use rand::{Rng, SeedableRng};

    #[test]
    fn division_free_screen_agrees_with_the_gap_cutoff() {
        // the screen must reject exactly the pairs whose Berne–Pechukas gap exceeds h_c: the
        // closed form for bodies of revolution (one type, two types of different size) and
        // the cofactor form for a biaxial shape; the fused screen and evaluation of the force
        // loop gives what the screen and `pair` give
        let radial =
            [RadialParams { gamma_sb: 1.0, sigma: 0.01, c12: 0.0, c6: 1.0, c3: 1.0, h_th: 0.0005, a_q: 1e6, b_q: -1e3, c_q: -1.0 }; 6];
        let p = ClayParams {
            upsilon: 0.0,
            mu: 1.0,
            a_exp: 1.0,
            cutoff: 2.25,
            face_wells: DVec3::ONE,
            radial,
            forces: ForceModel::Exact,
            gap: GapModel::BernePechukas,
            weights: WeightModel::CentreLine,
            h_assoc: 0.02,
        };
        let shapes: [&[DVec3]; 3] =
            [&[DVec3::new(1.0, 1.0, 0.1)], &[DVec3::new(1.0, 1.0, 0.1), DVec3::new(0.6, 0.6, 0.15)], &[DVec3::new(1.0, 0.8, 0.1)]];
        for (case, radii) in shapes.into_iter().enumerate() {
            let c = Clay::new(p.clone(), radii);
            assert_eq!(c.axial.is_some(), case < 2, "closed form for bodies of revolution only");
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
            let (mut kept, mut near) = (0, 0);
            for _ in 0..40000 {
                let q = |rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
                    Quat::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize()
                };
                let (ki, kj) = (rng.gen_range(0..radii.len()) as u32, rng.gen_range(0..radii.len()) as u32);
                let (qi, qj) = (q(&mut rng), q(&mut rng));
                let (si, sj) = (c.site(ki, qi), c.site(kj, qj));
                let r = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5) * 4.4;
                if r.length() >= 2.25 || r.length() < 0.05 {
                    continue;
                }
                let gc = c.gap_cutoff(ki, kj);
                let full = c.evaluate(ki, kj, &si, &sj, r, gc);
                let screened = c.pair(ki, kj, &si, &sj, r);
                assert_eq!(full.is_some(), screened.is_some(), "screen and gap cut-off disagree at r = {r:?} (case {case})");
                // the force loop's fused screen and evaluation: the same terms, bit for bit
                assert_eq!(c.pair_checked(ki, kj, &si, &sj, r, r.length_squared()), screened, "fused at r = {r:?} (case {case})");
                kept += usize::from(full.is_some());
                let h = BpGeometry::new(&c.full_site(ki, qi).g, &c.full_site(kj, qj).g, r).gap();
                near += usize::from((h - gc).abs() < 0.05);
            }
            assert!(kept > 100 && near > 100, "some pairs interact, some lie near the gap cut-off (case {case}: {kept}, {near})");
        }
    }

    #[test]
    fn closed_form_for_bodies_of_revolution_equals_the_general_matrices() {
        // two platelet sizes, equal wells (χ constant: 1 with unit wells, the default) and
        // axial wells (χ varies),
        // several η, χ and weight exponents and both force models: every pair within the gap
        // cut-off at random separations and orientations, the closed form (the sites of
        // `site`) against the matrices (`full_site`), energy, force, torques, contact and details
        let radial =
            [RadialParams { gamma_sb: 1.0, sigma: 0.01, c12: 1e-3, c6: 2.0, c3: 1.0, h_th: 0.001, a_q: 2e5, b_q: -500.0, c_q: 0.5 }; 6];
        let base = ClayParams {
            upsilon: 0.0,
            mu: 1.0,
            a_exp: 1.0,
            cutoff: 2.25,
            face_wells: DVec3::ONE,
            radial,
            forces: ForceModel::Exact,
            gap: GapModel::BernePechukas,
            weights: WeightModel::CentreLine,
            h_assoc: 0.02,
        };
        let radii = [DVec3::new(1.0, 1.0, 0.1), DVec3::new(0.6, 0.6, 0.15)];
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let q = |rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
            Quat::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize()
        };
        let close = |a: DVec3, b: DVec3, scale: f64| (a - b).length() <= 1e-11 * scale;
        let mut compared = 0;
        for (upsilon, mu, a_exp, wells, forces) in [
            (0.0, 1.0, 1.0, DVec3::ONE, ForceModel::Exact),
            (0.0, 1.0, 1.0, DVec3::ONE, ForceModel::Reference),
            (1.0, 1.0, 1.0, DVec3::splat(0.5), ForceModel::Exact),
            (0.0, 2.0, 1.0, DVec3::splat(2.0), ForceModel::Reference),
            (1.0, 1.0, 1.0, DVec3::new(0.4, 0.4, 1.0), ForceModel::Exact),
            (2.0, 1.7, 1.5, DVec3::new(1.3, 1.3, 0.7), ForceModel::Exact),
            (1.3, 0.8, 1.0, DVec3::new(0.5, 0.5, 2.0), ForceModel::Reference),
        ] {
            // the closest-point weights with the exact force model of each set
            let weights = if forces == ForceModel::Exact {
                [WeightModel::CentreLine, WeightModel::ClosestPoint]
            } else {
                [WeightModel::CentreLine; 2]
            };
            for weights in weights {
                let c = Clay::new(ClayParams { upsilon, mu, a_exp, face_wells: wells, forces, weights, ..base.clone() }, &radii);
                assert!(c.axial_wells.is_some(), "bodies of revolution with axial wells take the closed form");
                for _ in 0..2000 {
                    let (ki, kj) = (rng.gen_range(0..2u32), rng.gen_range(0..2u32));
                    let (qi, qj) = (q(&mut rng), q(&mut rng));
                    let r = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize()
                        * (0.25 + 2.0 * rng.gen::<f64>());
                    let gc = c.gap_cutoff(ki, kj);
                    let (fi, fj) = (c.full_site(ki, qi), c.full_site(kj, qj));
                    let a = c.evaluate(ki, kj, &c.site(ki, qi), &c.site(kj, qj), r, gc);
                    let g = c.evaluate_general(ki, kj, &fi, &fj, r, gc);
                    // away from the gap cut-off, where the two may round to different sides
                    if (BpGeometry::new(&fi.g, &fj.g, r).gap() - gc).abs() < 1e-9 {
                        continue;
                    }
                    assert_eq!(a.is_some(), g.is_some(), "gap cut-off at r = {r:?}");
                    let (Some((a, ai)), Some((g, gi))) = (a, g) else { continue };
                    let scale = g.force_i.length().max(g.torque_i.length()).max(g.torque_j.length()).max(1e-300);
                    assert!((a.energy - g.energy).abs() <= 1e-11 * g.energy.abs().max(1e-300), "energy {} vs {}", a.energy, g.energy);
                    for (x, y) in [(a.force_i, g.force_i), (a.torque_i, g.torque_i), (a.torque_j, g.torque_j)] {
                        assert!(close(x, y, scale), "{x:?} vs {y:?} (υ {upsilon}, μ {mu}, A {a_exp}, types {ki} {kj})");
                    }
                    let (ca, cg) = (a.contact.expect("contact"), g.contact.expect("contact"));
                    assert!(
                        (ca.h - cg.h).abs() <= 1e-12
                            && (ai.eta - gi.eta).abs() <= 1e-12 * gi.eta
                            && (ai.chi - gi.chi).abs() <= 1e-12 * gi.chi
                    );
                    for (x, y) in [
                        (ca.gap_normal(), cg.gap_normal()),
                        (ca.arm_a, cg.arm_a),
                        (ca.arm_b, cg.arm_b),
                        (ca.arm_c_i, cg.arm_c_i),
                        (ca.arm_c_j, cg.arm_c_j),
                    ] {
                        assert!(close(x, y, 1.0), "contact {x:?} vs {y:?}");
                    }
                    assert_eq!(ai.faces, gi.faces);
                    for (x, y) in [(ai.w.0, gi.w.0), (ai.w.1, gi.w.1)] {
                        assert!((x - y).abs() <= 1e-12, "weights {:?} vs {:?}", ai.w, gi.w);
                    }
                    compared += 1;
                }
            }
        }
        assert!(compared > 15_000, "{compared} pairs compared");
        // unequal in-plane wells, a biaxial shape or the exact gap keep the matrices
        let cases = [
            (ClayParams { face_wells: DVec3::new(0.4, 0.5, 1.0), ..base.clone() }, radii[0]),
            (base.clone(), DVec3::new(1.0, 0.8, 0.1)),
            (ClayParams { gap: GapModel::Exact, ..base.clone() }, radii[0]),
        ];
        for (p, shape) in cases {
            assert!(Clay::new(p, &[shape]).axial_wells.is_none());
        }
    }
}
