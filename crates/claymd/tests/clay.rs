//! Clay potential physics (docs/model.md#the-clay-potential, §11): forces = −∇U, reference configurations, domain
//! switching, continuity edge-on, the reference code's force model term by term, angular
//! momentum balance and NVE energy conservation.

use claymd::config::LoadedConfig;
use claymd::dlvo::DomainPair;
use claymd::interaction::clay::{Clay, ClayParams, ForceModel, GapModel, WeightModel};
use claymd::interaction::PairInteraction;
use claymd::math::{random_orientation, DVec3, Quat};
use claymd::system::Species;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn preset_params(name: &str) -> ClayParams {
    let text = format!("[system.lattice]\nn = [3, 3, 3]\nspacing = 2.05\n[interaction]\nkind = \"clay\"\npreset = \"{name}\"\n");
    let lc = LoadedConfig::from_str(&text, "<test>", std::path::Path::new("."), "t", &[]).unwrap();
    claymd::config::clay_potential(&lc, &[Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)]).unwrap().params().clone()
}

fn clay(p: ClayParams) -> Clay {
    Clay::new(p, &[DVec3::new(1.0, 1.0, 0.1)])
}

fn eval(c: &Clay, qi: Quat, qj: Quat, r: DVec3) -> Option<(claymd::interaction::PairTerms, claymd::interaction::clay::ClayPairInfo)> {
    c.evaluate(0, 0, &c.site(0, qi), &c.site(0, qj), r, f64::INFINITY)
}

fn energy(c: &Clay, qi: Quat, qj: Quat, r: DVec3) -> f64 {
    eval(c, qi, qj, r).unwrap().0.energy
}

fn rotate(q: Quat, theta: DVec3) -> Quat {
    let a = theta.length();
    if a == 0.0 {
        q
    } else {
        Quat::from_axis_angle(theta / a, a) * q
    }
}

/// The direction whose cosines with the normals give the face weights: r̂ for the centre line,
/// κ̂ = G⁻¹r/|G⁻¹r| for the closest points (docs/model.md#face-weights).
fn weight_direction(c: &Clay, qi: Quat, qj: Quat, r: DVec3) -> DVec3 {
    match c.params().weights {
        WeightModel::CentreLine => r.normalize(),
        WeightModel::ClosestPoint => c.full_site(0, qi).g.add(&c.full_site(0, qj).g).inverse_det().0.mul_vec(r).normalize(),
    }
}

/// A random pair whose gap lies in (lo, hi) µm and away from the core boundary; with
/// `edge_on`, platelet j is turned so that |c_j| < 0.05 (c_j = n_j·r̂, or n_j·κ̂ for the
/// closest-point weights).
fn random_pair(c: &Clay, rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64, edge_on: bool) -> (Quat, Quat, DVec3) {
    let h_th = c.params().radial[0].h_th;
    loop {
        let qi = random_orientation(rng);
        let dir = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize();
        let mut qj = random_orientation(rng);
        let dist = 0.2 + 2.0 * rng.gen::<f64>();
        let r = dir * dist;
        if edge_on {
            // rotate n_j into the plane ⟂ the weight direction (which for κ̂ moves with n_j, so
            // a few times), then tilt it slightly
            let tilt = 0.05 * (rng.gen::<f64>() - 0.5);
            for _ in 0..4 {
                let d = weight_direction(c, qi, qj, r);
                let n = qj.to_mat().z_axis;
                let axis = n.cross(d).normalize();
                qj = Quat::from_axis_angle(axis, n.dot(d).acos() - std::f64::consts::FRAC_PI_2) * qj;
            }
            let n = qj.to_mat().z_axis;
            qj = Quat::from_axis_angle(n.cross(weight_direction(c, qi, qj, r)).normalize(), tilt) * qj;
        }
        if let Some((_, info)) = eval(c, qi, qj, r) {
            let d = weight_direction(c, qi, qj, r);
            let ci = c.site(0, qi).n.dot(d).abs();
            let cj = c.site(0, qj).n.dot(d).abs();
            let a = c.params().a_exp;
            let away_from_zero = a == 1.0 || (ci > 1e-3 && cj > 1e-3);
            if info.h > lo && info.h < hi && (info.h - h_th).abs() > 1e-5 && away_from_zero && (!edge_on || cj < 0.05) {
                return (qi, qj, r);
            }
        }
    }
}

