//! Relaxation by FIRE 2.0 over translations and rotations (docs/model.md#relaxation): a
//! frictionless cluster reaches static equilibrium to 1e-8 of the force and torque scales from
//! several starts to one minimum, a clay stack relaxes (slowly: its soft modes), and with
//! friction the springs are kept, follow the relaxation's displacements and decide the rest state.

use claymd::integrate::fire::{FireParams, Preconditioner};
use claymd::protocol::{RelaxTolerance, Simulation};

/// Platelets in a 20 µm box from LAMMPS data rows (`x y z` and quaternion `w i j k`), with
/// the pH 4 preset (attractive face–face wells) and the given overrides.
fn cluster(rows: &[([f64; 3], [f64; 4])], extra: &[&str]) -> Simulation {
    cluster_with(rows, CLAY, extra)
}

const CLAY: &str = "[interaction]\nkind = \"clay\"\npreset = \"kaolinite-ph4\"\n";
const GB: &str = "[interaction]\nkind = \"gay-berne\"\ngamma = 1.0\nupsilon = 1.0\nmu = 1.0\ncutoff = 2.5\n[[interaction.coeff]]\ntypes = [1, 1]\nepsilon = 1.0\nsigma = 0.2\nwell_i = [0.2, 0.2, 1.0]\nwell_j = [0.2, 0.2, 1.0]\n";

