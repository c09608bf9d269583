//! The clay potential against DLVO beyond the calibration's configurations
//! (docs/clay.md#beyond-the-calibration): two parallel platelets offset sideways, and two
//! platelets tilted against each other, each at a given exact surface gap, for each gap model
//! and weight direction, beside the DLVO energy of two flat plates of the platelets' radius
//! over their facing area (Derjaguin: the energy per area W(h) of the face pair summed over
//! the area where the plates face each other, at the local gap).
//!
//! The calibration fits each domain pair in one configuration (coaxial faces, a T, coplanar
//! edges); this survey asks how the fitted potential extrapolates to the configurations a
//! sample is made of, and how large a load pushes the pair through its barrier.

use crate::dlvo::{DlvoModel, DomainPair};
use crate::interaction::clay::{Clay, ClayParams, GapModel, WeightModel};
use crate::interaction::geometry::exact_gap;
use crate::interaction::PairInteraction;
use crate::math::{DVec3, Quat};
use crate::units::{ENERGY_J, FORCE_N};

/// One model variant: the gap coordinate and the direction of the face weights.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    /// gap model
    pub gap: GapModel,
    /// weight direction
    pub weights: WeightModel,
}

impl Variant {
    /// The four combinations, the paper's model first.
    pub const ALL: [Variant; 4] = [
        Variant { gap: GapModel::BernePechukas, weights: WeightModel::CentreLine },
        Variant { gap: GapModel::BernePechukas, weights: WeightModel::ClosestPoint },
        Variant { gap: GapModel::Exact, weights: WeightModel::CentreLine },
        Variant { gap: GapModel::Exact, weights: WeightModel::ClosestPoint },
    ];

    /// `gap/weights`, as the config keys spell them (`berne-pechukas/centre-line`).
    pub fn name(&self) -> String {
        let g = match self.gap {
            GapModel::BernePechukas => "berne-pechukas",
            GapModel::Exact => "exact",
        };
        let w = match self.weights {
            WeightModel::CentreLine => "centre-line",
            WeightModel::ClosestPoint => "closest-point",
        };
        format!("{g}/{w}")
    }
}

/// How platelet j sits against platelet i (i at the origin, normal +z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Arrangement {
    /// parallel, j's centre offset sideways along x by this distance (µm)
    Offset(f64),
    /// j turned about the y axis by this angle (rad), its centre on i's axis
    Tilt(f64),
}

/// Which faces look at each other: i's +z face (silica) at j's −z face (alumina, j upright)
/// or at j's +z face (silica, j turned over).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Faces {
    /// j upright: Af-Si
    AfSi,
    /// j turned over: Si-Si
    SiSi,
}

impl Faces {
    /// The domain pair.
    pub fn pair(self) -> DomainPair {
        match self {
            Faces::AfSi => DomainPair::AfSi,
            Faces::SiSi => DomainPair::SiSi,
        }
    }
}

/// The orientation of j for an arrangement and face pair.
fn orientation(arr: Arrangement, faces: Faces) -> Quat {
    let turn = match arr {
        Arrangement::Offset(_) => Quat::IDENTITY,
        Arrangement::Tilt(t) => Quat::from_axis_angle(DVec3::Y, t),
    };
    match faces {
        Faces::AfSi => turn,
        Faces::SiSi => turn * Quat::from_axis_angle(DVec3::X, std::f64::consts::PI),
    }
}