fn check_gradient(c: &Clay, cases: usize, seed: u64, lo: f64, hi: f64, edge_on: bool) -> f64 {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut worst = 0.0f64;
    for _ in 0..cases {
        let (qi, qj, r) = random_pair(c, &mut rng, lo, hi, edge_on);
        let (t, _) = eval(c, qi, qj, r).unwrap();
        let d = 1e-7;
        let mut f = DVec3::ZERO;
        let mut ti = DVec3::ZERO;
        let mut tj = DVec3::ZERO;
        for k in 0..3 {
            let e = DVec3::AXES[k] * d;
            f[k] = -(energy(c, qi, qj, r - e) - energy(c, qi, qj, r + e)) / (2.0 * d);
            ti[k] = -(energy(c, rotate(qi, e), qj, r) - energy(c, rotate(qi, -e), qj, r)) / (2.0 * d);
            tj[k] = -(energy(c, qi, rotate(qj, e), r) - energy(c, qi, rotate(qj, -e), r)) / (2.0 * d);
        }
        let scale = t.force_i.length().max(t.torque_i.length()).max(t.torque_j.length());
        let rel =
            [(t.force_i - f).length(), (t.torque_i - ti).length(), (t.torque_j - tj).length()].into_iter().fold(0.0f64, f64::max) / scale;
        assert!(rel <= 1e-6, "rel {rel:e}\n F {:?} fd {f:?}\n Ti {:?} fd {ti:?}\n Tj {:?} fd {tj:?}", t.force_i, t.torque_i, t.torque_j);
        worst = worst.max(rel);
    }
    worst
}

/// `p` with exponents and wells away from the presets': υ = 1, μ = 2, A = 0.75, wells
/// (0.6, 0.8, 1.4).
fn general_exponents(p: &ClayParams) -> ClayParams {
    ClayParams { upsilon: 1.0, mu: 2.0, a_exp: 0.75, face_wells: DVec3::new(0.6, 0.8, 1.4), ..p.clone() }
}

#[test]
fn exact_forces_and_torques_are_minus_gradient_of_energy() {
    for preset in ["kaolinite-ph8", "kaolinite-ph4"] {
        let p = preset_params(preset);
        let c = clay(p.clone());
        // beyond the core, random orientations (both face types occur at random)
        check_gradient(&c, 150, 1, 5e-4, 0.25, false);
        // near-edge-on platelets, |n·r̂| < 0.05
        check_gradient(&c, 100, 2, 5e-4, 0.25, true);
        // inside the quadratic core, down to overlapping surfaces
        check_gradient(&c, 100, 3, -0.02, 4.9e-4, false);
        // general exponents and wells
        check_gradient(&clay(general_exponents(&p)), 150, 4, 5e-4, 0.25, false);
        // the exact-gap variant (docs/model.md#exact-gap): envelope-theorem derivatives of the true gap
        let mut e = p.clone();
        e.gap = GapModel::Exact;
        check_gradient(&clay(e.clone()), 150, 5, 5e-4, 0.25, false);
        check_gradient(&clay(e), 100, 6, -0.02, 4.9e-4, false);
    }
}

