//! Interparticle friction: a Coulomb spring–slider with contact history, active while the
//! surface gap h ≤ h_f (docs/model.md#friction).
//!
//! Per contact the tangential spring ξ is carried from step to step; each step it is brought
//! into the current tangent plane, incremented by v_t Δt, and the trial force
//! F_t = −(k_t ξ + m_eff γ_t v_t) is capped at μ|F_n| (F_n: the normal component of the
//! conservative pair force), or at μ max(F_n, 0) with [`FrictionCap::Repulsive`]. On slip ξ is reset so that the spring carries the capped force:
//! ξ = −(F_t,capped + m_eff γ_t v_t)/k_t. Dissipated energy (slip, damping, spring energy lost
//! by projection or erasure) is accumulated for the energy ledger.

use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// How the stored spring is brought into the current tangent plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TangentUpdate {
    /// LAMMPS granular `linear_history`: rotate into the plane and rescale to keep |ξ|
    /// (Luding 2008, eq. 17), before the increment; only when |ξ·n| k_t > 1e-10 F_crit
    #[default]
    RotateRescale,
    /// the paper's code (classic gran/hooke/history): increment, then project ξ − (ξ·n)n
    /// without rescaling (the lost spring energy is dissipated)
    Project,
}

/// Where the sliding velocity is taken and the torques act.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactPoint {
    /// one common point x_m = (x_a + x_b)/2 for the relative velocity and both torques:
    /// friction power = F_t·v_t exactly, angular momentum conserved (default)
    #[default]
    Midpoint,
    /// the reference code: rotational velocity at x_a (on i) and x_b (on j), torques about x_c
    Reference,
}

/// Which unit vector is the contact normal n of the slider: the normal force F_n = F·n, the
/// tangential velocity v_t = v − (v·n)n, the Coulomb limit μ|F_n| and the tangent plane of the
/// spring all use it ([model: friction normal](../../../docs/model.md#friction-normal)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionNormal {
    /// the centre line r̂, as the reference code and the paper (default; 67° off the faces'
    /// normal for parallel platelets offset by 0.5 µm at a true gap of 21 nm)
    #[default]
    CentreLine,
    /// the unit gradient of the gap, ∂h/∂r / |∂h/∂r| (with `gap = "exact"`: the exact contact
    /// normal ν): normal to both surfaces where they face each other
    GapGradient,
}

/// The Coulomb limit of the slider ([model: friction](../../../docs/model.md#friction)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionCap {
    /// μ|F_n|, whichever the sign of F_n: an attracting pair resists sliding as hard as one
    /// pressed together with the same force (the reference code's `abs(F·r̂)`; default)
    #[default]
    Magnitude,
    /// μ max(F_n, 0) with F_n > 0 repulsive: only compression gives frictional strength, an
    /// attracting pair slides freely
    Repulsive,
}

/// Outcome of one slider update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SliderStep {
    /// tangential force on the body whose relative velocity is v_t
    pub force: DVec3,
    /// true when the Coulomb cap acted
    pub sliding: bool,
    /// energy dissipated in this step: slip + damping + spring energy lost by projection
    pub dissipated: f64,
}

