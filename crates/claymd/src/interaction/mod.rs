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
pub mod model;

use crate::math::{DVec3, Quat};
use crate::neighbor::NeighborList;
use crate::system::{ContactHistory, Spring, System};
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
    /// contact geometry, for interactions that define a surface gap (friction needs it)
    pub contact: Option<Contact>,
}

/// Contact geometry of a pair (docs/model.md#berne-pechukas-geometry): gap, normal and the arms from the centres to the
/// contact points x_a (on i), x_b (on j) and x_c.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Contact {
    /// surface gap h (µm)
    pub h: f64,
    /// unit centre line r̂ (from i to j)
    pub normal: DVec3,
    /// gradient of the gap ∂h/∂r (from i to j; along the exact contact normal ν with the
    /// exact gap), not normalised: [`Contact::gap_normal`] is its unit vector, computed only
    /// where it is used (the friction normal `gap-gradient`, the stiffness probe)
    pub gap_gradient: DVec3,
    /// x_a − x_i
    pub arm_a: DVec3,
    /// x_b − x_j
    pub arm_b: DVec3,
    /// x_c − x_i = G_i κ
    pub arm_c_i: DVec3,
    /// x_c − x_j = −G_j κ
    pub arm_c_j: DVec3,
}

impl Contact {
    /// The unit gradient of the gap ∂h/∂r / |∂h/∂r| (the exact contact normal ν with the
    /// exact gap).
    #[inline(always)]
    pub fn gap_normal(&self) -> DVec3 {
        self.gap_gradient.normalize()
    }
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

    /// A cheap exact test run inline by the force loop before [`PairInteraction::pair`]:
    /// `false` only where `pair` would return `None` (r = x_j − x_i, `rsq` = |r|²). The
    /// default keeps every pair.
    #[inline(always)]
    fn may_interact(&self, _kind_i: u32, _kind_j: u32, _si: &Self::Site, _sj: &Self::Site, _r: DVec3, _rsq: f64) -> bool {
        true
    }

    /// [`PairInteraction::pair`] for a pair that passed [`PairInteraction::may_interact`]
    /// (an implementation may skip the tests already made there); the same result.
    #[inline]
    fn pair_screened(&self, kind_i: u32, kind_j: u32, si: &Self::Site, sj: &Self::Site, r: DVec3) -> Option<PairTerms> {
        self.pair(kind_i, kind_j, si, sj, r)
    }

    /// How many listed pairs of one row the force loop hands to
    /// [`PairInteraction::pair_lanes`] at once: 1 (the default) for pair-by-pair evaluation,
    /// up to [`LANES`] for a kernel written over lanes.
    const LANES: usize = 1;

    /// [`PairInteraction::pair_checked`] of the first `m` ≤ [`LANES`] of four pairs (i, j_l)
    /// with the same first member, r_l = x_{j_l} − x_i; the remaining lanes are to be ignored
    /// (they repeat a valid pair). Each result must be `pair_checked`'s, bit for bit. The
    /// default evaluates the pairs one by one.
    #[inline(always)]
    fn pair_lanes(
        &self,
        ki: u32,
        si: &Self::Site,
        kj: [u32; LANES],
        sj: [&Self::Site; LANES],
        r: [DVec3; LANES],
        m: usize,
    ) -> [Option<PairTerms>; LANES] {
        let mut out = [None; LANES];
        for l in 0..m {
            out[l] = self.pair_checked(ki, kj[l], si, sj[l], r[l], r[l].length_squared());
        }
        out
    }

    /// What the force loop calls per listed pair: [`PairInteraction::may_interact`], then
    /// [`PairInteraction::pair_screened`] for a pair that passed. An implementation may fuse
    /// the two (reusing what the test computed); the result must be the same, bit for bit.
    #[inline(always)]
    fn pair_checked(&self, kind_i: u32, kind_j: u32, si: &Self::Site, sj: &Self::Site, r: DVec3, rsq: f64) -> Option<PairTerms> {
        if self.may_interact(kind_i, kind_j, si, sj, r, rsq) {
            self.pair_screened(kind_i, kind_j, si, sj, r)
        } else {
            None
        }
    }
}

/// The widest batch of [`PairInteraction::pair_lanes`].
pub const LANES: usize = 4;

