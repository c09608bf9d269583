//! Barrier crossing against load (docs/model.md#quasi-static-loading): a column of coaxial pH 8
//! platelets, every face–face contact Si against Af, loaded one-dimensionally. The load per
//! contact is F = σ_zz L_x L_y. Below the barrier's largest force −dU/dh, every method must
//! leave the contacts outside the barrier. Above it they must cross into the primary well.
//! Either way every method must end in the same place.

use claymd::analysis::potential_survey::{approach, gaps, model_point, Arrangement, Faces, Variant};
use claymd::math::DVec3;
use claymd::protocol::StopReason;
use std::sync::atomic::AtomicBool;

const N: usize = 24;
const WIDTH: f64 = 4.8; // µm: periodic images 2.8 µm apart sideways, beyond the cut-off
const GAP0: f64 = 0.03; // µm

/// The barrier of the coaxial Af-Si contact at pH 8 under the preset: (largest force beyond it
/// in nN, its gap in µm), from the approach of `claymd check-potential`.
fn barrier() -> (f64, f64) {
    let p = claymd::config::clay_potential(&preset_config(), &[claymd::system::Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)])
        .unwrap()
        .params()
        .clone();
    let h = gaps(0.5e-9, 60e-9, 2000);
    let v = Variant::ALL[0];
    let u: Vec<f64> =
        h.iter().map(|&x| model_point(&p, v, DVec3::new(1.0, 1.0, 0.1), Arrangement::Offset(0.0), Faces::AfSi, x * 1e6).energy_j).collect();
    let a = approach(&h, &u);
    (a.f_max * 1e9, a.h_at_max * 1e6)
}

fn preset_config() -> claymd::config::LoadedConfig {
    preset_config_of("kaolinite-ph8")
}

fn preset_config_of(preset: &str) -> claymd::config::LoadedConfig {
    claymd::config::LoadedConfig::from_str(
        &format!("[system.lattice]\nn = [3, 3, 3]\nspacing = 2.05\n[interaction]\nkind = \"clay\"\npreset = \"{preset}\"\n"),
        "<t>",
        std::path::Path::new("."),
        "t",
        &[],
    )
    .unwrap()
}

/// Load the column to σ_zz = `force_nn`/(L_x L_y) by `relax`; the gaps of its N contacts at
/// the end (µm), and whether the target converged.
fn loaded_gaps(relax: &str, force_nn: f64, tag: &str) -> (Vec<f64>, bool) {
    loaded_gaps_at("kaolinite-ph8", relax, force_nn, tag)
}

