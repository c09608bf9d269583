//! Relaxation to static equilibrium by FIRE 2.0 over the translations **and rotations** of
//! the rigid platelets, at a fixed box ([model: relaxation](../../../../docs/model.md#relaxation)).
//!
//! The friction springs follow the actual incremental displacements of the relaxation: before
//! every force evaluation the slider is given the displacement Δx and rotation Δθ of each
//! particle since the previous one (as the kinematics (Δx/h, Δθ/h) over the pseudo-time h
//! of the move), so the contact history stays path-dependent, as it is in dynamics. The
//! energy the relaxation removes (the velocities it zeroes or steers) is booked in the
//! ledger's `w_damping`, so that the energy balance of the run still closes.

use super::Simulation;
use crate::analysis;
use crate::error::{Error, Result};
use crate::integrate::fire::{FireParams, FireState, Power, Preconditioner};
use crate::interaction::friction::FrictionStep;
use crate::math::{DVec3, Quat};
use crate::system::{inverse_inertia_of, Particles};
use rayon::prelude::*;

/// When a relaxation is done: both ratios at or below their bound (docs/model.md#equilibrium-criteria).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelaxTolerance {
    /// bound of Σ_k|F_k| / Σ_pairs|F_ij|
    pub force_ratio: f64,
    /// bound of Σ_k|τ_k| / (a Σ_pairs|F_ij|), a the mean platelet radius
    pub torque_ratio: f64,
    /// iteration budget
    pub max_iterations: u64,
}

/// How a relaxation ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelaxOutcome {
    /// both ratios within their bounds
    pub converged: bool,
    /// FIRE gave up after too many uphill steps in a row
    pub stuck: bool,
    /// iterations (force evaluations) made
    pub iterations: u64,
    /// Σ_k|F_k| / Σ_pairs|F_ij| at the end
    pub force_ratio: f64,
    /// Σ_k|τ_k| / (a Σ_pairs|F_ij|) at the end
    pub torque_ratio: f64,
}

/// The box as one more degree of freedom of a relaxation (`relax = "fire-box"`): the log
/// strain x of the controlled axes, driven by the generalised force of the enthalpy
/// H = U + σ_t V, F_x = −∂H/∂x = V Σ_a∈axes (σ_aa − σ_t) (σ the configurational stress,
/// compression positive), with the inertia `box_mass` · M d²; or, with `each_axis`, one log
/// strain x_a per axis with F_a = V (σ_aa − σ_t) and the same inertia, so that every normal
/// stress relaxes to σ_t ([model: quasi-static loading](../../../../docs/model.md#quasi-static-loading)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxDof {
    /// 1 for each controlled axis, else 0: (1, 1, 1) isotropic, (0, 0, 1) one-dimensional
    pub axes: DVec3,
    /// the target stress σ_t (kPa)
    pub target: f64,
    /// one strain per axis instead of one for all the controlled axes
    pub each_axis: bool,
}

/// `q` turned by the rotation vector `w` (lab frame): q' = exp(w/2) ⊗ q.
fn rotated(q: Quat, w: DVec3) -> Quat {
    let angle = w.length();
    if angle == 0.0 {
        return q;
    }
    let (s, c) = (0.5 * angle).sin_cos();
    let u = w / angle;
    let r = Quat::vec_mul(u, q);
    Quat::new(c * q.w + s * r.w, c * q.x + s * r.x, c * q.y + s * r.y, c * q.z + s * r.z).normalize()
}

impl Simulation {
    /// The mean rim radius a (µm), the lever arm of the torque ratio.
    pub fn mean_rim(&self) -> f64 {
        self.rim_mean
    }

    /// The equilibrium ratios of the current forces: (Σ|F_k| / Σ|F_ij|, Σ|τ_k| / (a Σ|F_ij|)).
    pub fn residual_ratios(&mut self) -> (f64, f64) {
        self.ratios_with_rim(self.mean_rim())
    }

    fn ratios_with_rim(&mut self, a: f64) -> (f64, f64) {
        let p = &self.system.particles;
        let (fu, tu, fs) = (analysis::norm_sum(&p.f), analysis::norm_sum(&p.torque), self.last.force_sum);
        (self.unbalanced, self.unbalanced_torque) = (fu, tu);
        (analysis::ratio(fu, fs), analysis::ratio(tu, a * fs))
    }