#[test]
fn closest_point_forces_and_torques_are_minus_gradient_of_energy() {
    // the closest-point weights (docs/model.md#face-weights): c_k = n_k·κ̂ depends on r and on
    // both orientations, through κ = G⁻¹r; with both gaps, across the face/edge switch
    // (|c_j| < 0.05, where the face type of j changes sign) and inside the core
    for preset in ["kaolinite-ph8", "kaolinite-ph4"] {
        let p = ClayParams { weights: WeightModel::ClosestPoint, ..preset_params(preset) };
        let c = clay(p.clone());
        check_gradient(&c, 150, 21, 5e-4, 0.25, false);
        check_gradient(&c, 100, 22, 5e-4, 0.25, true);
        check_gradient(&c, 100, 23, -0.02, 4.9e-4, false);
        check_gradient(&clay(general_exponents(&p)), 150, 24, 5e-4, 0.25, false);
        let e = ClayParams { gap: GapModel::Exact, ..p };
        check_gradient(&clay(e.clone()), 150, 25, 5e-4, 0.25, false);
        check_gradient(&clay(e.clone()), 100, 26, 5e-4, 0.25, true);
        check_gradient(&clay(e), 100, 27, -0.02, 4.9e-4, false);
    }
}

#[test]
fn closest_point_weights_keep_offset_faces_faces_and_balance_angular_momentum() {
    let p = preset_params("kaolinite-ph8");
    let centre = clay(p.clone());
    let closest = clay(ClayParams { weights: WeightModel::ClosestPoint, ..p });
    let id = Quat::IDENTITY;
    // parallel platelets 10 nm apart (centres 0.21 µm apart vertically), offset sideways by s:
    // the centre line turns towards the plane of the faces, the closest points do not
    for (s, w_centre_max, w_closest_min) in [(0.3, 0.35, 0.99), (0.6, 0.11, 0.99), (1.0, 0.05, 0.99)] {
        let r = DVec3::new(s, 0.0, 0.21);
        let (_, a) = eval(&centre, id, id, r).unwrap();
        let (_, b) = eval(&closest, id, id, r).unwrap();
        assert!(a.w.0 < w_centre_max && b.w.0 > w_closest_min && b.w.1 > w_closest_min, "offset {s}: w {:?} vs {:?}", a.w, b.w);
        assert_eq!(format!("{:?}", b.faces), "(Si, Af)");
    }
    // the reference configurations are the same under both weights: coaxial faces, coplanar
    // edges, the T (κ̂ = r̂ there)
    let edge = Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2);
    for (qj, r) in [(id, DVec3::new(0.0, 0.0, 0.21)), (id, DVec3::new(2.01, 0.0, 0.0)), (edge, DVec3::new(0.0, 0.0, 1.431267040355189))] {
        let (a, _) = eval(&centre, id, qj, r).unwrap();
        let (b, _) = eval(&closest, id, qj, r).unwrap();
        assert!((a.energy - b.energy).abs() <= 1e-12 * a.energy.abs(), "{} vs {}", a.energy, b.energy);
    }
    // Σ τ + x × F = 0: U depends on relative positions and orientations alone
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(29);
    for _ in 0..200 {
        let (qi, qj, r) = random_pair(&closest, &mut rng, -0.01, 0.25, false);
        let xi = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 10.0;
        let (t, _) = eval(&closest, qi, qj, r).unwrap();
        let total = t.torque_i + t.torque_j + xi.cross(t.force_i) + (xi + r).cross(-t.force_i);
        let scale = t.force_i.length() * (xi + r).length() + t.torque_i.length();
        assert!(total.length() <= 1e-11 * scale, "Σ τ + x × F = {total:?}");
        let g = random_orientation(&mut rng);
        let (a, b) = (energy(&closest, qi, qj, r), energy(&closest, g * qi, g * qj, g.to_mat() * r));
        assert!((a - b).abs() <= 1e-10 * a.abs(), "{a} vs {b}");
    }
}

