//! Gay-Berne pair physics: LAMMPS test vectors, forces = −∇U, Newton's third law, angular
//! momentum balance, rotational invariance and the sphere (Lennard-Jones) limit.

use claymd::interaction::gay_berne::{GayBerne, GbPairCoeff, GbType};
use claymd::interaction::{PairInteraction, PairTerms};
use claymd::math::{random_orientation, DVec3, Quat};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::collections::HashMap;

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/lammps").join(name)
}

fn gb_one_type(gamma: f64, upsilon: f64, mu: f64, cut: f64, eps: f64, sigma: f64, radii: DVec3, wells: DVec3) -> GayBerne {
    GayBerne::new(gamma, upsilon, mu, cut, &[GbType { radii, wells }], vec![GbPairCoeff { epsilon: eps, sigma }]).unwrap()
}

fn eval(gb: &GayBerne, qi: Quat, qj: Quat, r: DVec3) -> PairTerms {
    let si = gb.site(0, qi);
    let sj = gb.site(0, qj);
    gb.evaluate(0, 0, &si, &sj, r)
}

fn v3(row: &HashMap<String, f64>, a: &str, b: &str, c: &str) -> DVec3 {
    DVec3::new(row[a], row[b], row[c])
}

#[test]
fn energies_forces_torques_match_lammps_test_vectors() {
    let mut rdr = csv::Reader::from_path(data("gayberne_pairs.csv")).unwrap();
    let headers = rdr.headers().unwrap().clone();
    let mut n = 0;
    let mut worst = 0.0f64;
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let row: HashMap<String, f64> =
            headers.iter().zip(rec.iter()).filter_map(|(h, v)| v.parse::<f64>().ok().map(|x| (h.to_string(), x))).collect();
        let label = format!("{} / {}", &rec[0], &rec[1]);
        let radii = 0.5 * v3(&row, "diam_a", "diam_b", "diam_c");
        let gb = gb_one_type(
            row["gamma"],
            row["upsilon"],
            row["mu"],
            row["cutoff"],
            row["epsilon"],
            row["sigma"],
            radii,
            v3(&row, "eps_a", "eps_b", "eps_c"),
        );
        let qi = Quat::new(row["qwi"], row["qxi"], row["qyi"], row["qzi"]);
        let qj = Quat::new(row["qwj"], row["qxj"], row["qyj"], row["qzj"]);
        let r = v3(&row, "xj", "yj", "zj") - v3(&row, "xi", "yi", "zi");
        let t = eval(&gb, qi, qj, r);
        let fi = v3(&row, "fxi", "fyi", "fzi");
        let fj = v3(&row, "fxj", "fyj", "fzj");
        let ti = v3(&row, "txi", "tyi", "tzi");
        let tj = v3(&row, "txj", "tyj", "tzj");
        // relative to the pair's largest force or torque magnitude
        let scale = fi.length().max(ti.length()).max(tj.length());
        let rel_e = (t.energy - row["energy"]).abs() / row["energy"].abs();
        let rel = [(t.force_i - fi).length(), (-t.force_i - fj).length(), (t.torque_i - ti).length(), (t.torque_j - tj).length()]
            .into_iter()
            .fold(0.0f64, f64::max)
            / scale;
        assert!(rel_e <= 1e-9, "{label}: energy {} vs LAMMPS {} (rel {rel_e:e})", t.energy, row["energy"]);
        assert!(
            rel <= 1e-9,
            "{label}: force/torque rel error {rel:e}\n  F {:?} vs {fi:?}\n  Ti {:?} vs {ti:?}\n  Tj {:?} vs {tj:?}",
            t.force_i,
            t.torque_i,
            t.torque_j
        );
        worst = worst.max(rel).max(rel_e);
        n += 1;
    }
    assert_eq!(n, 78, "all 78 LAMMPS pairs compared");
    eprintln!("worst relative deviation from LAMMPS over 78 pairs: {worst:e}");
}