    /// Forces and torques of the relaxation: pair forces plus friction, whose springs move by
    /// `moved` (Δx, Δθ per particle since the last evaluation) over the pseudo-time `h`;
    /// no thermostat, and no tangential damping γ_t (a rate term, meaningless for FIRE's
    /// pseudo-velocities).
    /// `strain_rate` is the box's part of the motion (ε/h per axis; zero at a fixed box).
    fn relax_forces(&mut self, moved: &[(DVec3, DVec3)], h: f64, strain_rate: DVec3) {
        match &self.friction_static {
            Some(fr) => {
                self.kinematics.clear();
                self.kinematics.extend(moved.iter().map(|(dx, dw)| (*dx / h, *dw / h)));
                let fs = FrictionStep { friction: fr, kinematics: &self.kinematics, strain_rate, dt: h, increment: true, trace: None };
                self.last = self.model.compute(&mut self.system, &self.nl, Some((&fs, &mut self.contacts)));
                self.ledger.w_friction += self.last.friction.dissipated;
            }
            None => self.last = self.model.compute(&mut self.system, &self.nl, None),
        }
    }

    /// The energy the ledger balances: pair energy, kinetic energy, spring energy and the
    /// friction dissipated so far.
    fn ledger_energy(&self) -> f64 {
        let (kt, kr, _) = analysis::kinetic(&self.system);
        self.last.energy + kt + kr + self.last.friction.e_spring + self.ledger.w_friction
    }

    /// Relax the particles at the fixed box by FIRE 2.0 until both equilibrium ratios are
    /// within `tol` (or its budget is spent, or FIRE is stuck), then leave them at rest. The
    /// step counter and clock do not advance; the forces are those of the final state.
    pub fn relax(&mut self, params: FireParams, tol: RelaxTolerance) -> Result<RelaxOutcome> {
        self.check_relaxable()?;
        let mut st = FireState::new(params, self.dt);
        let a_rim = self.mean_rim();
        let (mut fr, mut tr) = self.ratios_with_rim(a_rim);
        let mut out = RelaxOutcome { converged: false, stuck: false, iterations: 0, force_ratio: fr, torque_ratio: tr };
        let done = |fr: f64, tr: f64| fr <= tol.force_ratio && tr <= tol.torque_ratio;
        while !done(fr, tr) && out.iterations < tol.max_iterations {
            let it = self.fire_iteration(&mut st, a_rim, None)?;
            if it.stuck {
                out.stuck = true;
                break;
            }
            out.iterations += 1;
            (fr, tr) = (it.force_ratio, it.torque_ratio);
        }
        self.come_to_rest();
        out.converged = done(fr, tr);
        out.force_ratio = fr;
        out.torque_ratio = tr;
        Ok(out)
    }

