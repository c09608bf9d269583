//! Cundall's local (non-viscous) damping, the DEM standard for quasi-static loading
//! (Cundall & Strack 1979; Cundall 1987; Yade's `NewtonIntegrator.damping`, default 0.2):
//! every component of the net force and torque is reduced against the motion,
//! F_a ← F_a − α |F_a| sgn(v_a),  τ_a ← τ_a − α |τ_a| sgn(ω_a)  (lab frame, sgn 0 = 0),
//! so that the damping is proportional to the out-of-balance force, not to the velocity: it
//! vanishes at equilibrium, acts the same on slow and fast modes and has no viscous time
//! ([model: equations of motion](../../../docs/model.md#equations-of-motion)).

use crate::math::DVec3;
use crate::system::{omega_from, System};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Local damping with coefficient α ∈ [0, 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalDamping {
    /// α
    pub coefficient: f64,
}

fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

fn damp(f: DVec3, v: DVec3, a: f64) -> DVec3 {
    DVec3::new(-a * f.x.abs() * sgn(v.x), -a * f.y.abs() * sgn(v.y), -a * f.z.abs() * sgn(v.z))
}

impl LocalDamping {
    /// Reduce the forces and torques in place; returns the power of the damping forces and
    /// torques, Σ (ΔF·v + Δτ·ω) ≤ 0, summed in fixed chunks in order (thread-count independent).
    pub fn apply(&self, sys: &mut System) -> f64 {
        const CHUNK: usize = 1024;
        let a = self.coefficient;
        let species = &sys.species;
        let p = &mut sys.particles;
        let parts: Vec<f64> =
            p.f.par_chunks_mut(CHUNK)
                .zip(p.torque.par_chunks_mut(CHUNK))
                .zip(p.v.par_chunks(CHUNK).zip(p.angmom.par_chunks(CHUNK)))
                .zip(p.q.par_chunks(CHUNK).zip(p.kind.par_chunks(CHUNK)))
                .map(|(((f, t), (v, l)), (q, kind))| {
                    let mut power = 0.0;
                    for k in 0..f.len() {
                        // ω in the lab frame, as System::omega
                        let w = omega_from(q[k], l[k], species[kind[k] as usize].inertia);
                        let (df, dt) = (damp(f[k], v[k], a), damp(t[k], w, a));
                        f[k] += df;
                        t[k] += dt;
                        power += df.dot(v[k]) + dt.dot(w);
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
    fn each_component_is_reduced_against_its_own_motion() {
        let d = damp(DVec3::new(2.0, -2.0, 3.0), DVec3::new(1.0, 1.0, 0.0), 0.25);
        assert_eq!(d, DVec3::new(-0.5, -0.5, 0.0), "against v_x, against v_y whatever the force's sign, none at rest");
    }
}