/// Totals of one force evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairSums {
    /// total pair energy (1e-15 J)
    pub energy: f64,
    /// configurational virial W_ab = Σ_pairs (x_i − x_j)_a F_ij,b (row-major)
    pub virial: [f64; 9],
    /// pairs inside the cut-off
    pub interacting: u64,
    /// summed association weights (ff, ef, ee)
    pub assoc: [f64; 3],
    /// Σ_pairs |F_ij|, the denominator of the unbalanced-force ratio (docs/model.md#equilibrium-criteria)
    pub force_sum: f64,
    /// largest overlap max(−h, 0) over pairs with a contact geometry (µm)
    pub max_overlap: f64,
    /// friction totals
    pub friction: friction::FrictionSums,
}

impl std::ops::Add for PairSums {
    type Output = PairSums;
    fn add(mut self, o: PairSums) -> PairSums {
        self.energy += o.energy;
        for k in 0..9 {
            self.virial[k] += o.virial[k];
        }
        self.interacting += o.interacting;
        self.force_sum += o.force_sum;
        self.max_overlap = self.max_overlap.max(o.max_overlap);
        for k in 0..3 {
            self.assoc[k] += o.assoc[k];
        }
        self.friction += o.friction;
        self
    }
}

#[derive(Clone, Copy, Default)]
struct Slot {
    f: DVec3,
    tj: DVec3,
}

/// Reusable buffers of the force loop (no allocation per step once sized).
#[derive(Clone, Default)]
pub struct ForceWork<S> {
    /// per-particle sites of the last evaluation
    pub sites: Vec<S>,
    /// per-pair normal stiffness of the last [`pair_stiffness`]
    pub pair_k: Vec<f64>,
    slots: Vec<Slot>,
    /// per listed pair: the index of its slot where it interacted in the last evaluation,
    /// else `u32::MAX` (each leaf of the pair loop packs its slots at the start of its range)
    slot_of: Vec<u32>,
    own: Vec<(DVec3, DVec3)>,
    /// wall time of the loop's three phases when profiling is on (see [`ForcePhases`])
    pub phases: Option<ForcePhases>,
}

/// Wall time spent in the three phases of the force loop (seconds, summed over evaluations):
/// the per-particle sites, the pair loop (screening, evaluation, friction) and the gather of
/// the partners' halves.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForcePhases {
    /// per-particle sites (rotated shape matrices)
    pub sites: f64,
    /// the pair loop over the half list, with friction
    pub pairs: f64,
    /// the gather of each particle's second-member terms
    pub gather: f64,
}

/// Rows per leaf of the pair loop's split: n/32 within [8, 64], so that a small sample still
/// makes ≥ 32 leaves to balance over the threads. It depends on n only, never on the thread
/// count: the tree of partial sums, hence every total, is the same on any pool.
fn grain(n: usize) -> usize {
    (n / 32).clamp(8, 64)
}

struct Ctx<'a, I: PairInteraction> {
    inter: &'a I,
    sys: &'a System,
    nl: &'a NeighborList,
    sites: &'a [I::Site],
    friction: Option<&'a friction::FrictionStep<'a>>,
}

