//! Run configuration: the schema read from TOML, `--set` overrides, one validation pass and
//! the checked [`Plan`](crate::protocol::Plan) built from it. Units are the internal ones
//! (µm, pg, µs, K) unless a key says otherwise. The reference is `docs/config.md`.
//!
//! Every entry point collects all problems of a file in one pass and reports them with key
//! path, value and allowed range; nothing after the plan unwraps an optional key.

mod clay_params;
mod loading;
mod output;
mod overrides;
mod plan;
mod run;
mod schema;
mod validate;

pub use clay_params::{parameter_file, ClayParamFile, DomainPairConfig, CLAY_PRESETS};
pub use loading::*;
pub use output::*;
pub use overrides::apply_override;
pub use plan::*;
pub use run::{checkpointed_run, results_kept, resume, run_complete};
pub use schema::*;
pub use validate::validate;

use crate::error::{Error, Result};
use clay_params::{resolve_clay_source, validate_clay_tables};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The built-in default run (`claymd run` without a config): also `examples/quickstart.toml`.
pub const DEFAULT_CONFIG: &str = include_str!("../presets/default.toml");

/// A configuration read from text, with the folder that relative paths are taken from.
#[derive(Clone, Debug)]
pub struct LoadedConfig {
    /// the parsed configuration
    pub config: Config,
    /// folder of the config file (relative `system.data` is resolved against it)
    pub base_dir: PathBuf,
    /// name for messages (file path or `<built-in default>`)
    pub origin: String,
    /// stem used for the default output folder `runs/<name>/`
    pub name: String,
}

impl LoadedConfig {
    /// Parse TOML text, apply overrides, deserialise and validate.
    pub fn from_str(text: &str, origin: &str, base_dir: &Path, name: &str, overrides: &[String]) -> Result<Self> {
        let parse_err = |message: String| Error::ConfigParse { path: origin.to_string(), message };
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| parse_err(e.to_string()))?;
        if table.contains_key("config") && table.contains_key("axes") {
            return Err(parse_err(
                "this is a sweep file (it has `config` and `[axes]`), not a run configuration: run it with `claymd sweep FILE` (`--dry-run` lists its runs; docs/sweep.md)".into(),
            ));
        }
        for o in overrides {
            apply_override(&mut table, o).map_err(parse_err)?;
        }
        let config: Config = if overrides.is_empty() {
            toml::from_str(text).map_err(|e: toml::de::Error| parse_err(e.to_string()))?
        } else {
            Config::deserialize(toml::Value::Table(table)).map_err(|e| parse_err(format!("after --set: {e}")))?
        };
        let mut config = config;
        let problems = validate(&config);
        if !problems.is_empty() {
            return Err(Error::ConfigInvalid { path: origin.to_string(), problems });
        }
        if config.interaction.kind == InteractionKind::Clay {
            resolve_clay_source(&mut config.interaction, base_dir)?;
            let problems = validate_clay_tables(&config.interaction);
            if !problems.is_empty() {
                return Err(Error::ConfigInvalid { path: origin.to_string(), problems });
            }
        }
        Ok(LoadedConfig { config, base_dir: base_dir.to_path_buf(), origin: origin.to_string(), name: name.to_string() })
    }

    /// Read a config file.
    pub fn from_file(path: &Path, overrides: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("run").to_string();
        Self::from_str(&text, &path.display().to_string(), &base, &name, overrides)
    }

    /// The seeds of the run's random streams, those it has: the lattice's orientations, the
    /// initial velocities, the thermostat.
    pub fn seeds(&self) -> Vec<u64> {
        let c = &self.config;
        let mut seeds: Vec<u64> = c.system.lattice.iter().map(|l| l.seed).chain(c.system.velocity.iter().map(|v| v.seed)).collect();
        seeds.push(c.thermostat.seed);
        seeds
    }

    /// The built-in default configuration.
    pub fn builtin(overrides: &[String]) -> Result<Self> {
        Self::from_str(DEFAULT_CONFIG, "<built-in default>", Path::new("."), "default", overrides)
    }

    /// Absolute path of the data file, if any.
    pub fn data_path(&self) -> Option<PathBuf> {
        self.config.system.data.as_ref().map(|d| {
            let p = if d.is_absolute() { d.clone() } else { self.base_dir.join(d) };
            std::path::absolute(&p).unwrap_or(p)
        })
    }

    /// The run folder a `prepare` stage takes its sample from (`stage[0].from`), resolved
    /// against the config's folder.
    pub fn from_path(&self) -> Option<PathBuf> {
        self.config.stage.first().and_then(|s| s.from.as_ref()).map(|d| {
            let p = if d.is_absolute() { d.clone() } else { self.base_dir.join(d) };
            std::path::absolute(&p).unwrap_or(p)
        })
    }

    /// The fully resolved configuration as TOML (data and `from` paths made absolute), for
    /// `run.toml`.
    pub fn resolved_toml(&self) -> String {
        let mut c = self.config.clone();
        c.system.data = self.data_path();
        if let Some(s) = c.stage.first_mut() {
            s.from = self.from_path();
        }
        toml::to_string(&c).expect("config serialises")
    }

    /// The resolved configuration for the `run.toml` of the run folder `dir`: as
    /// [`resolved_toml`](Self::resolved_toml), with the data and `from` paths relative to `dir`
    /// where the two share more than the root. Read back from `dir` (`claymd run DIR/run.toml`,
    /// a resume, a sweep's check of kept results) they name the same files, and a folder of
    /// runs moved or committed as a whole names no machine's paths.
    pub fn resolved_toml_in(&self, dir: &Path) -> String {
        let mut c = self.config.clone();
        let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
        c.system.data = self.data_path().map(|p| relative_path(&p, &dir));
        if let Some(s) = c.stage.first_mut() {
            s.from = self.from_path().map(|p| relative_path(&p, &dir));
        }
        toml::to_string(&c).expect("config serialises")
    }
}