/// The same with the preset `preset`.
fn loaded_gaps_at(preset: &str, relax: &str, force_nn: f64, tag: &str) -> (Vec<f64>, bool) {
    let dir = std::env::temp_dir().join(format!("claymd-barrier-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let lz = N as f64 * (0.2 + GAP0);
    let mut data =
        format!("column\n\n{N} atoms\n{N} ellipsoids\n1 atom types\n\n0 {WIDTH} xlo xhi\n0 {WIDTH} ylo yhi\n0 {lz} zlo zhi\n\nAtoms\n\n");
    for k in 0..N {
        data += &format!("{} 1 1 2.6 {} {} {}\n", k + 1, WIDTH / 2.0, WIDTH / 2.0, (k as f64 + 0.5) * (0.2 + GAP0));
    }
    data += "\nEllipsoids\n\n";
    for k in 0..N {
        data += &format!("{} 2 2 0.2 1 0 0 0\n", k + 1);
    }
    std::fs::write(dir.join("column.data"), data).unwrap();
    let sigma = force_nn / (WIDTH * WIDTH); // kPa: 1 nN/µm² = 1 kPa
    let method = match relax {
        // damped dynamics: the Stokes drag of the built-in default, the servo 100× faster than
        // the default's (J ≤ 0.1), so that inertia has every chance to carry a contact over
        "dynamics" => "relax = \"dynamics\"\nwindow = 2000\nmax_steps = 8000000\n".to_string(),
        other => format!("relax = \"{other}\"\nmax_steps = 400000\n"),
    };
    let cfg = format!(
        "[system]\ndata = \"column.data\"\n[interaction]\nkind = \"clay\"\npreset = \"{preset}\"\n[integrator]\ntimestep = 0.00002\n\
         [thermostat]\nkind = \"langevin\"\nrandom = false\ndamp_trans = 0.08\ndamp_rot = 0.024\n[neighbor]\nskin = 0.1\n\
         [control]\nmode = \"none\"\ntarget_kpa = 1.0\ninertial_number = 0.1\nviscous_number = 0.1\n[fire]\ndt_max = 1000.0\n\
         [[stage]]\nkind = \"prepare\"\n[[stage]]\nkind = \"oedometer\"\ntargets_kpa = [{sigma}]\ntolerance = 0.001\n{method}\
         [output]\nthermo_every = 100000\ncheckpoint_every = 0\n"
    );
    let lc = claymd::config::LoadedConfig::from_str(&cfg, "<barrier>", &dir, "barrier", &[]).unwrap();
    let prov = claymd::io::provenance::Provenance::default();
    let mut d = lc.start(&dir.join("out"), false, &prov).unwrap();
    let s = d.run(&AtomicBool::new(false), &mut |_, _| {}).unwrap();
    let sys = d.sim().system();
    let mut z: Vec<f64> = sys.particles.x.iter().map(|x| x.z.rem_euclid(sys.domain.len.z)).collect();
    z.sort_by(f64::total_cmp);
    let lz = sys.domain.len.z;
    let gaps = (0..N).map(|k| (if k + 1 < N { z[k + 1] - z[k] } else { z[0] + lz - z[k] }) - 0.2).collect();
    let _ = std::fs::remove_dir_all(&dir);
    (gaps, s.reason == StopReason::Completed)
}

#[test]
fn no_method_pushes_a_contact_through_a_barrier_its_load_cannot_cross() {
    let (f_b, h_b) = barrier();
    eprintln!("coaxial Af-Si, pH 8: barrier at {:.2} nm, largest force beyond it {f_b:.2} nN", h_b * 1e3);
    assert!(f_b > 10.0 && h_b > 0.001, "a barrier ({f_b} nN at {h_b} µm)");
    let mut ends = Vec::new();
    for relax in ["fire-box", "fire", "dynamics"] {
        for (factor, outside) in [(0.7, true), (1.3, false)] {
            let (g, converged) = loaded_gaps(relax, factor * f_b, &format!("{relax}-{factor}"));
            let (lo, hi) = g.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
            eprintln!("{relax}, load {factor} × barrier force: gaps {:.3}–{:.3} nm, converged {converged}", lo * 1e3, hi * 1e3);
            assert!(converged, "{relax}: the target is reached");
            if outside {
                assert!(lo > h_b, "{relax}: a contact crossed the barrier at {:.3} nm under {factor} × its force", lo * 1e3);
            } else {
                assert!(hi < h_b, "{relax}: a contact stayed outside the barrier under {factor} × its force ({:.3} nm)", hi * 1e3);
            }
            ends.push((relax, factor, lo, hi));
        }
    }
    // every method ends in the same place: the same gaps to 0.05 nm (the stress tolerance of
    // 0.1 % allows ≈ 0.01 nm on the barrier's outer flank)
    for (relax, factor, lo, hi) in &ends {
        let (_, _, lo0, hi0) = ends.iter().find(|e| e.1 == *factor).unwrap();
        assert!((lo - lo0).abs() < 5e-5 && (hi - hi0).abs() < 5e-5, "{relax} at {factor}: {lo}–{hi} vs {lo0}–{hi0}");
    }
}

#[test]
fn an_attracting_column_falls_into_its_wells_the_same_way_under_every_method() {
    // pH 4: Si against Af attracts at every gap, so under a load (20 nN, below the pH 8
    // barrier force) the contacts close from 30 nm into their primary wells by every method,
    // to the same gap
    let mut ends = Vec::new();
    for relax in ["fire-box", "fire", "dynamics"] {
        let (g, converged) = loaded_gaps_at("kaolinite-ph4", relax, 20.0, &format!("ph4-{relax}"));
        let (lo, hi) = g.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        eprintln!("pH 4, {relax}, load 20 nN: gaps {:.3}–{:.3} nm, converged {converged}", lo * 1e3, hi * 1e3);
        assert!(converged, "{relax}: the target is reached");
        assert!(hi < 0.001, "{relax}: every contact in its well ({:.3} nm)", hi * 1e3);
        ends.push((lo, hi));
    }
    for (lo, hi) in &ends {
        assert!((lo - ends[0].0).abs() < 5e-5 && (hi - ends[0].1).abs() < 5e-5, "{lo}–{hi} vs {:?}", ends[0]);
    }
}

/// Two coaxial pH 8 columns, one contact 10.5 nm apart (outside the barrier at ≈ 4.9 nm), one
/// 1.5 nm apart (inside it): the census of `analysis::microfabric` counts both as face–face
/// pairs with a barrier, one inside, in the fine bins of both gaps; its barrier is the
/// survey's. At pH 4 the coaxial Si–Af pair has no barrier to be inside.
#[test]
fn the_barrier_census_puts_each_contact_on_its_side_of_the_barrier() {
    use claymd::analysis::microfabric::measure;
    use claymd::math::Quat;
    use claymd::system::{Domain, Particles, Species, System};
    let species = Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6);
    let pot = claymd::config::clay_potential(&preset_config(), std::slice::from_ref(&species)).unwrap();
    let mut p = Particles::default();
    for (k, (x, gap)) in [(4.0, 0.0015), (10.0, 0.0105), (16.0, 0.0155)].into_iter().enumerate() {
        p.push(2 * k as u64 + 1, 0, DVec3::new(x, 5.0, 5.0), Quat::IDENTITY);
        p.push(2 * k as u64 + 2, 0, DVec3::new(x, 5.0, 5.2 + gap), Quat::IDENTITY);
    }
    let sys =
        System { particles: p, species: vec![species.clone()], domain: Domain::new(DVec3::ZERO, DVec3::splat(24.0)), step: 0, time: 0.0 };
    let nl = claymd::neighbor::NeighborList::centre_pairs(&sys, 2.35);
    let m = measure(&sys, &nl, 0.02, Some(&pot));
    assert_eq!((m.barrier, m.inside), ([3, 0, 0], [1, 0, 0]), "{m:?}");
    for (name, h) in [("exact", &m.gaps), ("model", &m.gaps_model)] {
        let full: Vec<usize> = (0..h.len()).filter(|&k| h[k] != [0; 3]).collect();
        assert_eq!(full, vec![1, 10, 15], "{name} gap: the 1.5, 10.5 and 15.5 nm contacts: {h:?}");
        assert!(full.iter().all(|&k| h[k] == [1, 0, 0]), "{name}: {h:?}");
    }
    // nearest face–face gaps 1.5, 1.5, 10.5, 10.5, 15.5, 15.5 nm: the nearest-rank median is 10.5
    assert!((m.ff_nearest_p50 - 0.0105).abs() < 1e-9, "{}", m.ff_nearest_p50);
    let coaxial = |pot: &claymd::interaction::clay::Clay, gap: f64| {
        let s = pot.full_site(0, Quat::IDENTITY);
        pot.evaluate(0, 0, &s, &s, DVec3::new(0.0, 0.0, 0.2 + gap), f64::INFINITY).unwrap().1
    };
    let (_, h_survey) = barrier();
    let hb = pot.barrier_gap(&coaxial(&pot, 0.01), pot.gap_cutoff(0, 0)).expect("pH 8 faces have a barrier");
    assert!((hb / h_survey - 1.0).abs() < 0.03, "census {hb} µm, survey {h_survey} µm");
    let pot4 = claymd::config::clay_potential(&preset_config_of("kaolinite-ph4"), &[species]).unwrap();
    let none = pot4.barrier_gap(&coaxial(&pot4, 0.01), pot4.gap_cutoff(0, 0));
    assert_eq!(none, None, "pH 4 Si–Af faces attract into contact");
}
