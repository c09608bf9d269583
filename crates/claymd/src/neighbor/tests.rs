use super::*;
use crate::math::Quat;
use crate::system::{Particles, Species};
use proptest::prelude::*;

fn random_system(n: usize, len: DVec3, seed: u64) -> System {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut p = Particles::default();
    for k in 0..n {
        let x = DVec3::new(rng.gen::<f64>() * len.x, rng.gen::<f64>() * len.y, rng.gen::<f64>() * len.z);
        p.push(k as u64 + 1, 0, x, Quat::IDENTITY);
    }
    System {
        particles: p,
        species: vec![Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)],
        domain: Domain::new(DVec3::ZERO, len),
        step: 0,
        time: 0.0,
    }
}

fn brute_force(sys: &System, r_list: f64) -> Vec<(u32, u32)> {
    let x = &sys.particles.x;
    let mut out = Vec::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            if sys.domain.minimum_image(x[j] - x[i]).length() < r_list {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}

fn listed(nl: &NeighborList) -> Vec<(u32, u32)> {
    (0..nl.pairs()).map(|p| (nl.first[p], nl.partner[p])).collect()
}

fn check_transpose(nl: &NeighborList, n: usize) {
    for j in 0..n {
        let r = nl.second_start[j] as usize..nl.second_start[j + 1] as usize;
        let mut last = None;
        for &p in &nl.as_second[r] {
            assert_eq!(nl.partner[p as usize] as usize, j);
            let i = nl.first[p as usize];
            assert!(last.is_none_or(|l| l < i), "transposed index ascending");
            last = Some(i);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn verlet_list_equals_brute_force(
        n in 2usize..400,
        lx in 5.6f64..20.0, ly in 5.6f64..20.0, lz in 5.6f64..20.0,
        seed in any::<u64>(),
        strain in -0.3f64..0.3,
    ) {
        let len = DVec3::new(lx, ly, lz);
        let mut sys = random_system(n, len, seed);
        let mut nl = NeighborList::new(2.5, 0.3);
        prop_assume!(nl.check_box(&sys.domain).is_ok());
        nl.build(&mut sys).unwrap();
        prop_assert_eq!(listed(&nl), brute_force(&sys, 2.8));
        check_transpose(&nl, n);
        // deform the box affinely and rebuild
        let new_len = DVec3::new(lx, ly, (lz * (1.0 + strain)).max(5.6));
        let mut x = sys.particles.x.clone();
        sys.domain.deform(new_len, &mut x);
        sys.particles.x = x;
        nl.build(&mut sys).unwrap();
        prop_assert_eq!(listed(&nl), brute_force(&sys, 2.8));
    }
}

#[test]
fn small_box_of_two_cells_finds_each_pair_once() {
    let mut sys = random_system(60, DVec3::splat(5.7), 7);
    let mut nl = NeighborList::new(2.5, 0.3);
    nl.build(&mut sys).unwrap();
    assert_eq!(listed(&nl), brute_force(&sys, 2.8));
}

#[test]
fn box_below_twice_list_cutoff_is_an_error() {
    let mut sys = random_system(10, DVec3::new(20.0, 20.0, 5.0), 1);
    let mut nl = NeighborList::new(2.5, 0.3);
    let e = nl.build(&mut sys).unwrap_err().to_string();
    assert!(e.contains("Lz = 5 µm is below 2 × (cut-off + skin) = 5.6"), "{e}");
}

#[test]
fn rebuild_rule_triggers_at_half_skin_and_on_box_change() {
    let mut sys = random_system(50, DVec3::splat(12.0), 3);
    let mut nl = NeighborList::new(2.5, 0.3);
    nl.build(&mut sys).unwrap();
    assert!(!nl.needs_rebuild(&sys));
    sys.particles.x[5].x += 0.149;
    assert!(!nl.needs_rebuild(&sys));
    sys.particles.x[5].x += 0.002;
    assert!(nl.needs_rebuild(&sys));
    sys.particles.x[5].x -= 0.151;
    let mut x = sys.particles.x.clone();
    sys.domain.deform(DVec3::new(12.0, 12.0, 12.0 * (1.0 - 0.3 / 2.8 - 1e-3)), &mut x);
    sys.particles.x = x;
    assert!(nl.needs_rebuild(&sys), "a box strain of skin/r_list triggers a rebuild");
}

/// Platelets (semi-axes 1, 1, 0.1 µm) at random positions and orientations.
fn random_platelets(n: usize, len: DVec3, seed: u64) -> System {
    use rand::{Rng, SeedableRng};
    let mut sys = random_system(n, len, seed);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x9e37);
    for q in sys.particles.q.iter_mut() {
        let axis = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5);
        *q = Quat::from_axis_angle(axis.normalize(), rng.gen::<f64>() * std::f64::consts::PI);
    }
    sys
}

/// Pairs whose Berne–Pechukas or (with `exact`) exact gap is ≤ h_c and whose centre distance
/// is < r_c.
fn interacting(sys: &System, r_c: f64, h_c: f64, exact: bool) -> Vec<(u32, u32)> {
    use crate::interaction::geometry::{exact_gap, BpGeometry};
    use crate::math::Sym3;
    let p = &sys.particles;
    let g = |k: usize| Sym3::rotate_diag(&p.q[k].to_mat(), sys.species[0].radii * sys.species[0].radii);
    let mut out = Vec::new();
    for i in 0..sys.len() {
        for j in i + 1..sys.len() {
            let r = sys.domain.minimum_image(p.x[j] - p.x[i]);
            if r.length() >= r_c {
                continue;
            }
            let (gi, gj) = (g(i), g(j));
            let bp = BpGeometry::new(&gi, &gj, r).gap();
            if bp <= h_c || (exact && exact_gap(&gi, &gj, r, r.normalize()).d <= h_c) {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    /// The gap-aware list misses no pair that comes within the gap cut-off (Berne–Pechukas or
    /// exact) while every body moves and turns up to the rebuild rule's limits.
    #[test]
    fn gap_aware_list_keeps_every_pair_that_can_interact_before_the_next_rebuild(
        n in 20usize..300,
        l in 7.0f64..14.0,
        seed in any::<u64>(),
        move_frac in 0.5f64..1.0,
        turn_frac in 0.5f64..1.0,
        berne_pechukas in any::<bool>(),
    ) {
        use rand::{Rng, SeedableRng};
        let (r_c, skin, h_c) = (2.25, 0.1, 0.25);
        let mut sys = random_platelets(n, DVec3::splat(l), seed);
        // with the Berne–Pechukas bound the list answers for that gap only
        let mut nl = NeighborList::new(r_c, skin).with_gap_filter(Some(h_c)).with_berne_pechukas_gap(berne_pechukas);
        nl.build(&mut sys).unwrap();
        let kept = listed(&nl);
        check_transpose(&nl, n);
        // every listed pair is within r_list; the filter only removes pairs
        let centre = brute_force(&sys, r_c + skin);
        prop_assert!(kept.iter().all(|p| centre.binary_search(p).is_ok()));
        // move every body by up to skin/2 and turn it until its rim has moved up to skin/2
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed.wrapping_add(1));
        let unit = |rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
            DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5).normalize()
        };
        for k in 0..n {
            sys.particles.x[k] += unit(&mut rng) * (0.5 * skin * move_frac * 0.999);
            // 2 a sin(θ/2) = skin/2 · frac with a = 1
            let theta = 2.0 * (0.25 * skin * turn_frac * 0.999).asin();
            sys.particles.q[k] = (Quat::from_axis_angle(unit(&mut rng), theta) * sys.particles.q[k]).normalize();
        }
        prop_assert!(!nl.needs_rebuild(&sys));
        for pair in interacting(&sys, r_c, h_c, !berne_pechukas) {
            prop_assert!(kept.binary_search(&pair).is_ok(), "pair {:?} can interact but is not listed", pair);
        }
    }
}

/// Platelets (semi-axes 1, 1, 0.1 µm) as placed, in a 10 µm box.
fn platelets_in_box(particles: Particles) -> System {
    System {
        particles,
        species: vec![Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)],
        domain: Domain::new(DVec3::ZERO, DVec3::splat(10.0)),
        step: 0,
        time: 0.0,
    }
}