/// Platelet j's orientation and the separation r = x_j − x_i (µm) at which the exact surface
/// gap of the two ellipsoids (radii `radii`) is `h` µm: Newton on the height of j's centre,
/// with ∂d/∂z = ν_z (the envelope theorem, docs/model.md#exact-gap).
pub fn place(radii: DVec3, arr: Arrangement, faces: Faces, h: f64) -> (Quat, DVec3) {
    let qj = orientation(arr, faces);
    let s2 = radii * radii;
    let gi = crate::math::Sym3::rotate_diag(&Quat::IDENTITY.to_mat(), s2);
    let gj = crate::math::Sym3::rotate_diag(&qj.to_mat(), s2);
    let x = match arr {
        Arrangement::Offset(s) => s,
        Arrangement::Tilt(_) => 0.0,
    };
    // start above the bodies' vertical extents and step down
    let mut z = 2.0 * radii.x.max(radii.z) + h;
    let mut start = DVec3::Z;
    for _ in 0..100 {
        let r = DVec3::new(x, 0.0, z);
        let e = exact_gap(&gi, &gj, r, start);
        start = e.n;
        let step = (e.d - h) / e.n.z.max(1e-3);
        z -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    (qj, DVec3::new(x, 0.0, z))
}

/// The DLVO energy (J) of two flat plates of radius `a` (m) whose faces `faces` look at each
/// other in the arrangement, with the smallest local gap `h` (m): W(h)·A_facing for the
/// offset (A_facing the lens where two discs s apart overlap) and, for the tilt, plate j's
/// face a disc turned by θ whose lowest rim point is h above plate i, so the local gap is
/// h + (x + a cos θ) tan θ over j's shadow (an ellipse of semi-axes a cos θ, a), summed over x.
pub fn dlvo_plates(m: &DlvoModel, faces: Faces, arr: Arrangement, h: f64) -> f64 {
    let (d1, d2) = faces.pair().domains();
    let (p1, p2) = (m.psi.of(d1), m.psi.of(d2));
    let w = |h: f64| m.w_edl(p1, p2, h) + m.w_vdw(h) + m.w_born(h);
    let a = m.radius;
    match arr {
        Arrangement::Offset(s_um) => w(h) * facing_area(a, s_um * 1e-6),
        Arrangement::Tilt(t) => {
            if t == 0.0 {
                return w(h) * std::f64::consts::PI * a * a;
            }
            let (ct, tt) = (t.cos(), t.tan());
            let half = a * ct;
            // the integrand is sharp at the near rim (decay length 1/(κ tan θ)): a grid that
            // is fine there (x measured from the near rim, quadratic spacing) and midpoints
            let n = 20_000;
            let mut sum = 0.0;
            let mut prev = 0.0;
            for k in 1..=n {
                let u = 2.0 * half * (k as f64 / n as f64).powi(2);
                let du = u - prev;
                let um = 0.5 * (u + prev);
                prev = u;
                let x = um - half;
                let chord = 2.0 * a * (1.0 - (x / half).powi(2)).max(0.0).sqrt();
                sum += w(h + um * tt) * chord * du;
            }
            sum
        }
    }
}

/// Area (m²) where two discs of radius `a` whose centres are `s` apart overlap.
pub fn facing_area(a: f64, s: f64) -> f64 {
    if s >= 2.0 * a {
        return 0.0;
    }
    2.0 * a * a * (s / (2.0 * a)).acos() - 0.5 * s * (4.0 * a * a - s * s).sqrt()
}

/// The model at one point of an approach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelPoint {
    /// pair energy (J)
    pub energy_j: f64,
    /// the model's own gap coordinate (µm)
    pub h_model: f64,
    /// face weights (w_i, w_j)
    pub w: (f64, f64),
}

/// The clay potential of `params` with the variant's gap and weights, for platelets of radii
/// `radii`, in the arrangement at exact gap `h` µm.
pub fn model_point(params: &ClayParams, v: Variant, radii: DVec3, arr: Arrangement, faces: Faces, h: f64) -> ModelPoint {
    let clay = Clay::new(ClayParams { gap: v.gap, weights: v.weights, ..params.clone() }, &[radii]);
    model_point_of(&clay, radii, arr, faces, h)
}

fn model_point_of(clay: &Clay, radii: DVec3, arr: Arrangement, faces: Faces, h: f64) -> ModelPoint {
    let (qj, r) = place(radii, arr, faces, h);
    let (si, sj) = (clay.site(0, Quat::IDENTITY), clay.site(0, qj));
    match clay.evaluate(0, 0, &si, &sj, r, f64::INFINITY) {
        Some((t, info)) => ModelPoint { energy_j: t.energy * ENERGY_J, h_model: info.h, w: info.w },
        None => ModelPoint { energy_j: 0.0, h_model: f64::NAN, w: (f64::NAN, f64::NAN) },
    }
}

