//! Sample preparation (docs/model.md#protocol): simple-cubic lattice, uniformly random orientations,
//! Gaussian velocities at a temperature with zero total momentum, and the start-up check
//! for coincident or grossly interpenetrating particles.

use crate::error::{Error, Result};
use crate::interaction::gay_berne::bp_gap;
use crate::math::{DVec3, Quat, Sym3};
use crate::neighbor::NeighborList;
use crate::system::{Domain, Particles, Species, System};
use crate::units;
use rand::Rng;
use rand_distr::StandardNormal;

pub use crate::math::random_orientation;

/// Orientation of lattice particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Orientation {
    /// uniformly random (default)
    #[default]
    Random,
    /// all body frames aligned with the lab frame
    Aligned,
}

/// A simple-cubic lattice of n = [nx, ny, nz] particles of one species, spacing `spacing`,
/// particle centres at (i + ½) s, in the box [0, n s). Ids 1…N, type 1.
pub fn lattice<R: Rng>(n: [usize; 3], spacing: f64, species: Species, orientation: Orientation, rng: &mut R) -> System {
    let mut p = Particles::default();
    let mut id = 1;
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * spacing;
                let q = match orientation {
                    Orientation::Random => random_orientation(rng),
                    Orientation::Aligned => Quat::IDENTITY,
                };
                p.push(id, 0, x, q);
                id += 1;
            }
        }
    }
    let len = DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64) * spacing;
    System { particles: p, species: vec![species], domain: Domain::new(DVec3::ZERO, len), step: 0, time: 0.0 }
}

/// Gaussian velocities with variance kT/m per component, total momentum removed, then
/// rescaled to exactly `temperature` (translational, 3N − 3 degrees of freedom), as LAMMPS
/// `velocity all create T seed dist gaussian mom yes`. Angular momenta are left unchanged.
pub fn assign_velocities<R: Rng>(sys: &mut System, temperature: f64, rng: &mut R) {
    let n = sys.len();
    if n < 2 {
        return;
    }
    let kt = units::kt(temperature);
    let mut ptot = DVec3::ZERO;
    let mut mtot = 0.0;
    for k in 0..n {
        let m = sys.mass(k);
        let sd = (kt / m).sqrt();
        let g = DVec3::new(rng.sample(StandardNormal), rng.sample(StandardNormal), rng.sample(StandardNormal));
        sys.particles.v[k] = sd * g;
        ptot += m * sys.particles.v[k];
        mtot += m;
    }
    let vcm = ptot / mtot;
    let mut ke = 0.0;
    for k in 0..n {
        sys.particles.v[k] -= vcm;
        ke += 0.5 * sys.mass(k) * sys.particles.v[k].length_squared();
    }
    let t_now = 2.0 * ke / ((3 * n - 3) as f64 * units::KB);
    let scale = if t_now > 0.0 { (temperature / t_now).sqrt() } else { 0.0 };
    for v in &mut sys.particles.v {
        *v *= scale;
    }
}

/// Reject coincident particles (centres closer than 1e-9 µm) and grossly interpenetrating
/// ones (Berne–Pechukas gap below minus the smaller thickness), naming the ids.
pub fn check_overlaps(sys: &System, nl: &NeighborList) -> Result<()> {
    let p = &sys.particles;
    let g: Vec<Sym3> = (0..sys.len())
        .map(|k| {
            let s = &sys.species[p.kind[k] as usize];
            Sym3::rotate_diag(&p.q[k].to_mat(), s.radii * s.radii)
        })
        .collect();
    for pair in 0..nl.pairs() {
        let (i, j) = (nl.first[pair] as usize, nl.partner[pair] as usize);
        let r = sys.domain.minimum_image(p.x[j] - p.x[i]);
        let dist = r.length();
        if dist < 1e-9 {
            return Err(Error::Overlap { id_i: p.id[i], id_j: p.id[j], message: format!("centres coincide (distance {dist:e} µm)") });
        }
        let h = bp_gap(&g[i], &g[j], r);
        let t = sys.species[p.kind[i] as usize].thickness().min(sys.species[p.kind[j] as usize].thickness());
        if h < -t {
            return Err(Error::Overlap {
                id_i: p.id[i],
                id_j: p.id[j],
                message: format!("Berne–Pechukas gap {h:.6} µm is below minus the smaller thickness (−{t} µm)"),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn lattice_velocities_have_zero_momentum_and_exact_temperature() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut sys = lattice([4, 5, 6], 2.05, Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6), Orientation::Random, &mut rng);
        assert_eq!(sys.len(), 120);
        assert!((sys.domain.len - DVec3::new(8.2, 10.25, 12.3)).length() < 1e-12);
        assign_velocities(&mut sys, 300.0, &mut rng);
        let ptot: DVec3 = (0..sys.len()).map(|k| sys.mass(k) * sys.particles.v[k]).sum();
        assert!(ptot.length() < 1e-15);
        let ke: f64 = (0..sys.len()).map(|k| 0.5 * sys.mass(k) * sys.particles.v[k].length_squared()).sum();
        let t = 2.0 * ke / (357.0 * units::KB);
        assert!((t - 300.0).abs() < 1e-9);
    }

    #[test]
    fn interpenetrating_platelets_are_rejected_by_id() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut sys = lattice([3, 3, 3], 2.05, Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6), Orientation::Aligned, &mut rng);
        // coaxial discs 0.05 µm apart (gap −0.15 µm) are tolerated: above −thickness
        sys.particles.x[13] = sys.particles.x[4] + DVec3::new(0.0, 0.0, 0.05);
        let mut nl = NeighborList::new(2.5, 0.3);
        nl.build(&mut sys).unwrap();
        check_overlaps(&sys, &nl).unwrap();
        // an edge-on disc pushed 0.3 µm above the centre of a flat one: gap −1.12 µm
        sys.particles.x[13] = sys.particles.x[4] + DVec3::new(0.0, 0.0, 0.3);
        sys.particles.q[13] = Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2);
        nl.build(&mut sys).unwrap();
        let e = check_overlaps(&sys, &nl).unwrap_err().to_string();
        assert!(e.contains("particles 5 and 14 overlap"), "{e}");
        sys.particles.x[13] = sys.particles.x[4];
        nl.build(&mut sys).unwrap();
        let e = check_overlaps(&sys, &nl).unwrap_err().to_string();
        assert!(e.contains("centres coincide"), "{e}");
    }
}