    /// Estimate each particle's stiffness and set the factors of its FIRE mass and inertia
    /// ([`Preconditioner::Stiffness`]): K_k = Σ_j max(k_kj, 0) over its interacting pairs
    /// (normal stiffness by a central difference of the pair force) plus k_t of every active
    /// friction spring; s_t = max(1, 2 K_k τ² / m_k), s_r = max(1, 2 K_k a_k² τ² / I_min,k),
    /// τ = dt_max Δt (FIRE's largest step), so that ω τ ≤ 1 for every particle (Gershgorin:
    /// the largest eigenvalue of M⁻¹H is at most max_k 2 K_k / M_k).
    ///
    /// A new estimate keeps every pseudo-velocity: v is stored as a velocity, and the angular
    /// momentum L = s_r I ω is rescaled by s_r,new / s_r,old so that ω is kept too. (Keeping L
    /// instead made ω jump by s_r,old / s_r,new where a contact had opened; the half step back
    /// of a restart, which moves by the current velocities, then turned a platelet far past
    /// `dmax` (19 times it, in the case that found it) into its neighbours.)
    fn precondition(&mut self, st: &mut FireState) {
        let mut stiff = std::mem::take(&mut self.stiffness);
        self.model.stiffness(&self.system, &self.nl, &mut stiff);
        if let Some(fr) = &self.friction_static {
            let kind = &self.system.particles.kind;
            for (k, sp) in self.contacts.springs().iter().enumerate() {
                if sp.active {
                    let (i, j) = (self.nl.first[k] as usize, self.nl.partner[k] as usize);
                    let kt = fr.law(kind[i], kind[j]).k_t;
                    stiff[i] += kt;
                    stiff[j] += kt;
                }
            }
        }
        let tau = st.params.dt_max * st.dt0;
        let n = stiff.len();
        if st.scale.len() != n {
            // no estimate yet: all 1
            st.scale.clear();
            st.scale.resize(n, (1.0, 1.0));
        }
        let (species, p) = (&self.system.species, &mut self.system.particles);
        for (k, &kk) in stiff.iter().enumerate() {
            let sp = &species[p.kind[k] as usize];
            let a = sp.radii.max_element();
            let c = 2.0 * kk * tau * tau;
            let new = ((c / sp.mass).max(1.0), (c * a * a / sp.inertia.min_element()).max(1.0));
            // ω = I⁻¹L / s_r kept across the new estimate
            let s_old = st.scale[k].1;
            if new.1 != s_old {
                p.angmom[k] *= new.1 / s_old;
            }
            st.scale[k] = new;
        }
        self.stiffness = stiff;
    }

    /// FIRE needs the particles free: prescribed motions are refused.
    fn check_relaxable(&self) -> Result<()> {
        if !self.motions.is_empty() {
            return Err(Error::Protocol("relaxation (FIRE) with prescribed motions ([[motion]]) is not supported".into()));
        }
        Ok(())
    }

    /// One FIRE step of a stage schedule: one iteration of the relaxation `st`, counted as a
    /// step of the run (the clock reads step × Δt, a pseudo-time while relaxing).
    /// With `box_dof` the box strain of its axes relaxes with the particles (`fire-box`).
    pub fn fire_step(&mut self, st: &mut FireState, box_dof: Option<BoxDof>) -> Result<FireIteration> {
        self.check_relaxable()?;
        self.lap(|p| &mut p.check);
        self.sort_if_due(Some(&mut st.scale))?;
        self.system.step += 1;
        self.system.time = self.system.step as f64 * self.dt;
        let a_rim = self.mean_rim();
        self.fire_iteration(st, a_rim, box_dof)
    }

    /// The configurational stress diagonal (kPa) of the last force evaluation: the stress of
    /// the particles at rest, which FIRE's pseudo-velocities do not enter.
    pub fn configurational_stress_diag(&self) -> DVec3 {
        let (w, vol) = (self.last.virial, self.system.domain.volume());
        DVec3::new(w[0], w[4], w[8]) / vol
    }

    /// The controlled stress of `box_dof`'s axes (their mean configurational σ_aa, kPa) and
    /// the box force F_x = V Σ_a∈axes (σ_aa − σ_t) (1e-15 J); with `each_axis` 0 (the
    /// per-axis forces are [`Simulation::box_forces`]).
    fn box_force(&self, b: &BoxDof) -> (f64, f64) {
        let d = self.configurational_stress_diag();
        let n = b.axes.x + b.axes.y + b.axes.z;
        let sigma = d.dot(b.axes) / n;
        if b.each_axis {
            return (sigma, 0.0);
        }
        (sigma, self.system.domain.volume() * n * (sigma - b.target))
    }

    /// `each_axis`: the forces F_a = V (σ_aa − σ_t) of the controlled axes (zero elsewhere
    /// and without `each_axis`) (1e-15 J).
    fn box_forces(&self, b: Option<BoxDof>) -> DVec3 {
        match b {
            Some(b) if b.each_axis => self.system.domain.volume() * (self.configurational_stress_diag() - DVec3::splat(b.target)) * b.axes,
            _ => DVec3::ZERO,
        }
    }

