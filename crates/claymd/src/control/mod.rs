//! Box control: a stress servo acting on the box lengths with affine remapping (docs/model.md#protocol).
//!
//! Each step the controlled axes are strained at the rate
//! ε̇ = ε̇_max · clamp((σ − σ_t)/(b σ_ref), −1, 1), σ_ref = max(σ_t, σ_floor), b the
//! proportional band (the relative error at which the rate saturates),
//! with ε̇_max from the inertial-number limit I = ε̇ √(m/(σ_ref d)) ≤ I_max (docs/model.md#time-step:
//! ε̇_max = I_max √(σ_ref d/m), d the particle diameter), the viscous-number limit
//! J = ε̇ ζ/(σ_ref d) ≤ J_max with ζ the drag coefficient of the damping applied (ε̇_max =
//! J_max σ_ref d/ζ; docs/model.md#quasi-static-loading) and an absolute cap per step.
//! `isotropic` strains all three axes by the same ε̇ on the mean stress p' = tr σ/3;
//! `isotropic-each-axis` strains each axis a on its own normal stress σ_aa, so that every
//! normal stress, not only their mean, comes to the target (its measured stress is the
//! normal stress farthest from the target, which a target judges);
//! `oedometer` (one-dimensional loading) strains only z on σ'_v = σ_zz, with L_x and L_y
//! held exactly (zero lateral strain). Positions are remapped affinely about the box centre;
//! velocities stay peculiar, so damping and friction see no affine streaming.
//! The box work is −Σ_a σ_aa^conf V ε̇_a Δt with the configurational stress (the remap does
//! no work on the kinetic energy), so that the energy ledger closes.

use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// What the servo controls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControlMode {
    /// fixed box (default)
    #[default]
    None,
    /// all three lengths, on p' = tr σ/3
    Isotropic,
    /// each of the three lengths on its own normal stress σ_aa
    IsotropicEachAxis,
    /// L_z only, on σ'_v = σ_zz; L_x, L_y fixed
    Oedometer,
}

/// Servo settings (internal units: kPa, µm, pg, µs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StressServo {
    /// mode
    pub mode: ControlMode,
    /// target stress (kPa)
    pub target: f64,
    /// inertial-number limit I_max
    pub inertial_number: f64,
    /// viscous-number limit J_max
    pub viscous_number: f64,
    /// drag coefficient ζ of the damping applied (pg/µs; 0: none, no viscous limit)
    pub drag: f64,
    /// largest strain per step
    pub max_strain_per_step: f64,
    /// floor of the reference stress (kPa)
    pub stress_floor: f64,
    /// particle diameter d used in the inertial number (µm)
    pub diameter: f64,
    /// particle mass m used in the inertial number (pg)
    pub mass: f64,
    /// relative stress error at which the rate saturates
    pub band: f64,
}

/// The servo's decision for one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServoStep {
    /// strain rate per axis (1/µs)
    pub strain_rate: DVec3,
    /// inertial number of this step
    pub inertial_number: f64,
}

impl StressServo {
    /// The controlled stress (p', σ_zz, or for `isotropic-each-axis` the normal stress
    /// farthest from the target) from the symmetric stress diagonal.
    pub fn measured(&self, diag: DVec3) -> f64 {
        match self.mode {
            ControlMode::None => 0.0,
            ControlMode::Isotropic => (diag.x + diag.y + diag.z) / 3.0,
            ControlMode::IsotropicEachAxis => farthest(diag, self.target),
            ControlMode::Oedometer => diag.z,
        }
    }

    /// Strain rates for the current stress diagonal (compression positive, kPa).
    pub fn step(&self, diag: DVec3, dt: f64) -> ServoStep {
        if self.mode == ControlMode::None {
            return ServoStep::default();
        }
        let sigma = self.measured(diag);
        let sref = self.target.max(self.stress_floor).max(1e-300);
        let mut rate_max = (self.inertial_number * (sref * self.diameter / self.mass).sqrt()).min(self.max_strain_per_step / dt);
        if self.drag > 0.0 {
            rate_max = rate_max.min(self.viscous_number * sref * self.diameter / self.drag);
        }
        let rate_of = |sigma: f64| rate_max * ((sigma - self.target) / (self.band * sref)).clamp(-1.0, 1.0);
        let rate = rate_of(sigma);
        let strain_rate = match self.mode {
            ControlMode::Isotropic => DVec3::splat(rate),
            ControlMode::IsotropicEachAxis => DVec3::new(rate_of(diag.x), rate_of(diag.y), rate_of(diag.z)),
            _ => DVec3::new(0.0, 0.0, rate),
        };
        ServoStep { strain_rate, inertial_number: rate.abs() * (self.mass / (sigma.abs().max(sref) * self.diameter)).sqrt() }
    }
}