#[test]
fn gap_aware_list_leaves_out_far_pairs_of_a_stack_and_rebuilds_on_rotation() {
    // a column of 12 parallel platelets 0.25 µm apart: the plain list holds every pair within
    // 2.35 µm, the gap-aware list only those that can come within h_c = 0.25 µm
    let mut p = Particles::default();
    for k in 0..12 {
        p.push(k + 1, 0, DVec3::new(5.0, 5.0, 1.0 + 0.25 * k as f64), Quat::IDENTITY);
    }
    let mut sys = platelets_in_box(p);
    let mut plain = NeighborList::new(2.25, 0.1);
    plain.build(&mut sys).unwrap();
    let mut gap = NeighborList::new(2.25, 0.1).with_gap_filter(Some(0.25));
    gap.build(&mut sys).unwrap();
    assert_eq!(plain.pairs(), brute_force(&sys, 2.35).len());
    // kept: separations 0.25, 0.5, 0.75 (r₀ − δ ≤ …); left out: 1.0 µm and beyond
    let seps: Vec<f64> = listed(&gap).iter().map(|&(i, j)| 0.25 * (j - i) as f64).collect();
    assert!(seps.iter().all(|&s| s <= 0.75 + 1e-12) && seps.contains(&0.75), "{seps:?}");
    assert!(gap.pairs() < plain.pairs() / 2, "{} of {}", gap.pairs(), plain.pairs());
    // turning one platelet until its rim has moved skin/2 triggers a rebuild, just less does not
    let turn = |frac: f64| Quat::from_axis_angle(DVec3::X, 2.0 * (0.25 * 0.1 * frac).asin());
    sys.particles.q[3] = turn(0.999);
    assert!(!gap.needs_rebuild(&sys) && !plain.needs_rebuild(&sys));
    sys.particles.q[3] = turn(1.001);
    assert!(gap.needs_rebuild(&sys), "rotation counts for the gap-aware list");
    assert!(!plain.needs_rebuild(&sys), "the plain list does not watch rotations");
}