    /// The inertia of the box strain: `box_mass` · M d², M the sample's mass (with the
    /// stiffness preconditioner, FIRE's masses Σ s_t,k m_k, so that the box keeps its pace
    /// relative to the particles) and d the mean platelet diameter (1e-15 kg µm²).
    fn box_inertia(&self, params: &FireParams, scale: &[(f64, f64)]) -> f64 {
        let mass = if scale.is_empty() { self.mass_total } else { scale.iter().enumerate().map(|(k, s)| s.0 * self.system.mass(k)).sum() };
        params.box_mass * mass * (2.0 * self.mean_rim()).powi(2)
    }

    /// Strain the axes by the log strains `x` (L_a → L_a e^(x_a)), remapping the positions
    /// affinely about the box centre; returns the strain per axis.
    fn deform_box(&mut self, x: DVec3) -> Result<DVec3> {
        let eps = DVec3::new(x.x.exp_m1(), x.y.exp_m1(), x.z.exp_m1());
        let new_len = self.system.domain.len * (DVec3::ONE + eps);
        let mut pos = std::mem::take(&mut self.system.particles.x);
        self.system.domain.deform(new_len, &mut pos);
        self.system.particles.x = pos;
        self.nl.check_box(&self.system.domain)?;
        Ok(eps)
    }

    /// Zero every velocity and angular momentum, booking the kinetic energy as damping.
    pub fn come_to_rest(&mut self) {
        let (kt, kr, _) = analysis::kinetic(&self.system);
        self.ledger.w_damping += kt + kr;
        let p = &mut self.system.particles;
        p.v.iter_mut().for_each(|v| *v = DVec3::ZERO);
        p.angmom.iter_mut().for_each(|l| *l = DVec3::ZERO);
    }

