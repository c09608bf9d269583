//! Provenance record written into every output folder (`provenance.toml`).

use serde::Serialize;

/// Who ran what, when, and how.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Provenance {
    /// claymd version
    pub claymd_version: String,
    /// git commit of the build, when known
    pub git_commit: Option<String>,
    /// the command line
    pub command_line: Vec<String>,
    /// seeds used (orientation, velocity, thermostat)
    pub seeds: Vec<u64>,
    /// worker threads
    pub threads: usize,
    /// start time, UTC, RFC 3339
    pub start_time: String,
    /// host name, when known
    pub host: Option<String>,
}

impl Provenance {
    /// The record of a run that starts now: this claymd's version, the build's `git_commit`
    /// (when the front end knows it), the command line, the seeds and the worker threads; the
    /// time and the host (`/etc/hostname`) are read here.
    pub fn now(git_commit: Option<String>, command_line: Vec<String>, seeds: Vec<u64>, threads: usize) -> Provenance {
        Provenance {
            claymd_version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit,
            command_line,
            seeds,
            threads,
            start_time: utc_now(),
            host: std::fs::read_to_string("/etc/hostname").ok().map(|s| s.trim().to_string()),
        }
    }
}

/// Current UTC time as RFC 3339 (`2026-12-13T06:04:32Z`).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0) as i64;
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // civil-from-days (H. Hinnant)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, (rem / 60) % 60, rem % 60)
}
