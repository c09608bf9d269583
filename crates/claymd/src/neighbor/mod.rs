//! Neighbour search: a cell list bins particles, a Verlet half list with a skin keeps every
//! pair whose centre distance is below r_c + skin, rebuilt only when some pair could have
//! come closer than r_c since the last build.
//!
//! With a gap filter (the clay potential, whose pairs interact only while their surface gap is
//! below a gap cut-off h_c), the list keeps only the pairs within r_c + skin whose gap **can**
//! come below h_c before the next rebuild, from a bound that holds for the Berne–Pechukas and
//! the exact gap alike, and with the Berne–Pechukas gap also from a bound of its own
//! ([`GapFilter`]); the rebuild rule then watches rotations too.
//!
//! The half list holds, for each particle i, its partners j > i in ascending order, and a
//! transposed index lists for each j the pairs where it is the second member (also ascending
//! in i). The force loop sums each particle's pair terms in ascending partner order, so the
//! forces do not depend on when the list was built, on the cell layout or on the thread count.

pub mod cells;

use crate::error::{Error, Result};
use crate::math::{DMat3, DVec3, Quat};
use crate::system::{Domain, System};
use cells::CellGrid;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Verlet half list in compressed-row form.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// list cut-off r_c + skin (µm)
    pub r_list: f64,
    /// skin (µm)
    pub skin: f64,
    /// pair range of particle i: `start[i]..start[i+1]`
    pub start: Vec<u32>,
    /// second member j of each pair (j > i)
    pub partner: Vec<u32>,
    /// first member i of each pair
    pub first: Vec<u32>,
    /// range of particle j in `as_second`: `second_start[j]..second_start[j+1]`
    pub second_start: Vec<u32>,
    /// pair indices where the particle is the second member, ascending in the first member
    pub as_second: Vec<u32>,
    /// state at the last build, for the rebuild decision
    pub reference: ListReference,
    /// number of builds so far
    pub builds: u64,
    /// the gap filter, for potentials with a gap cut-off (None: every pair within r_list)
    pub gap_filter: Option<GapFilter>,
}

/// Which pairs within r_c + skin a gap-aware list keeps.
///
/// For ellipsoids with shape matrices G_k = R_k diag(a_k², b_k², c_k²) R_kᵀ, the support
/// half-width along a unit vector u is s_k(u) = √(uᵀG_k u) = |D_k R_kᵀ u|. For G = G_i + G_j and
/// unit u, (uᵀG⁻¹u)(uᵀGu) ≥ 1 (Cauchy–Schwarz on G^½u, G^−½u), so the Berne–Pechukas contact
/// distance σ₁₂ = (½ r̂ᵀG⁻¹r̂)^−½ ≤ √(2(s_i² + s_j²)); and the exact gap d ≥ r − s_i − s_j ≥
/// r − √(2(s_i² + s_j²)). Either gap is ≤ h_c only if, with S_k(r) = |D_k R_kᵀ r| = r s_k(r̂),
///
///   f(r) = r² − h_c r ≤ √(2(S_i(r)² + S_j(r)²)).
///
/// Until the next rebuild the pair vector moves by |Δr| ≤ δ = skin (the translation rule) and
/// each body turns by an angle θ_k with a_max,k · 2 sin(θ_k/2) ≤ w = skin/2 (the rotation rule);
/// then S_k(r) ≤ S_k(r₀) + a_k δ + w (r₀ + δ), and f is increasing beyond h_c/2, so a pair is
/// left out when r₀ − δ ≥ h_c/2 and f(r₀ − δ) > √(2(U_i² + U_j²)) with U_k that bound. No pair
/// that can interact before the next rebuild is left out.
///
/// **With the Berne–Pechukas gap** (`berne_pechukas`, the clay potential's default gap model)
/// and oblate bodies of revolution (semi-axes a_k = b_k ≥ c_k, normals n_k), a pair is also
/// left out when its Berne–Pechukas gap h = r − σ₁₂ cannot come within h_c
/// (docs/model.md#neighbour-list). With G = G_i + G_j = αI + δ_i n_in_iᵀ + δ_j n_jn_jᵀ
/// (α = a_i² + a_j², δ_k = c_k² − a_k² ≤ 0), p = n_i·r̂, q = n_j·r̂, c = n_i·n_j,
///
///   r̂ᵀG⁻¹r̂ = 1/α + (A p² + B q² + 2C c p q) / (α E),
///
/// A = −δ_i(α + δ_j), B = −δ_j(α + δ_i), C = δ_iδ_j, E = (α + δ_i)(α + δ_j) − C c² > 0, and
/// σ₁₂² = 2 / r̂ᵀG⁻¹r̂. Until the next rebuild the angle between n_i and r̂ changes by at most
/// θ_i + β (θ_k = 2 asin(w / 2a_max,k) the rotation rule's largest turn, β = asin(δ/r₀) the
/// largest turn of r̂), that between n_j and r̂ by θ_j + β, that between the normals by
/// θ_i + θ_j; over those ranges of p, q, c the numerator is bounded below (the cross term by
/// its sign where the ranges fix it; the whole by 0, since A B ≥ C²c²) and E above, which
/// bounds σ₁₂ above by σ_max; the pair is left out when r₀ − δ − σ_max > h_c. Facing platelets
/// of a stack 0.75 µm apart and side-by-side ones offset by more than about a thickness are
/// left out this way, which the support bound above cannot do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GapFilter {
    /// the largest gap cut-off h_c of the potential (µm)
    pub h_c: f64,
    /// the potential's gap is the Berne–Pechukas gap (so its bound may be used too)
    pub berne_pechukas: bool,
}