    /// One iteration of FIRE 2.0 over translations and rotations: adapt Δt and α to the power,
    /// step half back on an uphill step, semi-implicit Euler with the mixing, the dmax cap,
    /// new forces (friction springs moved by the actual displacements). The energy the
    /// iteration removes is booked as damping.
    ///
    /// With `box_dof` the box's log strain x is one more coordinate (Guénolé et al. 2020 relax
    /// the cell the same way): its power F_x ẋ joins the particles', it steps back with them,
    /// its pseudo-velocity follows ẍ = F_x / M_x and is zeroed when it points against F_x
    /// (a one-coordinate QuickMin), and the dmax cap counts the change r_list |Δx| of every
    /// listed pair separation. The friction springs see the box's part of the relative motion
    /// as the affine strain rate; the box work is booked with the trapezoidal rule.
    fn fire_iteration(&mut self, st: &mut FireState, a_rim: f64, box_dof: Option<BoxDof>) -> Result<FireIteration> {
        self.lap(|p| &mut p.check);
        let n = self.system.len();
        let e0 = self.ledger_energy();
        let w0 = self.last.virial;
        let params = st.params;
        let box_f = box_dof.map_or(0.0, |b| self.box_force(&b).1);
        let box_fa = self.box_forces(box_dof);
        let each_axis = box_dof.is_some_and(|b| b.each_axis);
        // log strain of the box over this iteration (of every controlled axis, or per axis)
        let mut box_x = 0.0;
        let mut box_xa = DVec3::ZERO;
        let precondition = params.preconditioner == Preconditioner::Stiffness;
        if precondition && (st.scale.len() != n || st.iteration % u64::from(params.precondition_every) == 0 || st.restarted()) {
            self.precondition(st);
        }
        // the factors of each particle's mass and inertia (1 without a preconditioner)
        let scale = std::mem::take(&mut st.scale);
        let s = |k: usize| scale.get(k).copied().unwrap_or((1.0, 1.0));

        let mut moved = std::mem::take(&mut self.moved);
        let mut omega = std::mem::take(&mut self.omega_scratch);
        moved.clear();
        moved.resize(n, (DVec3::ZERO, DVec3::ZERO));
        omega.resize(n, DVec3::ZERO);
        // the per-particle passes run in parallel and write each particle's terms into `terms`;
        // the sums over the particles are then taken on one thread in particle order, so that
        // every result is bitwise the same on any number of threads
        let mut terms = std::mem::take(&mut self.fire_terms);
        terms.resize(n, [0.0; 4]);
        // the power of the current velocities, translations and rotations
        let sys = &self.system;
        terms.par_iter_mut().enumerate().with_min_len(crate::PARTICLES_PER_TASK).for_each(|(k, t)| {
            t[0] = sys.particles.f[k].dot(sys.particles.v[k]) + sys.particles.torque[k].dot(sys.omega(k)) / s(k).1;
        });
        let power: f64 = terms.iter().map(|t| t[0]).sum();
        let box_power = if each_axis { box_fa.dot(st.box_v_axes) } else { box_f * st.box_v };
        let (what, back) = st.power(power + box_power);
        match what {
            Power::Stuck => {
                self.moved = moved;
                self.omega_scratch = omega;
                self.fire_terms = terms;
                st.scale = scale;
                let (force_ratio, torque_ratio) = self.ratios_with_rim(a_rim);
                let stress = self.controlled_stress(box_dof);
                return Ok(FireIteration { stuck: true, force_ratio, torque_ratio, stress });
            }
            Power::Restart => {
                // half a step back, then at rest
                for (k, m) in moved.iter_mut().enumerate() {
                    let w = self.system.omega(k) / s(k).1;
                    let p = &mut self.system.particles;
                    let (dx, dw) = (-0.5 * back * p.v[k], -0.5 * back * w);
                    p.x[k] += dx;
                    p.q[k] = rotated(p.q[k], dw);
                    p.v[k] = DVec3::ZERO;
                    p.angmom[k] = DVec3::ZERO;
                    m.0 += dx;
                    m.1 += dw;
                }
                box_x -= 0.5 * back * st.box_v;
                st.box_v = 0.0;
                box_xa -= 0.5 * back * st.box_v_axes;
                st.box_v_axes = DVec3::ZERO;
            }
            Power::Downhill => {}
        }
        // semi-implicit Euler: velocities from the forces, then FIRE's mixing towards them
        let dt = st.dt;
        {
            let species = &self.system.species;
            let Particles { kind, q, v, angmom, f, torque, .. } = &mut self.system.particles;
            let (kind, q, f, torque) = (&*kind, &*q, &*f, &*torque);
            v.par_iter_mut()
                .zip(angmom.par_iter_mut())
                .zip(terms.par_iter_mut())
                .enumerate()
                .with_min_len(crate::PARTICLES_PER_TASK)
                .for_each(|(k, ((v, l), t))| {
                    let sp = &species[kind[k] as usize];
                    let m = sp.mass * s(k).0;
                    *v += dt * f[k] / m;
                    *l += dt * torque[k];
                    *t = if precondition {
                        // the mixing in the metric of the kinetic energy (mass-weighted coordinates):
                        // v ← (1−α) v + α (|u|/|g|) M⁻¹F with |u|² = Σ M v², |g|² = Σ F·M⁻¹F, and
                        // likewise L ← (1−α) L + α (|u_r|/|g_r|) τ with |u_r|² = Σ ω·L, |g_r|² = Σ τ·I⁻¹τ
                        let sr = s(k).1;
                        [
                            m * v.length_squared(),
                            f[k].length_squared() / m,
                            inverse_inertia_of(sp, q[k], *l).dot(*l) / sr,
                            inverse_inertia_of(sp, q[k], torque[k]).dot(torque[k]) / sr,
                        ]
                    } else {
                        [v.length_squared(), f[k].length_squared(), l.length_squared(), torque[k].length_squared()]
                    };
                });
        }
        let (mut v2, mut f2, mut l2, mut t2) = (0.0, 0.0, 0.0, 0.0);
        for t in &terms {
            v2 += t[0];
            f2 += t[1];
            l2 += t[2];
            t2 += t[3];
        }
        let a = st.alpha;
        let (cv, cl) = (if f2 > 0.0 { a * (v2 / f2).sqrt() } else { 0.0 }, if t2 > 0.0 { a * (l2 / t2).sqrt() } else { 0.0 });
        // the box: ẍ = F_x / M_x, never against its force
        if each_axis {
            let inertia = self.box_inertia(&params, &scale);
            for a in 0..3 {
                st.box_v_axes[a] += dt * box_fa[a] / inertia;
                if st.box_v_axes[a] * box_fa[a] <= 0.0 {
                    st.box_v_axes[a] = 0.0;
                }
            }
        } else if box_dof.is_some() {
            st.box_v += dt * box_f / self.box_inertia(&params, &scale);
            if st.box_v * box_f <= 0.0 {
                st.box_v = 0.0;
            }
        }
        {
            let species = &self.system.species;
            let Particles { kind, q, v, angmom, f, torque, .. } = &mut self.system.particles;
            let (kind, q, f, torque) = (&*kind, &*q, &*f, &*torque);
            v.par_iter_mut()
                .zip(angmom.par_iter_mut())
                .zip(omega.par_iter_mut().zip(terms.par_iter_mut()))
                .enumerate()
                .with_min_len(crate::PARTICLES_PER_TASK)
                .for_each(|(k, ((v, l), (w, t)))| {
                    let sp = &species[kind[k] as usize];
                    let m = if precondition { sp.mass * s(k).0 } else { 1.0 };
                    *v = (1.0 - a) * *v + (cv / m) * f[k];
                    *l = (1.0 - a) * *l + cl * torque[k];
                    *w = inverse_inertia_of(sp, q[k], *l) / s(k).1;
                    t[0] = (v.length() + sp.radii.max_element() * w.length()) * dt;
                });
        }
        let box_speed = if each_axis { st.box_v_axes.abs().max_element() } else { st.box_v.abs() };
        let reach = terms.iter().fold(self.nl.r_list * box_speed * dt, |r, t| r.max(t[0]));
        st.scale = scale;
        // no point of a particle moves more than dmax in one iteration
        let h = if reach > params.dmax { dt * params.dmax / reach } else { dt };
        st.last_step = h;
        // the largest move of a point of a particle in this iteration, half step back included
        {
            let species = &self.system.species;
            let Particles { kind, x, q, v, .. } = &mut self.system.particles;
            let (kind, v, omega) = (&*kind, &*v, &omega);
            x.par_iter_mut()
                .zip(q.par_iter_mut())
                .zip(moved.par_iter_mut().zip(terms.par_iter_mut()))
                .enumerate()
                .with_min_len(crate::PARTICLES_PER_TASK)
                .for_each(|(k, ((x, q), (m, t)))| {
                    let (dx, dw) = (h * v[k], h * omega[k]);
                    *x += dx;
                    *q = rotated(*q, dw);
                    m.0 += dx;
                    m.1 += dw;
                    t[0] = m.0.length() + species[kind[k] as usize].radii.max_element() * m.1.length();
                });
        }
        let mut worst = (0, 0.0);
        for (k, t) in terms.iter().enumerate() {
            if t[0] > worst.1 {
                worst = (k, t[0]);
            }
        }
        self.fire_terms = terms;
        // the step is cut to dmax and the half step back undoes half of the last one: more
        // than 2 dmax means the pseudo-dynamics has come apart (a blow-up); stop before the
        // forces of the broken state are taken (the last checkpoint stays the good one)
        if worst.1 > 2.0 * params.dmax {
            let (k, jump) = worst;
            return Err(Error::Unstable {
                step: self.system.step,
                particle: self.system.particles.id[k],
                what: format!(
                    "moved {jump:.3e} µm in one FIRE iteration, more than twice dmax = {} µm: the relaxation has blown up",
                    params.dmax
                ),
            });
        }
        let mut eps = DVec3::ZERO;
        if let Some(b) = box_dof {
            let x = if each_axis {
                box_xa + h * st.box_v_axes
            } else {
                box_x += h * st.box_v;
                b.axes * box_x
            };
            if x != DVec3::ZERO {
                eps = self.deform_box(x)?;
            }
        }
        self.lap(|p| &mut p.integrate);
        self.update_list()?;
        self.relax_forces(&moved, h, eps / h);
        self.lap(|p| &mut p.forces_other);
        self.moved = moved;
        self.omega_scratch = omega;
        let (force_ratio, torque_ratio) = self.ratios_with_rim(a_rim);
        let w1 = self.last.virial;
        let box_work = -0.5 * ((w0[0] + w1[0]) * eps.x + (w0[4] + w1[4]) * eps.y + (w0[8] + w1[8]) * eps.z);
        self.ledger.w_box += box_work;
        self.ledger.w_damping += e0 + box_work - self.ledger_energy();
        let stress = self.controlled_stress(box_dof);
        self.lap_step(|p| &mut p.integrate);
        self.check_state_over(h)?;
        Ok(FireIteration { stuck: false, force_ratio, torque_ratio, stress })
    }

