//! Neighbour search: a cell list bins particles, a Verlet half list with a skin keeps every
//! pair whose centre distance is below r_c + skin, rebuilt only when some pair could have
//! come closer than r_c since the last build.
//!
//! The half list holds, for each particle i, its partners j > i in ascending order, and a
//! transposed index lists for each j the pairs where it is the second member (also ascending
//! in i). The force loop sums each particle's pair terms in ascending partner order, so the
//! forces do not depend on when the list was built, on the cell layout or on the thread count.

pub mod cells;

use crate::error::{Error, Result};
use crate::math::DVec3;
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
}

/// Positions and box at the last build (part of the checkpoint, so that a resumed run makes
/// the same rebuild decisions and wraps positions at the same steps).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ListReference {
    /// positions at the build (wrapped)
    pub x: Vec<DVec3>,
    /// box lengths at the build
    pub len: DVec3,
}

impl NeighborList {
    /// Empty list for cut-off `r_cut` and `skin`.
    pub fn new(r_cut: f64, skin: f64) -> Self {
        NeighborList { r_list: r_cut + skin, skin, ..Default::default() }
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
    /// box deformation. Conservative for any motion and any box change.
    pub fn needs_rebuild(&self, sys: &System) -> bool {
        let rf = &self.reference;
        if rf.x.len() != sys.len() {
            return true;
        }
        let len = sys.domain.len;
        let strain = ((len - rf.len) / rf.len).abs().max_element();
        let scale = len / rf.len;
        let centre = sys.domain.lo + 0.5 * len;
        // reference positions mapped affinely into the current box
        let ref_centre = centre; // the box deforms about its centre, which stays fixed
        let max_d2 = sys
            .particles
            .x
            .par_iter()
            .zip(rf.x.par_iter())
            .map(|(x, x0)| {
                let mapped = ref_centre + (*x0 - ref_centre) * scale;
                sys.domain.minimum_image(*x - mapped).length_squared()
            })
            .reduce(|| 0.0, f64::max);
        2.0 * max_d2.sqrt() + self.r_list * strain > self.skin
    }

    /// Wrap positions into the box and rebuild the list from scratch.
    pub fn build(&mut self, sys: &mut System) -> Result<()> {
        self.check_box(&sys.domain)?;
        sys.wrap_all();
        self.build_from(&sys.particles.x, &sys.domain);
        self.reference = ListReference { x: sys.particles.x.clone(), len: sys.domain.len };
        Ok(())
    }

    /// Rebuild from saved reference positions without touching the system (used on resume, so
    /// the list and its reference are exactly those of the uninterrupted run).
    pub fn restore(&mut self, reference: ListReference, domain: &Domain) -> Result<()> {
        self.check_box(domain)?;
        let mut d = domain.clone();
        d.len = reference.len;
        self.build_from(&reference.x, &d);
        self.reference = reference;
        Ok(())
    }

    fn build_from(&mut self, x: &[DVec3], domain: &Domain) {
        let n = x.len();
        let grid = CellGrid::build(x, domain, self.r_list);
        let rl2 = self.r_list * self.r_list;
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
                            if d.length_squared() < rl2 {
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
