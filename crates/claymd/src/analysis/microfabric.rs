//! Microfabric measures from the exact geometry of the platelets
//! ([model: microfabric](../../../docs/model.md#microfabric)): the nematic order, the local
//! alignment of associated pairs, associations classified from the **closest points** of the
//! two ellipsoids, face–face stacks, the gap histogram and the true overlaps.
//!
//! Every listed pair (i, j) whose centres are close enough to come within
//! [`H_RANGE`] (or `h_assoc`) is measured with the exact signed surface distance
//! d = max_ν [ν·r − √(νᵀG_iν) − √(νᵀG_jν)] ([`exact_gap`], positive apart, −depth when the
//! bodies overlap). The closest point of i is its support point in direction ν, where the
//! outward surface normal is ν (−ν on j): it lies on the **face** of a platelet when that
//! normal is within 45° of the platelet's normal n (|ν·n| ≥ 1/√2) and on the **rim**
//! otherwise. A pair is face–face, edge–face or edge–edge by the places of its two closest
//! points. This is a separate pass over the neighbour list, made only when observables are
//! written, so it costs the dynamics nothing.

use crate::interaction::clay::{Clay, ClaySite};
use crate::interaction::geometry::exact_gap;
use crate::interaction::PairInteraction;
use crate::math::{sym_eigen, DVec3, Sym3};
use crate::neighbor::NeighborList;
use crate::system::System;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Range of the gap histogram (µm): 0–200 nm.
pub const H_RANGE: f64 = 0.2;
/// Width of the histogram's fine bins (µm): 1 nm, from 0 to [`H_FINE`].
pub const H_FINE_BIN: f64 = 0.001;
/// End of the fine bins (µm): 20 nm, where double-layer barriers and contacts sit.
pub const H_FINE: f64 = 0.02;
/// Width of the coarse bins (µm): 10 nm, from [`H_FINE`] to [`H_RANGE`].
pub const H_BIN: f64 = 0.01;
/// Number of fine bins.
const FINE_BINS: usize = 20;
/// Number of histogram bins: 20 of 1 nm, then 18 of 10 nm.
pub const BINS: usize = FINE_BINS + 18;

/// The edges (µm) of histogram bin `k`.
pub fn bin_edges(k: usize) -> (f64, f64) {
    if k < FINE_BINS {
        (k as f64 * H_FINE_BIN, (k + 1) as f64 * H_FINE_BIN)
    } else {
        let lo = H_FINE + (k - FINE_BINS) as f64 * H_BIN;
        (lo, lo + H_BIN)
    }
}

/// The bin of gap `h` (µm; a negative gap in the first), or `None` at and beyond [`H_RANGE`].
pub fn bin_of(h: f64) -> Option<usize> {
    if h >= H_RANGE || h.is_nan() {
        return None;
    }
    let h = h.max(0.0);
    Some(if h < H_FINE {
        ((h / H_FINE_BIN) as usize).min(FINE_BINS - 1)
    } else {
        (FINE_BINS + ((h - H_FINE) / H_BIN) as usize).min(BINS - 1)
    })
}

/// |ν·n| at and above which a closest point is on the face (45°).
const FACE_COS: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// |n_i·n_j| at and above which a face–face pair joins a stack (normals within 20°): both
/// closest points on faces allows normals up to 90° apart (a wedge), a stack is parallel.
pub const STACK_COS: f64 = 0.939_692_620_785_908_4;

/// Where a pair's closest points lie: face–face, edge–face, edge–edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairClass {
    /// both closest points on faces
    FaceFace = 0,
    /// one on a face, the other on a rim
    EdgeFace = 1,
    /// both on rims
    EdgeEdge = 2,
}