#[test]
fn closest_point_energy_is_continuous_when_a_platelet_passes_edge_on() {
    // platelet j turned through c_j = n_j·κ̂ = 0 (where its face type switches) at a sideways
    // offset, where κ̂ ≠ r̂
    let c = clay(ClayParams { weights: WeightModel::ClosestPoint, ..preset_params("kaolinite-ph4") });
    let r = DVec3::new(0.4, 0.0, 1.45);
    let qj = |t: f64| Quat::from_axis_angle(DVec3::X, t);
    let cj = |t: f64| c.full_site(0, qj(t)).n.dot(weight_direction(&c, Quat::IDENTITY, qj(t), r));
    // bisect the tilt where c_j = 0 (n_j in the y–z plane, κ̂ has no y part: c_j = 0 at a
    // tilt near π/2 that depends on the offset through κ̂)
    let (mut lo, mut hi) = (1.2, 1.9);
    assert!(cj(lo) * cj(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cj(lo) * cj(mid) <= 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    let t0 = 0.5 * (lo + hi);
    let at = |eps: f64| energy(&c, Quat::IDENTITY, qj(t0 + eps), r);
    // the difference across the switch shrinks with ε (linearly, as a smooth function's
    // does); a jump in U would keep it near the jump's size
    let jump = |eps: f64| (at(eps) - at(-eps)).abs();
    let (j3, j5) = (jump(1e-3), jump(1e-5));
    assert!(j3 > 0.0 && j5 <= 1.1e-2 * j3, "difference {j3:e} at ε = 1e-3, {j5:e} at 1e-5: not vanishing with ε");
}

#[test]
fn exact_gap_places_the_t_contact_at_the_true_gap() {
    // BP puts h = 0 of an edge-to-face T at a true gap of 0.32 µm; the exact gap does not
    let p = preset_params("kaolinite-ph8");
    let edge = Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2);
    let r = DVec3::new(0.0, 0.0, 1.1 + 0.01); // true gap 10 nm
    let (_, bp) = eval(&clay(p.clone()), Quat::IDENTITY, edge, r).unwrap();
    let (_, ex) = eval(&clay(ClayParams { gap: GapModel::Exact, ..p }), Quat::IDENTITY, edge, r).unwrap();
    assert!((ex.h - 0.01).abs() < 1e-12, "exact gap {}", ex.h);
    assert!((bp.h - (0.01 - 0.321267040355189)).abs() < 1e-9, "BP gap {}", bp.h);
}

#[test]
fn reference_configurations_give_spec_values() {
    // docs/model.md#reference-values with υ = 1, μ = 1, face wells (ε_a, ε_b, ε_c) = (0.5, 0.5, 2)
    let mut p = preset_params("kaolinite-ph8");
    p.upsilon = 1.0;
    p.face_wells = DVec3::new(0.5, 0.5, 2.0);
    let c = clay(p.clone());
    let rad = |pair: DomainPair, h: f64| p.radial[DomainPair::ALL.iter().position(|&q| q == pair).unwrap()].eval(h).0;
    let h = 0.01;
    let id = Quat::IDENTITY;
    let edge = Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2);
    // coaxial face to face: σ12 = 0.2, η = 25.5^(1/2), χ = ε_c, w = 1, +z face (Si) of i looks at the −z face (Af) of j
    let (t, i) = eval(&c, id, id, DVec3::new(0.0, 0.0, 0.2 + h)).unwrap();
    assert!((i.sigma12 - 0.2).abs() < 1e-12 && (i.h - h).abs() < 1e-12);
    assert!((i.eta - 25.5025f64.sqrt()).abs() < 1e-9 && (i.chi - 2.0).abs() < 1e-12);
    assert_eq!(i.w, (1.0, 1.0));
    assert_eq!(format!("{:?}", i.faces), "(Si, Af)");
    assert!((t.energy - i.eta * i.chi * rad(DomainPair::AfSi, h)).abs() < 1e-12 * t.energy.abs());
    // coplanar edge to edge: σ12 = 2.0, η = 25.5^(1/2), χ = ε_a, w = 0 → U_EE
    let (t, i) = eval(&c, id, id, DVec3::new(2.0 + h, 0.0, 0.0)).unwrap();
    assert!((i.sigma12 - 2.0).abs() < 1e-12 && (i.eta - 25.5025f64.sqrt()).abs() < 1e-9 && (i.chi - 0.5).abs() < 1e-12);
    assert_eq!(i.w, (0.0, 0.0));
    assert!((t.energy - i.eta * i.chi * rad(DomainPair::EE, h)).abs() < 1e-12 * t.energy.abs());
    // T: σ12 = 1.4213, η = 1, χ = [2/(ε_c^(−1) + ε_a^(−1))], w = (1, 0) → U_{Si,E}
    let (t, i) = eval(&c, id, edge, DVec3::new(0.0, 0.0, 1.421267040355189 + h)).unwrap();
    assert!((i.sigma12 - 1.421267040355189).abs() < 1e-9, "σ12 {}", i.sigma12);
    assert!((i.eta - 1.0).abs() < 1e-12 && (i.chi - 2.0 / (0.5 + 2.0)).abs() < 1e-12, "η {} χ {}", i.eta, i.chi);
    assert!((i.w.0 - 1.0).abs() < 1e-15 && i.w.1 < 1e-30);
    assert!((t.energy - i.eta * i.chi * rad(DomainPair::SiE, h)).abs() < 1e-12 * t.energy.abs());
}