fn cluster_with(rows: &[([f64; 3], [f64; 4])], interaction: &str, extra: &[&str]) -> Simulation {
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("claymd-relax-{}-{call}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = rows.len();
    let mut data = format!("cluster\n\n{n} atoms\n{n} ellipsoids\n1 atom types\n\n0 20 xlo xhi\n0 20 ylo yhi\n0 20 zlo zhi\n\nAtoms\n\n");
    for (k, (x, _)) in rows.iter().enumerate() {
        data += &format!("{} 1 1 2.6 {} {} {}\n", k + 1, x[0], x[1], x[2]);
    }
    data += "\nEllipsoids\n\n";
    for (k, (_, q)) in rows.iter().enumerate() {
        data += &format!("{} 2 2 0.2 {} {} {} {}\n", k + 1, q[0], q[1], q[2], q[3]);
    }
    std::fs::write(dir.join("cluster.data"), data).unwrap();
    let cfg = format!("[system]\ndata = \"cluster.data\"\n{interaction}[integrator]\ntimestep = 0.00002\n[neighbor]\nskin = 0.1\n");
    let o: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    let lc = claymd::config::LoadedConfig::from_str(&cfg, "<test>", &dir, "t", &o).unwrap();
    let (plan, sys) = lc.prepare().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let mut sim = Simulation::new(&plan, sys);
    sim.setup().unwrap();
    sim
}

/// A turn by `a` (rad) about the unit axis `u`.
fn quat(u: [f64; 3], a: f64) -> [f64; 4] {
    let (s, c) = (0.5 * a).sin_cos();
    [c, s * u[0], s * u[1], s * u[2]]
}

/// Three platelets stacked face to face at gaps of ≈ 30–40 nm, offset sideways and tilted.
fn stack() -> Vec<([f64; 3], [f64; 4])> {
    vec![
        ([10.0, 10.0, 10.0], quat([1.0, 0.0, 0.0], 0.0)),
        ([10.25, 9.9, 10.235], quat([0.6, 0.8, 0.0], 0.03)),
        ([9.8, 10.15, 10.47], quat([0.0, 1.0, 0.0], -0.02)),
    ]
}

fn gb_stack(dz: f64) -> Vec<([f64; 3], [f64; 4])> {
    vec![
        ([10.0, 10.0, 10.0], quat([1.0, 0.0, 0.0], 0.0)),
        ([10.25, 9.9, 10.0 + dz], quat([0.6, 0.8, 0.0], 0.03)),
        ([9.8, 10.15, 10.0 + 2.0 * dz], quat([0.0, 1.0, 0.0], -0.02)),
    ]
}

#[test]
fn fire_brings_a_frictionless_cluster_to_rest_with_forces_and_torques_below_1e_8() {
    // three Gay-Berne discs, tilted and offset, from three spacings: one and the same minimum
    // by FIRE with the particles' own masses and with the stiffness preconditioner
    let mut energies = Vec::new();
    for (dz, preconditioner) in [0.22, 0.25, 0.3].into_iter().flat_map(|dz| [(dz, Preconditioner::None), (dz, Preconditioner::Stiffness)]) {
        let mut sim = cluster_with(&gb_stack(dz), GB, &["integrator.timestep=0.0005"]);
        let pe0 = sim.thermo().pe;
        let tol = RelaxTolerance { force_ratio: 1e-8, torque_ratio: 1e-8, max_iterations: 10_000 };
        let out = sim.relax(FireParams { preconditioner, ..FireParams::default() }, tol).unwrap();
        let t = sim.thermo();
        eprintln!("dz {dz}, {preconditioner:?}: pe {pe0:e} → {:.12e}, {out:?}", t.pe);
        assert!(out.converged && !out.stuck, "{out:?}");
        assert!(out.force_ratio <= 1e-8 && out.torque_ratio <= 1e-8);
        // the ratios are recomputed from the particles' forces and torques
        assert_eq!(sim.residual_ratios(), (out.force_ratio, out.torque_ratio));
        assert!(t.pe < pe0, "downhill");
        assert!(t.ke_trans == 0.0 && t.ke_rot == 0.0, "left at rest");
        energies.push(t.pe);
    }
    for e in &energies {
        assert!((e - energies[0]).abs() <= 1e-10 * energies[0].abs(), "different minima: {energies:?}");
    }
}

#[test]
fn fire_relaxes_a_clay_stack_whose_soft_modes_are_slow() {
    // pH 4 face–face wells are stiff (the cores) and the sideways slide soft: FIRE goes down
    // quickly in energy and slowly in the force ratio. With FIRE's own masses the largest
    // step must keep a tilted platelet's rim contact in the stiff core stable in rotation:
    // measured with the curvature-core presets, dt_max = 5 and 6 Δt converge (9.2e4 and
    // 7.8e4 iterations), 8 and 10 Δt restart every ≈ 15 iterations and do not converge in
    // 2e5; the stiffness preconditioner (its masses scaled for ω·dt_max ≤ 1) converges at
    // the default 10 Δt (5.8e4)
    for (preconditioner, dt_max) in [(Preconditioner::None, 6.0), (Preconditioner::Stiffness, 10.0)] {
        let mut sim = cluster(&stack(), &[]);
        let pe0 = sim.thermo().pe;
        let tol = RelaxTolerance { force_ratio: 1e-5, torque_ratio: 1e-5, max_iterations: 100_000 };
        let out = sim.relax(FireParams { preconditioner, dt_max, ..FireParams::default() }, tol).unwrap();
        let t = sim.thermo();
        eprintln!("{preconditioner:?}: pe {pe0:e} → {:e}, {out:?}", t.pe);
        assert!(out.converged, "{out:?}");
        assert!(t.pe < pe0 - 1.0, "into the face–face wells");
    }
}

#[test]
fn with_friction_the_springs_are_kept_and_follow_the_relaxation() {
    let fr = ["friction.mu=0.5", "friction.h_f=0.2"];
    let mut sim = cluster(&stack(), &fr);
    // slide the top platelet for a while: its springs stretch
    sim.system_mut().particles.v[2] = claymd::math::DVec3::new(0.5, -0.3, 0.0);
    for _ in 0..300 {
        sim.step().unwrap();
    }
    let before = sim.contact_records();
    assert!(!before.is_empty() && before.iter().any(|c| c.xi.length() > 0.0), "stretched springs: {before:?}");
    let (w0, e0) = (sim.thermo().w_friction, sim.thermo().e_spring);
    // the same state with the history erased
    let mut fresh = cluster(&stack(), &fr);
    *fresh.system_mut() = sim.system().clone();
    fresh.set_friction(None);
    fresh.set_friction(sim.friction().cloned());
    fresh.rebuild_now().unwrap();
    let tol = RelaxTolerance { force_ratio: 1e-6, torque_ratio: 1e-6, max_iterations: 100_000 };
    let a = sim.relax(FireParams::default(), tol).unwrap();
    let b = fresh.relax(FireParams::default(), tol).unwrap();
    eprintln!("with history {a:?}\nerased {b:?}");
    let after = sim.contact_records();
    assert!(!after.is_empty(), "contacts survive the relaxation");
    // every contact of before is still there (the pairs stay within h_f), its spring moved by
    // the relaxation's displacements, not reset
    for c in &before {
        let now = after.iter().find(|d| (d.i, d.j) == (c.i, c.j)).unwrap_or_else(|| panic!("contact {c:?} lost"));
        assert!(now.xi != claymd::math::DVec3::ZERO, "spring of {c:?} reset");
    }
    assert!(after.iter().zip(&before).any(|(x, y)| x.xi != y.xi), "the springs followed the relaxation");
    let t = sim.thermo();
    assert!(t.w_friction >= w0, "friction dissipation never decreases");
    assert!(t.e_spring > 0.0 && e0 > 0.0);
    // the history decides where the stack comes to rest: path dependence
    let (xa, xb) = (sim.system().particles.x[2], fresh.system().particles.x[2]);
    assert!((xa - xb).length() > 1e-6, "same rest state with and without history: {xa:?} {xb:?}");
}

/// 288 platelets of the dense clay benchmark with friction, relaxed by 150 FIRE iterations
/// (with the stiffness preconditioner and with FIRE's own masses) on a pool of `threads`.
fn relaxed_on(
    threads: usize,
    preconditioner: Preconditioner,
) -> (claymd::system::System, Vec<claymd::system::ContactRecord>, claymd::protocol::Ledger) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let set = ["friction.mu=0.5".to_string(), "friction.h_f=0.2".to_string()];
        let mut sim = claymd::bench::clay_dense(3, 32, 300.0, &set).unwrap();
        for _ in 0..20 {
            sim.step().unwrap();
        }
        let tol = RelaxTolerance { force_ratio: 0.0, torque_ratio: 0.0, max_iterations: 150 };
        let out = sim.relax(FireParams { preconditioner, ..FireParams::default() }, tol).unwrap();
        assert_eq!(out.iterations, 150, "{out:?}");
        (sim.system().clone(), sim.contact_records(), sim.ledger())
    })
}

#[test]
fn fire_is_bitwise_the_same_on_one_two_and_three_threads() {
    for pre in [Preconditioner::Stiffness, Preconditioner::None] {
        let (a, b, c) = (relaxed_on(1, pre), relaxed_on(2, pre), relaxed_on(3, pre));
        assert!(!a.1.is_empty(), "the sample has contacts");
        assert!(a.0 == b.0 && b.0 == c.0, "{pre:?}: states differ between 1, 2 and 3 threads");
        assert!(a.1 == b.1 && b.1 == c.1, "{pre:?}: springs differ between 1, 2 and 3 threads");
        assert!(a.2 == b.2 && b.2 == c.2, "{pre:?}: ledgers differ between 1, 2 and 3 threads");
    }
}