/// The Berne–Pechukas bound of the gap filter: over random pairs of oblate platelets (two
/// sizes) and every kind of allowed motion (translations of the pair vector up to the skin,
/// most of them across it, which turns r̂ most; turns of each body up to the rotation rule's
/// limit, most of them tilting its normal), σ₁₂ never exceeds the bound.
#[test]
fn berne_pechukas_bound_holds_over_every_allowed_motion() {
    use crate::interaction::geometry::BpGeometry;
    use crate::math::Sym3;
    use rand::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    let unit = |rng: &mut rand_xoshiro::Xoshiro256PlusPlus| loop {
        let v = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5);
        if v.length() > 0.05 && v.length() < 0.5 {
            return v.normalize();
        }
    };
    let (delta, w) = (0.1, 0.05);
    let shapes = [DVec3::new(1.0, 1.0, 0.1), DVec3::new(0.6, 0.6, 0.15)];
    let (mut tight, mut samples) = (0.0f64, 0u32);
    for case in 0..3000 {
        let (ri, rj) = (shapes[0], shapes[case % 2]);
        let (qi, qj) =
            (Quat::from_axis_angle(unit(&mut rng), rng.gen::<f64>() * 3.2), Quat::from_axis_angle(unit(&mut rng), rng.gen::<f64>() * 3.2));
        // near-parallel pairs half of the time (stacks), with small tilts
        let qj = if case % 4 < 2 { (Quat::from_axis_angle(unit(&mut rng), 0.1 * rng.gen::<f64>()) * qi).normalize() } else { qj };
        let r0 = 0.15 + 2.3 * rng.gen::<f64>();
        let d = r0 * unit(&mut rng);
        // the largest turn θ of each body, from the rotation rule 2 a sin(θ/2) = w
        let body = |r: DVec3, q: Quat| {
            let theta = 2.0 * (w / (2.0 * r.max_element())).asin();
            (Axial { n: q.to_mat() * DVec3::Z, a2: r.x * r.x, d: r.z * r.z - r.x * r.x, turn: (theta.cos(), theta.sin()) }, theta)
        };
        let ((bi, ti), (bj, tj)) = (body(ri, qi), body(rj, qj));
        if delta >= r0 {
            continue;
        }
        let bound = sigma_bound(d, r0, delta, &bi, &bj);
        for m in 0..40 {
            // the pair vector moved by up to delta (across r̂ for most samples)
            let dir = unit(&mut rng);
            let across = (dir - dir.dot(d) / (r0 * r0) * d).normalize_or_zero();
            let step = if m % 4 == 0 { dir * delta * rng.gen::<f64>() } else { across * delta };
            let turn = |q: Quat, n: DVec3, theta: f64, rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
                // about an axis across the normal (tilts it by θ) or any axis
                let a = unit(rng);
                let axis = if m % 3 == 0 { a } else { (a - a.dot(n) * n).normalize_or_zero() };
                let axis = if axis == DVec3::ZERO { a } else { axis };
                let t = if m % 5 == 0 { theta * rng.gen::<f64>() } else { theta * 0.999_999 };
                (Quat::from_axis_angle(axis, t) * q).normalize()
            };
            let (qi2, qj2) = (turn(qi, bi.n, ti, &mut rng), turn(qj, bj.n, tj, &mut rng));
            let r = d + step;
            let (gi, gj) = (Sym3::rotate_diag(&qi2.to_mat(), ri * ri), Sym3::rotate_diag(&qj2.to_mat(), rj * rj));
            let g = BpGeometry::new(&gi, &gj, r);
            let sigma = g.r - g.gap();
            assert!(sigma <= bound, "case {case}, motion {m}: σ = {sigma} above the bound {bound}");
            tight = tight.max(sigma / bound);
            samples += 1;
        }
    }
    assert!(samples > 100_000);
    // the bound is not vacuous: some motions come within 2 % of it
    assert!(tight > 0.98, "largest σ / bound {tight}");
}

