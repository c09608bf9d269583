//! Golden bad-input files: every file in `tests/bad_input/` whose first line reads
//! `# expect: MESSAGE` must fail with an error containing MESSAGE, without panicking.
//! `.toml` files go through the whole start-up path of a run (parse, validate, read data,
//! build the interaction, neighbour list and overlap check); `.data` files through the
//! LAMMPS data reader. Files without an expectation are helpers (data read by a config).

use claymd::io::config::LoadedConfig;
use claymd::protocol::runner::{initial_system, Simulation};
use std::path::Path;

fn start(path: &Path) -> Result<(), String> {
    let lc = LoadedConfig::from_file(path, &[]).map_err(|e| e.to_string())?;
    let sys = initial_system(&lc).map_err(|e| e.to_string())?;
    let mut sim = Simulation::new(&lc.config, sys).map_err(|e| e.to_string())?;
    sim.setup().map_err(|e| e.to_string())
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
