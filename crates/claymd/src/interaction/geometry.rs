//! Contact geometry of two ellipsoids: the Berne–Pechukas closest approach (docs/model.md#berne-pechukas-geometry) and
//! the exact signed surface gap (docs/model.md#exact-gap).
//!
//! For convex bodies with support functions h_k(n) = √(nᵀ G_k n), G_k = R_k S_k² R_kᵀ, the
//! signed gap is d = max over unit n of f(n) = n·r − h_i(n) − h_j(n) (positive: separation,
//! negative: minus the penetration depth along the best separating direction). The closest
//! points are p_i = x_i + G_i n/h_i and p_j = x_j − G_j n/h_j, and by the envelope theorem
//! ∂d/∂r = n, ∂d/∂θ_k = n × (G_k n)/h_k (k = i, j; lab-frame rotations).

use crate::math::{DVec3, Sym3};

/// Berne–Pechukas geometry of a pair, shared by the Gay-Berne and clay potentials:
/// r = x_j − x_i, G = G_i + G_j, κ = G⁻¹ r, σ₁₂ = [½ r̂ᵀ G⁻¹ r̂]^(−1/2), h = r − σ₁₂.
#[derive(Clone, Copy, Debug)]
pub struct BpGeometry {
    /// |r|² (µm²)
    pub rsq: f64,
    /// |r| (µm)
    pub r: f64,
    /// 1/|r|
    pub rinv: f64,
    /// r̂
    pub rhat: DVec3,
    /// G⁻¹
    pub ginv: Sym3,
    /// det G
    pub det_g: f64,
    /// κ = G⁻¹ r
    pub kappa: DVec3,
    /// σ₁₂ (µm)
    pub sigma12: f64,
}

impl BpGeometry {
    /// The geometry of separation `r` between bodies with shape matrices `gi`, `gj`.
    #[inline(always)]
    pub fn new(gi: &Sym3, gj: &Sym3, r: DVec3) -> Self {
        let rsq = r.length_squared();
        let rl = rsq.sqrt();
        let rinv = 1.0 / rl;
        let rhat = r * rinv;
        let (ginv, det_g) = gi.add(gj).inverse_det();
        let kappa = ginv.mul_vec(r);
        let sigma12 = 1.0 / (0.5 * kappa.dot(rhat) * rinv).sqrt();
        BpGeometry { rsq, r: rl, rinv, rhat, ginv, det_g, kappa, sigma12 }
    }

    /// Berne–Pechukas gap h = r − σ₁₂ (µm).
    #[inline(always)]
    pub fn gap(&self) -> f64 {
        self.r - self.sigma12
    }
}

/// The exact gap and its maximising direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactGap {
    /// signed gap d (µm)
    pub d: f64,
    /// unit separating direction (from i towards j)
    pub n: DVec3,
    /// support values h_i(n), h_j(n)
    pub h: (f64, f64),
    /// Newton iterations used
    pub iterations: u32,
}

fn support(g: &Sym3, n: DVec3) -> f64 {
    g.mul_vec(n).dot(n).sqrt()
}

fn objective(gi: &Sym3, gj: &Sym3, r: DVec3, n: DVec3) -> f64 {
    n.dot(r) - support(gi, n) - support(gj, n)
}