#[test]
fn turning_a_platelet_over_swaps_silica_and_alumina() {
    let c = clay(preset_params("kaolinite-ph8"));
    let r = DVec3::new(0.0, 0.0, 0.21);
    let flip = Quat::from_axis_angle(DVec3::X, std::f64::consts::PI);
    let (_, a) = eval(&c, Quat::IDENTITY, Quat::IDENTITY, r).unwrap();
    let (_, b) = eval(&c, flip, Quat::IDENTITY, r).unwrap();
    let (_, d) = eval(&c, flip, flip, r).unwrap();
    assert_eq!(format!("{:?} {:?} {:?}", a.faces, b.faces, d.faces), "(Si, Af) (Af, Af) (Af, Si)");
}

#[test]
fn energy_is_continuous_when_a_platelet_passes_edge_on() {
    let c = clay(preset_params("kaolinite-ph4"));
    // platelet j tilted through edge-on in the T configuration, c_j = ±ε
    let r = DVec3::new(0.0, 0.0, 1.43);
    let at = |eps: f64| energy(&c, Quat::IDENTITY, Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2 + eps), r);
    // the face type of j switches at c_j = 0 where w_j = c_j² vanishes: the jump between
    // c_j = +ε and −ε is ε²(U_{Si,Af} − U_{Si,Si}) and vanishes quadratically (a true
    // discontinuity would not shrink with ε)
    let jump = |eps: f64| (at(eps) - at(-eps)).abs();
    let (j3, j5) = (jump(1e-3), jump(1e-5));
    assert!(j5 <= 2.0 * j3 * 1e-4, "jump {j3:e} at ε = 1e-3, {j5:e} at 1e-5: not vanishing as ε²");
    // the ±ε tilts are mirror images, so the smooth parts cancel and the jump is exactly the
    // face switch: ε²·ηχ·|U_{Si,Af}(h) − U_{Si,Si}(h)| (η = χ = 1 here)
    let p = c.params();
    let h = eval(&c, Quat::IDENTITY, Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2), r).unwrap().1.h;
    let rad = |pair: DomainPair| p.radial[DomainPair::ALL.iter().position(|&q| q == pair).unwrap()].eval(h).0;
    let predicted = (rad(DomainPair::AfSi) - rad(DomainPair::SiSi)).abs();
    assert!((j5 / 1e-10 - predicted).abs() <= 1e-3 * predicted, "jump/ε² = {:e}, predicted {predicted:e}", j5 / 1e-10);
}