/// Update the spring ξ of one contact and return the tangential force.
///
/// `n`: unit contact normal; `v_t`: tangential relative velocity (already projected);
/// `f_crit`: μ|F_n|; `damp`: m_eff γ_t; `increment`: false in the setup force call (step 0),
/// where the history is neither moved nor incremented (as LAMMPS and the reference code).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn slider(
    xi: &mut DVec3,
    n: DVec3,
    v_t: DVec3,
    f_crit: f64,
    k_t: f64,
    damp: f64,
    dt: f64,
    update: TangentUpdate,
    increment: bool,
) -> SliderStep {
    let e_before = 0.5 * k_t * xi.length_squared();
    if increment {
        match update {
            TangentUpdate::RotateRescale => {
                let rsht = xi.dot(n);
                if rsht.abs() * k_t > 1e-10 * f_crit {
                    let shrmag = xi.length();
                    *xi -= rsht * n;
                    let prjmag = xi.length();
                    *xi *= if prjmag > 0.0 { shrmag / prjmag } else { 0.0 };
                }
                *xi += dt * v_t;
            }
            TangentUpdate::Project => {
                *xi += dt * v_t;
                *xi -= xi.dot(n) * n;
            }
        }
    }
    // |ξ| ≠ 0 before the projection of `project` ⟺ ξ ≠ 0 after it unless ξ ∥ n exactly; the
    // reference code tests the stored magnitude, which only matters for a spring along n
    let spring_nonzero = *xi != DVec3::ZERO;
    let mut f = -k_t * *xi - damp * v_t;
    let mag2 = f.length_squared();
    let mut sliding = false;
    if mag2 > f_crit * f_crit {
        sliding = true;
        if spring_nonzero {
            let scale = f_crit / mag2.sqrt();
            *xi = -(scale * f + damp * v_t) / k_t;
            f *= scale;
        } else {
            f = DVec3::ZERO;
        }
    }
    // energy balance of the step: the work the bodies lose to the contact, −F_t·v_t Δt, minus
    // the change of the spring energy. It is ≥ 0 (slip, damping, projection and the O(Δt²)
    // discretisation loss ½k_t|v_tΔt|²); clamped at 0 against round-off.
    let dissipated = if increment { (-f.dot(v_t) * dt - (0.5 * k_t * xi.length_squared() - e_before)).max(0.0) } else { 0.0 };
    SliderStep { force: f, sliding, dissipated }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(name: &str) -> Vec<std::collections::HashMap<String, f64>> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/lammps").join(name);
        let mut rdr = csv::Reader::from_path(path).unwrap();
        let h = rdr.headers().unwrap().clone();
        rdr.records()
            .map(|r| h.iter().zip(r.unwrap().iter()).filter_map(|(k, v)| v.parse().ok().map(|x| (k.to_string(), x))).collect())
            .collect()
    }

    /// The spring–slider alone against LAMMPS `pair_style granular … tangential linear_history
    /// 800 0.5 0.5 damping velocity`, spheres of mass 1 (m_eff γ_t = 0.5 η_n), dt 0.001.
    fn replay(name: &str, damp: f64) -> f64 {
        let mut xi = DVec3::ZERO;
        let mut worst = 0.0f64;
        for r in rows(name) {
            let n = DVec3::new(r["nx"], r["ny"], r["nz"]);
            let v = DVec3::new(r["vx2"], r["vy2"], r["vz2"]); // sphere 1 is at rest, no spin
            let v_t = v - v.dot(n) * n;
            let step = r["step"] as u64;
            let s = slider(&mut xi, n, v_t, r["mu_Fn"], 800.0, damp, 0.001, TangentUpdate::RotateRescale, step > 0);
            let want = DVec3::new(r["Ftx"], r["Fty"], r["Ftz"]);
            let err = (s.force - want).length();
            assert!(err <= 1e-12, "{name} step {step}: F_t {:?} vs LAMMPS {want:?} ({err:e})", s.force);
            // the CSV's `slipping` marks |F_t| at the cap to round-off (at step 625 of the
            // fixed case |F_t| = 4.999999999999931 < μF_n = 5.000000000000004 is flagged)
            let at_cap = s.force.length() >= r["mu_Fn"] * (1.0 - 1e-9);
            assert_eq!(at_cap, r["slipping"] == 1.0, "{name} step {step}: slipping flag");
            worst = worst.max(err);
        }
        worst
    }

    #[test]
    fn slider_reproduces_lammps_linear_history_with_fixed_geometry() {
        replay("granular_slider_fixed.csv", 0.0);
    }

    #[test]
    fn slider_reproduces_lammps_linear_history_while_the_normal_rotates() {
        replay("granular_slider_sliding.csv", 0.25);
    }

    #[test]
    fn coulomb_limit_caps_tangential_force() {
        let mut xi = DVec3::ZERO;
        let n = DVec3::Z;
        let mut last = 0.0;
        for step in 1..=2000 {
            let s = slider(&mut xi, n, DVec3::new(0.01, 0.0, 0.0), 5.0, 800.0, 0.0, 0.001, TangentUpdate::Project, true);
            let f = s.force.length();
            assert!(f <= 5.0 * (1.0 + 1e-12));
            if step < 625 {
                assert!((f - 800.0 * 0.01 * 0.001 * step as f64).abs() < 1e-9, "grows as k_t × displacement");
            }
            last = f;
        }
        assert!((last - 5.0).abs() < 1e-12, "stays at μ|F_n| while sliding");
    }
}