    /// The mean configurational stress of `box_dof`'s axes, or with `each_axis` the one
    /// farthest from the target (kPa; 0 without).
    fn controlled_stress(&self, box_dof: Option<BoxDof>) -> f64 {
        match box_dof {
            Some(b) if b.each_axis => crate::control::farthest(self.configurational_stress_diag(), b.target),
            Some(b) => self.box_force(&b).0,
            None => 0.0,
        }
    }

    /// Strain the box by `eps` per axis at once (L_a → L_a (1 + ε_a)), remapping the positions
    /// affinely, as one increment of a quasi-static stage. The friction springs see the affine
    /// part of the relative motion as over a step (`affine_slip`); the box work is booked with
    /// the trapezoidal rule, −½ Σ_a (W_aa before + W_aa after) ε_a, and the forces are those of
    /// the strained state, the particles at rest.
    pub fn strain_box(&mut self, eps: DVec3) -> Result<()> {
        let w0 = self.last.virial;
        let new_len = self.system.domain.len * (DVec3::ONE + eps);
        let mut x = std::mem::take(&mut self.system.particles.x);
        self.system.domain.deform(new_len, &mut x);
        self.system.particles.x = x;
        self.nl.check_box(&self.system.domain)?;
        if self.nl.needs_rebuild(&self.system) {
            self.rebuild_now()?;
        }
        let n = self.system.len();
        if let Some(fr) = &self.friction_static {
            // the springs take the affine motion over one pseudo-step h (no particle moves
            // relative to the affine field, so there is no damping force); then the forces
            // are evaluated again without motion, at rest
            let h = self.dt;
            self.kinematics.clear();
            self.kinematics.resize(n, (DVec3::ZERO, DVec3::ZERO));
            let fs = FrictionStep { friction: fr, kinematics: &self.kinematics, strain_rate: eps / h, dt: h, increment: true, trace: None };
            self.last = self.model.compute(&mut self.system, &self.nl, Some((&fs, &mut self.contacts)));
            self.ledger.w_friction += self.last.friction.dissipated;
        }
        self.moved.clear();
        self.moved.resize(n, (DVec3::ZERO, DVec3::ZERO));
        let moved = std::mem::take(&mut self.moved);
        self.relax_forces(&moved, self.dt, DVec3::ZERO);
        self.moved = moved;
        let w1 = self.last.virial;
        self.ledger.w_box -= 0.5 * ((w0[0] + w1[0]) * eps.x + (w0[4] + w1[4]) * eps.y + (w0[8] + w1[8]) * eps.z);
        self.strain_rate = DVec3::ZERO;
        self.check_state()
    }
}