#[test]
fn reference_forces_follow_the_fidelity_formulas_term_by_term() {
    let p = preset_params("kaolinite-ph8");
    let exact = clay(p.clone());
    let reference = clay(ClayParams { forces: ForceModel::Reference, ..p.clone() });
    let rad = |pair: DomainPair, h: f64| p.radial[DomainPair::ALL.iter().position(|&q| q == pair).unwrap()].eval(h).0;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    let mut max_dev: f64 = 0.0;
    for _ in 0..200 {
        let (qi, qj, r) = random_pair(&exact, &mut rng, 5e-4, 0.25, false);
        let (te, info) = eval(&exact, qi, qj, r).unwrap();
        let (tr, _) = eval(&reference, qi, qj, r).unwrap();
        assert_eq!(te.energy, tr.energy, "energies agree");
        // independent evaluation of the weight terms (docs/model.md#forces-and-torques), A = 1: w' = 2c
        // the matrices G_k of the sites (`site` leaves them zero for the closed form)
        let (si, sj) = (exact.full_site(0, qi), exact.full_site(0, qj));
        let rl = r.length();
        let rh = r / rl;
        let (ci, cj) = (si.n.dot(rh), sj.n.dot(rh));
        let (wi, wj) = info.w;
        let (a, b) = info.faces;
        let dp = |x, y| DomainPair::of(x, y);
        use claymd::dlvo::Domain::E;
        let (uab, uae, ueb, uee) = (rad(dp(a, b), info.h), rad(dp(a, E), info.h), rad(dp(E, b), info.h), rad(dp(E, E), info.h));
        let du_dwi = wj * uab + (1.0 - wj) * uae - wj * ueb - (1.0 - wj) * uee;
        let du_dwj = wi * uab - wi * uae + (1.0 - wi) * ueb - (1.0 - wi) * uee;
        let ec = info.eta * info.chi;
        let v = du_dwi * 2.0 * ci * (si.n - ci * rh) + du_dwj * 2.0 * cj * (sj.n - cj * rh);
        // F_ref − F_exact = −ηχV/r² − ηχV/r
        let df = -ec * v / (rl * rl) - ec * v / rl;
        let scale = te.force_i.length().max(te.torque_i.length()).max(te.torque_j.length());
        assert!((tr.force_i - te.force_i - df).length() <= 1e-9 * scale);
        // τ_k,ref − τ_k,exact = (ηχ/r³) V × (G_k κ) + ηχ (∂u/∂w_k) w'(c_k) (n_k × r̂)
        let kappa = si.g.add(&sj.g).inverse_det().0.mul_vec(r);
        for (sk, du, ck, tref, tex) in [(&si, du_dwi, ci, tr.torque_i, te.torque_i), (&sj, du_dwj, cj, tr.torque_j, te.torque_j)] {
            let dt = ec / (rl * rl * rl) * v.cross(sk.g.mul_vec(kappa)) + ec * du * 2.0 * ck * sk.n.cross(rh);
            assert!((tref - tex - dt).length() <= 1e-9 * scale);
        }
        max_dev = max_dev.max((tr.force_i - te.force_i).length() / te.force_i.length());
    }
    assert!(max_dev > 1e-3, "the reference force model differs from −∇U for random orientations");
    // where the weight gradients vanish (coaxial stack, coplanar edges) both models agree
    for r in [DVec3::new(0.0, 0.0, 0.23), DVec3::new(2.03, 0.0, 0.0)] {
        let (a, _) = eval(&exact, Quat::IDENTITY, Quat::IDENTITY, r).unwrap();
        let (b, _) = eval(&reference, Quat::IDENTITY, Quat::IDENTITY, r).unwrap();
        assert!((a.force_i - b.force_i).length() <= 1e-12 * a.force_i.length() && (a.torque_i - b.torque_i).length() <= 1e-12);
    }
}

