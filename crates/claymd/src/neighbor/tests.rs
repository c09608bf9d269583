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
