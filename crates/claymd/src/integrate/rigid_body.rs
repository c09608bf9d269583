//! Rigid-body velocity Verlet in the LAMMPS step order (docs/model.md#equations-of-motion):
//! `initial_integrate` (half kick v, L; drift x; rotate q) → forces → `final_integrate`
//! (half kick v, L). Angular momentum L is kept in the lab frame.
//!
//! Rotation schemes:
//! * NO_SQUISH (Miller et al., J. Chem. Phys. 116, 8649 (2002)): symplectic and time
//!   reversible; free rotation split as R3(Δt/2) R2(Δt/2) R1(Δt) R2(Δt/2) R3(Δt/2) on the
//!   conjugate quaternion momentum p = 2 S(q)(0, L_body), as LAMMPS `fix rigid/nve`.
//! * Richardson iteration of LAMMPS `fix nve/asphere` (for trajectory parity with LAMMPS).
//! * Exact free rotation of a symmetric top (a body of revolution, two equal moments, as every
//!   clay platelet is): the body turns about the fixed lab L at |L|/I⊥ and about its own
//!   symmetry axis u at (1/I∥ − 1/I⊥)(L·u), so q(t) = exp(½ t|L|/I⊥ L̂) ⊗ q ⊗ exp(½ t(1/I∥ −
//!   1/I⊥)(L·u) ê_u). As the drift of the kick–drift–kick splitting it is symplectic and time
//!   reversible (Dullweber, Leimkuhler & McLachlan, J. Chem. Phys. 107, 5840 (1997)), with no
//!   splitting error in the free rotation, and it takes two sin/cos instead of NO_SQUISH's
//!   five. Bodies without two equal moments fall back to NO_SQUISH.

use crate::math::{DVec3, F64x4, Quat, Real, V3};
use crate::system::System;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Quaternion update scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rotation {
    /// NO_SQUISH symplectic splitting (default)
    #[default]
    NoSquish,
    /// Richardson iteration as LAMMPS `fix nve/asphere`
    Richardson,
    /// exact free rotation of a body of revolution (NO_SQUISH for other bodies)
    SymmetricTop,
}

/// First half of the step: v += Δt/(2m) F; x += Δt v; L += Δt/2 τ; q advanced by Δt.
pub fn initial_integrate(sys: &mut System, dt: f64, rotation: Rotation) {
    let symmetric = match rotation {
        Rotation::Richardson => return initial_integrate_richardson(sys, dt),
        Rotation::NoSquish => false,
        Rotation::SymmetricTop => true,
    };
    let species = &sys.species;
    let p = &mut sys.particles;
    p.x.par_iter_mut()
        .zip(p.v.par_iter_mut())
        .zip(p.q.par_iter_mut())
        .zip(p.angmom.par_iter_mut())
        .zip(p.f.par_iter().zip(p.torque.par_iter()))
        .zip(p.kind.par_iter())
        .with_min_len(crate::PARTICLES_PER_TASK)
        .for_each(|(((((x, v), q), l), (f, t)), &k)| {
            let s = &species[k as usize];
            *v += (0.5 * dt / s.mass) * *f;
            *x += dt * *v;
            *l += (0.5 * dt) * *t;
            // a body without angular momentum does not turn (and keeps q bit for bit)
            if *l == DVec3::ZERO {
                return;
            }
            // the exact top where asked and the body has two equal moments, else NO_SQUISH
            if !(symmetric && symmetric_top(q, *l, s.inertia, dt)) {
                no_squish(q, *l, s.inertia, dt)
            }
        });
}

/// [`initial_integrate`] with the Richardson rotation, four particles at a time in lanes
/// ([`richardson_lanes`]).
fn initial_integrate_richardson(sys: &mut System, dt: f64) {
    const L: usize = 4;
    let species = &sys.species;
    let p = &mut sys.particles;
    p.x.par_chunks_mut(L)
        .zip(p.v.par_chunks_mut(L))
        .zip(p.q.par_chunks_mut(L))
        .zip(p.angmom.par_chunks_mut(L))
        .zip(p.f.par_chunks(L).zip(p.torque.par_chunks(L)))
        .zip(p.kind.par_chunks(L))
        .with_min_len(crate::PARTICLES_PER_TASK / L)
        .for_each(|(((((x, v), q), l), (f, t)), kind)| {
            let m = x.len();
            for a in 0..m {
                let s = &species[kind[a] as usize];
                v[a] += (0.5 * dt / s.mass) * f[a];
                x[a] += dt * v[a];
                l[a] += (0.5 * dt) * t[a];
            }
            // a short last chunk repeats its last particle in the spare lanes
            let at = |a: usize| a.min(m - 1);
            let lane = |g: &dyn Fn(usize) -> f64| F64x4::new(std::array::from_fn(|a| g(at(a))));
            let ql = QuatLanes { w: lane(&|a| q[a].w), x: lane(&|a| q[a].x), y: lane(&|a| q[a].y), z: lane(&|a| q[a].z) };
            let ll = V3::gather(std::array::from_fn(|a| l[at(a)]));
            let il = V3::gather(std::array::from_fn(|a| species[kind[at(a)] as usize].inertia));
            let out = richardson_lanes(ql, ll, il, 0.5 * dt);
            for a in 0..m {
                // a body without angular momentum does not turn (and keeps q bit for bit)
                if l[a] != DVec3::ZERO {
                    let c = |v: F64x4| v.as_array_ref()[a];
                    q[a] = Quat::new(c(out.w), c(out.x), c(out.y), c(out.z));
                }
            }
        });
}