/// A random pair at a gap where the potential is smooth and sizeable.
fn random_pair(gb: &GayBerne, rng: &mut Xoshiro256PlusPlus) -> (Quat, Quat, DVec3) {
    loop {
        let qi = random_orientation(rng);
        let qj = random_orientation(rng);
        let dir = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize();
        let si = gb.full_site(0, qi);
        let sj = gb.full_site(0, qj);
        let dist = 0.3 + 2.0 * rng.gen::<f64>();
        let r = dir * dist;
        let h = claymd::interaction::gay_berne::bp_gap(&si.g, &sj.g, r);
        if h > 0.02 && h < 0.4 && dist < gb.cutoff() {
            return (qi, qj, r);
        }
    }
}

fn rotate(q: Quat, theta: DVec3) -> Quat {
    let a = theta.length();
    if a == 0.0 {
        q
    } else {
        Quat::from_axis_angle(theta / a, a) * q
    }
}

fn check_gradient(gb: &GayBerne, cases: usize, seed: u64) -> f64 {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut worst = 0.0f64;
    for _ in 0..cases {
        let (qi, qj, r) = random_pair(gb, &mut rng);
        let t = eval(gb, qi, qj, r);
        let d = 1e-7;
        let mut fd_f = DVec3::ZERO;
        let mut fd_ti = DVec3::ZERO;
        let mut fd_tj = DVec3::ZERO;
        for k in 0..3 {
            let e = DVec3::AXES[k] * d;
            // moving x_i by +e changes r by −e: F_i = −∂U/∂x_i
            let up = eval(gb, qi, qj, r - e).energy;
            let dn = eval(gb, qi, qj, r + e).energy;
            fd_f[k] = -(up - dn) / (2.0 * d);
            fd_ti[k] = -(eval(gb, rotate(qi, e), qj, r).energy - eval(gb, rotate(qi, -e), qj, r).energy) / (2.0 * d);
            fd_tj[k] = -(eval(gb, qi, rotate(qj, e), r).energy - eval(gb, qi, rotate(qj, -e), r).energy) / (2.0 * d);
        }
        let scale = t.force_i.length().max(t.torque_i.length()).max(t.torque_j.length());
        let rel =
            [(t.force_i - fd_f).length(), (t.torque_i - fd_ti).length(), (t.torque_j - fd_tj).length()].into_iter().fold(0.0f64, f64::max)
                / scale;
        assert!(
            rel <= 1e-6,
            "finite differences disagree: rel {rel:e}\n F {:?} fd {fd_f:?}\n Ti {:?} fd {fd_ti:?}\n Tj {:?} fd {fd_tj:?}",
            t.force_i,
            t.torque_i,
            t.torque_j
        );
        worst = worst.max(rel);
    }
    worst
}

#[test]
fn forces_and_torques_are_minus_gradient_of_energy_for_discs() {
    let gb = gb_one_type(1.0, 1.0, 1.0, 2.5, 1.0, 0.2, DVec3::new(1.0, 1.0, 0.1), DVec3::new(0.2, 0.2, 1.0));
    check_gradient(&gb, 200, 1);
    let gb = gb_one_type(1.2, 2.0, 1.7, 3.0, 1.3, 0.25, DVec3::new(1.0, 1.0, 0.1), DVec3::new(0.3, 0.3, 1.5));
    check_gradient(&gb, 200, 2);
}

#[test]
fn forces_and_torques_are_minus_gradient_of_energy_for_triaxial_ellipsoids() {
    let gb = gb_one_type(1.0, 1.5, 2.0, 3.0, 1.0, 0.2, DVec3::new(1.0, 0.6, 0.1), DVec3::new(0.4, 0.7, 1.2));
    check_gradient(&gb, 300, 3);
}

#[test]
fn newton_third_law_and_angular_momentum_balance() {
    let gb = gb_one_type(1.0, 1.5, 2.0, 3.0, 1.0, 0.2, DVec3::new(1.0, 0.6, 0.1), DVec3::new(0.4, 0.7, 1.2));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    for _ in 0..200 {
        let (qi, qj, r) = random_pair(&gb, &mut rng);
        let xi = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 10.0;
        let xj = xi + r;
        let t = eval(&gb, qi, qj, r);
        let fj = -t.force_i;
        // total torque about the origin: Σ τ + x × F = 0
        let total = t.torque_i + t.torque_j + xi.cross(t.force_i) + xj.cross(fj);
        let scale = t.force_i.length() * xj.length() + t.torque_i.length();
        assert!(total.length() <= 1e-12 * scale, "angular momentum balance {total:?} (scale {scale})");
    }
}

