//! Pair interactions and the force loop.
//!
//! A [`PairInteraction`] has one job: given two particles' per-step data and their separation,
//! return the pair energy, the force on the first particle and both torques. The force loop
//! [`compute_forces`] is generic over it (monomorphised, no virtual call per pair), runs in
//! parallel over particles and sums every particle's pair terms in ascending partner order,
//! so results are bitwise identical for any thread count and any neighbour-list schedule.

pub mod clay;
pub mod friction;
pub mod gay_berne;
pub mod geometry;

use crate::math::{DVec3, Quat};
use crate::neighbor::NeighborList;
use crate::system::System;
use rayon::prelude::*;

pub use gay_berne::GayBerne;

/// Energy, force and torques of one pair (i, j), r = x_j − x_i.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairTerms {
    /// pair energy U (1e-15 J)
    pub energy: f64,
    /// force on i, F_i = +∂U/∂r; the force on j is −F_i (1e-9 N)
    pub force_i: DVec3,
    /// torque on i (lab frame)
    pub torque_i: DVec3,
    /// torque on j (lab frame)
    pub torque_j: DVec3,
    /// association weights (face–face, edge–face, edge–edge) when the pair counts as
    /// associated (clay: gap ≤ h_assoc), else zero; they sum to 1 for an associated pair
    pub assoc: [f64; 3],
}

/// A pair potential between rigid bodies.
pub trait PairInteraction: Sync {
    /// Per-particle quantities computed once per step (rotated shape matrices, …).
    type Site: Copy + Default + Send + Sync;

    /// Largest centre–centre cut-off over all type pairs (µm).
    fn cutoff(&self) -> f64;

    /// Per-particle data for a particle of type `kind` with orientation `q`.
    fn site(&self, kind: u32, q: Quat) -> Self::Site;

    /// Energy, force and torques of a pair, or `None` when it is beyond the cut-off.
    fn pair(&self, kind_i: u32, kind_j: u32, si: &Self::Site, sj: &Self::Site, r: DVec3) -> Option<PairTerms>;
}

/// Totals of one force evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairSums {
    /// total pair energy (1e-15 J)
    pub energy: f64,
    /// configurational virial W_ab = Σ_pairs (x_i − x_j)_a F_ij,b (row-major)
    pub virial: [f64; 9],
    /// pairs inside the cut-off
    pub interacting: u64,
    /// summed association weights (ff, ef, ee)
    pub assoc: [f64; 3],
}

impl std::ops::Add for PairSums {
    type Output = PairSums;
    fn add(mut self, o: PairSums) -> PairSums {
        self.energy += o.energy;
        for k in 0..9 {
            self.virial[k] += o.virial[k];
        }
        self.interacting += o.interacting;
        for k in 0..3 {
            self.assoc[k] += o.assoc[k];
        }
        self
    }
}

#[derive(Clone, Copy, Default)]
struct Slot {
    f: DVec3,
    tj: DVec3,
}

/// Reusable buffers of the force loop (no allocation per step once sized).
#[derive(Default)]
pub struct ForceWork<S> {
    /// per-particle sites of the last evaluation
    pub sites: Vec<S>,
    slots: Vec<Slot>,
    own: Vec<(DVec3, DVec3)>,
}

const GRAIN: usize = 64;

struct Ctx<'a, I: PairInteraction> {
    inter: &'a I,
    sys: &'a System,
    nl: &'a NeighborList,
    sites: &'a [I::Site],
}

fn first_pass<I: PairInteraction>(c: &Ctx<'_, I>, lo: usize, hi: usize, slots: &mut [Slot], own: &mut [(DVec3, DVec3)]) -> PairSums {
    if hi - lo > GRAIN {
        let mid = lo + (hi - lo) / 2;
        let split = (c.nl.start[mid] - c.nl.start[lo]) as usize;
        let (sa, sb) = slots.split_at_mut(split);
        let (oa, ob) = own.split_at_mut(mid - lo);
        let (a, b) = rayon::join(|| first_pass(c, lo, mid, sa, oa), || first_pass(c, mid, hi, sb, ob));
        return a + b;
    }
    let p = &c.sys.particles;
    let base = c.nl.start[lo] as usize;
    let mut sums = PairSums::default();
    for i in lo..hi {
        let (xi, ki, si) = (p.x[i], p.kind[i], &c.sites[i]);
        let mut fi = DVec3::ZERO;
        let mut ti = DVec3::ZERO;
        for k in c.nl.start[i] as usize..c.nl.start[i + 1] as usize {
            let j = c.nl.partner[k] as usize;
            let r = c.sys.domain.minimum_image(p.x[j] - xi);
            let slot = &mut slots[k - base];
            match c.inter.pair(ki, p.kind[j], si, &c.sites[j], r) {
                Some(t) => {
                    fi += t.force_i;
                    ti += t.torque_i;
                    *slot = Slot { f: t.force_i, tj: t.torque_j };
                    sums.energy += t.energy;
                    let d = -r;
                    for a in 0..3 {
                        for b in 0..3 {
                            sums.virial[3 * a + b] += d[a] * t.force_i[b];
                        }
                    }
                    sums.interacting += 1;
                    for a in 0..3 {
                        sums.assoc[a] += t.assoc[a];
                    }
                }
                None => *slot = Slot::default(),
            }
        }
        own[i - lo] = (fi, ti);
    }
    sums
}

/// Evaluate all pair forces and torques into `sys.particles.f` / `.torque` (overwritten).
pub fn compute_forces<I: PairInteraction>(inter: &I, sys: &mut System, nl: &NeighborList, work: &mut ForceWork<I::Site>) -> PairSums {
    let n = sys.len();
    {
        let p = &sys.particles;
        work.sites.resize(n, I::Site::default());
        work.sites.par_iter_mut().zip(p.kind.par_iter().zip(p.q.par_iter())).for_each(|(s, (&k, &q))| *s = inter.site(k, q));
    }
    work.slots.resize(nl.pairs(), Slot::default());
    work.own.resize(n, (DVec3::ZERO, DVec3::ZERO));
    let sums = {
        let c = Ctx { inter, sys: &*sys, nl, sites: &work.sites };
        if n == 0 {
            PairSums::default()
        } else {
            first_pass(&c, 0, n, &mut work.slots, &mut work.own)
        }
    };
    let slots = &work.slots;
    let own = &work.own;
    let p = &mut sys.particles;
    p.f.par_iter_mut().zip(p.torque.par_iter_mut()).enumerate().for_each(|(j, (f, t))| {
        let mut fj = DVec3::ZERO;
        let mut tj = DVec3::ZERO;
        for &k in &nl.as_second[nl.second_start[j] as usize..nl.second_start[j + 1] as usize] {
            let s = &slots[k as usize];
            fj -= s.f;
            tj += s.tj;
        }
        *f = fj + own[j].0;
        *t = tj + own[j].1;
    });
    sums
}
