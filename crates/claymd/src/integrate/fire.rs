//! FIRE 2.0, the fast inertial relaxation engine: damped dynamics that steers the velocity
//! towards the force and adapts its time step, used to bring a sample to static equilibrium
//! ([model: relaxation](../../../docs/model.md#relaxation)).
//!
//! Bitzek, Koskinen, Gähler, Moseler & Gumbsch, Phys. Rev. Lett. 97, 170201 (2006);
//! Guénolé, Nöhring, Vaid, Houllé, Xie, Prakash & Bitzek, Comput. Mater. Sci. 175, 109584
//! (2020), Algorithm 2 (semi-implicit Euler, "FIRE 2.0"). The defaults are those of LAMMPS
//! `min_style fire` (`min_modify`: tmax 10, tmin 0.02, delaystep 20, dtgrow 1.1, dtshrink 0.5,
//! alpha0 0.25, alphashrink 0.99, vdfmax 2000, halfstepback yes, initialdelay yes).
//!
//! This file holds the parameters and the adaptation of Δt and α from the power P = F·v
//! (+ τ·ω for the rotations); the moves are made by the simulation, which owns the particles,
//! the neighbour list and the contact history.

use serde::{Deserialize, Serialize};

/// Parameters of FIRE 2.0. Times are multiples of the run's time step Δt.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FireParams {
    /// largest time step, in units of Δt (LAMMPS `tmax`)
    pub dt_max: f64,
    /// smallest time step, in units of Δt (LAMMPS `tmin`)
    pub dt_min: f64,
    /// steps with P > 0 before Δt may grow (LAMMPS `delaystep`)
    pub delay: u32,
    /// growth factor of Δt (LAMMPS `dtgrow`)
    pub f_inc: f64,
    /// shrink factor of Δt after an uphill step (LAMMPS `dtshrink`)
    pub f_dec: f64,
    /// mixing parameter at a restart (LAMMPS `alpha0`)
    pub alpha0: f64,
    /// factor of α per downhill step after the delay (LAMMPS `alphashrink`)
    pub f_alpha: f64,
    /// consecutive uphill steps after which the relaxation gives up (LAMMPS `vdfmax`)
    pub max_uphill: u32,
    /// largest displacement of any point of a particle in one iteration (µm; centre plus
    /// rim: |Δx| + a|Δθ|), as LAMMPS `dmax`; Δt of the iteration is cut to respect it
    pub dmax: f64,
    /// `relax = "fire-box"`: the inertia of the box strain, in units of M d² (M the sample's
    /// mass, d the mean platelet diameter); smaller lets the box follow the stress sooner
    pub box_mass: f64,
    /// the masses FIRE moves the particles with: their own, or scaled to the stiffness of
    /// their contacts ([`Preconditioner`])
    pub preconditioner: Preconditioner,
    /// with `preconditioner = "stiffness"`: iterations between two estimates of the
    /// stiffness (also estimated at the start and after every uphill step)
    pub precondition_every: u32,
}

/// The masses of FIRE's pseudo-dynamics ([model: relaxation](../../../docs/model.md#relaxation)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preconditioner {
    /// the particles' own masses and moments of inertia (LAMMPS `min_style fire`)
    None,
    /// each particle's mass and inertia raised so that its stiffest motion against its
    /// neighbours is stable at the largest step: M_k = max(m_k, 2 K_k (dt_max Δt / c)²) and
    /// I_k → s_k I_k with s_k = max(1, 2 K_k a_k² (dt_max Δt / c)² / I_min,k), K_k the sum of
    /// its pairs' normal stiffnesses (and friction springs), a_k its rim radius, c = 1
    /// (a diagonal, Gershgorin-bounded preconditioner of the Hessian)
    Stiffness,
}

impl Default for FireParams {
    fn default() -> Self {
        FireParams {
            dt_max: 10.0,
            dt_min: 0.02,
            delay: 20,
            f_inc: 1.1,
            f_dec: 0.5,
            alpha0: 0.25,
            f_alpha: 0.99,
            max_uphill: 2000,
            dmax: 0.01,
            box_mass: 0.01,
            preconditioner: Preconditioner::Stiffness,
            precondition_every: 100,
        }
    }
}

/// What the relaxation does after measuring the power of an iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Power {
    /// downhill: go on (Δt and α possibly adapted)
    Downhill,
    /// uphill: step half back, zero the velocities, go on
    Restart,
    /// too many uphill steps in a row: stop
    Stuck,
}