/// One body as the gap filter sees it at a build.
#[derive(Clone, Copy, Debug)]
struct FilterBody {
    /// D_k R_kᵀ (the support bound)
    m: DMat3,
    /// largest semi-axis a_max,k
    a_max: f64,
    /// oblate body of revolution: its normal, a_k², δ_k = c_k² − a_k² and the largest turn θ_k
    axial: Option<Axial>,
}

/// An oblate body of revolution as the Berne–Pechukas bound sees it.
#[derive(Clone, Copy, Debug)]
struct Axial {
    /// normal n_k at the build
    n: DVec3,
    /// a_k²
    a2: f64,
    /// δ_k = c_k² − a_k² (≤ 0)
    d: f64,
    /// cos θ_k, sin θ_k of the rotation rule's largest turn
    turn: (f64, f64),
}

/// cos and sin of the sum of two angles given by theirs.
fn add_angles((ca, sa): (f64, f64), (cb, sb): (f64, f64)) -> (f64, f64) {
    (ca * cb - sa * sb, sa * cb + ca * sb)
}

/// The range of |cos| over the angles within Δ of γ = acos(x) (clamped to [0, π]), Δ given by
/// (cos Δ, sin Δ) with 0 ≤ Δ < π/2: (least, largest, the sign of cos over the whole range, 0
/// where the range reaches π/2). No trigonometric call: cos(γ ∓ Δ) = x cos Δ ± sin γ sin Δ.
fn cos_range(x: f64, (cd, sd): (f64, f64)) -> (f64, f64, f64) {
    let x = x.clamp(-1.0, 1.0);
    let sx = (1.0 - x * x).max(0.0).sqrt();
    // γ − Δ ≤ 0 ⟺ x ≥ cos Δ; γ + Δ ≥ π ⟺ x ≤ −cos Δ
    let at_lo = if x >= cd { 1.0 } else { x * cd + sx * sd };
    let at_hi = if x <= -cd { -1.0 } else { x * cd - sx * sd };
    let largest = at_lo.abs().max(at_hi.abs());
    // the range reaches π/2 ⟺ |γ − π/2| ≤ Δ ⟺ |x| ≤ sin Δ
    if x.abs() <= sd {
        (0.0, largest, 0.0)
    } else {
        (at_lo.abs().min(at_hi.abs()), largest, x.signum())
    }
}

