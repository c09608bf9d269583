//! `claymd init`: write the built-in default (or a named example) as a commented TOML file,
//! with the data files it reads, for the user to edit.

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `claymd init`.
#[derive(clap::Args)]
pub struct InitArgs {
    /// example name (default: the built-in default run); `--list` shows them
    example: Option<String>,
    /// output file (default: claymd.toml, or <example>.toml)
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// overwrite existing files
    #[arg(long)]
    force: bool,
    /// list the examples
    #[arg(long)]
    list: bool,
}

/// (name, description, config text, [(data file name, contents)]).
type Example = (&'static str, &'static str, &'static str, &'static [(&'static str, &'static str)]);

const EXAMPLES: &[Example] = &[
    ("default", "the built-in default run (as `claymd run` without a config)", claymd::config::DEFAULT_CONFIG, &[]),
    ("quickstart", "two-minute Gay-Berne smoke run (the engine check)", include_str!("../../../examples/quickstart.toml"), &[]),
    (
        "lammps-parity",
        "300 Gay-Berne discs for a side-by-side check with LAMMPS",
        include_str!("../../../examples/lammps-parity/gayberne.toml"),
        &[("start.data", include_str!("../../../examples/lammps-parity/start.data"))],
    ),
    (
        "clay-pair",
        "the pH 8 clay potential on two platelets, zero steps",
        include_str!("../../../examples/clay-pair/pair.toml"),
        &[("pair.data", include_str!("../../../examples/clay-pair/pair.data"))],
    ),
    (
        "friction-slide",
        "the spring–slider experiment: one platelet dragged over another",
        include_str!("../../../examples/friction/slide.toml"),
        &[("slide.data", include_str!("../../../examples/friction/slide.data"))],
    ),
];

pub fn run(a: InitArgs) -> Result<ExitCode, claymd::Error> {
    if a.list {
        for (name, what, _, _) in EXAMPLES {
            println!("{name:<16} {what}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    let name = a.example.as_deref().unwrap_or("default");
    let Some((_, _, text, data)) = EXAMPLES.iter().find(|e| e.0 == name) else {
        return Err(claymd::Error::Argument(format!(
            "no example `{name}`; choose one of: {}",
            EXAMPLES.iter().map(|e| e.0).collect::<Vec<_>>().join(", ")
        )));
    };
    let out = a
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(if name == "default" { "claymd.toml".to_string() } else { format!("{name}.toml") }));
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty()).map(PathBuf::from).unwrap_or_else(|| PathBuf::from("."));
    let mut files = vec![(out.clone(), text.to_string())];
    for (f, body) in data.iter() {
        files.push((dir.join(f), body.to_string()));
    }
    for (p, _) in &files {
        if p.exists() && !a.force {
            return Err(claymd::Error::Argument(format!("{} exists; pass --force to overwrite it", p.display())));
        }
    }
    std::fs::create_dir_all(&dir).map_err(|e| claymd::Error::io(&dir, e))?;
    for (p, body) in &files {
        claymd::io::write_atomic(p, body.as_bytes())?;
        eprintln!("wrote {}", p.display());
    }
    eprintln!("run it with: claymd run {}", out.display());
    Ok(ExitCode::SUCCESS)
}