/// The adaptive state of FIRE 2.0: its time step and mixing parameter (part of a checkpoint
/// taken during a relaxation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FireState {
    /// parameters
    pub params: FireParams,
    /// the run's time step Δt (µs), the unit of `dt_max`, `dt_min`
    pub dt0: f64,
    /// current time step (µs)
    pub dt: f64,
    /// current mixing parameter
    pub alpha: f64,
    /// iterations so far
    pub iteration: u64,
    /// `relax = "fire-box"`: the pseudo-velocity of the box's log strain ẋ (1/µs) of the
    /// controlled axes
    pub box_v: f64,
    /// `relax = "fire-box"` on each axis: the pseudo-velocities of the three log strains ẋ_a
    /// (1/µs)
    pub box_v_axes: crate::math::DVec3,
    /// the step the last iteration actually took (µs): Δt, or less where `dmax` cut it; the
    /// half step back of a restart undoes half of it
    pub last_step: f64,
    /// with the stiffness preconditioner: the factors (s_t, s_r) of each particle's mass and
    /// inertia, from the last stiffness estimate (empty: all 1)
    pub scale: Vec<(f64, f64)>,
    downhill: u32,
    uphill: u32,
}

impl FireState {
    /// Start: Δt = the run's time step, α = α0.
    pub fn new(params: FireParams, dt0: f64) -> Self {
        FireState {
            params,
            dt0,
            dt: dt0,
            alpha: params.alpha0,
            iteration: 0,
            box_v: 0.0,
            box_v_axes: crate::math::DVec3::ZERO,
            last_step: 0.0,
            scale: Vec::new(),
            downhill: 0,
            uphill: 0,
        }
    }

    /// Whether the last iteration was uphill (and restarted).
    pub fn restarted(&self) -> bool {
        self.uphill > 0
    }

    /// Adapt Δt and α to the power `p` = Σ F·v + τ·ω of the current velocities (Guénolé et al.
    /// 2020, Algorithm 2, lines 4–19). The caller makes the half step back and zeroes the
    /// velocities on [`Power::Restart`]: the half step uses the step returned in `back`, the
    /// one the last iteration took ([`last_step`](Self::last_step), which the caller records:
    /// Δt where `dmax` did not cut it), not the Δt this call has shrunk.
    pub fn power(&mut self, p: f64) -> (Power, f64) {
        self.iteration += 1;
        let pr = self.params;
        if p > 0.0 {
            self.downhill += 1;
            self.uphill = 0;
            if self.downhill > pr.delay {
                self.dt = (self.dt * pr.f_inc).min(pr.dt_max * self.dt0);
                self.alpha *= pr.f_alpha;
            }
            return (Power::Downhill, 0.0);
        }
        self.downhill = 0;
        self.uphill += 1;
        if self.uphill > pr.max_uphill {
            return (Power::Stuck, 0.0);
        }
        let back = self.last_step;
        // initial delay: no shrinking in the first `delay` iterations
        if self.iteration >= u64::from(pr.delay) {
            if self.dt * pr.f_dec >= pr.dt_min * self.dt0 {
                self.dt *= pr.f_dec;
            }
            self.alpha = pr.alpha0;
        }
        (Power::Restart, back)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_grows_after_the_delay_and_shrinks_on_an_uphill_step() {
        let mut s = FireState::new(FireParams::default(), 1.0);
        for _ in 0..20 {
            assert_eq!(s.power(1.0).0, Power::Downhill);
        }
        assert_eq!((s.dt, s.alpha), (1.0, 0.25), "nothing changes during the delay");
        s.power(1.0);
        assert!((s.dt - 1.1).abs() < 1e-15 && (s.alpha - 0.2475).abs() < 1e-15);
        for _ in 0..100 {
            s.power(1.0);
        }
        assert_eq!(s.dt, 10.0, "capped at dt_max");
        // the last move was cut by dmax to 4: the half step back undoes half of that move
        s.last_step = 4.0;
        let (what, back) = s.power(-1.0);
        assert_eq!((what, back), (Power::Restart, 4.0));
        assert_eq!((s.dt, s.alpha), (5.0, 0.25));
    }

    #[test]
    fn too_many_uphill_steps_stop_the_relaxation() {
        let params = FireParams { max_uphill: 3, ..FireParams::default() };
        let mut s = FireState::new(params, 1.0);
        for _ in 0..3 {
            assert_eq!(s.power(0.0).0, Power::Restart);
        }
        assert_eq!(s.power(0.0).0, Power::Stuck);
        assert!(s.dt >= 0.02, "never below dt_min");
    }
}