/// The microfabric of one configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Microfabric {
    /// nematic order parameter S: the largest eigenvalue of Q = (3Φ − I)/2 (1 aligned, ≈ 0 random)
    pub nematic_s: f64,
    /// ⟨P2(n_i·n_j)⟩ = ⟨(3(n_i·n_j)² − 1)/2⟩ over associated pairs (NaN when none is associated)
    pub p2_local: f64,
    /// associated pairs (exact gap ≤ h_assoc) by closest points: face–face, edge–face, edge–edge
    pub cp: [u64; 3],
    /// mean number of platelets of a face–face stack (a connected cluster of ≥ 2 platelets
    /// joined by associated face–face pairs whose normals are within 20°); 0 when there is none
    pub stack_mean: f64,
    /// platelets of the largest face–face stack; 0 when there is none
    pub stack_max: u64,
    /// pairs per bin ([`BINS`] of them) of the exact gap ([`bin_edges`]: 1 nm to 20 nm, then 10 nm to 200 nm), by
    /// closest points (ff, ef, ee); overlapping pairs (d < 0) are counted in the first bin
    pub gaps: Vec<[u64; 3]>,
    /// pairs per bin of the potential's own gap (the Berne–Pechukas gap, or the exact gap
    /// under `gap = "exact"`), by closest points; pairs within the potential's centre cut-off
    /// only, a negative gap in the first bin (all zero without the clay potential)
    pub gaps_model: Vec<[u64; 3]>,
    /// pairs with exact gap below 200 nm whose energy along the line of centres has a barrier
    /// ([`Clay::barrier_gap`]), by closest points (zero without the clay potential)
    pub barrier: [u64; 3],
    /// of those, the pairs inside their barrier: the potential's gap below the barrier's
    pub inside: [u64; 3],
    /// median over the platelets with a face–face neighbour below 200 nm of the exact gap to
    /// the nearest one (µm; 0 when none has one)
    pub ff_nearest_p50: f64,
    /// median overlap depth over overlapping pairs (µm; 0 when none overlaps)
    pub overlap_p50: f64,
    /// 99th-percentile overlap depth over overlapping pairs (µm; 0 when none overlaps)
    pub overlap_p99: f64,
    /// largest overlap depth (µm; 0 when none overlaps)
    pub overlap_max: f64,
    /// per particle, in particle order: its associated pairs (exact gap ≤ h_assoc)
    #[serde(skip)]
    pub coordination: Vec<u32>,
}

impl Default for Microfabric {
    fn default() -> Self {
        Microfabric {
            nematic_s: 0.0,
            p2_local: f64::NAN,
            cp: [0; 3],
            stack_mean: 0.0,
            stack_max: 0,
            gaps: vec![[0; 3]; BINS],
            gaps_model: vec![[0; 3]; BINS],
            barrier: [0; 3],
            inside: [0; 3],
            ff_nearest_p50: 0.0,
            overlap_p50: 0.0,
            overlap_p99: 0.0,
            overlap_max: 0.0,
            coordination: Vec::new(),
        }
    }
}

/// One measured pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairGeometry {
    /// exact signed surface distance (µm)
    pub d: f64,
    /// class of the closest points
    pub class: PairClass,
}

/// The shape matrix G = R diag(radii²) Rᵀ of particle k.
fn shape(sys: &System, k: usize) -> Sym3 {
    let s = &sys.species[sys.particles.kind[k] as usize];
    Sym3::rotate_diag(&sys.particles.q[k].to_mat(), s.radii * s.radii)
}

/// The exact gap of two bodies with shape matrices `gi`, `gj`, normals `ni`, `nj` at
/// separation `r` (= x_j − x_i), and where their closest points lie.
pub fn classify(gi: &Sym3, gj: &Sym3, ni: DVec3, nj: DVec3, r: DVec3) -> PairGeometry {
    let e = exact_gap(gi, gj, r, r.normalize());
    let face_i = e.n.dot(ni).abs() >= FACE_COS;
    let face_j = e.n.dot(nj).abs() >= FACE_COS;
    let class = match (face_i, face_j) {
        (true, true) => PairClass::FaceFace,
        (false, false) => PairClass::EdgeEdge,
        _ => PairClass::EdgeFace,
    };
    PairGeometry { d: e.d, class }
}

/// Nearest-rank percentile `p` (0–100) of sorted values (0 for none).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn find(parent: &mut [u32], mut k: u32) -> u32 {
    while parent[k as usize] != k {
        let p = parent[k as usize];
        parent[k as usize] = parent[p as usize];
        k = p;
    }
    k
}

