//! The simulated system: particles, species, periodic box and clock.

pub mod domain;
pub mod particles;
pub mod species;

pub use domain::Domain;
pub use particles::Particles;
pub use species::Species;

use crate::math::{DVec3, Quat};
use serde::{Deserialize, Serialize};

/// Everything that defines the physical state at one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct System {
    /// per-particle state
    pub particles: Particles,
    /// particle types, indexed by `Particles::kind`
    pub species: Vec<Species>,
    /// periodic box
    pub domain: Domain,
    /// current step number
    pub step: u64,
    /// current time (µs)
    pub time: f64,
}

impl System {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.particles.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    /// Mass of particle k.
    #[inline]
    pub fn mass(&self, k: usize) -> f64 {
        self.species[self.particles.kind[k] as usize].mass
    }

    /// Total solids volume Σ V_p (µm³).
    pub fn solids_volume(&self) -> f64 {
        self.particles.kind.iter().map(|&t| self.species[t as usize].volume()).sum()
    }

    /// Unit minor axis (platelet normal) n = R(q) ê_minor of particle k.
    pub fn normal(&self, k: usize) -> DVec3 {
        let s = &self.species[self.particles.kind[k] as usize];
        self.particles.q[k].to_mat().col(s.minor_axis())
    }

    /// Angular velocity ω = R I⁻¹ Rᵀ L of particle k (lab frame).
    pub fn omega(&self, k: usize) -> DVec3 {
        let s = &self.species[self.particles.kind[k] as usize];
        omega_from(self.particles.q[k], self.particles.angmom[k], s.inertia)
    }

    /// Wrap all positions into the box.
    pub fn wrap_all(&mut self) {
        let p = &mut self.particles;
        for (x, im) in p.x.iter_mut().zip(p.image.iter_mut()) {
            self.domain.wrap(x, im);
        }
    }
}

/// ω = R I⁻¹ Rᵀ L (LAMMPS `mq_to_omega`; a zero moment gives zero spin about that axis).
#[inline]
pub fn omega_from(q: Quat, l: DVec3, inertia: DVec3) -> DVec3 {
    let r = q.to_mat();
    let lb = r.transpose() * l;
    let div = |a: f64, i: f64| if i == 0.0 { 0.0 } else { a / i };
    r * DVec3::new(div(lb.x, inertia.x), div(lb.y, inertia.y), div(lb.z, inertia.z))
}
