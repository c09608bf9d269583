//! Whole-system dynamics: NVE energy conservation and its order in Δt, momentum
//! conservation, thread-count independence and bitwise-exact checkpoint/resume.

use claymd::config::LoadedConfig;
use claymd::io::provenance::Provenance;
use claymd::protocol::Simulation;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn parity_config(overrides: &[&str]) -> LoadedConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/lammps-parity/gayberne.toml");
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    LoadedConfig::from_file(&path, &o).unwrap()
}

fn simulation(lc: &LoadedConfig) -> Simulation {
    let (plan, sys) = lc.prepare().unwrap();
    let mut sim = Simulation::new(&plan, sys);
    sim.setup().unwrap();
    sim
}

/// (max E − min E) / mean |pe| over `steps` steps, E = KE_trans + KE_rot + pe.
fn energy_error(overrides: &[&str], steps: usize) -> f64 {
    let lc = parity_config(overrides);
    let mut sim = simulation(&lc);
    let (mut emin, mut emax, mut pe_sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    for n in 0..=steps {
        if n > 0 {
            sim.step().unwrap();
        }
        let t = sim.thermo();
        let e = t.pe + t.ke_trans + t.ke_rot;
        emin = emin.min(e);
        emax = emax.max(e);
        pe_sum += t.pe.abs();
    }
    (emax - emin) / (pe_sum / (steps + 1) as f64)
}

#[test]
fn nve_conserves_total_energy_on_the_parity_system() {
    // Documented time step 5e-5 µs (docs/physics-checks.md): the discs fall into wells of
    // depth ≈ 5 energy units and the unshifted cut-off (as LAMMPS) adds jumps of ≈ 1e-4
    // when pairs cross r_c, so Δt must keep the integration error well below that.
    for rot in ["richardson", "no-squish"] {
        let rot_set = format!("integrator.rotation={rot}");
        let err = energy_error(&["integrator.timestep=0.00005", &rot_set], 10_000);
        eprintln!("{rot}: (max E − min E)/mean|pe| = {err:e} over 10,000 steps of 5e-5 µs");
        assert!(err <= 1e-4, "{rot}: energy error {err:e}");
    }
}

#[test]
fn nve_energy_error_is_second_order_in_the_time_step() {
    // the same 1 µs of dynamics at Δt and Δt/2, cut-off 4 µm so truncation jumps are negligible
    let coarse = energy_error(&["integrator.timestep=0.0001", "interaction.cutoff=4.0", "integrator.rotation=no-squish"], 10_000);
    let fine = energy_error(&["integrator.timestep=0.00005", "interaction.cutoff=4.0", "integrator.rotation=no-squish"], 20_000);
    let ratio = coarse / fine;
    eprintln!("energy error {coarse:e} at Δt = 1e-4 µs, {fine:e} at 5e-5 µs: ratio {ratio}");
    assert!((3.0..5.5).contains(&ratio), "ratio {ratio} (second order expects ≈ 4)");
}

#[test]
fn nve_conserves_total_linear_momentum() {
    let lc = parity_config(&[]);
    let mut sim = simulation(&lc);
    let momentum = |s: &Simulation| -> (claymd::math::DVec3, f64) {
        let mut p = claymd::math::DVec3::ZERO;
        let mut scale = 0.0;
        for k in 0..s.system().len() {
            let m = s.system().mass(k) * s.system().particles.v[k];
            p += m;
            scale += m.length();
        }
        (p, scale)
    };
    let (p0, _) = momentum(&sim);
    for _ in 0..2000 {
        sim.step().unwrap();
    }
    let (p1, scale) = momentum(&sim);
    assert!((p1 - p0).length() <= 1e-12 * scale, "momentum changed by {:?} (scale {scale})", p1 - p0);
}

fn run_with_threads(threads: usize, steps: usize) -> claymd::system::System {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let lc = parity_config(&["thermostat.kind=langevin", "thermostat.damp_trans=0.5", "thermostat.damp_rot=0.5"]);
        let mut sim = simulation(&lc);
        for _ in 0..steps {
            sim.step().unwrap();
        }
        sim.system().clone()
    })
}

#[test]
fn results_are_bitwise_identical_for_any_thread_count() {
    let a = run_with_threads(1, 300);
    let b = run_with_threads(2, 300);
    let c = run_with_threads(3, 300);
    assert!(a == b && b == c, "trajectories differ between 1, 2 and 3 threads");
}

/// 288 platelets of the dense clay benchmark with friction (μ = 0.5, h_f = 200 nm) on a
/// pool of `threads`: the state and the contact ledger after `steps` steps.
fn clay_with_threads(threads: usize, steps: usize, profile: bool) -> (claymd::system::System, claymd::protocol::Ledger) {
    clay_with_threads_and(threads, steps, profile, &[])
}

