//! Contact history: the tangential spring of every frictional contact, part of the physical
//! state ([model: friction](../../../docs/model.md#friction)). One slot per pair of the Verlet
//! list, in list order, so the force loop reads and writes it without hashing; carried over
//! at list rebuilds by a sorted merge per row, written to checkpoints as records keyed by the
//! particle indices, and erased with the energy its springs held.
//!
//! The list layout is passed in as its compressed rows (`start`, `partner`, `first`), so this
//! module does not depend on the neighbour list.

use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// Tangential spring of one pair of the Verlet list.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spring {
    /// spring displacement ξ (µm)
    pub xi: DVec3,
    /// true while the pair is a frictional contact (h ≤ h_f)
    pub active: bool,
}

/// An active contact as stored in a checkpoint: particle indices i < j and the spring ξ.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactRecord {
    /// first particle (index)
    pub i: u32,
    /// second particle (index), j > i
    pub j: u32,
    /// spring displacement ξ (µm)
    pub xi: DVec3,
}

/// The springs of all listed pairs, with the number of active contacts per row (the force
/// loop skips the history of rows without any). Empty while friction is off.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactHistory {
    springs: Vec<Spring>,
    rows: Vec<u32>,
}

impl ContactHistory {
    /// True while no history is kept (friction off).
    pub fn is_empty(&self) -> bool {
        self.springs.is_empty() && self.rows.is_empty()
    }

    /// The springs, in list order.
    pub fn springs(&self) -> &[Spring] {
        &self.springs
    }

    /// Springs and per-row contact counts for the force loop, which updates both.
    pub fn parts_mut(&mut self) -> (&mut [Spring], &mut [u32]) {
        (&mut self.springs, &mut self.rows)
    }

    /// A fresh history for a list with these rows: every pair out of contact.
    pub fn reset(&mut self, start: &[u32]) {
        let pairs = start.last().copied().unwrap_or(0) as usize;
        self.springs.clear();
        self.springs.resize(pairs, Spring::default());
        self.count_rows(start);
    }

    /// Forget everything (friction switched off), returning nothing: use [`erase`](Self::erase)
    /// to account for the energy the springs held.
    pub fn clear(&mut self) {
        self.springs.clear();
        self.rows.clear();
    }

    /// Carry the springs of pairs present in both lists over a rebuild from the old rows to the
    /// new. Rows of both lists are sorted by partner, so a merge per particle finds each pair.
    pub fn carry_over(&mut self, old_start: &[u32], old_partner: &[u32], new_start: &[u32], new_partner: &[u32]) {
        self.springs = merge(old_start, old_partner, &self.springs, new_start, new_partner);
        self.count_rows(new_start);
    }

    /// The active contacts as records, in list order.
    pub fn records(&self, first: &[u32], partner: &[u32]) -> Vec<ContactRecord> {
        self.springs
            .iter()
            .enumerate()
            .filter(|(_, s)| s.active)
            .map(|(k, s)| ContactRecord { i: first[k], j: partner[k], xi: s.xi })
            .collect()
    }

    /// Renumber records after the particles were reordered (`new_index[old]` the new index):
    /// each pair keeps i < j (a pair whose members swap roles turns its spring, ξ → −ξ, the
    /// displacement of the first member relative to the second) and the records are put back
    /// in list order, as [`restore`](Self::restore) wants them.
    pub fn renumber(records: &mut [ContactRecord], new_index: &[u32]) {
        for r in records.iter_mut() {
            let (i, j) = (new_index[r.i as usize], new_index[r.j as usize]);
            *r = if i < j { ContactRecord { i, j, xi: r.xi } } else { ContactRecord { i: j, j: i, xi: -r.xi } };
        }
        records.sort_unstable_by_key(|r| (r.i, r.j));
    }

    /// Restore the springs of `records` (in list order, as [`records`](Self::records) wrote
    /// them) onto a list with the given rows; pairs no longer listed are dropped.
    pub fn restore(&mut self, records: &[ContactRecord], start: &[u32], partner: &[u32]) {
        let n = start.len().saturating_sub(1);
        let mut old_start = vec![0u32; n + 1];
        for r in records {
            old_start[r.i as usize + 1] += 1;
        }
        for k in 0..n {
            old_start[k + 1] += old_start[k];
        }
        let old_partner: Vec<u32> = records.iter().map(|r| r.j).collect();
        let old: Vec<Spring> = records.iter().map(|r| Spring { xi: r.xi, active: true }).collect();
        self.springs = merge(&old_start, &old_partner, &old, start, partner);
        self.count_rows(start);
    }

