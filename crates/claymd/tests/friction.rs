//! Friction in whole systems (docs/model.md#friction): μ = 0 equals the friction-free path bitwise, h > h_f
//! gives no friction and clears the history, Newton's third law and angular momentum with
//! friction, invariance under a global rotation, and the energy ledger.

use claymd::bench::clay_dense;
use claymd::protocol::Simulation;

fn columns(friction: &[&str], temperature: f64) -> Simulation {
    let o: Vec<String> = friction.iter().map(|s| s.to_string()).collect();
    clay_dense(3, 20, temperature, &o).unwrap()
}

#[test]
fn zero_mu_is_bitwise_equal_to_the_friction_free_path() {
    let mut a = columns(&[], 1e6);
    let mut b = columns(&["friction.mu=0.0", "friction.h_f=0.2"], 1e6);
    for _ in 0..1000 {
        a.step().unwrap();
        b.step().unwrap();
    }
    assert!(b.thermo().contacts > 0, "the friction path ran on real contacts");
    assert!(a.system() == b.system(), "μ = 0 changed the trajectory");
}

#[test]
fn energy_ledger_is_conserved_and_dissipation_never_decreases() {
    let mut sim = columns(&["friction.mu=0.5", "friction.h_f=0.2"], 1e6);
    let (mut lo, mut hi, mut pe) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    let mut last_w = 0.0;
    let steps = 10_000;
    let mut sliding_seen = 0u64;
    for n in 0..=steps {
        if n > 0 {
            sim.step().unwrap();
        }
        let t = sim.thermo();
        let e = t.pe + t.ke_trans + t.ke_rot + t.e_spring + t.w_friction + t.w_damping - t.w_box;
        lo = lo.min(e);
        hi = hi.max(e);
        pe += t.pe.abs();
        assert!(t.w_friction >= last_w, "w_friction decreased at step {n}");
        last_w = t.w_friction;
        sliding_seen += (t.sliding_fraction > 0.0) as u64;
    }
    let err = (hi - lo) / (pe / (steps + 1) as f64);
    let t = sim.thermo();
    eprintln!(
        "ledger error {err:e}; w_friction {:e}, e_spring {:e}, contacts {}, steps with sliding {sliding_seen}",
        t.w_friction, t.e_spring, t.contacts
    );
    assert!(t.w_friction > 0.0 && sliding_seen > 0, "friction acted and slipped");
    assert!(err <= 1e-4, "kinetic + potential + e_spring + w_friction varies by {err:e}");
}