/// Stacks of face–face pairs: (mean size, largest size) over clusters of ≥ 2 platelets.
pub fn stacks(n: usize, ff_pairs: &[(u32, u32)]) -> (f64, u64) {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for &(i, j) in ff_pairs {
        let (a, b) = (find(&mut parent, i), find(&mut parent, j));
        if a != b {
            parent[a.max(b) as usize] = a.min(b);
        }
    }
    let mut size = vec![0u64; n];
    for k in 0..n as u32 {
        let root = find(&mut parent, k);
        size[root as usize] += 1;
    }
    let big: Vec<u64> = size.into_iter().filter(|&s| s >= 2).collect();
    if big.is_empty() {
        return (0.0, 0);
    }
    (big.iter().sum::<u64>() as f64 / big.len() as f64, *big.iter().max().expect("non-empty"))
}

/// One measured pair of [`measure`]: the partner, the exact geometry, n_i·n_j, and with the
/// clay potential the potential's gap and whether the pair is inside its barrier (`None`: no
/// barrier on its line of centres).
type Measured = (u32, PairGeometry, f64, Option<(f64, Option<bool>)>);

/// The microfabric of `sys` over the pairs within the centre range of `nl` (the pairs of a
/// plain list; with a gap-aware list, every pair within its r_list, listed anew), counting a
/// pair as associated when its exact gap is ≤ `h_assoc` (µm). With the clay potential `clay`,
/// also the histogram of its own gap and the pairs inside their barriers.
pub fn measure(sys: &System, nl: &NeighborList, h_assoc: f64, clay: Option<&Clay>) -> Microfabric {
    let n = sys.len();
    let mut out = Microfabric::default();
    if n == 0 {
        return out;
    }
    let fab = super::fabric(sys);
    let (eig, _) = sym_eigen(&fab);
    out.nematic_s = 0.5 * (3.0 * eig[2] - 1.0);
    if nl.start.len() != n + 1 {
        return out;
    }
    // a gap-aware list leaves out pairs that cannot reach the gap cut-off, which the
    // histogram and the associations still see: list every pair within the centre range
    let all;
    let nl = match nl.gap_filter {
        Some(_) => {
            all = NeighborList::centre_pairs(sys, nl.r_list);
            &all
        }
        None => nl,
    };
    let reach = H_RANGE.max(h_assoc);
    let rim: Vec<f64> = (0..n).map(|k| sys.species[sys.particles.kind[k] as usize].radii.max_element()).collect();
    let shapes: Vec<Sym3> = (0..n).into_par_iter().map(|k| shape(sys, k)).collect();
    let normals: Vec<DVec3> = (0..n).into_par_iter().map(|k| sys.normal(k)).collect();
    let p = &sys.particles;
    let sites: Vec<ClaySite> = match clay {
        Some(c) => (0..n).into_par_iter().map(|k| c.site(p.kind[k], p.q[k])).collect(),
        None => Vec::new(),
    };
    // the potential's gap of a pair within its centre cut-off, and its place against its barrier
    let model = |i: usize, j: usize, r: DVec3, exact: f64| -> Option<(f64, Option<bool>)> {
        let c = clay?;
        if r.length_squared() > c.params().cutoff * c.params().cutoff {
            return None;
        }
        let (_, info) = c.evaluate(p.kind[i], p.kind[j], &sites[i], &sites[j], r, f64::INFINITY)?;
        let inside = (exact < H_RANGE).then(|| c.barrier_gap(&info, c.gap_cutoff(p.kind[i], p.kind[j])).map(|hb| info.h < hb)).flatten();
        Some((info.h, inside))
    };
    // per first member, in list order
    let rows: Vec<Vec<Measured>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut row = Vec::new();
            for k in nl.start[i] as usize..nl.start[i + 1] as usize {
                let j = nl.partner[k] as usize;
                let r = sys.domain.minimum_image(p.x[j] - p.x[i]);
                let len = r.length();
                // d is a maximum over directions: its value along r̂ is a lower bound
                let u = r / len;
                let near = len <= rim[i] + rim[j] + reach
                    && len - shapes[i].mul_vec(u).dot(u).sqrt() - shapes[j].mul_vec(u).dot(u).sqrt() <= reach;
                // the Berne–Pechukas gap can be far below the exact one (an edge-to-face T
                // touches in it at an exact gap of 0.32 µm), so the potential sees pairs of its own
                let g = near.then(|| classify(&shapes[i], &shapes[j], normals[i], normals[j], r));
                let m = model(i, j, r, g.map_or(f64::INFINITY, |g| g.d));
                let g = match (g, m) {
                    (Some(g), _) => g,
                    (None, Some((h, _))) if h < H_RANGE => classify(&shapes[i], &shapes[j], normals[i], normals[j], r),
                    _ => continue,
                };
                row.push((j as u32, g, normals[i].dot(normals[j]), m));
            }
            row
        })
        .collect();
    let (mut p2_sum, mut assoc) = (0.0, 0u64);
    let mut ff_pairs = Vec::new();
    let mut overlaps = Vec::new();
    let mut ff_nearest = vec![f64::INFINITY; n];
    out.coordination = vec![0; n];
    for (i, row) in rows.iter().enumerate() {
        for &(j, g, cos, m) in row {
            let c = g.class as usize;
            if g.d < 0.0 {
                overlaps.push(-g.d);
            }
            if let Some((h, inside)) = m {
                if let Some(bin) = bin_of(h) {
                    out.gaps_model[bin][c] += 1;
                }
                if let Some(inside) = inside {
                    out.barrier[c] += 1;
                    out.inside[c] += u64::from(inside);
                }
            }
            if g.d < H_RANGE && g.class == PairClass::FaceFace {
                for k in [i, j as usize] {
                    ff_nearest[k] = ff_nearest[k].min(g.d);
                }
            }
            if let Some(bin) = bin_of(g.d) {
                out.gaps[bin][c] += 1;
            }
            if g.d <= h_assoc {
                out.coordination[i] += 1;
                out.coordination[j as usize] += 1;
                out.cp[c] += 1;
                p2_sum += 0.5 * (3.0 * cos * cos - 1.0);
                assoc += 1;
                if g.class == PairClass::FaceFace && cos.abs() >= STACK_COS {
                    ff_pairs.push((i as u32, j));
                }
            }
        }
    }
    if assoc > 0 {
        out.p2_local = p2_sum / assoc as f64;
    }
    (out.stack_mean, out.stack_max) = stacks(n, &ff_pairs);
    let mut nearest: Vec<f64> = ff_nearest.into_iter().filter(|d| d.is_finite()).collect();
    nearest.sort_by(f64::total_cmp);
    out.ff_nearest_p50 = percentile(&nearest, 50.0);
    overlaps.sort_by(f64::total_cmp);
    out.overlap_p50 = percentile(&overlaps, 50.0);
    out.overlap_p99 = percentile(&overlaps, 99.0);
    out.overlap_max = overlaps.last().copied().unwrap_or(0.0);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;
    use crate::system::{Domain, Particles, Species};
    use rand::SeedableRng;
    use std::f64::consts::FRAC_PI_2;

    fn system(place: &[(DVec3, Quat)], side: f64) -> System {
        let mut p = Particles::default();
        for (k, (x, q)) in place.iter().enumerate() {
            p.push(k as u64 + 1, 0, *x, *q);
        }
        System {
            particles: p,
            species: vec![Species::new(DISC, 2.6)],
            domain: Domain::new(DVec3::ZERO, DVec3::splat(side)),
            step: 0,
            time: 0.0,
        }
    }

    fn listed(sys: &mut System) -> NeighborList {
        let mut nl = NeighborList::new(2.25, 0.1);
        nl.build(sys).unwrap();
        nl
    }

    const DISC: DVec3 = DVec3::new(1.0, 1.0, 0.1);

    fn g(q: Quat) -> Sym3 {
        Sym3::rotate_diag(&q.to_mat(), DISC * DISC)
    }

    #[test]
    fn parallel_platelets_offset_sideways_are_face_face_by_their_closest_points() {
        // the centre-line weights call these 28 %, 2 % and 0.1 % face–face (issue 11)
        let flat = g(Quat::IDENTITY);
        for offset in [0.0, 0.2, 0.5, 1.0, 1.5] {
            let r = DVec3::new(offset, 0.0, 0.21);
            let pg = classify(&flat, &flat, DVec3::Z, DVec3::Z, r);
            assert_eq!(pg.class, PairClass::FaceFace, "offset {offset}: {pg:?}");
            assert!(pg.d > 0.0, "offset {offset}: gap {}", pg.d);
            if offset == 0.0 {
                assert!((pg.d - 0.01).abs() < 1e-12, "coaxial faces: the gap is 10 nm, not {}", pg.d);
            }
        }
    }

    #[test]
    fn a_t_junction_is_edge_face_and_coplanar_rims_are_edge_edge() {
        let flat = g(Quat::IDENTITY);
        let q = Quat::from_axis_angle(DVec3::X, FRAC_PI_2);
        let upright = g(q);
        let n_up = q.to_mat().col(2);
        // the rim of the upright platelet 10 nm above the face of the flat one
        let t = classify(&flat, &upright, DVec3::Z, n_up, DVec3::new(0.0, 0.0, 1.11));
        assert_eq!(t.class, PairClass::EdgeFace);
        assert!((t.d - 0.01).abs() < 1e-9, "{}", t.d);
        // and the other way round
        let t = classify(&upright, &flat, n_up, DVec3::Z, DVec3::new(0.0, 0.0, -1.11));
        assert_eq!(t.class, PairClass::EdgeFace);
        let e = classify(&flat, &flat, DVec3::Z, DVec3::Z, DVec3::new(2.01, 0.0, 0.0));
        assert_eq!(e.class, PairClass::EdgeEdge);
        assert!((e.d - 0.01).abs() < 1e-9);
    }

    #[test]
    fn the_nematic_order_is_one_aligned_and_near_zero_random() {
        let aligned: Vec<(DVec3, Quat)> = (0..8).map(|k| (DVec3::splat(k as f64), Quat::from_axis_angle(DVec3::Z, k as f64))).collect();
        let m = measure(&system(&aligned, 40.0), &NeighborList::new(2.25, 0.1), 0.02, None);
        assert!((m.nematic_s - 1.0).abs() < 1e-12, "S = {}", m.nematic_s);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let random: Vec<(DVec3, Quat)> = (0..2000).map(|_| (DVec3::ZERO, crate::math::random_orientation(&mut rng))).collect();
        let m = measure(&system(&random, 40.0), &NeighborList::new(2.25, 0.1), 0.02, None);
        // the largest eigenvalue of a sample Q of N random axes is O(1/√N) (≈ 0.03 at N = 2000)
        assert!(m.nematic_s > 0.0 && m.nematic_s < 0.06, "S = {}", m.nematic_s);
    }

    #[test]
    fn a_built_stack_is_one_face_face_cluster_with_aligned_neighbours() {
        // a stack of four platelets 15 nm apart, a pair of two, one edge-on platelet standing
        // 15 nm above the stack's top face (a T), and one far away
        let up = Quat::from_axis_angle(DVec3::X, FRAC_PI_2);
        let mut place: Vec<(DVec3, Quat)> = (0..4).map(|k| (DVec3::new(5.0, 5.0, 5.0 + 0.215 * k as f64), Quat::IDENTITY)).collect();
        place.push((DVec3::new(5.0, 5.0, 5.0 + 3.0 * 0.215 + 0.1 + 0.015 + 1.0), up));
        place.push((DVec3::new(12.0, 5.0, 5.0), Quat::IDENTITY));
        place.push((DVec3::new(12.3, 5.0, 5.215), Quat::IDENTITY));
        place.push((DVec3::new(12.0, 12.0, 12.0), Quat::IDENTITY));
        let mut sys = system(&place, 20.0);
        let nl = listed(&mut sys);
        let m = measure(&sys, &nl, 0.02, None);
        assert_eq!(m.cp, [4, 1, 0], "three pairs in the stack, one in the pair of two, the T: {:?}", m.cp);
        assert_eq!((m.stack_mean, m.stack_max), (3.0, 4));
        // ⟨P2⟩: four parallel pairs (1) and the T (−½)
        assert!((m.p2_local - (4.0 - 0.5) / 5.0).abs() < 1e-12, "{}", m.p2_local);
        // every associated gap is 15–18 nm: fine bins of 1 nm, and none elsewhere
        let sum = |r: std::ops::Range<usize>| r.fold([0; 3], |a, k| [a[0] + m.gaps[k][0], a[1] + m.gaps[k][1], a[2] + m.gaps[k][2]]);
        assert_eq!(sum(14..18), [4, 1, 0], "{:?}", m.gaps);
        assert_eq!(sum(0..14), [0; 3]);
        assert!((bin_edges(14).0 - 0.014).abs() < 1e-15 && (bin_edges(17).1 - 0.018).abs() < 1e-15);
        assert_eq!(
            (bin_of(-0.01), bin_of(0.0195), bin_of(0.02), bin_of(0.1995), bin_of(0.2)),
            (Some(0), Some(19), Some(20), Some(37), None)
        );
        assert_eq!((m.overlap_p50, m.overlap_p99, m.overlap_max), (0.0, 0.0, 0.0));
        // a wedge: face–face by closest points, normals 40° apart, is not a stack
        let tilt = Quat::from_axis_angle(DVec3::Y, 40f64.to_radians());
        let (s40, c40) = 40f64.to_radians().sin_cos();
        // the lowest point of the tilted disc, `low` below its centre and `x` aside, 15 nm above
        // the centre of the flat one's top face (so the true gap is at most 15 nm)
        let low = (s40 * s40 + 0.01 * c40 * c40).sqrt();
        let x = 0.99 * s40 * c40 / low;
        let mut wedge = system(&[(DVec3::splat(5.0), Quat::IDENTITY), (DVec3::new(5.0 - x, 5.0, 5.0 + 0.1 + 0.015 + low), tilt)], 20.0);
        let nl = listed(&mut wedge);
        let m = measure(&wedge, &nl, 0.02, None);
        assert_eq!((m.cp, m.stack_max), ([1, 0, 0], 0), "{m:?}");
        // non-stacked platelets far apart: nothing associated, P2 undefined
        let mut far = system(&[(DVec3::splat(2.0), Quat::IDENTITY), (DVec3::splat(9.0), up)], 20.0);
        let nl = listed(&mut far);
        let m = measure(&far, &nl, 0.02, None);
        assert_eq!((m.cp, m.stack_max), ([0; 3], 0));
        assert!(m.p2_local.is_nan());
    }

    #[test]
    fn overlaps_are_the_exact_depths() {
        // coaxial faces 30 nm into each other, coplanar rims 50 nm into each other
        let mut sys = system(
            &[
                (DVec3::new(3.0, 3.0, 3.0), Quat::IDENTITY),
                (DVec3::new(3.0, 3.0, 3.17), Quat::IDENTITY),
                (DVec3::new(10.0, 10.0, 10.0), Quat::IDENTITY),
                (DVec3::new(11.95, 10.0, 10.0), Quat::IDENTITY),
            ],
            20.0,
        );
        let nl = listed(&mut sys);
        let m = measure(&sys, &nl, 0.02, None);
        assert!((m.overlap_max - 0.05).abs() < 1e-9 && (m.overlap_p99 - 0.05).abs() < 1e-9, "{m:?}");
        assert!((m.overlap_p50 - 0.03).abs() < 1e-9, "{m:?}");
        assert_eq!(m.cp, [1, 0, 1]);
        assert_eq!(m.gaps[0], [1, 0, 1], "overlapping pairs count in the first bin");
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 100.0);
        assert_eq!(percentile(&v, 99.0), 198.0);
        assert_eq!(percentile(&[3.0], 99.0), 3.0);
        assert_eq!(percentile(&[], 50.0), 0.0);
    }

    #[test]
    fn stacks_are_connected_face_face_clusters() {
        // 0-1-2 a stack of three, 5-6 a pair, 3, 4, 7 alone
        assert_eq!(stacks(8, &[(0, 1), (1, 2), (5, 6)]), (2.5, 3));
        assert_eq!(stacks(4, &[]), (0.0, 0));
        assert_eq!(stacks(3, &[(0, 2), (2, 1), (0, 1)]), (3.0, 3));
    }
}
