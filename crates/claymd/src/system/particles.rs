//! Per-particle state, stored as a structure of arrays.

use crate::math::{DVec3, Quat};
use serde::{Deserialize, Serialize};

/// Reorder one per-particle array: the element at `order[k]` goes to place k.
pub fn permute<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
    let old = std::mem::take(v);
    v.extend(order.iter().map(|&k| old[k as usize]));
}

/// Structure-of-arrays particle storage. Types are 0-based internally (LAMMPS type − 1).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// particle ids (LAMMPS atom ids), unique
    pub id: Vec<u64>,
    /// 0-based type index
    pub kind: Vec<u32>,
    /// centre positions (µm)
    pub x: Vec<DVec3>,
    /// image counters (how often each particle was wrapped through each face)
    pub image: Vec<[i32; 3]>,
    /// orientation quaternions (body → lab)
    pub q: Vec<Quat>,
    /// velocities (µm/µs)
    pub v: Vec<DVec3>,
    /// lab-frame angular momenta (pg µm²/µs)
    pub angmom: Vec<DVec3>,
    /// forces (1e-9 N)
    pub f: Vec<DVec3>,
    /// lab-frame torques (1e-15 N m)
    pub torque: Vec<DVec3>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Reorder every per-particle array: the particle at `order[k]` goes to place k (`order`
    /// a permutation of 0..N).
    pub fn permute(&mut self, order: &[u32]) {
        permute(&mut self.id, order);
        permute(&mut self.kind, order);
        permute(&mut self.x, order);
        permute(&mut self.image, order);
        permute(&mut self.q, order);
        permute(&mut self.v, order);
        permute(&mut self.angmom, order);
        permute(&mut self.f, order);
        permute(&mut self.torque, order);
    }

    /// The indices in ascending id order, or `None` when the particles are stored so already.
    pub fn id_order(&self) -> Option<Vec<usize>> {
        if self.id.windows(2).all(|w| w[0] < w[1]) {
            return None;
        }
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_unstable_by_key(|&k| self.id[k]);
        Some(order)
    }

    /// Append one particle at rest.
    pub fn push(&mut self, id: u64, kind: u32, x: DVec3, q: Quat) {
        self.id.push(id);
        self.kind.push(kind);
        self.x.push(x);
        self.image.push([0; 3]);
        self.q.push(q);
        self.v.push(DVec3::ZERO);
        self.angmom.push(DVec3::ZERO);
        self.f.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
    }
}