/// Second half of the step: v += Δt/(2m) F; L += Δt/2 τ.
pub fn final_integrate(sys: &mut System, dt: f64) {
    let species = &sys.species;
    let p = &mut sys.particles;
    p.v.par_iter_mut()
        .zip(p.angmom.par_iter_mut())
        .zip(p.f.par_iter().zip(p.torque.par_iter()))
        .zip(p.kind.par_iter())
        .with_min_len(crate::PARTICLES_PER_TASK)
        .for_each(|(((v, l), (f, t)), &k)| {
            let s = &species[k as usize];
            *v += (0.5 * dt / s.mass) * *f;
            *l += (0.5 * dt) * *t;
        });
}

/// A quaternion over [`Real`] lanes, for [`richardson_lanes`].
#[derive(Clone, Copy)]
struct QuatLanes<T> {
    w: T,
    x: T,
    y: T,
    z: T,
}

impl<T: Real> QuatLanes<T> {
    /// q + s·d, component by component
    #[inline(always)]
    fn plus_scaled(self, s: T, d: Self) -> Self {
        QuatLanes { w: self.w + s * d.w, x: self.x + s * d.x, y: self.y + s * d.y, z: self.z + s * d.z }
    }
    /// [`Quat::normalize`]
    #[inline(always)]
    fn normalize(self) -> Self {
        let n = T::splat(1.0) / (self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z).sqrt();
        QuatLanes { w: self.w * n, x: self.x * n, y: self.y * n, z: self.z * n }
    }
    /// [`Quat::vec_mul`]: (0, v) ⊗ q
    #[inline(always)]
    fn vec_mul(v: V3<T>, q: Self) -> Self {
        QuatLanes {
            w: v.x.neg() * q.x - v.y * q.y - v.z * q.z,
            x: q.w * v.x + v.y * q.z - v.z * q.y,
            y: q.w * v.y + v.z * q.x - v.x * q.z,
            z: q.w * v.z + v.x * q.y - v.y * q.x,
        }
    }
    /// [`omega_from`]: ω = R diag(1/I) Rᵀ L with R = R(q) as [`Quat::to_mat`], in glam's
    /// order of operations
    #[inline(always)]
    fn omega(self, l: V3<T>, inertia: V3<T>) -> V3<T> {
        let (w, i, j, k) = (self.w, self.x, self.y, self.z);
        let two = T::splat(2.0);
        let (w2, i2, j2, k2) = (w * w, i * i, j * j, k * k);
        let (twoij, twoik, twojk) = (two * i * j, two * i * k, two * j * k);
        let (twoiw, twojw, twokw) = (two * i * w, two * j * w, two * k * w);
        // rows of R
        let r0 = V3::new(w2 + i2 - j2 - k2, twoij - twokw, twojw + twoik);
        let r1 = V3::new(twoij + twokw, w2 - i2 + j2 - k2, twojk - twoiw);
        let r2 = V3::new(twoik - twojw, twojk + twoiw, w2 - i2 - j2 + k2);
        // L_body = Rᵀ L = r0 L_x + r1 L_y + r2 L_z
        let lb = r0.scale(l.x) + r1.scale(l.y) + r2.scale(l.z);
        let wb = V3::new(lb.x.div_or_zero(inertia.x), lb.y.div_or_zero(inertia.y), lb.z.div_or_zero(inertia.z));
        // R ω_body: R's columns are (r0.x, r1.x, r2.x), …
        let col = |a: usize| -> V3<T> {
            let pick = |r: V3<T>| [r.x, r.y, r.z][a];
            V3::new(pick(r0), pick(r1), pick(r2))
        };
        col(0).scale(wb.x) + col(1).scale(wb.y) + col(2).scale(wb.z)
    }
}

