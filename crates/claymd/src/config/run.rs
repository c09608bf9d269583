//! From a configuration to a running [`Driver`]: the initial particles (data file, lattice or
//! another run's end state), the plan, and the resumption of a run from its checkpoint.

use super::LoadedConfig;
use crate::error::{Error, Result};
use crate::io::lammps_data;
use crate::io::provenance::Provenance;
use crate::neighbor::NeighborList;
use crate::protocol::prepare;
use crate::protocol::{files, Driver, Plan, RunState};
use crate::system::{Species, System};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;

impl LoadedConfig {
    /// The initial particles: another run's end state (`stage[0].from`, its clock restarted
    /// at 0), a LAMMPS data file or a lattice; then the initial velocities.
    pub fn initial_system(&self) -> Result<System> {
        let c = &self.config;
        if let Some(dir) = self.from_path() {
            let path = dir.join(files::CHECKPOINT);
            if !path.is_file() {
                return Err(Error::Protocol(format!("stage[0].from = {}: no run there (no {})", dir.display(), files::CHECKPOINT)));
            }
            let saved = RunState::read(&path)?;
            if !run_complete(&dir)? {
                return Err(Error::Protocol(format!(
                    "stage[0].from = {}: that run has not finished; finish it (claymd resume) before branching from it",
                    dir.display()
                )));
            }
            let mut sys = saved.system;
            sys.step = 0;
            sys.time = 0.0;
            return Ok(sys);
        }
        let mut sys = match (self.data_path(), &c.system.lattice) {
            (Some(path), _) => lammps_data::read(&path)?,
            (None, Some(l)) => {
                let radii = 0.5 * crate::math::DVec3::from_array(l.diameters);
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(l.seed);
                prepare::lattice(l.n, l.spacing, Species::new(radii, l.density), l.orientation, &mut rng)
            }
            (None, None) => return Err(Error::Protocol("[system]: give `data` or `[system.lattice]`".into())),
        };
        if let Some(v) = &c.system.velocity {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(v.seed);
            prepare::assign_velocities(&mut sys, v.temperature, &mut rng);
        }
        Ok(sys)
    }

    /// The initial particles and the checked plan for them.
    pub fn prepare(&self) -> Result<(Plan, System)> {
        let system = self.initial_system()?;
        let plan = self.plan(&system)?;
        Ok((plan, system))
    }

    /// Everything `claymd validate` checks: the file, the particles, the plan, and that no two
    /// particles overlap (a neighbour list is built; no forces are computed). Returns the plan
    /// and the particles.
    pub fn check(&self) -> Result<(Plan, System)> {
        let (plan, mut system) = self.prepare()?;
        let mut nl = NeighborList::new(plan.model.cutoff(), plan.skin);
        nl.build(&mut system)?;
        prepare::check_overlaps(&system, &nl)?;
        Ok((plan, system))
    }

    /// Start this run in `out_dir` (refused if it holds a run, unless `force`).
    pub fn start(&self, out_dir: &Path, force: bool, provenance: &Provenance) -> Result<Driver> {
        let (mut plan, system) = self.prepare()?;
        plan.resolved_toml = self.resolved_toml_in(out_dir);
        Driver::start(plan, system, out_dir, force, provenance)
    }
}

/// Continue the run in `out_dir` from its checkpoint; `steps` replaces `run.steps` of a plain
/// run; `overrides` (`key=value`, as `--set`) change the saved configuration from here on,
/// for example a larger `stage[N].max_steps` for a target that spent its budget. The changed
/// configuration replaces `run.toml` and is saved in the following checkpoints.
pub fn resume(out_dir: &Path, steps: Option<u64>, overrides: &[String]) -> Result<Driver> {
    let path = out_dir.join(files::CHECKPOINT);
    let saved = RunState::read(&path)?;
    let lc = LoadedConfig::from_str(&saved.config_toml, &path.display().to_string(), out_dir, "resume", overrides)?;
    let mut plan = lc.plan(&saved.system)?;
    plan.resolved_toml = lc.resolved_toml_in(out_dir);
    if !overrides.is_empty() {
        crate::io::write_atomic(&out_dir.join(files::RUN_TOML), plan.resolved_toml.as_bytes())?;
    }
    Driver::resume(plan, saved, out_dir, steps)
}