/// What one FIRE iteration left.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FireIteration {
    /// FIRE gave up (too many uphill steps in a row); nothing moved
    pub stuck: bool,
    /// Σ_k|F_k| / Σ_pairs|F_ij| after it
    pub force_ratio: f64,
    /// Σ_k|τ_k| / (a Σ_pairs|F_ij|) after it
    pub torque_ratio: f64,
    /// `fire-box`: the mean configurational stress of the controlled axes after it (kPa;
    /// 0 at a fixed box)
    pub stress: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::LoadedConfig;

    /// Two platelets face to face, 20 µm box, the pH 8 preset: `dz` apart along z.
    fn pair(dz: f64) -> Simulation {
        static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("claymd-fire-pair-{}-{call}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let data = format!(
            "pair\n\n2 atoms\n2 ellipsoids\n1 atom types\n\n0 20 xlo xhi\n0 20 ylo yhi\n0 20 zlo zhi\n\nAtoms\n\n\
             1 1 1 2.6 10 10 10\n2 1 1 2.6 10.3 10.1 {}\n\nEllipsoids\n\n1 2 2 0.2 1 0 0 0\n2 2 2 0.2 0.9998 0.02 0 0\n",
            10.0 + dz
        );
        std::fs::write(dir.join("pair.data"), data).unwrap();
        let cfg = "[system]\ndata = \"pair.data\"\n[interaction]\nkind = \"clay\"\npreset = \"kaolinite-ph8\"\n\
                   [friction]\nmu = 1.0\nh_f = 0.2\n[integrator]\ntimestep = 0.00002\n[neighbor]\nskin = 0.1\n";
        let lc = LoadedConfig::from_str(cfg, "<test>", &dir, "t", &[]).unwrap();
        let (plan, sys) = lc.prepare().unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let mut sim = Simulation::new(&plan, sys);
        sim.setup().unwrap();
        sim
    }

    /// FIRE's pseudo-velocities: v and ω = I⁻¹L / s_r per particle.
    fn pseudo_velocities(sim: &Simulation, st: &FireState) -> Vec<(DVec3, DVec3)> {
        (0..sim.system.len()).map(|k| (sim.system.particles.v[k], sim.system.omega(k) / st.scale.get(k).map_or(1.0, |s| s.1))).collect()
    }

    #[test]
    fn a_new_stiffness_estimate_keeps_the_pseudo_velocities() {
        let mut sim = pair(0.25);
        let p = &mut sim.system.particles;
        p.v = vec![DVec3::new(0.01, -0.02, 0.005), DVec3::new(-0.003, 0.0, 0.02)];
        p.angmom = vec![DVec3::new(3e-4, -2e-4, 1e-4), DVec3::new(-1e-4, 5e-4, 2e-4)];
        let mut st = FireState::new(FireParams { dt_max: 1000.0, ..FireParams::default() }, sim.dt);
        let close = |a: &[(DVec3, DVec3)], b: &[(DVec3, DVec3)]| {
            a.iter().zip(b).all(|(x, y)| (x.0 - y.0).length() <= 1e-12 * y.0.length() && (x.1 - y.1).length() <= 1e-12 * y.1.length())
        };
        // the first estimate, from the particles' own masses: stiff contacts, s_r ≫ 1
        let before = pseudo_velocities(&sim, &st);
        sim.precondition(&mut st);
        assert!(st.scale.iter().all(|s| s.0 > 1.0 && s.1 > 10.0), "the pair is stiff: {:?}", st.scale);
        let stiff = pseudo_velocities(&sim, &st);
        assert!(close(&stiff, &before), "first estimate: {stiff:?} against {before:?}");
        // the contact opens: back to the own masses (s = 1), the pseudo-velocities unchanged
        sim.system.particles.x[1].z += 5.0;
        sim.rebuild_now().unwrap();
        sim.precondition(&mut st);
        assert_eq!(st.scale, vec![(1.0, 1.0); 2], "apart, nothing is stiff");
        let free = pseudo_velocities(&sim, &st);
        assert!(close(&free, &stiff), "contact opened: {free:?} against {stiff:?}");
    }

    #[test]
    fn a_fire_move_past_dmax_is_reported_as_a_blow_up() {
        let mut sim = pair(0.25);
        // an angular momentum against the torque, far too large for the last step: the half
        // step back of the restart would turn the platelet by ≈ 0.5 rad
        let tau = sim.system.particles.torque[1];
        assert!(tau.length() > 0.0, "the tilted pair has a torque");
        sim.system.particles.angmom[1] = -1e4 * tau.normalize();
        let mut st = FireState::new(FireParams { preconditioner: Preconditioner::None, ..FireParams::default() }, sim.dt);
        st.last_step = st.dt;
        match sim.fire_step(&mut st, None) {
            Err(Error::Unstable { particle, what, .. }) => {
                assert_eq!(particle, 2);
                assert!(what.contains("dmax"), "{what}");
            }
            other => panic!("a blow-up was not reported: {other:?}"),
        }
        // the same pair at rest relaxes without a report
        let mut sim = pair(0.25);
        let mut st = FireState::new(FireParams { dt_max: 1000.0, ..FireParams::default() }, sim.dt);
        for _ in 0..2000 {
            sim.fire_step(&mut st, None).unwrap();
        }
    }
}