/// What an approach from the largest gap down to the smallest meets: the largest energy
/// (the barrier, or the energy at the smallest gap where U still rises there) and the largest
/// repulsive force −dU/dh outside it, which a load must exceed to push the pair over it
/// (−∞ where U falls all the way, the pair attracting at every gap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approach {
    /// largest energy on the way (J)
    pub u_max: f64,
    /// exact gap at that energy (m)
    pub h_at_max: f64,
    /// largest −dU/dh at gaps beyond `h_at_max` (N)
    pub f_max: f64,
    /// exact gap where that force acts (m)
    pub h_at_f_max: f64,
}

/// The approach of an energy curve given on ascending gaps `h` (m) with energies `u` (J).
pub fn approach(h: &[f64], u: &[f64]) -> Approach {
    let mut a = Approach { u_max: f64::NEG_INFINITY, h_at_max: f64::NAN, f_max: f64::NEG_INFINITY, h_at_f_max: f64::NAN };
    let mut top = 0;
    for k in 0..h.len() {
        if u[k] > a.u_max {
            a.u_max = u[k];
            a.h_at_max = h[k];
            top = k;
        }
    }
    for k in top + 1..h.len() {
        let f = -(u[k] - u[k - 1]) / (h[k] - h[k - 1]);
        if f > a.f_max {
            a.f_max = f;
            a.h_at_f_max = (h[k] * h[k - 1]).sqrt();
        }
    }
    a
}

/// The gap (m) at which a pair pushed together by the load `load` (N) comes to rest, from an
/// energy curve on ascending gaps `h` (m) with energies `u` (J): the largest gap beyond the
/// barrier (the approach's `h_at_max`) where the repulsion −dU/dh reaches the load. NaN when
/// the repulsion beyond the barrier never reaches it: the load pushes the pair over, or the
/// pair attracts at every gap.
pub fn balance_gap(h: &[f64], u: &[f64], load: f64) -> f64 {
    let top = approach(h, u).h_at_max;
    for k in (1..h.len()).rev() {
        if h[k - 1] < top {
            break;
        }
        if -(u[k] - u[k - 1]) / (h[k] - h[k - 1]) >= load {
            return (h[k] * h[k - 1]).sqrt();
        }
    }
    f64::NAN
}

/// One curve of the survey: an arrangement and face pair, DLVO or one model variant.
#[derive(Clone, Debug)]
pub struct Curve {
    /// the arrangement
    pub arrangement: Arrangement,
    /// the faces that look at each other
    pub faces: Faces,
    /// `None` for DLVO's flat plates
    pub variant: Option<Variant>,
    /// facing area over πa² (of the flat plates)
    pub facing_fraction: f64,
    /// exact gaps (m)
    pub h: Vec<f64>,
    /// energies (J)
    pub u: Vec<f64>,
    /// the model's gap coordinate (µm; NaN for DLVO)
    pub h_model: Vec<f64>,
    /// face weights (NaN for DLVO)
    pub w: Vec<(f64, f64)>,
    /// the approach along `h`
    pub approach: Approach,
}

/// The gaps of a survey: `n` points log-spaced from `lo` to `hi` (m).
pub fn gaps(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64)).collect()
}