/// `target` relative to the folder `base` (both absolute), component by component; `target`
/// itself where they share no more than the root.
fn relative_path(target: &Path, base: &Path) -> PathBuf {
    let (t, b): (Vec<_>, Vec<_>) = (target.components().collect(), base.components().collect());
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common <= 1 {
        return target.to_path_buf();
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    if out.as_os_str().is_empty() {
        out.push(".");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::Rotation;

    #[test]
    fn run_toml_names_its_files_relative_to_the_run_folder() {
        assert_eq!(relative_path(Path::new("/a/b/prep"), Path::new("/a/b/run")), PathBuf::from("../prep"));
        assert_eq!(relative_path(Path::new("/a/x/y.data"), Path::new("/a/b/c")), PathBuf::from("../../x/y.data"));
        assert_eq!(relative_path(Path::new("/a/b"), Path::new("/a/b")), PathBuf::from("."));
        assert_eq!(relative_path(Path::new("/x/y"), Path::new("/a/b")), PathBuf::from("/x/y"), "only the root in common");
        let text = include_str!("../../../../examples/friction/slide.toml");
        let lc = LoadedConfig::from_str(text, "slide.toml", Path::new("/w/ex"), "slide", &[]).unwrap();
        let run = Path::new("/w/runs/r");
        let t: toml::Table = lc.resolved_toml_in(run).parse().unwrap();
        assert_eq!(t["system"]["data"].as_str(), Some("../../ex/slide.data"));
        // read back from the run folder, it names the same file
        let back = LoadedConfig::from_str(&lc.resolved_toml_in(run), "run.toml", run, "r", &[]).unwrap();
        assert_eq!(back.data_path(), Some(run.join("../../ex/slide.data")));
    }

    #[test]
    fn builtin_default_is_valid() {
        LoadedConfig::builtin(&[]).unwrap();
    }

    #[test]
    fn builtin_default_is_the_small_compression_experiment() {
        let c = LoadedConfig::builtin(&[]).unwrap().config;
        let kinds: Vec<StageKind> = c.stage.iter().map(|s| s.kind).collect();
        assert_eq!(kinds, vec![StageKind::Prepare, StageKind::Isotropic, StageKind::Oedometer]);
        assert_eq!(c.stage[1].p_kpa, Some(0.1));
        // μ = 1.0, h_f = 200 nm at the top level; the isotropic stage prepares without friction
        let f = c.friction.as_ref().unwrap();
        assert_eq!((f.mu, f.h_f), (1.0, 0.2));
        assert_eq!(c.stage[1].friction.as_ref().map(|f| f.mu), Some(0.0));
        assert!(c.stage[2].friction.is_none());
        let raw: toml::Table = DEFAULT_CONFIG.parse().unwrap();
        assert_eq!(raw["interaction"]["preset"].as_str(), Some("kaolinite-ph8"), "pH 8");
        // an unload–reload loop through 200 (A), 10 (B) and 1000 (C) kPa
        let t = c.stage[2].targets();
        let a = t.iter().position(|&x| x == 200.0).unwrap();
        assert!(t[a + 1] < 200.0 && t.contains(&10.0) && *t.last().unwrap() == 1000.0, "{t:?}");
        let l = c.system.lattice.as_ref().unwrap();
        assert!(l.n.iter().product::<usize>() < 1000, "a few hundred platelets");
        // examples/default.toml is the same file, for sweeps and editing
        let copy = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/default.toml");
        assert_eq!(std::fs::read_to_string(copy).unwrap(), DEFAULT_CONFIG, "examples/default.toml differs from the built-in default");
        // the engine's smoke run is kept as an example
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/quickstart.toml");
        assert!(LoadedConfig::from_file(&path, &[]).unwrap().config.stage.is_empty());
    }

    #[test]
    fn overrides_set_nested_keys_and_typed_values() {
        let c = LoadedConfig::builtin(&["run.steps=2000".into(), "integrator.rotation=richardson".into()]).unwrap();
        assert_eq!(c.config.run.steps, 2000);
        assert_eq!(c.config.integrator.rotation, Rotation::Richardson);
        let e = LoadedConfig::builtin(&["run.stepz=3".into()]).unwrap_err().to_string();
        assert!(e.contains("unknown field `stepz`"), "{e}");
    }

    #[test]
    fn overrides_index_arrays_of_tables() {
        let st = StageConfig {
            kind: StageKind::Oedometer,
            p_kpa: None,
            targets_kpa: vec![0.1],
            log_steps: vec![[0.1, 200.0, 10.0], [200.0, 10.0, 10.0], [10.0, 1000.0, 10.0]],
            tolerance: 0.01,
            window: Window::Steps(1),
            max_steps: 1,
            force_ratio: 0.0,
            torque_ratio: 0.0,
            ke_ratio: 0.0,
            creep: 0.0,
            relax: RelaxMethod::Dynamics,
            on_budget: OnBudget::Continue,
            strain_increment: 0.01,
            relax_iterations: 1,
            on_tension: OnTension::FireBox,
            overshoot: 0.0,
            inertial_number: None,
            preconditioner: None,
            from: None,
            friction: None,
            servo: None,
            hold: 0,
        };
        let t = st.targets();
        // 0.1 → 200: 3.30 decades at ≥ 10 per decade = 34 even steps; 200 → 10: 14; 10 → 1000: 20
        assert_eq!(t.len(), 1 + 34 + 14 + 20);
        assert_eq!((t[0], t[34], t[34 + 14], t[68]), (0.1, 200.0, 10.0, 1000.0));
        assert_eq!(t[10], 0.1 * 10f64.powf(2000f64.log10() * 10.0 / 34.0));
        assert!(t[35] < 200.0 && t[35] > 150.0, "the way down: {}", t[35]);
        let mut t: toml::Table = "[[stage]]\nkind = \"prepare\"\n[[stage]]\nkind = \"isotropic\"\np_kpa = 0.1\n".parse().unwrap();
        apply_override(&mut t, "stage[1].p_kpa=0.5").unwrap();
        apply_override(&mut t, "stage[1].friction.mu=0.25").unwrap();
        let st = t["stage"].as_array().unwrap();
        assert_eq!(st[1]["p_kpa"].as_float(), Some(0.5));
        assert_eq!(st[1]["friction"]["mu"].as_float(), Some(0.25));
        let e = apply_override(&mut t, "stage[2].p_kpa=1").unwrap_err();
        assert!(e.contains("index out of range (it has 2)"), "{e}");
        let e = apply_override(&mut t, "stage[x].p_kpa=1").unwrap_err();
        assert!(e.contains("the index must be a number"), "{e}");
    }

    #[test]
    fn all_problems_are_reported_at_once() {
        let e = LoadedConfig::builtin(&["integrator.timestep=-1".into(), "neighbor.skin=-0.1".into()]).unwrap_err().to_string();
        assert!(e.contains("integrator.timestep = -1: must be in (0, 1] µs"), "{e}");
        assert!(e.contains("neighbor.skin = -0.1: must be in [0, 10] µm"), "{e}");
    }
}