/// Apply the spring–slider of one pair to its terms (docs/model.md#friction, §4.3).
#[inline(always)]
fn apply_friction(
    fs: &friction::FrictionStep<'_>,
    sys: &System,
    i: usize,
    j: usize,
    r: DVec3,
    t: &mut PairTerms,
    hist: &mut Spring,
    sums: &mut friction::FrictionSums,
) {
    let p = &sys.particles;
    let law = fs.friction.law(p.kind[i], p.kind[j]);
    let Some(c) = t.contact.filter(|c| c.h <= law.h_f) else {
        if hist.active {
            sums.dissipated += 0.5 * law.k_t * hist.xi.length_squared();
            *hist = Spring::default();
        }
        return;
    };
    if !hist.active {
        *hist = Spring { xi: DVec3::ZERO, active: true };
    }
    let n = match fs.friction.normal {
        friction::FrictionNormal::GapGradient => c.gap_normal(),
        friction::FrictionNormal::CentreLine => c.normal,
    };
    let ((vi, wi), (vj, wj)) = (fs.kinematics[i], fs.kinematics[j]);
    // relative velocity of i with respect to j, and the torque arms
    let (mut v_rel, arm_i, arm_j) = match fs.friction.contact_point {
        friction::ContactPoint::Midpoint => {
            let xm_i = 0.5 * (c.arm_a + r + c.arm_b); // x_m − x_i
            let xm_j = xm_i - r; // x_m − x_j
            (vi + wi.cross(xm_i) - vj - wj.cross(xm_j), xm_i, xm_j)
        }
        friction::ContactPoint::Reference => (vi + wi.cross(c.arm_a) - vj - wj.cross(c.arm_b), c.arm_c_i, c.arm_c_j),
    };
    if fs.friction.affine_slip {
        // affine streaming: the velocity of i relative to j contains −ε̇ r
        v_rel -= fs.strain_rate * r;
    }
    let v_t = v_rel - v_rel.dot(n) * n;
    let m_eff = fs.friction.m_eff[p.kind[i] as usize * fs.friction.ntypes + p.kind[j] as usize];
    // F_n = −F_i·n is the normal force, repulsive positive (n points from i to j)
    let f_crit = match fs.friction.cap {
        friction::FrictionCap::Magnitude => law.mu * t.force_i.dot(n).abs(),
        friction::FrictionCap::Repulsive => law.mu * (-t.force_i.dot(n)).max(0.0),
    };
    let cons_force = t.force_i;
    let s = friction::slider(&mut hist.xi, n, v_t, f_crit, law.k_t, m_eff * law.gamma_t, fs.dt, fs.friction.update, fs.increment);
    t.force_i += s.force;
    t.torque_i += arm_i.cross(s.force);
    t.torque_j += arm_j.cross(-s.force);
    sums.contacts += 1;
    sums.sliding += u64::from(s.sliding);
    if f_crit > 0.0 {
        sums.mobilised += s.force.length() / f_crit;
    }
    sums.e_spring += 0.5 * law.k_t * hist.xi.length_squared();
    sums.dissipated += s.dissipated;
    if let Some((k, rec)) = fs.trace {
        if k == i || k == j {
            let f_t = if k == i { s.force } else { -s.force };
            let f_n = cons_force.dot(n).abs();
            if let Ok(mut r) = rec.lock() {
                *r = Some(friction::TraceRecord { f_n, mu_f_n: f_crit, f_t, sliding: s.sliding });
            }
        }
    }
}