/// Maximise f(n) on the unit sphere by Riemannian Newton steps (safeguarded by gradient
/// ascent and backtracking), starting from `start` (e.g. r̂ or the previous step's n).
pub fn exact_gap(gi: &Sym3, gj: &Sym3, r: DVec3, start: DVec3) -> ExactGap {
    let mut n = start.normalize();
    let mut f = objective(gi, gj, r, n);
    let scale = r.length().max(1e-12);
    let mut it = 0;
    while it < 100 {
        it += 1;
        let (ui, uj) = (gi.mul_vec(n), gj.mul_vec(n));
        let (hi, hj) = (ui.dot(n).sqrt(), uj.dot(n).sqrt());
        let g = r - ui / hi - uj / hj;
        // tangent basis
        let t1 = n.any_orthonormal_vector();
        let t2 = n.cross(t1);
        let b = [g.dot(t1), g.dot(t2)];
        if (b[0] * b[0] + b[1] * b[1]).sqrt() < 1e-14 * scale {
            break;
        }
        // Euclidean Hessian H = −Σ (G/h − (Gn)(Gn)ᵀ/h³); Riemannian: PHP − (n·g) P
        let hess = |u: DVec3, v: DVec3| -> f64 {
            -(gi.mul_vec(u).dot(v) / hi - ui.dot(u) * ui.dot(v) / (hi * hi * hi))
                - (gj.mul_vec(u).dot(v) / hj - uj.dot(u) * uj.dot(v) / (hj * hj * hj))
        };
        let ng = n.dot(g);
        let a = [[hess(t1, t1) - ng, hess(t1, t2)], [hess(t1, t2), hess(t2, t2) - ng]];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let negative_definite = a[0][0] < 0.0 && det > 0.0;
        let step = if negative_definite {
            // s = −A⁻¹ b
            [-(a[1][1] * b[0] - a[0][1] * b[1]) / det, -(-a[1][0] * b[0] + a[0][0] * b[1]) / det]
        } else {
            // gradient ascent, scaled by the largest curvature
            let c = 1.0 / (a[0][0].abs() + a[1][1].abs() + ng.abs()).max(1e-12);
            [c * b[0], c * b[1]]
        };
        let mut alpha = 1.0;
        let mut improved = false;
        for _ in 0..40 {
            let m = (n + alpha * (step[0] * t1 + step[1] * t2)).normalize();
            let fm = objective(gi, gj, r, m);
            if fm >= f {
                n = m;
                f = fm;
                improved = true;
                break;
            }
            alpha *= 0.5;
        }
        if !improved {
            break;
        }
    }
    ExactGap { d: f, n, h: (support(gi, n), support(gj, n)), iterations: it }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;
    use rand::{Rng, SeedableRng};

    fn g(q: Quat, radii: DVec3) -> Sym3 {
        Sym3::rotate_diag(&q.to_mat(), radii * radii)
    }

    #[test]
    fn reference_contacts_have_the_true_gap() {
        let disc = DVec3::new(1.0, 1.0, 0.1);
        let flat = g(Quat::IDENTITY, disc);
        let edge = g(Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2), disc);
        // face to face 0.05 apart, edge to edge coplanar 0.05 apart, T junction 0.05 apart
        for (gi, gj, r, want) in [
            (flat, flat, DVec3::new(0.0, 0.0, 0.25), 0.05),
            (flat, flat, DVec3::new(2.05, 0.0, 0.0), 0.05),
            (flat, edge, DVec3::new(0.0, 0.0, 1.15), 0.05),
            (flat, flat, DVec3::new(0.0, 0.0, 0.15), -0.05),
        ] {
            let e = exact_gap(&gi, &gj, r, r.normalize());
            assert!((e.d - want).abs() < 1e-12, "gap {} vs {want}", e.d);
        }
    }

    #[test]
    fn spheres_give_centre_distance_minus_radii_and_the_gap_is_start_independent() {
        let s = Sym3::rotate_diag(&Quat::IDENTITY.to_mat(), DVec3::splat(0.25));
        let r = DVec3::new(0.3, -0.4, 1.2);
        let e = exact_gap(&s, &s, r, DVec3::new(1.0, 0.2, 0.0));
        assert!((e.d - (r.length() - 1.0)).abs() < 1e-12);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let q = |rng: &mut rand_xoshiro::Xoshiro256PlusPlus| crate::math::random_orientation(rng);
        for _ in 0..500 {
            let (gi, gj) = (g(q(&mut rng), DVec3::new(1.0, 1.0, 0.1)), g(q(&mut rng), DVec3::new(1.0, 1.0, 0.1)));
            let r = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize()
                * (1.0 + 1.2 * rng.gen::<f64>());
            let a = exact_gap(&gi, &gj, r, r.normalize());
            if a.d <= 0.0 {
                continue;
            }
            // separated bodies: the maximum is global, every start finds it
            let b = exact_gap(&gi, &gj, r, (r.normalize() + DVec3::new(0.3, -0.2, 0.1)).normalize());
            assert!((a.d - b.d).abs() < 1e-10, "{} vs {}", a.d, b.d);
            // the closest points are on the surfaces and d apart along n
            let pi = gi.mul_vec(a.n) / a.h.0;
            let pj = r - gj.mul_vec(a.n) / a.h.1;
            assert!(((pj - pi).dot(a.n) - a.d).abs() < 1e-10);
        }
    }
}