#[test]
fn energy_is_invariant_under_a_global_rotation() {
    let gb = gb_one_type(1.0, 1.5, 2.0, 3.0, 1.0, 0.2, DVec3::new(1.0, 0.6, 0.1), DVec3::new(0.4, 0.7, 1.2));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    for _ in 0..100 {
        let (qi, qj, r) = random_pair(&gb, &mut rng);
        let g = random_orientation(&mut rng);
        let a = eval(&gb, qi, qj, r);
        let b = eval(&gb, g * qi, g * qj, g.to_mat() * r);
        assert!((a.energy - b.energy).abs() <= 1e-11 * a.energy.abs(), "{} vs {}", a.energy, b.energy);
        // and forces/torques rotate with it
        let rf = g.to_mat() * a.force_i;
        assert!((rf - b.force_i).length() <= 1e-9 * a.force_i.length());
    }
}

/// Gay-Berne spheres of radius 0.5 (γ = 1, unit wells, cut-off 3): the Lennard-Jones limit,
/// by the general ellipsoid formula.
fn spheres(upsilon: f64, mu: f64, eps: f64, sigma: f64) -> GayBerne {
    GayBerne::new_general(
        1.0,
        upsilon,
        mu,
        3.0,
        &[GbType { radii: DVec3::splat(0.5), wells: DVec3::ONE }],
        vec![GbPairCoeff { epsilon: eps, sigma }],
    )
}

#[test]
fn sphere_limit_is_lennard_jones() {
    // a = b = c = 0.5, ε_a = ε_b = ε_c = 1, γ = 1, σ = 2a: U = 4ε[(σ/r)¹² − (σ/r)⁶]
    let (eps, sigma) = (0.7, 1.0);
    for &(upsilon, mu) in &[(1.0, 1.0), (2.0, 2.0), (0.0, 1.5)] {
        let gb = spheres(upsilon, mu, eps, sigma);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        for _ in 0..50 {
            let r = 0.9 + 1.5 * rng.gen::<f64>();
            let dir = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize();
            let t = eval(&gb, random_orientation(&mut rng), random_orientation(&mut rng), dir * r);
            let sr6 = (sigma / r).powi(6);
            let lj = 4.0 * eps * (sr6 * sr6 - sr6);
            let lj_f = 24.0 * eps * (2.0 * sr6 * sr6 - sr6) / r; // repulsive positive, along r̂ on j
            assert!((t.energy - lj).abs() <= 1e-12 * lj.abs().max(1e-3), "U {} vs LJ {}", t.energy, lj);
            assert!((-t.force_i - lj_f * dir).length() <= 1e-10 * lj_f.abs().max(1e-3));
            assert!(t.torque_i.length() < 1e-10 && t.torque_j.length() < 1e-10, "no torque on spheres");
        }
    }
}

#[test]
fn spheres_are_rejected_with_a_clear_error() {
    let e = GayBerne::new(
        1.0,
        1.0,
        1.0,
        2.5,
        &[GbType { radii: DVec3::splat(0.5), wells: DVec3::ONE }],
        vec![GbPairCoeff { epsilon: 1.0, sigma: 1.0 }],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("type 1 is a sphere"), "{e}");
}