/// DLVO and every variant for each arrangement and face pair, on the gaps `h` (m).
pub fn survey(m: &DlvoModel, params: &ClayParams, radii: DVec3, arrangements: &[Arrangement], h: &[f64]) -> Vec<Curve> {
    let a = m.radius;
    let clays: Vec<(Variant, Clay)> =
        Variant::ALL.iter().map(|&v| (v, Clay::new(ClayParams { gap: v.gap, weights: v.weights, ..params.clone() }, &[radii]))).collect();
    let mut out = Vec::new();
    for &arr in arrangements {
        let facing_fraction = match arr {
            Arrangement::Offset(s) => facing_area(a, s * 1e-6) / (std::f64::consts::PI * a * a),
            Arrangement::Tilt(t) => t.cos(),
        };
        for faces in [Faces::AfSi, Faces::SiSi] {
            let u: Vec<f64> = h.iter().map(|&x| dlvo_plates(m, faces, arr, x)).collect();
            let n = h.len();
            out.push(Curve {
                arrangement: arr,
                faces,
                variant: None,
                facing_fraction,
                h: h.to_vec(),
                approach: approach(h, &u),
                u,
                h_model: vec![f64::NAN; n],
                w: vec![(f64::NAN, f64::NAN); n],
            });
            for (v, clay) in &clays {
                let pts: Vec<ModelPoint> = h.iter().map(|&x| model_point_of(clay, radii, arr, faces, x * 1e6)).collect();
                let u: Vec<f64> = pts.iter().map(|p| p.energy_j).collect();
                out.push(Curve {
                    arrangement: arr,
                    faces,
                    variant: Some(*v),
                    facing_fraction,
                    h: h.to_vec(),
                    approach: approach(h, &u),
                    u,
                    h_model: pts.iter().map(|p| p.h_model).collect(),
                    w: pts.iter().map(|p| p.w).collect(),
                });
            }
        }
    }
    out
}

/// The load per platelet (N) of an effective stress `sigma_kpa` on its face area πa² (a in m).
pub fn load_per_platelet(sigma_kpa: f64, a: f64) -> f64 {
    sigma_kpa * 1e3 * std::f64::consts::PI * a * a
}