fn clay_with_threads_and(
    threads: usize,
    steps: usize,
    profile: bool,
    extra: &[&str],
) -> (claymd::system::System, claymd::protocol::Ledger) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let set: Vec<String> = ["friction.mu=0.5", "friction.h_f=0.2"].iter().chain(extra).map(|s| s.to_string()).collect();
        let mut sim = claymd::bench::clay_dense(3, 32, 300.0, &set).unwrap();
        if profile {
            sim.enable_profile();
        }
        for _ in 0..steps {
            sim.step().unwrap();
        }
        if profile {
            let p = sim.take_profile().unwrap();
            assert_eq!(p.steps, steps as u64);
            assert!(p.forces.pairs > 0.0 && p.integrate > 0.0 && p.neighbor > 0.0, "{p:?}");
            assert!(p.forces_other >= 0.0 && p.total() > p.forces.pairs, "{p:?}");
        }
        (sim.system().clone(), sim.ledger())
    })
}

#[test]
fn clay_with_friction_is_bitwise_identical_for_any_thread_count_and_with_profiling() {
    // 288 platelets: the per-particle passes split into tasks of ≥ 128, the pair loop into
    // blocks of 64 rows, so 2 and 3 threads take different schedules
    let a = clay_with_threads(1, 200, false);
    assert!(a.1.w_friction > 0.0, "no friction work: the test would not see the springs");
    let b = clay_with_threads(2, 200, true);
    let c = clay_with_threads(3, 200, false);
    assert!(a == b && b == c, "clay trajectories differ between 1, 2 and 3 threads (or with the profiler on)");
}

#[test]
fn spatial_reordering_is_bitwise_identical_for_any_thread_count() {
    // reordered at the first step and after every list build of a small skin: the order, and so every sum, is
    // decided from the positions alone, whatever the pool
    let set = ["neighbor.sort_every=1", "neighbor.sort_above=0", "neighbor.skin=0.002"];
    let a = clay_with_threads_and(1, 200, false, &set);
    assert!(a.0.particles.id_order().is_some(), "the particles were reordered");
    let b = clay_with_threads_and(2, 200, false, &set);
    let c = clay_with_threads_and(3, 200, false, &set);
    assert!(a == b && b == c, "reordered clay trajectories differ between 1, 2 and 3 threads");
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("claymd-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn provenance() -> Provenance {
    Provenance::default()
}

#[test]
fn resumed_run_is_bitwise_identical_to_an_uninterrupted_one() {
    // Langevin with random forces on, so the random stream is part of what must resume
    let o = [
        "thermostat.kind=langevin",
        "thermostat.damp_trans=0.5",
        "thermostat.damp_rot=0.5",
        "output.thermo_every=7",
        "output.dump.every=25",
        "output.checkpoint_every=40",
    ];
    let never = AtomicBool::new(false);
    // uninterrupted: 300 steps
    let full = temp_dir("full");
    let mut lc = parity_config(&o);
    lc.config.run.steps = 300;
    let mut d = lc.start(&full, false, &provenance()).unwrap();
    d.run(&never, &mut |_, _| {}).unwrap();
    let end_full = d.sim().system().clone();
    // interrupted at step 130 (the flag is raised by the progress callback, as Ctrl-C would),
    // then resumed to 300
    let part = temp_dir("part");
    let stop = AtomicBool::new(false);
    let mut d = lc.start(&part, false, &provenance()).unwrap();
    let s = d
        .run(&stop, &mut |step, _| {
            if step >= 128 {
                stop.store(true, std::sync::atomic::Ordering::Relaxed)
            }
        })
        .unwrap();
    assert_eq!(s.reason, claymd::protocol::StopReason::Interrupted);
    assert!(s.step < 300);
    drop(d);
    // simulate rows written after the checkpoint by a killed process: they must be cut back
    let mut d = claymd::config::resume(&part, None, &[]).unwrap();
    d.run(&never, &mut |_, _| {}).unwrap();
    assert!(*d.sim().system() == end_full, "final state differs after resume");
    for f in ["thermo.csv", "dump.lammpstrj"] {
        let a = std::fs::read(full.join(f)).unwrap();
        let b = std::fs::read(part.join(f)).unwrap();
        assert!(a == b, "{f} differs between the resumed and the uninterrupted run");
    }
    let _ = std::fs::remove_dir_all(&full);
    let _ = std::fs::remove_dir_all(&part);
}

#[test]
fn resume_cuts_back_rows_written_after_the_checkpoint() {
    let never = AtomicBool::new(false);
    let dir = temp_dir("cut");
    let mut lc = parity_config(&["output.checkpoint_every=50", "output.thermo_every=10", "output.dump.every=10"]);
    lc.config.run.steps = 100;
    let mut d = lc.start(&dir, false, &provenance()).unwrap();
    d.run(&never, &mut |_, _| {}).unwrap();
    let thermo_100 = std::fs::read_to_string(dir.join("thermo.csv")).unwrap();
    // a killed run would leave a stale checkpoint with rows after it: emulate by rewinding
    // to the step-50 state (a copy of the checkpoint taken then would be equivalent)
    let mut lc2 = lc.clone();
    lc2.config.run.steps = 50;
    let dir2 = temp_dir("cut2");
    let mut d2 = lc2.start(&dir2, false, &provenance()).unwrap();
    d2.run(&never, &mut |_, _| {}).unwrap();
    // append junk rows, as a process killed between checkpoint and exit could leave
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new().append(true).open(dir2.join("thermo.csv")).unwrap();
    writeln!(f, "51,junk").unwrap();
    drop(f);
    let mut d3 = claymd::config::resume(&dir2, Some(100), &[]).unwrap();
    d3.run(&never, &mut |_, _| {}).unwrap();
    assert_eq!(std::fs::read_to_string(dir2.join("thermo.csv")).unwrap(), thermo_100);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&dir2);
}

