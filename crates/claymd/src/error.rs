//! Typed errors at the library boundary.

use std::path::PathBuf;

/// One problem found while validating a configuration: where, what value, what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigProblem {
    /// dotted key path, e.g. `integrator.timestep`
    pub path: String,
    /// the offending value as written
    pub value: String,
    /// what would be accepted
    pub allowed: String,
}

/// For problems of `[[stage]]` keys: how `stage[i]` counts, beside `curves.csv`'s stage column.
fn stage_note(problems: &[ConfigProblem]) -> &'static str {
    if problems.iter().any(|p| p.path.starts_with("stage[")) {
        "\n  (stage[i] counts the [[stage]] tables from 0, as --set paths do; curves.csv, the figures and the progress number stages from 1)"
    } else {
        ""
    }
}

impl std::fmt::Display for ConfigProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} = {}: {}", self.path, self.value, self.allowed)
    }
}

/// Every error claymd's library reports.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The configuration text could not be parsed (syntax, unknown key, wrong type).
    #[error("{path}: {message}")]
    ConfigParse {
        /// file (or `<built-in default>`)
        path: String,
        /// parser message, naming the key
        message: String,
    },
    /// The configuration parsed but has invalid values; all problems are listed.
    #[error("{path}: invalid configuration\n{}{}", problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"), stage_note(problems))]
    ConfigInvalid {
        /// file (or `<built-in default>`)
        path: String,
        /// every problem found
        problems: Vec<ConfigProblem>,
    },
    /// A malformed LAMMPS data file.
    #[error("{}:{line}: {message}", path.display())]
    DataFile {
        /// the data file
        path: PathBuf,
        /// 1-based line number (0 when the whole file is concerned)
        line: usize,
        /// what is wrong
        message: String,
    },
    /// Particles coincide or interpenetrate too far to start from.
    #[error("particles {id_i} and {id_j} overlap: {message}")]
    Overlap {
        /// first particle id
        id_i: u64,
        /// second particle id
        id_j: u64,
        /// detail (distance, gap)
        message: String,
    },
    /// The box is too small for the cut-off and skin, or otherwise unusable.
    #[error("box: {0}")]
    Box(String),
    /// A protocol step cannot be carried out (e.g. branching from an unfinished run).
    #[error("protocol: {0}")]
    Protocol(String),
    /// The model cannot handle the given input (e.g. a shape it does not implement).
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A command-line argument the command cannot use (the message names the flag or file).
    #[error("{0}")]
    Argument(String),
    /// The dynamics became non-finite or exploded.
    #[error("run became unstable at step {step}: particle {particle} {what}")]
    Unstable {
        /// step at which the problem was detected
        step: u64,
        /// particle id
        particle: u64,
        /// what was non-finite or too large
        what: String,
    },
    /// A checkpoint could not be read or does not fit.
    #[error("checkpoint {}: {message}", path.display())]
    Checkpoint {
        /// the checkpoint file
        path: PathBuf,
        /// what is wrong
        message: String,
    },
    /// The output folder already holds a run.
    #[error("output folder {} already holds a run (found {}); choose another --output or pass --force", path.display(), found)]
    OutputExists {
        /// the folder
        path: PathBuf,
        /// the file that shows a run is there
        found: String,
    },
    /// File-system error, with the path concerned.
    #[error("{}: {source}", path.display())]
    Io {
        /// the file or folder
        path: PathBuf,
        /// the underlying error
        source: std::io::Error,
    },
}

/// Result alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Wrap an I/O error with its path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stage_problem_says_how_stages_are_counted() {
        let p = |path: &str| ConfigProblem { path: path.into(), value: "1".into(), allowed: "≥ 2".into() };
        let with = Error::ConfigInvalid { path: "a.toml".into(), problems: vec![p("stage[2].max_steps")] }.to_string();
        assert!(with.contains("stage[2].max_steps = 1") && with.contains("counts the [[stage]] tables from 0"), "{with}");
        let without = Error::ConfigInvalid { path: "a.toml".into(), problems: vec![p("friction.mu")] }.to_string();
        assert!(!without.contains("[[stage]]"), "{without}");
    }
}