/// Friction parameters of one type pair (internal units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrictionLaw {
    /// Coulomb coefficient μ
    pub mu: f64,
    /// friction cut-off: active while h ≤ h_f (µm)
    pub h_f: f64,
    /// tangential stiffness k_t (1e-3 N/m)
    pub k_t: f64,
    /// tangential damping rate γ_t (1/µs); the damping force is m_eff γ_t v_t
    pub gamma_t: f64,
}

/// Friction model: per-type-pair laws and the fidelity switches.
#[derive(Clone, Debug, PartialEq)]
pub struct Friction {
    /// laws, `ntypes × ntypes`
    pub laws: Vec<FrictionLaw>,
    /// number of particle types
    pub ntypes: usize,
    /// tangent-plane update of ξ
    pub update: TangentUpdate,
    /// include the affine (box-deformation) part of the relative motion (docs/model.md#friction)
    pub affine_slip: bool,
    /// contact point convention
    pub contact_point: ContactPoint,
    /// which vector is the contact normal
    pub normal: FrictionNormal,
    /// the Coulomb limit
    pub cap: FrictionCap,
    /// reduced masses m_i m_j/(m_i + m_j) per type pair (pg)
    pub m_eff: Vec<f64>,
}

impl Friction {
    /// The same model without tangential damping (γ_t = 0 for every type pair), for
    /// relaxations, whose velocities are not physical.
    pub fn without_damping(&self) -> Friction {
        let mut f = self.clone();
        f.laws.iter_mut().for_each(|l| l.gamma_t = 0.0);
        f
    }

    /// The law of a type pair.
    #[inline]
    pub fn law(&self, ki: u32, kj: u32) -> &FrictionLaw {
        &self.laws[ki as usize * self.ntypes + kj as usize]
    }
}

/// Friction totals of one force evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrictionSums {
    /// pairs with h ≤ h_f
    pub contacts: u64,
    /// of them at the Coulomb cap
    pub sliding: u64,
    /// Σ |F_t| / (μ|F_n|) over contacts with μ|F_n| > 0
    pub mobilised: f64,
    /// Σ ½ k_t |ξ|² after the update
    pub e_spring: f64,
    /// energy dissipated in this step (slip, damping, projection, erasure)
    pub dissipated: f64,
}

impl std::ops::AddAssign for FrictionSums {
    fn add_assign(&mut self, o: FrictionSums) {
        self.contacts += o.contacts;
        self.sliding += o.sliding;
        self.mobilised += o.mobilised;
        self.e_spring += o.e_spring;
        self.dissipated += o.dissipated;
    }
}

/// The frictional contact of the traced particle in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceRecord {
    /// |F_n| (normal component of the conservative force, 1e-9 N)
    pub f_n: f64,
    /// μ|F_n|
    pub mu_f_n: f64,
    /// tangential force on the traced particle
    pub f_t: DVec3,
    /// at the Coulomb cap
    pub sliding: bool,
}

/// What the force loop needs to apply friction in one step.
pub struct FrictionStep<'a> {
    /// the model
    pub friction: &'a Friction,
    /// velocity and angular velocity (lab frame) of every particle, side by side
    pub kinematics: &'a [(DVec3, DVec3)],
    /// box strain rate (ε̇_x, ε̇_y, ε̇_z) (1/µs), for `affine_slip`
    pub strain_rate: DVec3,
    /// time step (µs)
    pub dt: f64,
    /// false in the setup force call: the history is not incremented
    pub increment: bool,
    /// particle index whose contact is recorded, and where
    pub trace: Option<(usize, &'a std::sync::Mutex<Option<TraceRecord>>)>,
}