#[test]
fn berne_pechukas_bound_leaves_out_the_far_pairs_of_stacks_and_of_side_by_side_platelets() {
    // a column of 12 parallel platelets 0.25 µm apart beside a second column 2.05 µm away,
    // shifted by half a spacing (the benchmark's columns)
    let mut p = Particles::default();
    for k in 0..12 {
        p.push(k + 1, 0, DVec3::new(5.0, 5.0, 1.0 + 0.25 * k as f64), Quat::IDENTITY);
        p.push(k + 13, 0, DVec3::new(7.05, 5.0, 1.125 + 0.25 * k as f64), Quat::IDENTITY);
    }
    let mut sys = platelets_in_box(p);
    let mut support = NeighborList::new(2.25, 0.1).with_gap_filter(Some(0.25));
    support.build(&mut sys).unwrap();
    let mut bp = NeighborList::new(2.25, 0.1).with_gap_filter(Some(0.25)).with_berne_pechukas_gap(true);
    bp.build(&mut sys).unwrap();
    let x = &sys.particles.x;
    let seps = |nl: &NeighborList| -> Vec<(f64, f64)> {
        listed(nl)
            .iter()
            .map(|&(i, j)| {
                let d = x[j as usize] - x[i as usize];
                ((d.x * d.x + d.y * d.y).sqrt(), d.z.abs())
            })
            .collect()
    };
    let near = |v: f64, t: f64| (v - t).abs() < 1e-9;
    // in a column: 0.25 and 0.5 µm kept, 0.75 µm left out (the support bound keeps it)
    let (s_bp, s_support) = (seps(&bp), seps(&support));
    assert!(s_support.iter().any(|&(l, z)| near(l, 0.0) && near(z, 0.75)));
    assert!(s_bp.iter().any(|&(l, z)| near(l, 0.0) && near(z, 0.5)));
    assert!(!s_bp.iter().any(|&(l, z)| near(l, 0.0) && z > 0.5 + 1e-9), "{s_bp:?}");
    // side by side: offsets 0.125 µm kept, 0.375 µm and beyond left out
    assert!(s_bp.iter().any(|&(l, z)| near(l, 2.05) && near(z, 0.125)));
    assert!(!s_bp.iter().any(|&(l, z)| near(l, 2.05) && z > 0.125 + 1e-9), "{s_bp:?}");
    assert!(s_support.iter().any(|&(l, z)| near(l, 2.05) && near(z, 0.375)));
    assert!(bp.pairs() < support.pairs() / 2, "{} of {}", bp.pairs(), support.pairs());
}