    /// Erase every spring (friction switched off), adding the energy each held,
    /// ½ k_t(i, j) |ξ|², to `dissipated` in list order. `k_t(i, j)` gives the stiffness of a pair.
    pub fn erase(&mut self, first: &[u32], partner: &[u32], k_t: impl Fn(usize, usize) -> f64, dissipated: &mut f64) {
        for (k, s) in self.springs.iter().enumerate().filter(|(_, s)| s.active) {
            *dissipated += 0.5 * k_t(first[k] as usize, partner[k] as usize) * s.xi.length_squared();
        }
        self.clear();
    }

    fn count_rows(&mut self, start: &[u32]) {
        let n = start.len().saturating_sub(1);
        self.rows.clear();
        self.rows.extend((0..n).map(|i| self.springs[start[i] as usize..start[i + 1] as usize].iter().filter(|s| s.active).count() as u32));
    }
}

fn merge(old_start: &[u32], old_partner: &[u32], old: &[Spring], new_start: &[u32], new_partner: &[u32]) -> Vec<Spring> {
    let mut out = vec![Spring::default(); new_partner.len()];
    let n = new_start.len().saturating_sub(1).min(old_start.len().saturating_sub(1));
    for i in 0..n {
        let (mut a, a1) = (old_start[i] as usize, old_start[i + 1] as usize);
        for b in new_start[i] as usize..new_start[i + 1] as usize {
            while a < a1 && old_partner[a] < new_partner[b] {
                a += 1;
            }
            if a < a1 && old_partner[a] == new_partner[b] {
                out[b] = old[a];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of a small list: particle 0 with partners 1, 2, 3; particle 1 with 3; 2 and 3 none.
    fn list() -> (Vec<u32>, Vec<u32>, Vec<u32>) {
        (vec![0, 3, 4, 4, 4], vec![1, 2, 3, 3], vec![0, 0, 0, 1])
    }

    #[test]
    fn springs_survive_a_rebuild_that_keeps_their_pairs_and_records_round_trip() {
        let (start, partner, first) = list();
        let mut h = ContactHistory::default();
        h.reset(&start);
        assert_eq!(h.springs().len(), 4);
        let (s, _) = h.parts_mut();
        s[1] = Spring { xi: DVec3::new(1.0, 0.0, 0.0), active: true };
        s[3] = Spring { xi: DVec3::new(0.0, 2.0, 0.0), active: true };
        // the new list drops pair (0, 1) and (0, 3), adds (2, 3)
        let (ns, np) = (vec![0, 1, 2, 3, 3], vec![2, 3, 3]);
        h.carry_over(&start, &partner, &ns, &np);
        assert_eq!(h.springs()[0].xi, DVec3::new(1.0, 0.0, 0.0), "(0, 2) kept");
        assert_eq!(h.springs()[1].xi, DVec3::new(0.0, 2.0, 0.0), "(1, 3) kept");
        assert!(!h.springs()[2].active, "(2, 3) is new");
        let nf = vec![0, 1, 2];
        let rec = h.records(&nf, &np);
        assert_eq!(rec.len(), 2);
        let mut back = ContactHistory::default();
        back.restore(&rec, &ns, &np);
        assert_eq!(back, h);
        let _ = first;
    }

    #[test]
    fn renumbering_keeps_i_below_j_turns_swapped_springs_and_restores_list_order() {
        // particles 0, 1, 2 become 2, 0, 1: pair (0, 1) → (2, 0) = (0, 2) with ξ turned,
        // pair (1, 2) → (0, 1) as it is
        let x = DVec3::new(1.0, 2.0, 3.0);
        let mut rec = vec![ContactRecord { i: 0, j: 1, xi: x }, ContactRecord { i: 1, j: 2, xi: 2.0 * x }];
        ContactHistory::renumber(&mut rec, &[2, 0, 1]);
        assert_eq!(rec, vec![ContactRecord { i: 0, j: 1, xi: 2.0 * x }, ContactRecord { i: 0, j: 2, xi: -x }]);
    }

    #[test]
    fn erasing_returns_the_energy_the_springs_held() {
        let (start, partner, first) = list();
        let mut h = ContactHistory::default();
        h.reset(&start);
        h.parts_mut().0[2] = Spring { xi: DVec3::new(0.0, 0.0, 3.0), active: true };
        let mut e = 1.0;
        h.erase(&first, &partner, |i, j| if (i, j) == (0, 3) { 2.0 } else { f64::NAN }, &mut e);
        assert_eq!(e, 1.0 + 0.5 * 2.0 * 9.0);
        assert!(h.is_empty());
    }
}