/// Upper bound of the Berne–Pechukas contact distance σ₁₂ of two oblate bodies of revolution
/// ([`GapFilter`]) over every state the rebuild rule allows: the pair vector `d` (length `r0`)
/// moved by at most `delta` (< r0), body k turned by at most θ_k.
fn sigma_bound(d: DVec3, r0: f64, delta: f64, bi: &Axial, bj: &Axial) -> f64 {
    // a little slack against round-off
    const EPS: f64 = 1e-9;
    let alpha = bi.a2 + bj.a2;
    let sb = delta / r0;
    let beta = ((1.0 - sb * sb).max(0.0).sqrt(), sb);
    let (dp, dq, dc) = (add_angles(bi.turn, beta), add_angles(bj.turn, beta), add_angles(bi.turn, bj.turn));
    if dp.0 <= 0.0 || dq.0 <= 0.0 || dc.0 <= 0.0 {
        // turns of π/2 or more: any direction, the largest σ₁₂ = √(2α)
        return (2.0 * alpha).sqrt() * (1.0 + EPS);
    }
    let u = d / r0;
    let (plo, phi, ps) = cos_range(bi.n.dot(u), dp);
    let (qlo, qhi, qs) = cos_range(bj.n.dot(u), dq);
    let (clo, chi, cs) = cos_range(bi.n.dot(bj.n), dc);
    let (di, dj) = (bi.d, bj.d);
    let (a, b, c) = (-di * (alpha + dj), -dj * (alpha + di), di * dj);
    let cross = if ps * qs * cs > 0.0 { 2.0 * c * clo * plo * qlo } else { -2.0 * c * chi * phi * qhi };
    let numerator = (a * plo * plo + b * qlo * qlo + cross).max(0.0);
    let e_max = (alpha + di) * (alpha + dj) - c * clo * clo;
    let inv_lo = (1.0 + numerator / e_max) / alpha;
    (2.0 / inv_lo).sqrt() * (1.0 + EPS)
}

/// Positions and box at the last build (part of the checkpoint, so that a resumed run makes
/// the same rebuild decisions and wraps positions at the same steps).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ListReference {
    /// positions at the build (wrapped)
    pub x: Vec<DVec3>,
    /// box lengths at the build
    pub len: DVec3,
    /// orientations at the build (kept with a gap filter, whose rebuild rule watches rotations)
    #[serde(default)]
    pub q: Vec<Quat>,
}

/// A spatial order of the particles: the cells of edge ≥ `r_list` in x-fastest order, the
/// members of each cell by their current index (a stable, deterministic order). `order[k]` is
/// the current index of the particle that goes to place k.
pub fn spatial_order(sys: &System, r_list: f64) -> Vec<u32> {
    CellGrid::build(&sys.particles.x, &sys.domain, r_list).into_members()
}

impl NeighborList {
    /// Empty list for cut-off `r_cut` and `skin`.
    pub fn new(r_cut: f64, skin: f64) -> Self {
        NeighborList { r_list: r_cut + skin, skin, ..Default::default() }
    }

    /// The same list, keeping only the pairs whose gap can come within `h_c` ([`GapFilter`]).
    pub fn with_gap_filter(mut self, h_c: Option<f64>) -> Self {
        self.gap_filter = h_c.map(|h_c| GapFilter { h_c, berne_pechukas: false });
        self
    }

    /// With a gap filter: whether the potential's gap is the Berne–Pechukas gap, so that the
    /// filter may also use its bound ([`GapFilter`]).
    pub fn with_berne_pechukas_gap(mut self, on: bool) -> Self {
        if let Some(f) = &mut self.gap_filter {
            f.berne_pechukas = on;
        }
        self
    }

    /// Every pair of `sys` whose centre distance is now below `r_list` (no skin, no gap
    /// filter; positions need not be wrapped): for measures that look beyond the gap cut-off.
    pub fn centre_pairs(sys: &System, r_list: f64) -> NeighborList {
        let mut nl = NeighborList::new(r_list, 0.0);
        nl.build_from(&sys.particles.x, &[], sys, &sys.domain);
        nl
    }

