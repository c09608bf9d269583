//! Observables: kinetic energies, temperature, stress tensor (docs/model.md#observables), void ratio and the
//! fabric tensor Φ_ij = (1/N) Σ n_i n_j of the platelet normals.

pub mod curves;
pub mod microfabric;
pub mod potential_survey;

use crate::interaction::PairSums;
use crate::math::{sym_eigen, DVec3, Sym3};
use crate::system::System;
use crate::units;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One set of thermodynamic observables.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Thermo {
    /// step
    pub step: u64,
    /// time (µs)
    pub time: f64,
    /// potential energy (1e-15 J)
    pub pe: f64,
    /// translational kinetic energy Σ ½ m v² (1e-15 J)
    pub ke_trans: f64,
    /// rotational kinetic energy Σ ½ L·ω (1e-15 J)
    pub ke_rot: f64,
    /// translational temperature 2 KE_trans / ((3N − 3) k_B) (K)
    pub temperature: f64,
    /// symmetric part of the pressure tensor (kPa, compression positive)
    pub pressure: Sym3,
    /// norm of the antisymmetric part of the pressure tensor (kPa)
    pub p_asym: f64,
    /// box volume (µm³)
    pub volume: f64,
    /// box lengths (µm)
    pub len: DVec3,
    /// void ratio V/V_s − 1
    pub void_ratio: f64,
    /// fabric tensor
    pub fabric: Sym3,
    /// fabric eigenvalues, ascending
    pub fabric_eig: [f64; 3],
    /// pairs inside the cut-off
    pub pairs: u64,
    /// association weights summed over pairs with gap ≤ h_assoc: face–face, edge–face,
    /// edge–edge (ff + ef + ee = number of associated pairs)
    pub assoc: [f64; 3],
    /// largest surface overlap max(−h, 0) over interacting pairs (µm)
    pub max_overlap: f64,
    /// coordination 2 (ff + ef + ee) / N
    pub coordination: f64,
    /// friction contacts (pairs with h ≤ h_f)
    pub contacts: u64,
    /// fraction of contacts at the Coulomb cap
    pub sliding_fraction: f64,
    /// mean mobilised friction |F_t|/(μ|F_n|)
    pub mobilised: f64,
    /// spring energy Σ ½ k_t |ξ|² (1e-15 J)
    pub e_spring: f64,
    /// energy dissipated by friction so far (1e-15 J)
    pub w_friction: f64,
    /// energy removed by damping/thermostat so far (1e-15 J)
    pub w_damping: f64,
    /// work done on the system by the box (1e-15 J)
    pub w_box: f64,
    /// inertial number of the last box step (0 with a fixed box)
    pub inertial_number: f64,
    /// neighbour-list builds so far
    pub neigh_builds: u64,
    /// microfabric from the exact geometry (closest points, true overlaps; [`microfabric`])
    pub micro: microfabric::Microfabric,
}

/// Kinetic energies and the kinetic stress tensor Σ m v v. Summed in fixed chunks whose
/// totals are added in order, so the result is bitwise independent of the thread schedule.
pub fn kinetic(sys: &System) -> (f64, f64, [f64; 9]) {
    const CHUNK: usize = 1024;
    let p = &sys.particles;
    let n = sys.len();
    let chunk = |c: usize| {
        let mut acc = (0.0, 0.0, [0.0; 9]);
        for k in c * CHUNK..((c + 1) * CHUNK).min(n) {
            let s = &sys.species[p.kind[k] as usize];
            let v = p.v[k];
            for a in 0..3 {
                for b in 0..3 {
                    acc.2[3 * a + b] += s.mass * v[a] * v[b];
                }
            }
            acc.0 += 0.5 * s.mass * v.length_squared();
            acc.1 += 0.5 * p.angmom[k].dot(sys.omega(k));
        }
        acc
    };
    let add = |mut a: (f64, f64, [f64; 9]), b: (f64, f64, [f64; 9])| {
        a.0 += b.0;
        a.1 += b.1;
        for k in 0..9 {
            a.2[k] += b.2[k];
        }
        a
    };
    let chunks = n.div_ceil(CHUNK);
    if chunks <= 1 {
        // a small sample: one chunk, on the calling thread, without a fork or an allocation
        return (0..chunks).map(chunk).fold((0.0, 0.0, [0.0; 9]), add);
    }
    let parts: Vec<(f64, f64, [f64; 9])> = (0..chunks).into_par_iter().map(chunk).collect();
    parts.into_iter().fold((0.0, 0.0, [0.0; 9]), add)
}

/// A criterion's ratio a / b of non-negative sums: +∞ for a > 0 = b, 0 for 0 / 0 (nothing to
/// balance is balanced).
pub fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else if a > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// Σ_k |f_k| over a per-particle vector field, in fixed chunks added in order (deterministic).
pub fn norm_sum(f: &[crate::math::DVec3]) -> f64 {
    const CHUNK: usize = 1024;
    let parts: Vec<f64> = f.par_chunks(CHUNK).map(|c| c.iter().map(|v| v.length()).sum::<f64>()).collect();
    parts.into_iter().sum()
}