fn pair_config(data: &str, extra: &[&str]) -> Simulation {
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("claymd-fric-{}-{call}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("pair.data"), data).unwrap();
    let cfg = "[system]\ndata = \"pair.data\"\n[interaction]\nkind = \"clay\"\npreset = \"kaolinite-ph4\"\n[integrator]\ntimestep = 0.00001\n[neighbor]\nskin = 0.1\n[friction]\nmu = 0.5\nh_f = 0.2\n";
    let o: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    let lc = claymd::config::LoadedConfig::from_str(cfg, "<test>", &dir, "t", &o).unwrap();
    let (plan, sys) = lc.prepare().unwrap();
    let mut sim = Simulation::new(&plan, sys);
    sim.setup().unwrap();
    sim
}

/// Two platelets in a 20 µm box, face to face at a gap of ≈ 30 nm (pH 4: Si of 1 faces Af of 2,
/// attractive), the upper one tilted and sliding sideways and spinning.
fn sliding_pair(q: [f64; 4], lateral: [f64; 3], spin: [f64; 3], z2: f64) -> String {
    format!(
        "two platelets\n\n2 atoms\n2 ellipsoids\n1 atom types\n\n0 20 xlo xhi\n0 20 ylo yhi\n0 20 zlo zhi\n\nAtoms\n\n1 1 1 2.6 10 10 10\n2 1 1 2.6 10.2 10.1 {z2}\n\nEllipsoids\n\n1 2 2 0.2 1 0 0 0\n2 2 2 0.2 {} {} {} {}\n\nVelocities\n\n1 0 0 0 0 0 0\n2 {} {} {} {} {} {}\n",
        q[0], q[1], q[2], q[3], lateral[0], lateral[1], lateral[2], spin[0], spin[1], spin[2]
    )
}

#[test]
fn newton_third_law_and_angular_momentum_hold_with_friction() {
    let a = 0.02f64;
    let data = sliding_pair([(a / 2.0).cos(), (a / 2.0).sin(), 0.0, 0.0], [0.3, -0.2, 0.0], [0.001, 0.002, 0.003], 10.23);
    let mut sim = pair_config(&data, &[]);
    let mut checked = 0;
    for _ in 0..400 {
        sim.step().unwrap();
        let p = &sim.system().particles;
        if sim.thermo().contacts == 0 {
            continue;
        }
        checked += 1;
        let f = p.f[0] + p.f[1];
        let scale = p.f[0].length();
        assert!(f.length() <= 1e-12 * scale, "Σ F = {f:?}");
        // unwrapped positions (the box is large; nothing crosses it)
        let l = p.torque[0] + p.torque[1] + p.x[0].cross(p.f[0]) + p.x[1].cross(p.f[1]);
        assert!(l.length() <= 1e-10 * scale * p.x[1].length(), "Σ τ + x × F = {l:?}");
    }
    assert!(checked > 100, "the pair was a frictional contact");
}

#[test]
fn no_friction_beyond_h_f_and_the_history_is_cleared() {
    // h_f = 10 nm: the pair at ≈ 30 nm feels no friction
    let data = sliding_pair([1.0, 0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0; 3], 10.23);
    let mut far = pair_config(&data, &["friction.h_f=0.01"]);
    let mut none = pair_config(&data, &["friction.mu=0.0"]);
    for _ in 0..200 {
        far.step().unwrap();
        none.step().unwrap();
    }
    assert_eq!(far.thermo().contacts, 0);
    assert!(far.system() == none.system(), "h > h_f must give the friction-free motion");
    // a contact that separates past h_f loses its history (and its spring energy is dissipated)
    let data = sliding_pair([1.0, 0.0, 0.0, 0.0], [0.3, 0.0, 2.0], [0.0; 3], 10.21);
    let mut sim = pair_config(&data, &["friction.h_f=0.05"]);
    sim.step().unwrap();
    assert!(sim.contact_history().springs().iter().any(|h| h.active && h.xi.length() > 0.0), "contact with a stretched spring");
    for _ in 0..3000 {
        sim.step().unwrap();
        if sim.thermo().contacts == 0 {
            break;
        }
    }
    assert_eq!(sim.thermo().contacts, 0, "the platelets separated beyond h_f");
    assert!(sim.contact_history().springs().iter().all(|h| !h.active && h.xi == claymd::math::DVec3::ZERO), "history cleared");
    assert!(sim.ledger().w_friction > 0.0);
}

#[test]
fn a_spring_whose_pair_jumps_past_the_cut_off_is_erased_with_its_energy() {
    // a stretched contact, then the upper platelet moved 0.45 µm away at once: the pair no
    // longer interacts but stays listed (skin 1 µm, no rebuild), so the force loop must find
    // the spring on a non-interacting pair and dissipate exactly the energy it held
    let data = sliding_pair([1.0, 0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0; 3], 10.21);
    let mut sim = pair_config(&data, &["friction.h_f=0.05", "neighbor.skin=1.0"]);
    for _ in 0..20 {
        sim.step().unwrap();
    }
    let t = sim.thermo();
    assert!(t.contacts == 1 && t.e_spring > 0.0, "a stretched contact: {} contacts, e_spring {:e}", t.contacts, t.e_spring);
    let (w0, e0, builds) = (sim.ledger().w_friction, t.e_spring, sim.neighbor_list().builds);
    sim.system_mut().particles.x[1].z += 0.45;
    sim.system_mut().particles.v[1] = claymd::math::DVec3::ZERO;
    sim.step().unwrap();
    assert_eq!(sim.neighbor_list().builds, builds, "the pair stayed listed");
    assert_eq!(sim.last().interacting, 0, "the pair no longer interacts");
    assert!(sim.contact_history().springs().iter().all(|h| !h.active), "the spring is erased");
    let dw = sim.ledger().w_friction - w0;
    assert!((dw - e0).abs() <= 1e-12 * e0, "dissipated {dw:e} against the spring's {e0:e}");
}

#[test]
fn friction_is_invariant_under_a_global_rotation() {
    use claymd::math::{DVec3, Quat};
    let a = 0.02f64;
    let q2 = Quat::new((a / 2.0).cos(), (a / 2.0).sin(), 0.0, 0.0);
    let (v2, w2) = (DVec3::new(0.3, -0.2, 0.0), DVec3::new(0.001, 0.002, 0.003));
    let g = Quat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 0.9);
    let rm = g.to_mat();
    let c = DVec3::splat(10.0);
    let x2 = DVec3::new(10.2, 10.1, 10.23);
    let rot = |x: DVec3| c + rm * (x - c);
    let build = |q1: Quat, q2: Quat, x2: DVec3, v2: DVec3, w2: DVec3| {
        sliding_pair([q2.w, q2.x, q2.y, q2.z], v2.to_array(), w2.to_array(), x2.z)
            .replace("1 2 2 0.2 1 0 0 0", &format!("1 2 2 0.2 {} {} {} {}", q1.w, q1.x, q1.y, q1.z))
            .replace("2 1 1 2.6 10.2 10.1", &format!("2 1 1 2.6 {} {}", x2.x, x2.y))
    };
    let mut a_sim = pair_config(&build(Quat::IDENTITY, q2, x2, v2, w2), &[]);
    let mut b_sim = pair_config(&build(g, g * q2, rot(x2), rm * v2, rm * w2), &["neighbor.skin=0.11"]);
    for _ in 0..300 {
        a_sim.step().unwrap();
        b_sim.step().unwrap();
    }
    assert!(a_sim.thermo().contacts > 0);
    let (pa, pb) = (&a_sim.system().particles, &b_sim.system().particles);
    for k in 0..2 {
        let scale = pa.f[k].length();
        assert!((rm * pa.f[k] - pb.f[k]).length() <= 1e-8 * scale, "force rotates with the configuration");
        assert!((rot(pa.x[k]) - pb.x[k]).length() <= 1e-10);
    }
    assert!((a_sim.thermo().e_spring - b_sim.thermo().e_spring).abs() <= 1e-9 * a_sim.thermo().e_spring.abs());
}