#[test]
fn pair_stiffness_of_spheres_is_the_lennard_jones_curvature() {
    // the preconditioner's stiffness K_k = Σ_j max(U''(r_kj), 0) (docs/model.md#relaxation):
    // for Gay-Berne spheres U'' = 4ε(156σ¹²/r¹⁴ − 42σ⁶/r⁸); three spheres on a line at
    // 1.0 and 1.1σ (repulsive side, U'' > 0) and a fourth at 1.4σ from the last (U'' < 0:
    // not counted)
    use claymd::system::{Domain, Particles, Species, System};
    let (eps, sigma) = (0.7, 1.0);
    let gb = spheres(1.0, 1.0, eps, sigma);
    let mut p = Particles::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let xs = [5.0, 6.0, 7.1, 8.5];
    for (k, x) in xs.iter().enumerate() {
        p.push(k as u64 + 1, 0, DVec3::new(*x, 5.0, 5.0), random_orientation(&mut rng));
    }
    let sys = System {
        particles: p,
        species: vec![Species::new(DVec3::splat(0.5), 1.0)],
        domain: Domain::new(DVec3::ZERO, DVec3::splat(30.0)),
        step: 0,
        time: 0.0,
    };
    let nl = claymd::neighbor::NeighborList::centre_pairs(&sys, 3.5);
    let curv = |r: f64| 4.0 * eps * (156.0 * sigma.powi(12) / r.powi(14) - 42.0 * sigma.powi(6) / r.powi(8));
    let mut expect = [0.0; 4];
    for i in 0..4 {
        for j in i + 1..4 {
            let r: f64 = xs[j] - xs[i];
            if r < 3.0 && curv(r) > 0.0 {
                expect[i] += curv(r);
                expect[j] += curv(r);
            }
        }
    }
    assert!(curv(1.4) < 0.0 && expect[3] == 0.0, "the last sphere sits on the attractive side");
    let (mut sites, mut pair_k, mut k) = (Vec::new(), Vec::new(), Vec::new());
    claymd::interaction::pair_stiffness(&gb, &sys, &nl, &mut sites, &mut pair_k, &mut k);
    for i in 0..4 {
        assert!((k[i] - expect[i]).abs() <= 1e-6 * expect[0], "particle {i}: K = {} vs {}", k[i], expect[i]);
    }
}

#[test]
fn pair_stiffness_is_the_serial_sum_on_any_number_of_threads() {
    // a dense lattice of randomly turned discs: the parallel per-pair evaluation and per-particle
    // sums give bit for bit the serial loop over the half list (each pair's k_ij added to both
    // members in pair order), on 1, 2 and 3 threads
    use claymd::protocol::prepare::{lattice, Orientation};
    use claymd::system::Species;
    let gb = gb_one_type(1.0, 1.0, 2.0, 4.0, 1.0, 1.0, DVec3::new(1.0, 1.0, 0.34), DVec3::new(1.0, 1.0, 0.2));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut sys = lattice([8, 8, 8], 1.9, Species::new(DVec3::new(2.0, 2.0, 0.68), 1.0), Orientation::Random, &mut rng);
    let mut nl = claymd::neighbor::NeighborList::new(4.0, 0.3);
    nl.build(&mut sys).unwrap();
    let p = &sys.particles;
    let sites: Vec<_> = (0..sys.len()).map(|k| gb.site(p.kind[k], p.q[k])).collect();
    let mut serial = vec![0.0; sys.len()];
    let mut interacting = 0;
    for i in 0..sys.len() {
        for k in nl.start[i] as usize..nl.start[i + 1] as usize {
            let j = nl.partner[k] as usize;
            let r = sys.domain.minimum_image(p.x[j] - p.x[i]);
            let Some(t) = gb.pair(0, 0, &sites[i], &sites[j], r) else { continue };
            interacting += 1;
            let nu = t.contact.map_or(r.normalize(), |c| c.gap_normal());
            let f = |s: f64| gb.pair(0, 0, &sites[i], &sites[j], r + s * 1e-6 * nu).map_or(DVec3::ZERO, |t| t.force_i);
            let kij = nu.dot(f(1.0) - f(-1.0)) / 2e-6;
            if kij > 0.0 {
                serial[i] += kij;
                serial[j] += kij;
            }
        }
    }
    assert!(interacting > 2 * sys.len() && serial.iter().filter(|&&k| k > 0.0).count() > sys.len() / 2, "a dense sample");
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let (mut sites, mut pair_k, mut k) = (Vec::new(), Vec::new(), Vec::new());
        pool.install(|| claymd::interaction::pair_stiffness(&gb, &sys, &nl, &mut sites, &mut pair_k, &mut k));
        assert!(k.iter().zip(&serial).all(|(a, b)| a.to_bits() == b.to_bits()), "{threads} threads");
    }
}