/// Fabric tensor Φ = (1/N) Σ n ⊗ n over the minor axes.
pub fn fabric(sys: &System) -> Sym3 {
    let n = sys.len().max(1) as f64;
    let mut f = Sym3::default();
    for k in 0..sys.len() {
        let v = sys.normal(k);
        f.xx += v.x * v.x;
        f.yy += v.y * v.y;
        f.zz += v.z * v.z;
        f.xy += v.x * v.y;
        f.xz += v.x * v.z;
        f.yz += v.y * v.z;
    }
    Sym3 { xx: f.xx / n, yy: f.yy / n, zz: f.zz / n, xy: f.xy / n, xz: f.xz / n, yz: f.yz / n }
}

/// All observables from the state and the totals of the last force evaluation
/// (`extra_virial` adds contributions beyond the pair forces, zero for now).
pub fn measure(sys: &System, sums: &PairSums) -> Thermo {
    let (ke_trans, ke_rot, kin) = kinetic(sys);
    let vol = sys.domain.volume();
    let mut p = [0.0; 9];
    for k in 0..9 {
        p[k] = (kin[k] + sums.virial[k]) / vol;
    }
    let pressure = Sym3 { xx: p[0], yy: p[4], zz: p[8], xy: 0.5 * (p[1] + p[3]), xz: 0.5 * (p[2] + p[6]), yz: 0.5 * (p[5] + p[7]) };
    let p_asym = (0.5 * ((p[1] - p[3]).powi(2) + (p[2] - p[6]).powi(2) + (p[5] - p[7]).powi(2))).sqrt();
    let dof = (3 * sys.len()).saturating_sub(3).max(1) as f64;
    let fab = fabric(sys);
    let (eig, _) = sym_eigen(&fab);
    Thermo {
        step: sys.step,
        time: sys.time,
        pe: sums.energy,
        ke_trans,
        ke_rot,
        temperature: 2.0 * ke_trans / (dof * units::KB),
        pressure,
        p_asym,
        volume: vol,
        len: sys.domain.len,
        void_ratio: sys.void_ratio(),
        fabric: fab,
        fabric_eig: eig,
        pairs: sums.interacting,
        assoc: sums.assoc,
        max_overlap: sums.max_overlap,
        coordination: 2.0 * (sums.assoc[0] + sums.assoc[1] + sums.assoc[2]) / sys.len().max(1) as f64,
        contacts: sums.friction.contacts,
        sliding_fraction: if sums.friction.contacts > 0 { sums.friction.sliding as f64 / sums.friction.contacts as f64 } else { 0.0 },
        mobilised: if sums.friction.contacts > 0 { sums.friction.mobilised / sums.friction.contacts as f64 } else { 0.0 },
        e_spring: sums.friction.e_spring,
        w_friction: 0.0,
        w_damping: 0.0,
        w_box: 0.0,
        inertial_number: 0.0,
        neigh_builds: 0,
        micro: microfabric::Microfabric { nematic_s: 0.5 * (3.0 * eig[2] - 1.0), ..Default::default() },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;
    use crate::system::{Domain, Particles, Species};
    use rand::SeedableRng;

    #[test]
    fn random_orientations_give_isotropic_fabric() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut p = Particles::default();
        let n = 20_000;
        for k in 0..n {
            p.push(k as u64 + 1, 0, DVec3::ZERO, crate::math::random_orientation(&mut rng));
        }
        let sys = System {
            particles: p,
            species: vec![Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)],
            domain: Domain::new(DVec3::ZERO, DVec3::splat(10.0)),
            step: 0,
            time: 0.0,
        };
        let f = fabric(&sys);
        // docs/model.md#reference-values: 1σ scatter of each diagonal √((1/5 − 1/9)/N) = 0.0021 here; allow 4σ
        let tol = 4.0 * ((0.2f64 - 1.0 / 9.0) / n as f64).sqrt();
        for d in [f.xx, f.yy, f.zz] {
            assert!((d - 1.0 / 3.0).abs() < tol, "diagonal {d}");
        }
        assert!((f.xx + f.yy + f.zz - 1.0).abs() < 1e-12, "trace 1");
        assert!(f.xy.abs() < tol && f.xz.abs() < tol && f.yz.abs() < tol);
    }

    #[test]
    fn horizontal_platelets_give_phi_zz_one_and_void_ratio_matches_spec() {
        let mut p = Particles::default();
        for k in 0..8 {
            p.push(k + 1, 0, DVec3::splat(k as f64), Quat::from_axis_angle(DVec3::Z, k as f64));
        }
        let sys = System {
            particles: p,
            species: vec![Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)],
            domain: Domain::new(DVec3::ZERO, DVec3::splat(45.1 / 22.0 * 2.0)),
            step: 0,
            time: 0.0,
        };
        let t = measure(&sys, &PairSums::default());
        assert!((t.fabric.zz - 1.0).abs() < 1e-14 && (t.fabric_eig[2] - 1.0).abs() < 1e-12);
        // docs/model.md#units-and-constants: e0 = 19.567 for spacing 2.05 µm (8 particles in a 4.1 µm box)
        assert!((t.void_ratio - 19.567).abs() < 1e-3, "e = {}", t.void_ratio);
    }
}