fn slide_rows() -> Vec<Vec<f64>> {
    use claymd::config::LoadedConfig;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/friction/slide.toml");
    let lc = LoadedConfig::from_file(&path, &[]).unwrap();
    let dir = std::env::temp_dir().join(format!("claymd-slide-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let prov = claymd::io::provenance::Provenance::default();
    let mut d = lc.start(&dir, false, &prov).unwrap();
    d.run(&std::sync::atomic::AtomicBool::new(false), &mut |_, _| {}).unwrap();
    let text = std::fs::read_to_string(dir.join("slide.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "time,disp_x,disp_y,fn,mu_fn,ft_x,ft_y,ft_z,ft,sliding");
    let rows = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    let _ = std::fs::remove_dir_all(&dir);
    rows
}

#[test]
fn sliding_example_shows_the_spring_slider_loop() {
    // columns: 0 time, 1 disp_x, 2 disp_y, 3 fn, 4 mu_fn, 5 ft_x, 6 ft_y, 7 ft_z, 8 ft, 9 sliding
    let rows = slide_rows();
    let k_t = 1e5;
    assert_eq!(rows.len(), 8501);
    // never above the Coulomb cap; at the cap whenever sliding
    for (n, r) in rows.iter().enumerate() {
        assert!(r[8] <= r[4] * (1.0 + 1e-12), "row {n}: |F_t| {} > μ|F_n| {}", r[8], r[4]);
        if r[9] == 1.0 {
            assert!((r[8] - r[4]).abs() <= 1e-12 * r[4], "row {n}: sliding below the cap");
        }
    }
    // segments (rows = steps of 1e-5 µs): rest to 500, +x to 2500, −x to 6500, +y to 8500
    let first_slide = |from: usize, to: usize| (from..to).find(|&n| rows[n][9] == 1.0);
    for (from, to) in [(501, 2500), (2501, 6500), (6501, 8500)] {
        let s = first_slide(from, to).expect("every segment reaches the cap and slides");
        assert!((s..=to).all(|n| rows[n][9] == 1.0), "stays at the cap once sliding in segment {from}..{to}");
    }
    // sticking: the slope dF_t/d(displacement) is −k_t from step to step. The spring integrates
    // the tangential velocity v_t, not the platelet's velocity v: the centre line tilts by
    // θ ≈ disp/r ≈ 1e-3 and the pressed platelet moves slowly in z, so v_t and v differ at
    // order θ·v_z/v_x (measured: 7.5e-8 before the first slip, 2.1e-6 after the reversal)
    let check_slope = |start: usize, end: usize, comp: usize| {
        for n in start..end - 1 {
            let slope = (rows[n + 1][5 + comp] - rows[n][5 + comp]) / (rows[n + 1][1 + comp] - rows[n][1 + comp]);
            assert!((slope / -k_t - 1.0).abs() <= 1e-5, "row {n}: slope {slope} vs −k_t");
        }
    };
    let s1 = first_slide(501, 2500).unwrap();
    assert!(s1 > 1000, "sticks for ≈ μ|F_n|/(k_t v) = 620 steps");
    check_slope(500, s1, 0);
    // reversal: unloading with slope k_t from the cap, through zero, until it slides the other way
    let s2 = first_slide(2501, 6500).unwrap();
    check_slope(2500, s2, 0);
    assert!(rows[s2][5] > 0.0 && rows[2500][5] < 0.0, "the force reverses");
}

#[test]
fn resumed_frictional_run_is_bitwise_identical() {
    frictional_run_resumes_bitwise("plain", &[]);
}

#[test]
fn resumed_frictional_run_with_spatial_reordering_is_bitwise_identical() {
    // reordered every second list build: the checkpoint keeps the order and the build count
    // of the last reordering, so the resumed run reorders at the same steps
    frictional_run_resumes_bitwise("sorted", &["neighbor.sort_every=2", "neighbor.sort_above=0", "neighbor.skin=0.0005"]);
}

fn frictional_run_resumes_bitwise(name: &str, extra: &[&str]) {
    use claymd::protocol::StopReason;
    use std::sync::atomic::{AtomicBool, Ordering};
    let dir = std::env::temp_dir().join(format!("claymd-fric-resume-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sys = claymd::bench::clay_columns(3, 20, 99);
    std::fs::write(dir.join("columns.data"), claymd::io::lammps_data::write(&sys, "columns")).unwrap();
    let o: Vec<String> = [
        "friction.mu=0.5",
        "friction.h_f=0.2",
        "run.steps=1500",
        "output.checkpoint_every=200",
        "output.dump.every=100",
        "output.thermo_every=10",
    ]
    .iter()
    .chain(extra)
    .map(|s| s.to_string())
    .collect();
    let lc = claymd::config::LoadedConfig::from_str(&claymd::bench::clay_config(1e6), "<t>", &dir, "t", &o).unwrap();
    let prov = claymd::io::provenance::Provenance::default();
    let never = AtomicBool::new(false);
    let mut a = lc.start(&dir.join("a"), false, &prov).unwrap();
    a.run(&never, &mut |_, _| {}).unwrap();
    let stop = AtomicBool::new(false);
    let mut b = lc.start(&dir.join("b"), false, &prov).unwrap();
    let s = b
        .run(&stop, &mut |step, _| {
            if step >= 700 {
                stop.store(true, Ordering::Relaxed)
            }
        })
        .unwrap();
    assert_eq!(s.reason, StopReason::Interrupted);
    drop(b);
    let mut b = claymd::config::resume(&dir.join("b"), None, &[]).unwrap();
    assert!(b.sim().contact_history().springs().iter().any(|h| h.active), "contacts restored from the checkpoint");
    b.run(&never, &mut |_, _| {}).unwrap();
    if !extra.is_empty() {
        let (sorted_at, builds) = (a.sim().sorted_at(), a.sim().neighbor_list().builds);
        assert!(sorted_at > 6 && a.sim().system().particles.id_order().is_some(), "reordered: at build {sorted_at} of {builds}");
    }
    assert!(a.sim().system() == b.sim().system(), "state differs after resume");
    assert_eq!(a.sim().contact_history().springs(), b.sim().contact_history().springs(), "friction history differs after resume");
    assert_eq!(a.sim().ledger().w_friction.to_bits(), b.sim().ledger().w_friction.to_bits());
    for f in ["thermo.csv", "dump.lammpstrj"] {
        assert!(std::fs::read(dir.join("a").join(f)).unwrap() == std::fs::read(dir.join("b").join(f)).unwrap(), "{f} differs");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reference_contact_point_and_affine_slip_switches_act() {
    let a = 0.02f64;
    let data = sliding_pair([(a / 2.0).cos(), (a / 2.0).sin(), 0.0, 0.0], [0.3, -0.2, 0.0], [0.001, 0.002, 0.003], 10.23);
    // the reference code's kinematics: Newton's third law still holds, the torques differ
    let mut mid = pair_config(&data, &[]);
    let mut refc =
        pair_config(&data, &["friction.contact_point=reference", "friction.tangent_update=project", "friction.affine_slip=false"]);
    for _ in 0..200 {
        mid.step().unwrap();
        refc.step().unwrap();
    }
    let p = &refc.system().particles;
    assert!((p.f[0] + p.f[1]).length() <= 1e-12 * p.f[0].length());
    assert!(refc.thermo().contacts > 0);
    assert!((mid.system().particles.torque[1] - p.torque[1]).length() > 0.0, "contact point changes the torques");
    // affine slip: with a box strain rate the spring also loads from the affine motion
    let mut on = pair_config(&data, &[]);
    let mut off = pair_config(&data, &["friction.affine_slip=false"]);
    on.set_strain_rate(claymd::math::DVec3::new(0.0, 0.0, -50.0));
    off.set_strain_rate(on.strain_rate());
    for _ in 0..50 {
        on.step().unwrap();
        off.step().unwrap();
    }
    let (xa, xb) = (
        on.contact_history().springs().iter().find(|h| h.active).unwrap().xi,
        off.contact_history().springs().iter().find(|h| h.active).unwrap().xi,
    );
    assert!((xa - xb).length() > 1e-3 * xb.length(), "affine_slip adds −ε̇ r to the sliding velocity");
}

#[test]
fn history_survives_neighbour_list_rebuilds() {
    // the same run with a rebuild forced every 20 steps keeps every contact's spring
    let o = ["friction.mu=0.5", "friction.h_f=0.2"];
    let mut a = columns(&o, 1e6);
    let mut b = columns(&o, 1e6);
    for n in 1..=600 {
        a.step().unwrap();
        b.step().unwrap();
        if n % 20 == 0 {
            b.rebuild_now().unwrap();
        }
    }
    let (ca, cb) = (a.contact_records(), b.contact_records());
    assert!(b.neighbor_list().builds > a.neighbor_list().builds + 20, "rebuilds happened");
    assert!(!ca.is_empty());
    assert_eq!(ca.len(), cb.len(), "the same contacts");
    for (x, y) in ca.iter().zip(&cb) {
        assert_eq!((x.i, x.j), (y.i, y.j));
        // positions are re-wrapped at rebuilds, which may change the last bits
        assert!((x.xi - y.xi).length() <= 1e-12 * x.xi.length().max(1e-12), "spring of pair ({}, {}) changed", x.i, x.j);
    }
}

/// Two parallel platelets (normals along z) offset sideways by `offset` µm, centres 0.215 µm
/// apart in z (true gap 16 nm at 0.2 µm offset, 21 nm at 0.5 µm), the upper one sliding along
/// x; the friction records of particle 2, with `friction.normal` set to `normal`, over `steps` steps.
fn offset_slide(normal: &str, offset: f64, steps: usize) -> (Simulation, Vec<claymd::interaction::friction::TraceRecord>) {
    offset_slide_with(normal, offset, steps, "magnitude")
}

/// Two parallel pH 8 platelets ≈ 15 nm apart, offset sideways by `offset` µm, the upper one
/// sliding along x, with the friction normal and cap given; the trace of platelet 2's contact.
fn offset_slide_with(normal: &str, offset: f64, steps: usize, cap: &str) -> (Simulation, Vec<claymd::interaction::friction::TraceRecord>) {
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("claymd-fric-offset-{}-{call}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let x2 = 10.0 + offset;
    let data = format!("offset platelets\n\n2 atoms\n2 ellipsoids\n1 atom types\n\n0 20 xlo xhi\n0 20 ylo yhi\n0 20 zlo zhi\n\nAtoms\n\n1 1 1 2.6 10 10 10\n2 1 1 2.6 {x2} 10 10.215\n\nEllipsoids\n\n1 2 2 0.2 1 0 0 0\n2 2 2 0.2 1 0 0 0\n\nVelocities\n\n1 0 0 0 0 0 0\n2 0.5 0 0 0 0 0\n");
    std::fs::write(dir.join("pair.data"), data).unwrap();
    let cfg = format!(
        "[system]\ndata = \"pair.data\"\n[interaction]\nkind = \"clay\"\npreset = \"kaolinite-ph8\"\n[integrator]\ntimestep = 0.00001\n[neighbor]\nskin = 0.1\n[friction]\nmu = 0.5\nh_f = 0.2\nnormal = \"{normal}\"\ncap = \"{cap}\"\n[output.trace]\nfile = \"t.csv\"\nid = 2\nevery = 1\n"
    );
    let lc = claymd::config::LoadedConfig::from_str(&cfg, "<test>", &dir, "t", &[]).unwrap();
    let (plan, sys) = lc.prepare().unwrap();
    let mut sim = Simulation::new(&plan, sys);
    sim.setup().unwrap();
    let mut rec = Vec::new();
    for _ in 0..steps {
        sim.step().unwrap();
        rec.push(sim.trace_record().expect("the platelets are a frictional contact"));
    }
    (sim, rec)
}

#[test]
fn the_gap_gradient_normal_keeps_friction_in_the_plane_of_facing_platelets() {
    // at 0.2 µm offset the gap gradient is within 1° of the faces' normal and the centre line
    // 43° off it; at 0.5 µm the centre line is 67° off (the Berne–Pechukas gradient is 3.5° off
    // there, docs/model.md#friction-normal)
    for (normal, offset, in_plane) in [("gap-gradient", 0.2, true), ("centre-line", 0.2, false), ("centre-line", 0.5, false)] {
        let (sim, rec) = offset_slide(normal, offset, 200);
        for (n, r) in rec.iter().enumerate().skip(1) {
            let ft = r.f_t.length();
            assert!(ft > 0.0, "{normal} step {n}: the spring is loaded");
            // the Coulomb cap holds with either normal
            assert!(ft <= r.mu_f_n * (1.0 + 1e-12), "{normal} step {n}: |F_t| {ft} > μ|F_n| {}", r.mu_f_n);
            let out_of_plane = r.f_t.z.abs() / ft;
            if in_plane {
                assert!(out_of_plane <= 0.05, "{normal} step {n}: |F_t·n_face|/|F_t| = {out_of_plane}");
            } else {
                // the centre line is 67° off the faces' normal: most of F_t is along it
                assert!(out_of_plane > 0.5, "{normal} step {n}: |F_t·n_face|/|F_t| = {out_of_plane}");
            }
        }
        // Newton's third law and the balance of angular momentum (unwrapped positions)
        let p = &sim.system().particles;
        let scale = p.f[0].length();
        assert!((p.f[0] + p.f[1]).length() <= 1e-12 * scale, "{normal}: Σ F");
        let l = p.torque[0] + p.torque[1] + p.x[0].cross(p.f[0]) + p.x[1].cross(p.f[1]);
        assert!(l.length() <= 1e-10 * scale * p.x[1].length(), "{normal}: Σ τ + x × F = {l:?}");
    }
}

#[test]
fn the_ledger_closes_with_either_friction_normal() {
    for normal in ["gap-gradient", "centre-line"] {
        let (mut sim, _) = offset_slide(normal, 0.5, 1);
        let e = |s: &Simulation| {
            let t = s.thermo();
            t.pe + t.ke_trans + t.ke_rot + t.e_spring + t.w_friction + t.w_damping - t.w_box
        };
        let (e0, pe0) = (e(&sim), sim.thermo().pe.abs());
        for _ in 0..3000 {
            sim.step().unwrap();
        }
        let t = sim.thermo();
        assert!(t.w_friction > 0.0, "{normal}: friction dissipated");
        let err = (e(&sim) - e0).abs() / pe0.max(t.w_friction);
        assert!(err <= 1e-4, "{normal}: the ledger drifts by {err:e}");
    }
}

#[test]
fn the_gap_aware_list_gives_bitwise_the_trajectory_of_the_full_list() {
    // a small skin and a hot sample make the lists rebuild often (and at different steps:
    // the gap-aware list also watches rotations); friction on, so the springs are carried
    // across rebuilds of two different lists. A pair wrongly left out would change the forces.
    // (Positions are wrapped into the box at rebuilds, so over long runs, where platelets cross
    // the box between the two lists' rebuilds, trajectories agree only to round-off; in these
    // 1000 steps they agree bitwise.)
    let o = ["friction.mu=0.5", "friction.h_f=0.2", "neighbor.skin=0.0005"];
    let mut full = columns(&[&o[..], &["neighbor.gap_aware=false"]].concat(), 1e6);
    let mut gap = columns(&o, 1e6);
    assert!(
        gap.neighbor_list().pairs() < full.neighbor_list().pairs(),
        "{} vs {}",
        gap.neighbor_list().pairs(),
        full.neighbor_list().pairs()
    );
    for _ in 0..1000 {
        full.step().unwrap();
        gap.step().unwrap();
    }
    let (bf, bg) = (full.neighbor_list().builds, gap.neighbor_list().builds);
    assert!(bf > 3 && bg > 3, "rebuilds: {bf} (full), {bg} (gap-aware)");
    assert!(gap.thermo().contacts > 0, "the friction path ran on real contacts");
    assert!(full.system() == gap.system(), "the gap-aware list changed the trajectory");
    assert!(full.ledger() == gap.ledger(), "the gap-aware list changed the energy ledger");
}

/// Each particle's id and (unwrapped x, q, v, angmom).
type StateById = Vec<(u64, [f64; 13])>;
/// Each active spring by the ids of its pair (lower first) and ξ of the lower id relative to the other.
type SpringsById = Vec<((u64, u64), claymd::math::DVec3)>;

/// The state and the active springs by particle id, sorted by id.
fn by_id(sim: &Simulation) -> (StateById, SpringsById) {
    let p = &sim.system().particles;
    let mut s: StateById = (0..p.len())
        .map(|k| {
            let (x, q, v, l) = (sim.system().unwrapped(k), p.q[k], p.v[k], p.angmom[k]);
            (p.id[k], [x.x, x.y, x.z, q.w, q.x, q.y, q.z, v.x, v.y, v.z, l.x, l.y, l.z])
        })
        .collect();
    s.sort_by_key(|r| r.0);
    let mut springs: SpringsById = sim
        .contact_records()
        .iter()
        .map(|r| {
            let (a, b) = (p.id[r.i as usize], p.id[r.j as usize]);
            if a < b {
                ((a, b), r.xi)
            } else {
                ((b, a), -r.xi)
            }
        })
        .collect();
    springs.sort_by_key(|s| s.0);
    (s, springs)
}

#[test]
fn spatial_reordering_carries_every_particle_and_spring_with_it() {
    // the same hot, frictional sample stored in a random order, run without and with a spatial
    // reordering at every list build (tiny skin: dozens of rebuilds): the particles, their
    // springs (renumbered, turned where a pair's members swap roles) and the energy ledger
    // follow them, so the two runs agree per particle id to round-off
    let o = |sort: &str| -> Vec<String> {
        ["friction.mu=0.5", "friction.h_f=0.2", "neighbor.skin=0.0005", "neighbor.sort_above=0", sort]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    let mut a = claymd::bench::clay_dense_ordered(3, 20, 1e6, &o("neighbor.sort_every=0"), true).unwrap();
    let mut b = claymd::bench::clay_dense_ordered(3, 20, 1e6, &o("neighbor.sort_every=1"), true).unwrap();
    assert!(b.system().particles.id_order().is_some(), "the sample starts out of order");
    for _ in 0..400 {
        a.step().unwrap();
        b.step().unwrap();
    }
    assert!(b.neighbor_list().builds > 10, "rebuilds: {}", b.neighbor_list().builds);
    let ids = &b.system().particles.id;
    let in_order = ids.windows(2).filter(|w| w[0] < w[1]).count();
    let ids_a = &a.system().particles.id;
    assert!(ids != ids_a, "the reordering changed the storage order");
    let ((sa, ka), (sb, kb)) = (by_id(&a), by_id(&b));
    let scale = sa.iter().flat_map(|r| r.1).fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = sa.iter().zip(&sb).flat_map(|(x, y)| x.1.iter().zip(&y.1).map(|(u, v)| (u - v).abs())).fold(0.0, f64::max);
    assert!(worst <= 1e-9 * scale, "states differ by {worst:e} (scale {scale:e}); {in_order} ordered neighbours");
    assert!(!ka.is_empty() && ka.len() == kb.len(), "active springs: {} vs {}", ka.len(), kb.len());
    let xi_max = ka.iter().fold(0.0f64, |m, s| m.max(s.1.length()));
    for (x, y) in ka.iter().zip(&kb) {
        assert_eq!(x.0, y.0, "the same contacts");
        assert!((x.1 - y.1).length() <= 1e-9 * xi_max, "spring {:?}: {:?} vs {:?}", x.0, x.1, y.1);
    }
    let (la, lb) = (a.ledger(), b.ledger());
    assert!(la.w_friction > 0.0 && (la.w_friction - lb.w_friction).abs() <= 1e-9 * la.w_friction, "{la:?} vs {lb:?}");
}

#[test]
fn the_repulsive_cap_gives_attracting_pairs_no_friction_and_repelling_pairs_the_same() {
    // pH 4, Si facing Af ≈ 30 nm apart: the pair attracts (F_n < 0). Under the magnitude cap
    // μ|F_n| the slider resists the sliding; under the repulsive cap μ max(F_n, 0) it carries
    // nothing, so the motion is bitwise that of μ = 0
    let data = sliding_pair([1.0, 0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0; 3], 10.23);
    let mut magnitude = pair_config(&data, &[]);
    let mut repulsive = pair_config(&data, &["friction.cap=\"repulsive\""]);
    let mut free = pair_config(&data, &["friction.mu=0.0"]);
    for _ in 0..300 {
        magnitude.step().unwrap();
        repulsive.step().unwrap();
        free.step().unwrap();
        let p = &repulsive.system().particles;
        let r = p.x[1] - p.x[0];
        assert!(p.f[0].dot(r) > 0.0, "the pair attracts throughout");
    }
    assert!(repulsive.thermo().contacts > 0 && magnitude.ledger().w_friction > 0.0, "a frictional contact");
    assert!(repulsive.system() == free.system(), "an attracting pair slides freely under the repulsive cap");
    assert!(magnitude.system() != free.system(), "and is held by the magnitude cap");
    // pH 8 faces (repulsive) offset and sliding: the two caps are the same law there
    let (a, ra) = offset_slide_with("centre-line", 0.2, 100, "magnitude");
    let (b, rb) = offset_slide_with("centre-line", 0.2, 100, "repulsive");
    assert!(ra.iter().all(|r| r.f_t.length() > 0.0) && ra == rb && a.system() == b.system());
}
