//! Particle species: shape (semi-axes), density, mass and principal moments of inertia.

use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// A rigid solid ellipsoid type.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Species {
    /// semi-axes (a, b, c) in µm along the body x, y, z axes (LAMMPS `shape` / 2)
    pub radii: DVec3,
    /// density in pg/µm³
    pub density: f64,
    /// mass m = ρ (4/3)π a b c in pg
    pub mass: f64,
    /// principal moments I = m/5 (b²+c², a²+c², a²+b²) in pg·µm² (solid ellipsoid)
    pub inertia: DVec3,
}

impl Species {
    /// Species from semi-axes and density; mass and inertia of a solid ellipsoid
    /// (as LAMMPS `fix nve/asphere`, docs/model.md#units-and-constants).
    pub fn new(radii: DVec3, density: f64) -> Self {
        let volume = 4.0 / 3.0 * std::f64::consts::PI * radii.x * radii.y * radii.z;
        let mass = density * volume;
        let (a2, b2, c2) = (radii.x * radii.x, radii.y * radii.y, radii.z * radii.z);
        let inertia = DVec3::new(0.2 * mass * (b2 + c2), 0.2 * mass * (a2 + c2), 0.2 * mass * (a2 + b2));
        Species { radii, density, mass, inertia }
    }

    /// Particle volume (4/3)π a b c in µm³.
    pub fn volume(&self) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.radii.x * self.radii.y * self.radii.z
    }

    /// Index (0, 1, 2) of the shortest semi-axis: the platelet normal is that body axis.
    pub fn minor_axis(&self) -> usize {
        let r = self.radii;
        if r.z <= r.x && r.z <= r.y {
            2
        } else if r.y <= r.x {
            1
        } else {
            0
        }
    }

    /// Smallest full thickness 2·min(a, b, c).
    pub fn thickness(&self) -> f64 {
        2.0 * self.radii.min_element()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kaolinite_platelet_mass_and_inertia_match_spec() {
        // docs/model.md#units-and-constants: m = 1.08909e-15 kg, Ix = 2.19995e-28, Iz = 4.35634e-28 kg m²
        let s = Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6);
        assert!((s.mass - 1.08909).abs() < 1e-5);
        // kg m² = 1e15 pg * 1e12 µm² → 1e27 internal
        assert!((s.inertia.x * 1e-27 - 2.19995e-28).abs() < 1e-32);
        assert!((s.inertia.z * 1e-27 - 4.35634e-28).abs() < 1e-32);
        assert_eq!(s.minor_axis(), 2);
    }
}