#[test]
fn exact_model_balances_angular_momentum() {
    let c = clay(preset_params("kaolinite-ph8"));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    for _ in 0..200 {
        let (qi, qj, r) = random_pair(&c, &mut rng, -0.01, 0.25, false);
        let xi = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 10.0;
        let (t, _) = eval(&c, qi, qj, r).unwrap();
        let total = t.torque_i + t.torque_j + xi.cross(t.force_i) + (xi + r).cross(-t.force_i);
        let scale = t.force_i.length() * (xi + r).length() + t.torque_i.length();
        assert!(total.length() <= 1e-11 * scale, "Σ τ + x × F = {total:?}");
    }
}

#[test]
fn energy_is_invariant_under_a_global_rotation() {
    let c = clay(preset_params("kaolinite-ph4"));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(10);
    for _ in 0..100 {
        let (qi, qj, r) = random_pair(&c, &mut rng, -0.01, 0.25, false);
        let g = random_orientation(&mut rng);
        let a = energy(&c, qi, qj, r);
        let b = energy(&c, g * qi, g * qj, g.to_mat() * r);
        assert!((a - b).abs() <= 1e-10 * a.abs(), "{a} vs {b}");
    }
}

fn nve_error(forces: &str, steps: usize) -> f64 {
    // 3×3 columns of 20 platelets, 50 nm apart, velocities at 1e6 K (≈ 0.1 µm/µs): pairs
    // collide through barriers and into primary wells within the run
    let o = vec![format!("interaction.forces={forces}")];
    let mut sim = claymd::bench::clay_dense(3, 20, 1e6, &o).unwrap();
    let (mut lo, mut hi, mut pe) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    for n in 0..=steps {
        if n > 0 {
            sim.step().unwrap();
        }
        let t = sim.thermo();
        let e = t.pe + t.ke_trans + t.ke_rot;
        lo = lo.min(e);
        hi = hi.max(e);
        pe += t.pe.abs();
    }
    (hi - lo) / (pe / (steps + 1) as f64)
}

#[test]
fn nve_with_the_clay_potential_conserves_energy() {
    let exact = nve_error("exact", 10_000);
    let reference = nve_error("reference", 10_000);
    eprintln!("NVE, 10,000 steps of 1e-5 µs: (max E − min E)/mean|pe| = {exact:e} (exact forces), {reference:e} (reference forces)");
    assert!(exact <= 1e-4, "exact forces: energy error {exact:e}");
}

#[test]
fn association_weights_classify_face_face_edge_face_and_edge_edge() {
    let c = clay(preset_params("kaolinite-ph8"));
    let id = Quat::IDENTITY;
    let edge = Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2);
    let assoc = |qj: Quat, r: DVec3| c.pair(0, 0, &c.site(0, id), &c.site(0, qj), r).map(|t| t.assoc);
    // h = 10 nm ≤ h_assoc = 20 nm
    assert_eq!(assoc(id, DVec3::new(0.0, 0.0, 0.21)), Some([1.0, 0.0, 0.0]), "face–face stack");
    let t = assoc(edge, DVec3::new(0.0, 0.0, 1.421267040355189 + 0.01)).unwrap();
    assert!((t[1] - 1.0).abs() < 1e-15 && t[0] < 1e-30 && t[2] < 1e-30, "edge–face T: {t:?}");
    assert_eq!(assoc(id, DVec3::new(2.01, 0.0, 0.0)), Some([0.0, 0.0, 1.0]), "coplanar edges");
    // 30 nm: interacting but not associated
    assert_eq!(assoc(id, DVec3::new(0.0, 0.0, 0.23)), Some([0.0, 0.0, 0.0]));
    // a general pair: the three weights sum to one
    let q = Quat::from_axis_angle(DVec3::new(1.0, 1.0, 0.0).normalize(), 0.7);
    let mut h = 0.0;
    for _ in 0..60 {
        let s = assoc(q, DVec3::new(0.3, 0.1, 0.5 + h)).unwrap_or([0.0; 3]);
        if s.iter().sum::<f64>() > 0.0 {
            assert!((s.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        }
        h += 0.01;
    }
}