fn first_pass<I: PairInteraction>(
    c: &Ctx<'_, I>,
    lo: usize,
    hi: usize,
    slots: &mut [Slot],
    slot_of: &mut [u32],
    own: &mut [(DVec3, DVec3)],
    hist: &mut [Spring],
    rows: &mut [u32],
) -> PairSums {
    if hi - lo > grain(c.sys.len()) {
        let mid = lo + (hi - lo) / 2;
        let split = (c.nl.start[mid] - c.nl.start[lo]) as usize;
        let (sa, sb) = slots.split_at_mut(split);
        let (la, lb) = slot_of.split_at_mut(split);
        let (oa, ob) = own.split_at_mut(mid - lo);
        let (ha, hb) = if hist.is_empty() { (&mut [][..], &mut [][..]) } else { hist.split_at_mut(split) };
        let (ra, rb) = if rows.is_empty() { (&mut [][..], &mut [][..]) } else { rows.split_at_mut(mid - lo) };
        let (a, b) = rayon::join(|| first_pass(c, lo, mid, sa, la, oa, ha, ra), || first_pass(c, mid, hi, sb, lb, ob, hb, rb));
        return a + b;
    }
    let p = &c.sys.particles;
    let base = c.nl.start[lo] as usize;
    let mut packed = 0usize;
    let mut sums = PairSums::default();
    for i in lo..hi {
        let (xi, ki, si) = (p.x[i], p.kind[i], &c.sites[i]);
        let mut fi = DVec3::ZERO;
        let mut ti = DVec3::ZERO;
        let row_had_contacts = !rows.is_empty() && rows[i - lo] > 0;
        let mut row_contacts = 0u32;
        // one listed pair's evaluated terms: friction, the slot, the sums (in list order)
        let mut handle = |k: usize, j: usize, r: DVec3, pair: Option<PairTerms>| {
            // a pair that does not interact can only hold a spring if its row has contacts:
            // rows without any skip the history entirely (no memory traffic per listed pair)
            if let (Some(fs), None, true) = (c.friction, &pair, row_had_contacts) {
                let h = &mut hist[k - base];
                if h.active {
                    let law = fs.friction.law(ki, p.kind[j]);
                    sums.friction.dissipated += 0.5 * law.k_t * h.xi.length_squared();
                    *h = Spring::default();
                }
            }
            match pair {
                Some(mut t) => {
                    if let Some(fs) = c.friction {
                        let h = &mut hist[k - base];
                        apply_friction(fs, c.sys, i, j, r, &mut t, h, &mut sums.friction);
                        row_contacts += u32::from(h.active);
                    }
                    fi += t.force_i;
                    ti += t.torque_i;
                    slots[packed] = Slot { f: t.force_i, tj: t.torque_j };
                    slot_of[k - base] = (base + packed) as u32;
                    packed += 1;
                    sums.energy += t.energy;
                    let d = -r;
                    for a in 0..3 {
                        for b in 0..3 {
                            sums.virial[3 * a + b] += d[a] * t.force_i[b];
                        }
                    }
                    sums.interacting += 1;
                    sums.force_sum += t.force_i.length();
                    if let Some(c) = &t.contact {
                        sums.max_overlap = sums.max_overlap.max(-c.h);
                    }
                    for a in 0..3 {
                        sums.assoc[a] += t.assoc[a];
                    }
                }
                None => slot_of[k - base] = u32::MAX,
            }
        };
        let row = c.nl.start[i] as usize..c.nl.start[i + 1] as usize;
        if I::LANES == 1 {
            for k in row {
                let j = c.nl.partner[k] as usize;
                let r = c.sys.domain.minimum_image(p.x[j] - xi);
                let (kj, sj) = (p.kind[j], &c.sites[j]);
                handle(k, j, r, c.inter.pair_checked(ki, kj, si, sj, r, r.length_squared()));
            }
        } else {
            // the row in batches of lanes (a short batch repeats its last pair in the rest)
            let mut k = row.start;
            while k < row.end {
                let m = (row.end - k).min(I::LANES);
                let (mut js, mut rs, mut kjs, mut sjs) = ([0usize; LANES], [DVec3::ZERO; LANES], [0u32; LANES], [si; LANES]);
                for l in 0..LANES {
                    let j = c.nl.partner[k + l.min(m - 1)] as usize;
                    (js[l], kjs[l], sjs[l]) = (j, p.kind[j], &c.sites[j]);
                    rs[l] = c.sys.domain.minimum_image(p.x[j] - xi);
                }
                let res = c.inter.pair_lanes(ki, si, kjs, sjs, rs, m);
                for l in 0..m {
                    handle(k + l, js[l], rs[l], res[l]);
                }
                k += m;
            }
        }
        own[i - lo] = (fi, ti);
        if !rows.is_empty() {
            rows[i - lo] = row_contacts;
        }
    }
    sums
}

