//! Output regression: short runs of the built-in default, `examples/quickstart.toml` and
//! `examples/friction/slide.toml` must write byte-identical `thermo.csv`, `curves.csv`, trace
//! and trajectory files to the recorded ones in `tests/golden/`. Refactoring must not change a
//! single byte of what users read; a physics change that is meant to change the outputs
//! re-records them with `CLAYMD_BLESS=1 cargo test --release --test regression` and says so
//! in its commit.
//!
//! The small files are kept whole, so a failure shows the first differing line; the large
//! ones (trajectories, per-step traces) as their length and FNV-1a 64 digest.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A recorded case: the command line after `claymd run`, the files kept whole and the files
/// kept as digests.
struct Case {
    name: &'static str,
    args: &'static [&'static str],
    whole: &'static [&'static str],
    digested: &'static [&'static str],
}

const CASES: &[Case] = &[
    Case {
        name: "default",
        // the built-in default: prepare, isotropic without friction, the loop with friction
        args: &[
            "--set",
            "stage[1].max_steps=600",
            "--set",
            "stage[1].on_budget=\"continue\"",
            "--set",
            "stage[2].max_steps=150",
            "--set",
            "stage[2].on_budget=\"continue\"",
            "--set",
            "stage[1].relax_iterations=100",
            "--set",
            "stage[2].relax_iterations=50",
            "--set",
            "output.thermo_every=50",
            "--set",
            "output.dump.every=500",
        ],
        whole: &["thermo.csv", "curves.csv", "run.toml"],
        digested: &["dump.lammpstrj"],
    },
    Case {
        name: "quickstart",
        args: &["examples/quickstart.toml", "--set", "run.steps=300", "--set", "output.thermo_every=20", "--set", "output.dump.every=150"],
        whole: &["thermo.csv"],
        digested: &["dump.lammpstrj"],
    },
    Case {
        name: "slide",
        // friction with prescribed motion and the per-step contact trace
        args: &["examples/friction/slide.toml", "--set", "run.steps=1500", "--set", "output.thermo_every=50"],
        whole: &["thermo.csv"],
        digested: &["slide.csv", "dump.lammpstrj"],
    },
];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
}

fn digest_line(name: &str, bytes: &[u8]) -> String {
    format!("{name} {} {:016x}\n", bytes.len(), fnv1a64(bytes))
}

fn first_difference(a: &str, b: &str) -> String {
    for (n, (x, y)) in a.lines().zip(b.lines()).enumerate() {
        if x != y {
            return format!("line {}:\n  recorded: {x}\n  now:      {y}", n + 1);
        }
    }
    format!("lengths differ: {} recorded lines, {} now", a.lines().count(), b.lines().count())
}

#[test]
fn outputs_are_byte_identical_to_the_recorded_runs() {
    let bless = std::env::var_os("CLAYMD_BLESS").is_some();
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let tmp = std::env::temp_dir().join(format!("claymd-regression-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let mut failures = Vec::new();
    for case in CASES {
        let out = tmp.join(case.name);
        let o = Command::new(env!("CARGO_BIN_EXE_claymd"))
            .arg("run")
            .args(case.args)
            .args(["--quiet", "--threads", "2", "--output"])
            .arg(&out)
            .current_dir(repo())
            .output()
            .expect("run claymd");
        assert!(o.status.success(), "{}: {}", case.name, String::from_utf8_lossy(&o.stderr));
        let dir = golden.join(case.name);
        let mut digests = String::new();
        for f in case.digested {
            digests.push_str(&digest_line(f, &std::fs::read(out.join(f)).unwrap()));
        }
        if bless {
            std::fs::create_dir_all(&dir).unwrap();
            for f in case.whole {
                std::fs::copy(out.join(f), dir.join(f)).unwrap();
            }
            std::fs::write(dir.join("digests.txt"), &digests).unwrap();
            continue;
        }
        for f in case.whole {
            let now = std::fs::read_to_string(out.join(f)).unwrap();
            let recorded = std::fs::read_to_string(dir.join(f)).unwrap_or_default();
            if now != recorded {
                failures.push(format!("{}/{f} differs ({}): {}", case.name, out.display(), first_difference(&recorded, &now)));
            }
        }
        let recorded = std::fs::read_to_string(dir.join("digests.txt")).unwrap_or_default();
        if digests != recorded {
            failures.push(format!("{} digests differ ({}):\n  recorded: {recorded}\n  now:      {digests}", case.name, out.display()));
        }
    }
    assert!(failures.is_empty(), "outputs changed:\n{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&tmp);
}