/// Whether `dir` holds the kept results of a finished staged run of `config_toml` (a run
/// configuration) without its checkpoint, as a study commits them: no `checkpoint.bin`, a
/// `curves.csv` with a row for every target of the schedule, and a `run.toml` that resolves to
/// what `config_toml` resolves to. In that comparison a prepare stage's `from` counts by its
/// last component (the content-named preparation folder), so that kept results survive a move
/// of the tree; and the step budgets (`max_steps`) may differ where every target of the kept
/// run converged within the budget `config_toml` gives its stage, since a budget that is not
/// reached does not change a run (a run resumed with a larger budget is so recognised).
pub fn results_kept(dir: &Path, config_toml: &str) -> Result<bool> {
    if dir.join(files::CHECKPOINT).exists() {
        return Ok(false);
    }
    let path = dir.join(files::RUN_TOML);
    let Ok(saved) = std::fs::read_to_string(&path) else { return Ok(false) };
    let lc = LoadedConfig::from_str(config_toml, &path.display().to_string(), dir, "check", &[])?;
    let targets = super::plan::target_count(&lc.config);
    let curves = dir.join(files::CURVES);
    if targets == 0 || !curves.exists() || crate::io::curves::read(&curves)?.len() < targets {
        return Ok(false);
    }
    same_run(dir, &saved, &lc, true)
}

/// The run whose checkpoint is in `dir` (which must hold one), measured against
/// `config_toml`: `Some(finished)` if it is a run of that configuration (its saved
/// configuration resolves to the same, a prepare stage's `from` counted by its folder name;
/// for a finished run the step budgets may differ where every target converged within the
/// budget of `config_toml`, as for [`results_kept`]), `None` if it is a run of another one. A
/// sweep uses it not to count, or resume, a run of another configuration as one of its own.
pub fn checkpointed_run(dir: &Path, config_toml: &str) -> Result<Option<bool>> {
    let path = dir.join(files::CHECKPOINT);
    let saved = RunState::read(&path)?;
    let lc = LoadedConfig::from_str(config_toml, &path.display().to_string(), dir, "check", &[])?;
    let finished = finished(dir, &saved)?;
    Ok(same_run(dir, &saved.config_toml, &lc, finished)?.then_some(finished))
}

/// The comparison behind [`results_kept`] and [`checkpointed_run`]: `saved` (a run's configuration)
/// against `lc`, both resolved with `dir` as their folder; budgets may differ only for a
/// `finished` run whose `curves.csv` shows every target converged within `lc`'s budgets.
fn same_run(dir: &Path, saved: &str, lc: &LoadedConfig, finished: bool) -> Result<bool> {
    let origin = dir.join(files::RUN_TOML).display().to_string();
    // both resolved (defaults filled in), so that a generated configuration and the run.toml
    // its run wrote compare equal
    let Ok(kept) = LoadedConfig::from_str(saved, &origin, dir, "check", &[]) else { return Ok(false) };
    let (a, b) = (kept.resolved_toml(), lc.resolved_toml());
    if comparable(&a, false).is_some() && comparable(&a, false) == comparable(&b, false) {
        return Ok(true);
    }
    if !finished || comparable(&a, true).is_none() || comparable(&a, true) != comparable(&b, true) {
        return Ok(false);
    }
    let curves = dir.join(files::CURVES);
    if !curves.exists() {
        return Ok(false);
    }
    // the file's stage numbers count from 1
    let within = |r: &crate::analysis::curves::CurveRow| {
        r.converged && r.stage >= 1 && lc.config.stage.get(r.stage - 1).is_some_and(|st| r.steps <= st.max_steps)
    };
    Ok(crate::io::curves::read(&curves)?.iter().all(within))
}

/// A resolved configuration as a TOML table with a prepare stage's `from` cut to its last
/// component, and without the stages' `max_steps` if `drop_budgets`; `None` if it does not
/// parse.
fn comparable(text: &str, drop_budgets: bool) -> Option<toml::Table> {
    let mut t: toml::Table = text.parse().ok()?;
    if let Some(stages) = t.get_mut("stage").and_then(|s| s.as_array_mut()) {
        if let Some(toml::Value::String(p)) = stages.first_mut().and_then(|s| s.get_mut("from")) {
            *p = Path::new(p.as_str()).file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
        }
        if drop_budgets {
            for st in stages.iter_mut().filter_map(|s| s.as_table_mut()) {
                st.remove("max_steps");
            }
        }
    }
    Some(t)
}

/// Whether the run in `dir` has finished: its checkpoint is at the last step of `run.steps`,
/// or past the last target of its stage schedule. A folder without a checkpoint is not.
pub fn run_complete(dir: &Path) -> Result<bool> {
    let path = dir.join(files::CHECKPOINT);
    if !path.exists() {
        return Ok(false);
    }
    finished(dir, &RunState::read(&path)?)
}

/// Whether the saved state of the run in `dir` is finished (see [`run_complete`]).
fn finished(dir: &Path, saved: &RunState) -> Result<bool> {
    let path = dir.join(files::CHECKPOINT);
    let lc = LoadedConfig::from_str(&saved.config_toml, &path.display().to_string(), dir, "check", &[])?;
    Ok(match &saved.stage {
        // a last target still held is not finished (its row comes when the hold ends)
        Some(st) if !lc.config.stage.is_empty() => st.target >= super::plan::target_count(&lc.config) && st.held.is_none(),
        _ => saved.system.step >= lc.config.run.steps,
    })
}
