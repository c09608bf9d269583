//! The Python package's tests (crates/claymd-py/tests) under `cargo test`, so that the README's
//! one test command runs them too. They need the package installed (`pip install
//! ./crates/claymd-py`) with pytest; without them this test says so and passes, unless
//! `CLAYMD_REQUIRE_PYTHON=1` (as `.ci/run` sets after installing them).

use std::path::Path;
use std::process::Command;

#[test]
fn the_python_package_passes_its_tests() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let found = Command::new(&python).args(["-c", "import claymd, pytest"]).output();
    let required = std::env::var_os("CLAYMD_REQUIRE_PYTHON").is_some_and(|v| v == "1");
    match found {
        Ok(o) if o.status.success() => {}
        other => {
            let why = match other {
                Ok(o) => String::from_utf8_lossy(&o.stderr).trim().to_string(),
                Err(e) => e.to_string(),
            };
            assert!(!required, "CLAYMD_REQUIRE_PYTHON=1 but the package cannot be imported: {why}");
            eprintln!("skipped: the claymd Python package or pytest is not installed ({why}); pip install ./crates/claymd-py pytest");
            return;
        }
    }
    let status = Command::new(&python)
        .args(["-m", "pytest", "-q", "crates/claymd-py/tests"])
        .current_dir(&root)
        .env("CLAYMD_BIN", env!("CARGO_BIN_EXE_claymd"))
        .status()
        .expect("python3 runs");
    assert!(status.success(), "pytest crates/claymd-py/tests failed");
}