/// Evaluate all pair forces and torques into `sys.particles.f` / `.torque` (overwritten),
/// with friction when `friction` is given (its history aligned with the list's pairs).
pub fn compute_forces<I: PairInteraction>(
    inter: &I,
    sys: &mut System,
    nl: &NeighborList,
    work: &mut ForceWork<I::Site>,
    friction: Option<(&friction::FrictionStep<'_>, &mut ContactHistory)>,
) -> PairSums {
    let n = sys.len();
    let clock = work.phases.map(|_| std::time::Instant::now());
    {
        let p = &sys.particles;
        work.sites.resize(n, I::Site::default());
        work.sites
            .par_iter_mut()
            .zip(p.kind.par_iter().zip(p.q.par_iter()))
            .with_min_len(crate::PARTICLES_PER_TASK)
            .for_each(|(s, (&k, &q))| *s = inter.site(k, q));
    }
    let t_sites = clock.map(|c| c.elapsed().as_secs_f64());
    work.slots.resize(nl.pairs(), Slot::default());
    work.slot_of.resize(nl.pairs(), u32::MAX);
    work.own.resize(n, (DVec3::ZERO, DVec3::ZERO));
    let sums = {
        let (fs, hist, rows) = match friction {
            Some((fs, history)) => {
                let (h, rows) = history.parts_mut();
                assert_eq!(h.len(), nl.pairs(), "friction history aligned with the neighbour list");
                assert_eq!(rows.len(), n, "one contact count per particle");
                (Some(fs), h, rows)
            }
            None => (None, &mut [][..], &mut [][..]),
        };
        let c = Ctx { inter, sys: &*sys, nl, sites: &work.sites, friction: fs };
        if n == 0 {
            PairSums::default()
        } else {
            first_pass(&c, 0, n, &mut work.slots, &mut work.slot_of, &mut work.own, hist, rows)
        }
    };
    let t_pairs = clock.map(|c| c.elapsed().as_secs_f64());
    let slots = &work.slots;
    let slot_of = &work.slot_of;
    let own = &work.own;
    let p = &mut sys.particles;
    p.f.par_iter_mut().zip(p.torque.par_iter_mut()).enumerate().with_min_len(crate::PARTICLES_PER_TASK).for_each(|(j, (f, t))| {
        let mut fj = DVec3::ZERO;
        let mut tj = DVec3::ZERO;
        for &k in &nl.as_second[nl.second_start[j] as usize..nl.second_start[j + 1] as usize] {
            let m = slot_of[k as usize];
            if m != u32::MAX {
                let s = &slots[m as usize];
                fj -= s.f;
                tj += s.tj;
            }
        }
        *f = fj + own[j].0;
        *t = tj + own[j].1;
    });
    if let (Some(ph), Some(c), Some(ts), Some(tp)) = (&mut work.phases, clock, t_sites, t_pairs) {
        ph.sites += ts;
        ph.pairs += tp - ts;
        ph.gather += c.elapsed().as_secs_f64() - tp;
    }
    sums
}

/// The normal stiffness k_ij = ν·(F_i(r + δν) − F_i(r − δν)) / 2δ of every listed pair that
/// interacts (ν its gap normal, or r̂ without a contact geometry; δ = 1e-6 µm), summed per
/// particle over its pairs where positive: K_k = Σ_j max(k_kj, 0) (1e-3 N/m), into `out`.
/// The bound of the largest frequency of particle k against fixed neighbours, used to
/// precondition FIRE (docs/model.md#relaxation).
pub fn pair_stiffness<I: PairInteraction>(
    inter: &I,
    sys: &System,
    nl: &NeighborList,
    sites: &mut Vec<I::Site>,
    pair_k: &mut Vec<f64>,
    out: &mut Vec<f64>,
) {
    const DELTA: f64 = 1e-6;
    let n = sys.len();
    let p = &sys.particles;
    sites.clear();
    sites.extend((0..n).map(|k| inter.site(p.kind[k], p.q[k])));
    let sites = &sites[..];
    // every pair's k_ij on its own (in parallel), then each particle's sum over its pairs in
    // ascending pair order: first those where it is the second member (rows i < k), then its
    // own row, the order of a serial loop over the half list, so the result is the same on
    // any number of threads
    pair_k.clear();
    pair_k.resize(nl.partner.len(), 0.0);
    pair_k.par_iter_mut().enumerate().with_min_len(crate::PARTICLES_PER_TASK).for_each(|(k, kij)| {
        let (i, j) = (nl.first[k] as usize, nl.partner[k] as usize);
        let r = sys.domain.minimum_image(p.x[j] - p.x[i]);
        let Some(t) = inter.pair(p.kind[i], p.kind[j], &sites[i], &sites[j], r) else { return };
        let nu = t.contact.map_or(r.normalize(), |c| c.gap_normal());
        let f = |s: f64| inter.pair(p.kind[i], p.kind[j], &sites[i], &sites[j], r + s * DELTA * nu).map_or(DVec3::ZERO, |t| t.force_i);
        *kij = nu.dot(f(1.0) - f(-1.0)) / (2.0 * DELTA);
    });
    let pair_k = &pair_k[..];
    out.clear();
    out.resize(n, 0.0);
    out.par_iter_mut().enumerate().with_min_len(crate::PARTICLES_PER_TASK).for_each(|(m, km)| {
        let second = nl.as_second[nl.second_start[m] as usize..nl.second_start[m + 1] as usize].iter().map(|&k| k as usize);
        let own = nl.start[m] as usize..nl.start[m + 1] as usize;
        for k in second.chain(own) {
            if pair_k[k] > 0.0 {
                *km += pair_k[k];
            }
        }
    });
}
