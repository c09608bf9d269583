//! Langevin damping / thermostat on translation and rotation (docs/model.md#equations-of-motion):
//! F_L = −(m/τ_t) v + √(2 m kT/(τ_t Δt)) ξ,  τ_L,body = −I ω_body/τ_r + √(2 I kT/(τ_r Δt)) ξ
//! (per body axis), ξ standard normal. With `random = false` only the drag acts.
//!
//! Random numbers come from a counter-based stream: SplitMix64 hashes of (seed, step,
//! particle id, component) turned into normals by Box–Muller. The stream has no state to
//! save, does not depend on the thread count or particle order, and resumes exactly.

use crate::math::DVec3;
use crate::system::System;
use crate::units;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Langevin thermostat settings in internal units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Langevin {
    /// bath temperature (K)
    pub temperature: f64,
    /// translational damping time τ_t (µs)
    pub damp_trans: f64,
    /// rotational damping time τ_r (µs)
    pub damp_rot: f64,
    /// include the random force (false: pure viscous drag)
    pub random: bool,
    /// seed of the counter-based random stream
    pub seed: u64,
}

#[inline]
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Three standard normals for (seed, step, id, channel), channel 0 = force, 1 = torque.
#[inline]
pub fn normals(seed: u64, step: u64, id: u64, channel: u64) -> DVec3 {
    let base = splitmix64(seed ^ splitmix64(step ^ splitmix64(id.wrapping_mul(4).wrapping_add(channel))));
    let u = |k: u64| -> f64 {
        let bits = splitmix64(base.wrapping_add(k));
        ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    };
    let (u1, u2, u3, u4) = (u(0), u(1), u(2), u(3));
    let r1 = (-2.0 * u1.ln()).sqrt();
    let r2 = (-2.0 * u3.ln()).sqrt();
    let t1 = std::f64::consts::TAU * u2;
    let t2 = std::f64::consts::TAU * u4;
    DVec3::new(r1 * t1.cos(), r1 * t1.sin(), r2 * t2.cos())
}

impl Langevin {
    /// Add the Langevin forces and torques to `sys.particles.f` / `.torque`; returns the
    /// power they deliver, Σ (F_L·v + τ_L·ω), evaluated with the current v and ω (summed in
    /// fixed chunks, in order, so bitwise independent of the thread schedule).
    pub fn apply(&self, sys: &mut System, dt: f64) -> f64 {
        const CHUNK: usize = 1024;
        let kt = units::kt(self.temperature);
        let step = sys.step;
        let species = &sys.species;
        let p = &mut sys.particles;
        let parts: Vec<f64> =
            p.f.par_chunks_mut(CHUNK)
                .zip(p.torque.par_chunks_mut(CHUNK))
                .zip(p.v.par_chunks(CHUNK).zip(p.angmom.par_chunks(CHUNK)))
                .zip(p.q.par_chunks(CHUNK).zip(p.kind.par_chunks(CHUNK).zip(p.id.par_chunks(CHUNK))))
                .map(|(((f, t), (v, l)), (q, (kind, id)))| {
                    let mut power = 0.0;
                    for k in 0..f.len() {
                        let s = &species[kind[k] as usize];
                        let mut ff = -(s.mass / self.damp_trans) * v[k];
                        let r = q[k].to_mat();
                        let lb = r.transpose() * l[k];
                        let wb = lb / s.inertia;
                        let mut tb = -wb * s.inertia / self.damp_rot;
                        if self.random {
                            ff += (2.0 * s.mass * kt / (self.damp_trans * dt)).sqrt() * normals(self.seed, step, id[k], 0);
                            let amp = (2.0 * s.inertia * kt / (self.damp_rot * dt)).map(f64::sqrt);
                            tb += amp * normals(self.seed, step, id[k], 1);
                        }
                        f[k] += ff;
                        t[k] += r * tb;
                        power += ff.dot(v[k]) + tb.dot(wb);
                    }
                    power
                })
                .collect();
        parts.into_iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counter_based_normals_have_unit_variance_and_are_reproducible() {
        let mut s = 0.0;
        let mut s2 = 0.0;
        let n = 20000;
        for id in 0..n {
            let g = normals(42, 7, id, 0);
            s += g.x + g.y + g.z;
            s2 += g.length_squared();
        }
        let mean = s / (3 * n) as f64;
        let var = s2 / (3 * n) as f64 - mean * mean;
        assert!(mean.abs() < 0.02 && (var - 1.0).abs() < 0.03, "mean {mean} var {var}");
        assert_eq!(normals(1, 2, 3, 0), normals(1, 2, 3, 0));
        assert_ne!(normals(1, 2, 3, 0), normals(1, 2, 3, 1));
    }
}