/// LAMMPS `MathExtra::richardson` with dtq = Δt/2, over lanes: full and two half updates of
/// dq/dt = ½ (0, ω) ⊗ q, combined as q = N(2 q_half − q_full), each lane bitwise LAMMPS's
/// scalar form (the test's `richardson`).
#[inline(always)]
fn richardson_lanes<T: Real>(q: QuatLanes<T>, l: V3<T>, inertia: V3<T>, dtq: f64) -> QuatLanes<T> {
    let dtq = T::splat(dtq);
    let h = T::splat(0.5) * dtq;
    let w = q.omega(l, inertia);
    let wq = QuatLanes::vec_mul(w, q);
    let qfull = q.plus_scaled(dtq, wq).normalize();
    let mut qhalf = q.plus_scaled(h, wq).normalize();
    let w = qhalf.omega(l, inertia);
    let wq = QuatLanes::vec_mul(w, qhalf);
    qhalf = qhalf.plus_scaled(h, wq).normalize();
    let two = T::splat(2.0);
    QuatLanes { w: two * qhalf.w - qfull.w, x: two * qhalf.x - qfull.x, y: two * qhalf.y - qfull.y, z: two * qhalf.z - qfull.z }.normalize()
}

/// Free-rotation NO_SQUISH step of length Δt for the current angular momentum L (lab).
fn no_squish(q: &mut Quat, l: DVec3, inertia: DVec3, dt: f64) {
    let lb = q.to_mat().transpose() * l;
    let qa = q.to_array();
    // p = 2 S(q) (0, L_body) = 2 q ⊗ (0, L_body)
    let pq = *q * Quat::new(0.0, lb.x, lb.y, lb.z);
    let mut p = [2.0 * pq.w, 2.0 * pq.x, 2.0 * pq.y, 2.0 * pq.z];
    let mut qq = qa;
    let half = 0.5 * dt;
    ns_rotate(3, &mut p, &mut qq, inertia, half);
    ns_rotate(2, &mut p, &mut qq, inertia, half);
    ns_rotate(1, &mut p, &mut qq, inertia, dt);
    ns_rotate(2, &mut p, &mut qq, inertia, half);
    ns_rotate(3, &mut p, &mut qq, inertia, half);
    // Each sub-flow R_k is the exact flow of L_k²/(2I_k), which is invariant under lab-frame
    // rotations, so the lab-frame L is unchanged by free rotation: only q is updated (reading
    // L back from p would add round-off to a conserved quantity).
    *q = Quat::from_array(qq).normalize();
}

/// Exact free rotation over Δt of a body with two equal principal moments I⊥ (its symmetry
/// axis the third body axis, moment I∥) and lab angular momentum L ≠ 0; false (q untouched)
/// for a body without two equal moments.
fn symmetric_top(q: &mut Quat, l: DVec3, inertia: DVec3, dt: f64) -> bool {
    let axis = if inertia.x == inertia.y {
        2
    } else if inertia.y == inertia.z {
        0
    } else if inertia.x == inertia.z {
        1
    } else {
        return false;
    };
    let (i_perp, i_par) = (inertia[(axis + 1) % 3], inertia[axis]);
    let m = q.to_mat();
    let u = [m.x_axis, m.y_axis, m.z_axis][axis];
    // precession of the whole body about L (lab frame)
    let lmag = l.length();
    let (sa, ca) = (0.5 * dt * lmag / i_perp).sin_cos();
    let a = (sa / lmag) * l;
    let precess = Quat::new(ca, a.x, a.y, a.z);
    // spin about the body's own symmetry axis (body frame)
    let (sb, cb) = (0.5 * dt * (1.0 / i_par - 1.0 / i_perp) * l.dot(u)).sin_cos();
    let mut b = [0.0; 3];
    b[axis] = sb;
    let spin = Quat::new(cb, b[0], b[1], b[2]);
    *q = (precess * *q * spin).normalize();
    true
}

