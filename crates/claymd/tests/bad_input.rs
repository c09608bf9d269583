//! Golden bad-input files: every file in `tests/bad_input/` whose first line reads
//! `# expect: MESSAGE` must fail with an error containing MESSAGE, without panicking.
//! `.toml` files go through what `claymd validate` checks (parse, validate, read the
//! particles, build the plan, neighbour list and overlap check) and must fail there, not
//! later: a file that `validate` accepts is also started (step-0 forces) to prove that
//! nothing it let through fails for a configuration reason. `.data` files go through the
//! LAMMPS data reader. Files without an expectation are helpers (data read by a config).

use claymd::config::LoadedConfig;
use claymd::protocol::Simulation;
use std::path::Path;

fn start(path: &Path) -> Result<(), String> {
    let lc = LoadedConfig::from_file(path, &[]).map_err(|e| e.to_string())?;
    let (plan, sys) = lc.check().map_err(|e| e.to_string())?;
    let mut sim = Simulation::new(&plan, sys);
    sim.setup().map_err(|e| format!("accepted by validate, failed at the start of the run: {e}"))
}

#[test]
fn every_bad_input_fails_with_its_expected_message() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_input");
    let mut entries: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    let mut checked = 0;
    let mut failures = Vec::new();
    for path in entries {
        let text = std::fs::read_to_string(&path).unwrap();
        let Some(expect) = text.lines().next().and_then(|l| l.strip_prefix("# expect: ")) else { continue };
        let expect = expect.trim().to_string();
        let p = path.clone();
        let outcome = std::panic::catch_unwind(move || match p.extension().and_then(|e| e.to_str()) {
            Some("toml") => start(&p),
            Some("data") => claymd::io::lammps_data::read(&p).map(|_| ()).map_err(|e| e.to_string()),
            _ => Ok(()),
        });
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        match outcome {
            Err(_) => failures.push(format!("{name}: panicked")),
            Ok(Ok(())) => failures.push(format!("{name}: accepted, expected an error containing `{expect}`")),
            Ok(Err(msg)) if !msg.contains(&expect) => failures.push(format!("{name}: error\n    {msg}\n  does not contain\n    {expect}")),
            Ok(Err(_)) => {}
        }
        checked += 1;
    }
    assert!(failures.is_empty(), "{} of {checked} bad inputs misbehaved:\n{}", failures.len(), failures.join("\n"));
    assert!(checked >= 20, "only {checked} golden bad-input files");
    eprintln!("{checked} bad-input files each gave their expected error");
}

#[test]
fn the_good_helper_data_file_is_accepted() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_input");
    let sys = claymd::io::lammps_data::read(&dir.join("ok.data")).unwrap();
    assert_eq!(sys.len(), 2);
}

#[test]
fn every_problem_of_a_file_is_reported_at_once_including_stage_overrides() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_input");
    let e = start(&dir.join("stage_problems_at_once.toml")).unwrap_err();
    for m in ["friction.mu = 200: must be in [0, 100]", "stage[1].friction.mu = -1: must be in [0, 100]", "stage[2].friction.k_t = -5"] {
        assert!(e.contains(m), "missing `{m}` in\n{e}");
    }
}

#[test]
fn problems_that_need_the_particles_are_reported_together() {
    // a stage override with an unknown type pair and a trace of a particle that does not
    // exist: both found when the plan is built, in one report
    let text = r#"
[system.lattice]
n = [3, 3, 3]
spacing = 2.05
[interaction]
kind = "clay"
preset = "kaolinite-ph8"
[friction]
mu = 0.5
h_f = 0.2
[control]
mode = "none"
target_kpa = 1.0
[[stage]]
kind = "prepare"
[[stage]]
kind = "isotropic"
p_kpa = 0.1
friction = { mu = 0.5, h_f = 0.2, pair = [{ types = [1, 3], mu = 0.1 }] }
[output.trace]
id = 999
"#;
    let lc = LoadedConfig::from_str(text, "<test>", Path::new("."), "t", &[]).unwrap();
    let e = lc.check().err().expect("refused").to_string();
    assert!(e.contains("stage[1].friction.pair[0].types = [1, 3]"), "{e}");
    assert!(e.contains("output.trace.id = 999: no particle has this id"), "{e}");
}
