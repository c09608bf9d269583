//! Cell list: particles binned into cells no smaller than the list cut-off.

use crate::math::DVec3;
use crate::system::Domain;

/// Particles sorted into a regular grid of cells of edge ≥ r_list.
pub struct CellGrid {
    n: [usize; 3],
    cell_of: Vec<u32>,
    start: Vec<u32>,
    members: Vec<u32>,
    /// up to 27 distinct neighbour-cell offsets per axis, deduplicated for grids of < 3 cells
    offsets: [Vec<usize>; 3],
}

impl CellGrid {
    /// Bin positions (which need not be wrapped) into cells of edge ≥ `r_list`.
    pub fn build(x: &[DVec3], domain: &Domain, r_list: f64) -> Self {
        let n = [0, 1, 2].map(|k| ((domain.len[k] / r_list).floor() as usize).clamp(1, 1 << 10));
        let index = |p: DVec3| -> usize {
            let mut c = [0usize; 3];
            for k in 0..3 {
                let s = (p[k] - domain.lo[k]) / domain.len[k];
                let s = s - s.floor();
                c[k] = ((s * n[k] as f64) as usize).min(n[k] - 1);
            }
            (c[2] * n[1] + c[1]) * n[0] + c[0]
        };
        let ncell = n[0] * n[1] * n[2];
        let cell_of: Vec<u32> = x.iter().map(|&p| index(p) as u32).collect();
        let mut start = vec![0u32; ncell + 1];
        for &c in &cell_of {
            start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; x.len()];
        for (i, &c) in cell_of.iter().enumerate() {
            members[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        let offsets = n.map(|nk| {
            let mut o: Vec<usize> = [nk - 1, 0, 1].iter().map(|d| d % nk).collect();
            o.sort_unstable();
            o.dedup();
            o
        });
        CellGrid { n, cell_of, start, members, offsets }
    }

    /// The particles in cell order (cells in x-fastest order, each cell's members by index).
    pub fn into_members(self) -> Vec<u32> {
        self.members
    }

    /// Call `f(j)` for every particle j in the cells around particle i's cell (i included).
    #[inline]
    pub fn for_each_candidate(&self, i: usize, mut f: impl FnMut(usize)) {
        let c = self.cell_of[i] as usize;
        let [nx, ny, nz] = self.n;
        let cx = c % nx;
        let cy = (c / nx) % ny;
        let cz = c / (nx * ny);
        for &dz in &self.offsets[2] {
            let z = (cz + dz) % nz;
            for &dy in &self.offsets[1] {
                let y = (cy + dy) % ny;
                for &dx in &self.offsets[0] {
                    let xx = (cx + dx) % nx;
                    let cell = (z * ny + y) * nx + xx;
                    for &j in &self.members[self.start[cell] as usize..self.start[cell + 1] as usize] {
                        f(j as usize);
                    }
                }
            }
        }
    }
}