/// One NO_SQUISH sub-rotation R_k(δ) about body axis k (LAMMPS `no_squish_rotate`).
#[inline]
fn ns_rotate(k: usize, p: &mut [f64; 4], q: &mut [f64; 4], inertia: DVec3, dt: f64) {
    let perm = |v: &[f64; 4]| -> [f64; 4] {
        match k {
            1 => [-v[1], v[0], v[3], -v[2]],
            2 => [-v[2], -v[3], v[0], v[1]],
            _ => [-v[3], v[2], -v[1], v[0]],
        }
    };
    let kq = perm(q);
    let kp = perm(p);
    let ik = inertia[k - 1];
    let phi = if ik == 0.0 { 0.0 } else { (p[0] * kq[0] + p[1] * kq[1] + p[2] * kq[2] + p[3] * kq[3]) / (4.0 * ik) };
    let (s, c) = (dt * phi).sin_cos();
    for m in 0..4 {
        p[m] = c * p[m] + s * kp[m];
        q[m] = c * q[m] + s * kq[m];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::{omega_from, Domain, Particles, Species};

    /// LAMMPS `MathExtra::richardson` with dtq = Δt/2 written as LAMMPS writes it, one body at a
    /// time: the reference the lanes must equal bit for bit.
    fn richardson(q: &mut Quat, l: DVec3, inertia: DVec3, dtq: f64) {
        let w = omega_from(*q, l, inertia);
        let wq = Quat::vec_mul(w, *q);
        let qfull = Quat::new(q.w + dtq * wq.w, q.x + dtq * wq.x, q.y + dtq * wq.y, q.z + dtq * wq.z).normalize();
        let h = 0.5 * dtq;
        let mut qhalf = Quat::new(q.w + h * wq.w, q.x + h * wq.x, q.y + h * wq.y, q.z + h * wq.z).normalize();
        let w = omega_from(qhalf, l, inertia);
        let wq = Quat::vec_mul(w, qhalf);
        qhalf = Quat::new(qhalf.w + h * wq.w, qhalf.x + h * wq.x, qhalf.y + h * wq.y, qhalf.z + h * wq.z).normalize();
        *q = Quat::new(2.0 * qhalf.w - qfull.w, 2.0 * qhalf.x - qfull.x, 2.0 * qhalf.y - qfull.y, 2.0 * qhalf.z - qfull.z).normalize();
    }

    /// One free body of semi-axes `radii` at the origin, tilted, with angular momentum `l`.
    fn one_body(radii: DVec3, l: DVec3) -> System {
        let mut p = Particles::default();
        p.push(1, 0, DVec3::ZERO, Quat::new(0.9, 0.1, -0.3, 0.2).normalize());
        p.angmom[0] = l;
        System {
            particles: p,
            species: vec![Species::new(radii, 2.6)],
            domain: Domain::new(DVec3::splat(-10.0), DVec3::splat(10.0)),
            step: 0,
            time: 0.0,
        }
    }

    /// Torque-free asymmetric top (three different moments) spinning mostly about the
    /// intermediate axis, the hardest case (Dzhanibekov flips). Returns the largest relative
    /// kinetic-energy error over the first and the second half of the run, and |ΔL|/|L|.
    fn top(rotation: Rotation, dt: f64, steps: usize) -> (f64, f64, f64) {
        let mut sys = one_body(DVec3::new(1.0, 0.6, 0.2), DVec3::new(0.05, 3.0, 0.1));
        let ke = |s: &System| 0.5 * s.particles.angmom[0].dot(s.omega(0));
        let (e0, l0) = (ke(&sys), sys.particles.angmom[0]);
        let mut emax = [0.0f64; 2];
        for n in 0..steps {
            initial_integrate(&mut sys, dt, rotation);
            final_integrate(&mut sys, dt);
            let half = usize::from(n >= steps / 2);
            emax[half] = emax[half].max((ke(&sys) - e0).abs() / e0);
        }
        (emax[0], emax[1], (sys.particles.angmom[0] - l0).length() / l0.length())
    }

    /// A torque-free oblate platelet (radii 1, 1, 0.1) after `steps` steps of `dt`: its
    /// orientation and the largest relative kinetic-energy error on the way.
    fn platelet(rotation: Rotation, dt: f64, steps: usize) -> (Quat, f64) {
        let mut sys = one_body(DVec3::new(1.0, 1.0, 0.1), DVec3::new(0.03, -0.02, 0.05));
        let ke = |s: &System| 0.5 * s.particles.angmom[0].dot(s.omega(0));
        let e0 = ke(&sys);
        let mut emax = 0.0f64;
        for _ in 0..steps {
            initial_integrate(&mut sys, dt, rotation);
            final_integrate(&mut sys, dt);
            emax = emax.max((ke(&sys) - e0).abs() / e0);
        }
        (sys.particles.q[0], emax)
    }

    /// The angle (rad) between two orientations, from the relative rotation a* ⊗ b (accurate
    /// down to round-off, unlike the arccosine of their dot product).
    fn angle(a: Quat, b: Quat) -> f64 {
        let rel = Quat::new(a.w, -a.x, -a.y, -a.z) * b;
        2.0 * (rel.x * rel.x + rel.y * rel.y + rel.z * rel.z).sqrt().atan2(rel.w.abs())
    }

    #[test]
    fn symmetric_top_rotation_is_the_exact_free_rotation_of_a_platelet() {
        // the platelet turns by ≈ 0.6 rad about L over the run; with exact sub-flows the
        // energy is conserved to round-off and a coarse step lands where a fine one does
        let (coarse, e_coarse) = platelet(Rotation::SymmetricTop, 2e-3, 500);
        let (fine, e_fine) = platelet(Rotation::SymmetricTop, 1e-4, 10_000);
        assert!(e_coarse < 1e-12 && e_fine < 1e-12, "energy error {e_coarse:e} / {e_fine:e}");
        assert!(angle(coarse, fine) < 1e-10, "coarse and fine steps disagree by {} rad", angle(coarse, fine));
        // and it is the same motion as NO_SQUISH's, whose splitting error falls as Δt²
        let (ns1, _) = platelet(Rotation::NoSquish, 2e-3, 500);
        let (ns2, _) = platelet(Rotation::NoSquish, 1e-3, 1000);
        let (d1, d2) = (angle(ns1, fine), angle(ns2, fine));
        assert!(d1 > 1e-9 && d1 < 1e-3, "NO_SQUISH off by {d1} rad, {d2} rad with Δt/2");
        assert!((3.0..5.0).contains(&(d1 / d2)), "NO_SQUISH error ratio for Δt/2 is {} (expect ≈ 4)", d1 / d2);
        // a body without two equal moments takes the NO_SQUISH step instead
        let mut q = Quat::IDENTITY;
        assert!(!symmetric_top(&mut q, DVec3::X, DVec3::new(1.0, 2.0, 3.0), 0.1));
        assert_eq!(q, Quat::IDENTITY);
    }

    #[test]
    fn richardson_in_lanes_is_the_scalar_richardson() {
        // 11 bodies (two full chunks of four and a short one), two shapes, one with a zero
        // moment, one without angular momentum
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut sys = one_body(DVec3::new(1.0, 1.0, 0.1), DVec3::new(0.03, -0.02, 0.05));
        sys.species.push(Species::new(DVec3::new(1.0, 0.6, 0.2), 2.6));
        sys.species[1].inertia.y = 0.0;
        for k in 1..11 {
            let q = Quat::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize();
            sys.particles.push(1 + k as u64, (k % 2) as u32, DVec3::splat(k as f64), q);
            sys.particles.angmom[k] = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5);
            sys.particles.torque[k] = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5);
        }
        sys.particles.angmom[6] = DVec3::ZERO;
        sys.particles.torque[6] = DVec3::ZERO;
        let before = sys.clone();
        let dt = 0.01;
        initial_integrate(&mut sys, dt, Rotation::Richardson);
        for k in 0..11 {
            let s = &before.species[before.particles.kind[k] as usize];
            let l = before.particles.angmom[k] + (0.5 * dt) * before.particles.torque[k];
            let mut q = before.particles.q[k];
            if l != DVec3::ZERO {
                richardson(&mut q, l, s.inertia, 0.5 * dt);
            }
            assert_eq!(sys.particles.q[k], q, "body {k}");
            assert_eq!(sys.particles.angmom[k], l, "body {k}");
        }
        assert_eq!(sys.particles.q[6], before.particles.q[6], "a body without angular momentum keeps q");
        assert_ne!(sys.particles.q[3], before.particles.q[3], "the bodies turn");
    }

    #[test]
    fn torque_free_asymmetric_top_conserves_energy_and_angular_momentum() {
        for rot in [Rotation::NoSquish, Rotation::Richardson, Rotation::SymmetricTop] {
            let (e1, e2, dl) = top(rot, 1e-3, 40_000);
            // without torque the lab-frame L is never changed
            assert_eq!(dl, 0.0, "{rot:?}: lab-frame angular momentum changed");
            assert!(e1.max(e2) < 1e-4, "{rot:?}: relative energy error {e1:e} / {e2:e}");
        }
        // NO_SQUISH is symplectic and second order: no secular growth of the energy error,
        // and the error falls by ≈ 4 when Δt is halved
        let (e1, e2, _) = top(Rotation::NoSquish, 1e-3, 40_000);
        assert!(e2 < 1.5 * e1, "energy error grows: {e1:e} then {e2:e}");
        let (f1, f2, _) = top(Rotation::NoSquish, 5e-4, 80_000);
        let ratio = e1.max(e2) / f1.max(f2);
        assert!((3.0..5.0).contains(&ratio), "error ratio for dt/2 is {ratio} (expect ≈ 4)");
    }
}
