//! The simulated system: particles, species, periodic box, clock and contact history.

pub mod contacts;
pub mod domain;
pub mod particles;
pub mod species;

pub use contacts::{ContactHistory, ContactRecord, Spring};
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
    /// Unwrapped position of particle k, x + image · L (µm).
    pub fn unwrapped(&self, k: usize) -> DVec3 {
        let p = &self.particles;
        p.x[k] + DVec3::new(p.image[k][0] as f64, p.image[k][1] as f64, p.image[k][2] as f64) * self.domain.len
    }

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

    /// Void ratio e = V_box / Σ V_p − 1.
    pub fn void_ratio(&self) -> f64 {
        self.domain.volume() / self.solids_volume() - 1.0
    }

    /// Unit minor axis (platelet normal) n = R(q) ê_minor of particle k.
    pub fn normal(&self, k: usize) -> DVec3 {
        let s = &self.species[self.particles.kind[k] as usize];
        self.particles.q[k].to_mat().col(s.minor_axis())
    }

    /// Angular velocity ω = R I⁻¹ Rᵀ L of particle k (lab frame). For bodies of revolution
    /// about body z (I_x = I_y, as platelets) this is ω = L/I_x + (1/I_z − 1/I_x)(n·L) n,
    /// which needs only the symmetry axis n.
    #[inline]
    pub fn omega(&self, k: usize) -> DVec3 {
        self.inverse_inertia(k, self.particles.angmom[k])
    }

    /// R I⁻¹ Rᵀ l for particle k and a lab-frame vector l: its angular velocity when l is its
    /// angular momentum ([`omega`](Self::omega)).
    #[inline]
    pub fn inverse_inertia(&self, k: usize, l: DVec3) -> DVec3 {
        inverse_inertia_of(&self.species[self.particles.kind[k] as usize], self.particles.q[k], l)
    }

    /// Wrap all positions into the box.
    pub fn wrap_all(&mut self) {
        let p = &mut self.particles;
        for (x, im) in p.x.iter_mut().zip(p.image.iter_mut()) {
            self.domain.wrap(x, im);
        }
    }
}

/// R I⁻¹ Rᵀ l for a body of species `s` at orientation q and a lab-frame vector l
/// ([`System::inverse_inertia`] of a particle, for loops that hold its arrays apart).
#[inline]
pub fn inverse_inertia_of(s: &Species, q: Quat, l: DVec3) -> DVec3 {
    let i = s.inertia;
    if i.x == i.y && i.x > 0.0 && i.z > 0.0 {
        let n = DVec3::new(2.0 * (q.x * q.z + q.w * q.y), 2.0 * (q.y * q.z - q.w * q.x), q.w * q.w - q.x * q.x - q.y * q.y + q.z * q.z);
        l / i.x + (1.0 / i.z - 1.0 / i.x) * n.dot(l) * n
    } else {
        omega_from(q, l, i)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_omega_of_bodies_of_revolution_equals_the_general_formula() {
        let mut p = Particles::default();
        p.push(1, 0, DVec3::ZERO, Quat::new(0.3, -0.5, 0.7, 0.1).normalize());
        p.angmom[0] = DVec3::new(0.3, -1.2, 0.7);
        let sys = System {
            particles: p,
            species: vec![Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)],
            domain: Domain::new(DVec3::ZERO, DVec3::ONE),
            step: 0,
            time: 0.0,
        };
        let general = omega_from(sys.particles.q[0], sys.particles.angmom[0], sys.species[0].inertia);
        assert!((sys.omega(0) - general).length() <= 1e-14 * general.length());
    }
}