    /// Number of pairs in the list.
    pub fn pairs(&self) -> usize {
        self.partner.len()
    }

    /// Check that the box supports single-image minimum convention for this list.
    pub fn check_box(&self, domain: &Domain) -> Result<()> {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            if domain.len[k] < 2.0 * self.r_list {
                return Err(Error::Box(format!(
                    "L{axis} = {} µm is below 2 × (cut-off + skin) = {} µm; use a larger sample \
                     (claymd keeps one periodic image per pair)",
                    domain.len[k],
                    2.0 * self.r_list
                )));
            }
        }
        Ok(())
    }

    /// True when some pair may have come within r_c since the last build:
    /// 2 max|Δx| + r_list · max|ΔL/L| > skin, with Δx measured after removing the affine
    /// box deformation; with a gap filter also when some body's rim has turned by more than
    /// skin/2 (2 a sin(θ/2) > skin/2). Conservative for any motion and any box change.
    pub fn needs_rebuild(&self, sys: &System) -> bool {
        let rf = &self.reference;
        let turns = self.gap_filter.is_some();
        if rf.x.len() != sys.len() || (turns && rf.q.len() != sys.len()) {
            return true;
        }
        let len = sys.domain.len;
        let strain = ((len - rf.len) / rf.len).abs().max_element();
        let scale = len / rf.len;
        // reference positions mapped affinely into the current box, which deforms about its
        // centre (the centre stays fixed)
        let centre = sys.domain.lo + 0.5 * len;
        let p = &sys.particles;
        // one pass: the largest squared displacement and the largest rim displacement
        // 2 a_k sin(θ_k/2), θ_k the angle between the orientation now and at the build
        let (max_d2, max_turn) = (0..sys.len())
            .into_par_iter()
            .with_min_len(crate::PARTICLES_PER_TASK)
            .map(|k| {
                let mapped = centre + (rf.x[k] - centre) * scale;
                let d2 = sys.domain.minimum_image(p.x[k] - mapped).length_squared();
                if !turns {
                    return (d2, 0.0);
                }
                let (a, b) = (rf.q[k], p.q[k]);
                // vector part of a* b: sin(θ/2) times the axis, over |a||b|
                let (va, vb) = (DVec3::new(a.x, a.y, a.z), DVec3::new(b.x, b.y, b.z));
                let v = a.w * vb - b.w * va - va.cross(vb);
                let s = v.length() / (a.norm_sq() * b.norm_sq()).sqrt();
                (d2, 2.0 * sys.species[p.kind[k] as usize].radii.max_element() * s)
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        2.0 * max_turn > self.skin || 2.0 * max_d2.sqrt() + self.r_list * strain > self.skin
    }

    /// Wrap positions into the box and rebuild the list from scratch.
    pub fn build(&mut self, sys: &mut System) -> Result<()> {
        self.check_box(&sys.domain)?;
        sys.wrap_all();
        let q = if self.gap_filter.is_some() { sys.particles.q.clone() } else { Vec::new() };
        self.build_from(&sys.particles.x, &q, sys, &sys.domain);
        self.reference = ListReference { x: sys.particles.x.clone(), len: sys.domain.len, q };
        Ok(())
    }

    /// Rebuild from saved reference positions without touching the system (used on resume, so
    /// the list and its reference are exactly those of the uninterrupted run).
    pub fn restore(&mut self, reference: ListReference, sys: &System) -> Result<()> {
        self.check_box(&sys.domain)?;
        let mut d = sys.domain.clone();
        d.len = reference.len;
        self.build_from(&reference.x, &reference.q, sys, &d);
        self.reference = reference;
        Ok(())
    }

    /// Build from positions `x` (and, with a gap filter, orientations `q`; the shapes come
    /// from `sys`'s species).
    fn build_from(&mut self, x: &[DVec3], q: &[Quat], sys: &System, domain: &Domain) {
        let n = x.len();
        let grid = CellGrid::build(x, domain, self.r_list);
        let rl2 = self.r_list * self.r_list;
        // with a gap filter: D_k R_kᵀ and the largest radius of each body
        let filter = self.gap_filter.filter(|_| q.len() == n);
        let (delta, w) = (self.skin, 0.5 * self.skin);
        let shapes: Vec<FilterBody> = match filter {
            Some(GapFilter { berne_pechukas, .. }) => (0..n)
                .into_par_iter()
                .map(|k| {
                    let radii = sys.species[sys.particles.kind[k] as usize].radii;
                    let rot = q[k].to_mat();
                    let a_max = radii.max_element();
                    let axial = (berne_pechukas && radii.x == radii.y && radii.z <= radii.x).then(|| {
                        // θ = 2 asin(s), s = w / 2a_max: cos θ = 1 − 2s², sin θ = 2s√(1 − s²)
                        let s = (w / (2.0 * a_max)).min(1.0);
                        let turn = (1.0 - 2.0 * s * s, 2.0 * s * (1.0 - s * s).sqrt());
                        Axial { n: rot * DVec3::Z, a2: radii.x * radii.x, d: radii.z * radii.z - radii.x * radii.x, turn }
                    });
                    FilterBody { m: DMat3::from_diagonal(radii) * rot.transpose(), a_max, axial }
                })
                .collect(),
            None => Vec::new(),
        };
        let keep = |i: usize, j: usize, d: DVec3| -> bool {
            let Some(GapFilter { h_c, .. }) = filter else { return true };
            let r0 = d.length();
            let rho = r0 - delta;
            if rho < 0.5 * h_c {
                return true;
            }
            let f = rho * rho - h_c * rho;
            let u = |b: &FilterBody| (b.m * d).length() + b.a_max * delta + w * (r0 + delta);
            let (bi, bj) = (&shapes[i], &shapes[j]);
            let (ui, uj) = (u(bi), u(bj));
            if f > 0.0 && f * f > 2.0 * (ui * ui + uj * uj) {
                return false;
            }
            match (&bi.axial, &bj.axial) {
                (Some(ai), Some(aj)) => rho - sigma_bound(d, r0, delta, ai, aj) <= h_c,
                _ => true,
            }
        };
        const BLOCK: usize = 256;
        let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let lo = b * BLOCK;
                let hi = ((b + 1) * BLOCK).min(n);
                let mut counts = Vec::with_capacity(hi - lo);
                let mut partners = Vec::new();
                for i in lo..hi {
                    let before = partners.len();
                    let xi = x[i];
                    grid.for_each_candidate(i, |j| {
                        if j > i {
                            let d = domain.minimum_image(x[j] - xi);
                            if d.length_squared() < rl2 && keep(i, j, d) {
                                partners.push(j as u32);
                            }
                        }
                    });
                    partners[before..].sort_unstable();
                    counts.push((partners.len() - before) as u32);
                }
                (counts, partners)
            })
            .collect();
        self.start.clear();
        self.start.reserve(n + 1);
        self.partner.clear();
        self.start.push(0);
        for (counts, partners) in &blocks {
            let mut s = *self.start.last().unwrap();
            for c in counts {
                s += c;
                self.start.push(s);
            }
            self.partner.extend_from_slice(partners);
        }
        // first member of each pair, and the transposed index
        self.first.clear();
        self.first.resize(self.partner.len(), 0);
        let mut count = vec![0u32; n + 1];
        for i in 0..n {
            for p in self.start[i] as usize..self.start[i + 1] as usize {
                self.first[p] = i as u32;
                count[self.partner[p] as usize + 1] += 1;
            }
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        self.second_start = count.clone();
        self.as_second.clear();
        self.as_second.resize(self.partner.len(), 0);
        for p in 0..self.partner.len() {
            let j = self.partner[p] as usize;
            self.as_second[count[j] as usize] = p as u32;
            count[j] += 1;
        }
        self.builds += 1;
    }
}

#[cfg(test)]
mod tests;