/// One internal force unit is 1 nN: the force (N) of `f` internal units.
pub fn force_n(f: f64) -> f64 {
    f * FORCE_N
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_gives_the_asked_exact_gap() {
        let radii = DVec3::new(1.0, 1.0, 0.1);
        for arr in [Arrangement::Offset(0.0), Arrangement::Offset(0.6), Arrangement::Offset(1.5), Arrangement::Tilt(0.2)] {
            for faces in [Faces::AfSi, Faces::SiSi] {
                for h in [0.0005, 0.005, 0.05] {
                    let (qj, r) = place(radii, arr, faces, h);
                    let s2 = radii * radii;
                    let gi = crate::math::Sym3::rotate_diag(&Quat::IDENTITY.to_mat(), s2);
                    let gj = crate::math::Sym3::rotate_diag(&qj.to_mat(), s2);
                    let d = exact_gap(&gi, &gj, r, r.normalize()).d;
                    assert!((d - h).abs() < 1e-12, "{arr:?} {faces:?}: gap {d} for {h}");
                }
            }
        }
        // coaxial: the centres are 2c + h apart
        let (_, r) = place(radii, Arrangement::Offset(0.0), Faces::AfSi, 0.005);
        assert!((r.z - 0.205).abs() < 1e-12);
    }

    #[test]
    fn flat_plates_scale_with_the_facing_area_and_the_tilt_integral_converges_to_the_flat_limit() {
        let m = DlvoModel::kaolinite(8.0);
        let a = m.radius;
        // the lens: full disc at s = 0, half-width formula at s = a, nothing at 2a
        assert!((facing_area(a, 0.0) - std::f64::consts::PI * a * a).abs() < 1e-24);
        assert!((facing_area(a, a) - (2.0 * std::f64::consts::PI / 3.0 - 0.75f64.sqrt()) * a * a).abs() < 1e-24);
        assert_eq!(facing_area(a, 2.0 * a), 0.0);
        let h = 5e-9;
        let flat = dlvo_plates(&m, Faces::AfSi, Arrangement::Offset(0.0), h);
        let w = m.w_edl(m.psi.af, m.psi.si, h) + m.w_vdw(h) + m.w_born(h);
        assert!((flat - w * std::f64::consts::PI * a * a).abs() <= 1e-12 * flat.abs());
        // a tiny tilt is the flat plate at the mean gap; a larger one keeps a strip near the rim
        let tiny = dlvo_plates(&m, Faces::AfSi, Arrangement::Tilt(1e-6), h);
        let mean = dlvo_plates(&m, Faces::AfSi, Arrangement::Offset(0.0), h + a * 1e-6);
        assert!((tiny - mean).abs() <= 1e-4 * mean.abs(), "{tiny} vs {mean}");
        // the double layer over a wedge: u from the near rim, the chord of j's shadow
        // 2√(2au/cos θ)(1 − u/(4a cos θ) + …), so with β = κ tan θ the sum is
        // W_EDL(h) 2√(2a/cos θ) [Γ(3/2)β^(−3/2) − Γ(5/2)β^(−5/2)/(4a cos θ)] to O((βa)^(−2))
        let t: f64 = 0.3;
        let beta = m.electrolyte.kappa() * t.tan();
        let edl_only = DlvoModel { hamaker: 0.0, ..m.clone() };
        let got = dlvo_plates(&edl_only, Faces::AfSi, Arrangement::Tilt(t), h);
        let sqrt_pi = std::f64::consts::PI.sqrt();
        let want = edl_only.w_edl(m.psi.af, m.psi.si, h)
            * 2.0
            * (2.0 * a / t.cos()).sqrt()
            * (0.5 * sqrt_pi * beta.powf(-1.5) - 0.75 * sqrt_pi * beta.powf(-2.5) / (4.0 * a * t.cos()));
        assert!((got - want).abs() <= 1e-3 * want.abs(), "{got:e} vs {want:e}");
    }

    #[test]
    fn the_approach_finds_the_barrier_and_the_largest_repulsive_force() {
        let h = gaps(1e-10, 1e-7, 2000);
        // U = e^(−h/λ) − e^(−h/μ)·c: a barrier
        let u: Vec<f64> = h.iter().map(|&x| (-x / 1e-8).exp() - 3.0 * (-x / 2e-9).exp()).collect();
        let a = approach(&h, &u);
        // barrier where e^(−h/λ)/λ = 3 e^(−h/μ)/μ: h = ln(15)/(1/μ − 1/λ)
        let hb = 15f64.ln() / (1.0 / 2e-9 - 1.0 / 1e-8);
        assert!((a.h_at_max - hb).abs() < 5e-3 * hb, "{} vs {hb}", a.h_at_max);
        // the force outside it: the largest slope of the outer flank (the inner flank, where U
        // falls into the well, is steeper and does not count)
        let outer = |x: f64| (-x / 1e-8).exp() / 1e-8 - 3.0 * (-x / 2e-9).exp() / 2e-9;
        let hf = gaps(hb, 1e-7, 20_000).into_iter().fold((0.0, f64::NEG_INFINITY), |b, x| if outer(x) > b.1 { (x, outer(x)) } else { b });
        assert!(
            a.h_at_f_max > a.h_at_max && (a.f_max - hf.1).abs() < 1e-2 * hf.1,
            "{} at {} vs {} at {}",
            a.f_max,
            a.h_at_f_max,
            hf.1,
            hf.0
        );
        // purely attractive: no repulsive force anywhere
        let u: Vec<f64> = h.iter().map(|&x| -(-x / 1e-8).exp()).collect();
        assert!(approach(&h, &u).f_max < 0.0);
        assert!(balance_gap(&h, &u, 1.0).is_nan());
    }

    #[test]
    fn a_load_rests_where_the_repulsion_reaches_it_or_crosses_the_barrier() {
        let h = gaps(1e-10, 1e-7, 4000);
        // a pure exponential e^(−h/λ)·w: −dU/dh = (w/λ) e^(−h/λ) = F at h = λ ln(w/(λF))
        let (lam, w) = (1e-8, 1e-17);
        let u: Vec<f64> = h.iter().map(|&x| w * (-x / lam).exp() - 3.0 * w * (-x / 1e-9).exp()).collect();
        let load = 1e-11;
        let want = lam * (w / (lam * load)).ln();
        let got = balance_gap(&h, &u, load);
        assert!((got - want).abs() < 5e-3 * want, "{got:e} vs {want:e}");
        // above the largest repulsion beyond the barrier the load pushes the pair over
        let f_max = approach(&h, &u).f_max;
        assert!(balance_gap(&h, &u, 1.01 * f_max).is_nan() && balance_gap(&h, &u, 0.99 * f_max).is_finite());
    }
}