/// The component of `diag` farthest from `target` (the first of equals).
pub fn farthest(diag: DVec3, target: f64) -> f64 {
    let mut worst = diag.x;
    for s in [diag.y, diag.z] {
        if (s - target).abs() > (worst - target).abs() {
            worst = s;
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A servo on platelets of 2 µm and 1.09 pg, I ≤ 1e-3, no drag, the band 1.
    fn servo(mode: ControlMode, target: f64) -> StressServo {
        StressServo {
            mode,
            target,
            inertial_number: 1e-3,
            viscous_number: 1e-3,
            drag: 0.0,
            max_strain_per_step: 1e-5,
            stress_floor: 0.1,
            diameter: 2.0,
            mass: 1.09,
            band: 1.0,
        }
    }

    #[test]
    fn each_axis_servo_strains_every_axis_on_its_own_stress() {
        let s = servo(ControlMode::IsotropicEachAxis, 10.0);
        // x below the target (compress), y at it, z above it (extend)
        let d = DVec3::new(5.0, 10.0, 14.0);
        let r = s.step(d, 1e-5).strain_rate;
        assert!(r.x < 0.0 && r.y == 0.0 && r.z > 0.0, "{r:?}");
        // each axis as the one-axis servo would strain it on its own stress
        let one = StressServo { mode: ControlMode::Oedometer, ..s.clone() };
        for (k, sigma) in [(0, 5.0), (2, 14.0)] {
            assert_eq!(r[k], one.step(DVec3::new(0.0, 0.0, sigma), 1e-5).strain_rate.z);
        }
        // the measured stress is the one farthest from the target, so a target is met only
        // when every normal stress is within its tolerance
        assert_eq!(s.measured(d), 5.0);
        assert_eq!(s.measured(DVec3::new(10.1, 9.95, 10.05)), 10.1);
        let mean = StressServo { mode: ControlMode::Isotropic, ..s };
        assert_eq!(mean.measured(d), 29.0 / 3.0);
    }

    #[test]
    fn servo_compresses_below_target_expands_above_and_respects_caps() {
        let s = servo(ControlMode::Oedometer, 100.0);
        let lo = s.step(DVec3::new(10.0, 10.0, 10.0), 1e-5);
        let hi = s.step(DVec3::new(500.0, 500.0, 500.0), 1e-5);
        assert!(lo.strain_rate.z < 0.0 && hi.strain_rate.z > 0.0);
        assert_eq!((lo.strain_rate.x, lo.strain_rate.y), (0.0, 0.0), "no lateral strain in one-dimensional loading");
        // saturated at the inertial-number limit (σ_ref = target)
        let cap = 1e-3 * (100.0f64 * 2.0 / 1.09).sqrt();
        assert!((hi.strain_rate.z - cap).abs() < 1e-15);
        assert!(hi.inertial_number <= 1e-3 * (1.0 + 1e-12));
        // at the target nothing moves
        assert_eq!(s.step(DVec3::new(0.0, 0.0, 100.0), 1e-5).strain_rate, DVec3::ZERO);
        // the absolute per-step cap wins for large inertial numbers
        let t = StressServo { inertial_number: 10.0, ..s.clone() };
        assert!((t.step(DVec3::splat(1e4), 1e-5).strain_rate.z * 1e-5 - 1e-5).abs() < 1e-18);
        // with a strong drag the viscous number J = ε̇ ζ/(σ_ref d) binds: ζ = m/0.008 µs
        let v = StressServo { drag: 1.09 / 0.008, ..s };
        let r = v.step(DVec3::splat(500.0), 1e-5).strain_rate.z;
        assert!((r - 1e-3 * 100.0 * 2.0 / (1.09 / 0.008)).abs() < 1e-15, "{r}");
        assert!(r < cap, "J binds below the inertial cap");
    }
}