#[test]
fn local_damping_reduces_a_constant_force_by_its_coefficient_and_only_removes_energy() {
    // isolated platelets (5 µm apart, beyond the cut-off); particle 1 pushed by a constant
    // force from rest. With F ← F − α|F| sgn(v): the setup force is undamped (at rest, sgn 0 = 0),
    // every later one is F(1 − α), so velocity Verlet gives exactly
    // v_n = (F/m) Δt (n (1 − α) + α/2).
    let cfg = r#"
[system.lattice]
n = [3, 3, 3]
spacing = 5.0
diameters = [2.0, 2.0, 0.2]
density = 2.6
orientation = "random"
seed = 3
[interaction]
kind = "clay"
preset = "kaolinite-ph8"
[integrator]
timestep = 0.00002
[thermostat]
kind = "local"
coefficient = 0.2
[[motion]]
ids = [1]
add_force = [0.5, 0.0, -0.25]
"#;
    let lc = claymd::config::LoadedConfig::from_str(cfg, "<local>", std::path::Path::new("."), "local", &[]).unwrap();
    let (plan, sys) = lc.check().unwrap();
    let mut sim = claymd::protocol::Simulation::new(&plan, sys);
    sim.setup().unwrap();
    let k = sim.system().particles.id.iter().position(|&id| id == 1).unwrap();
    let (m, dt, a) = (sim.system().mass(k), sim.dt(), 0.2);
    let f = claymd::math::DVec3::new(0.5, 0.0, -0.25);
    let mut w_prev = 0.0;
    for n in 1..=200u32 {
        sim.step().unwrap();
        let v = sim.system().particles.v[k];
        let expect = f / m * dt * (f64::from(n) * (1.0 - a) + 0.5 * a);
        assert!((v - expect).length() <= 1e-12 * expect.length(), "step {n}: v = {v:?}, expected {expect:?}");
        let w = sim.ledger().w_damping;
        assert!(w >= w_prev, "local damping only removes energy");
        w_prev = w;
    }
    // the work removed is α of the work done: the kinetic energy is (1 − α) of F·Δx, up to the
    // first half step's undamped push
    let t = sim.thermo();
    let ke = t.ke_trans + t.ke_rot;
    assert!(ke > 0.0 && (w_prev / ke - a / (1.0 - a)).abs() < 2e-2, "w_damping {w_prev:e} vs KE {ke:e}");
    for (j, v) in sim.system().particles.v.iter().enumerate() {
        if j != k {
            assert_eq!(*v, claymd::math::DVec3::ZERO, "an isolated platelet at rest stays at rest");
        }
    }
}

#[test]
fn a_blow_up_names_its_step_and_the_first_bad_particle() {
    // two particles thrown across the box in one step (one and two box lengths: each lands on
    // its own periodic image, so the forces stay finite): the step is the one where it
    // happened, the particle the first one in the arrays
    let lc = parity_config(&[]);
    let mut sim = simulation(&lc);
    sim.step().unwrap();
    let n = sim.system().len();
    let (fast, broken) = (n / 3, 2 * n / 3);
    let speed = sim.system().domain.len.min_element() / sim.dt();
    sim.system_mut().particles.v[fast].x = speed;
    sim.system_mut().particles.v[broken].x = 2.0 * speed;
    let expected = sim.system().particles.id[fast];
    match sim.step() {
        Err(claymd::Error::Unstable { step, particle, what }) => {
            assert_eq!((step, particle), (2, expected), "{what}");
            assert!(what.contains("in one step"), "{what}");
        }
        other => panic!("expected a blow-up at step 2, got {other:?}"),
    }
}
