//! A run attached to its output folder: steps the simulation through its plan (a plain run of
//! `steps`, or the stage schedule), writes the outputs as it goes and checkpoints.
//!
//! Stop reasons are typed; a non-finite or exploding state stops the run with the step and
//! particle id, leaving the last good checkpoint in place. Every file in the output folder is
//! either appended row by row with flushes (thermo, curves, trace, trajectory) or written
//! atomically (run.toml, provenance, checkpoint). A start and a resume build the driver with
//! the same constructor.

use super::plan::Plan;
use super::simulation::{Restored, Simulation};
use super::stage::{Outcome, StageState, WindowSample};
use super::state::{OutputLengths, RunState};
use crate::analysis::Thermo;
use crate::error::{Error, Result};
use crate::io::curves::{CurvePoint, CurvesWriter};
use crate::io::dump::DumpWriter;
use crate::io::provenance::Provenance;
use crate::io::thermo::ThermoWriter;
use crate::io::trace::{TracePoint, TraceWriter};
use crate::io::write_atomic;
use crate::math::DVec3;
use crate::system::System;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Names of the files in an output folder.
pub mod files {
    /// resolved configuration
    pub const RUN_TOML: &str = "run.toml";
    /// provenance record
    pub const PROVENANCE: &str = "provenance.toml";
    /// thermodynamic curves
    pub const THERMO: &str = "thermo.csv";
    /// trajectory
    pub const DUMP: &str = "dump.lammpstrj";
    /// checkpoint
    pub const CHECKPOINT: &str = "checkpoint.bin";
    /// one row per stage target
    pub const CURVES: &str = "curves.csv";
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// all steps done
    Completed,
    /// interrupted (Ctrl-C); a checkpoint was written
    Interrupted,
}

/// The result of a run.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// why it stopped
    pub reason: StopReason,
    /// the last step
    pub step: u64,
    /// steps done in this invocation
    pub steps_done: u64,
    /// wall time of the loop (s)
    pub wall_s: f64,
    /// observables at the last step
    pub last: Thermo,
}

/// The contact trace of one particle.
struct Trace {
    writer: TraceWriter,
    particle: usize,
    every: u64,
    x0: DVec3,
}

/// The stage schedule in progress and its curves file.
struct Schedule {
    state: StageState,
    curves: CurvesWriter,
}

/// A run attached to its output folder.
pub struct Driver {
    sim: Simulation,
    plan: Plan,
    out_dir: PathBuf,
    thermo: ThermoWriter,
    dump: DumpWriter,
    trace: Option<Trace>,
    schedule: Option<Schedule>,
    total_steps: u64,
    /// the last step closed a stage (a dump frame is due)
    stage_ended: bool,
}

fn prepare_out_dir(dir: &Path, force: bool) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let ours = [files::RUN_TOML, files::THERMO, files::DUMP, files::CHECKPOINT, files::PROVENANCE, files::CURVES];
    for f in ours {
        let p = dir.join(f);
        if p.exists() {
            if !force {
                return Err(Error::OutputExists { path: dir.to_path_buf(), found: f.to_string() });
            }
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    Ok(())
}

impl Driver {
    /// Start a new run of `system` in `out_dir` (refused if it holds a run, unless `force`).
    pub fn start(plan: Plan, system: System, out_dir: &Path, force: bool, provenance: &Provenance) -> Result<Driver> {
        let mut sim = Simulation::new(&plan, system);
        sim.setup()?;
        prepare_out_dir(out_dir, force)?;
        write_atomic(&out_dir.join(files::RUN_TOML), plan.resolved_toml.as_bytes())?;
        let prov = toml::to_string(provenance).expect("provenance serialises");
        write_atomic(&out_dir.join(files::PROVENANCE), prov.as_bytes())?;
        let x0 = plan.output.trace.as_ref().map_or(DVec3::ZERO, |t| sim.system().unwrapped(t.particle));
        let steps = plan.steps;
        let mut d = Driver::assemble(plan, sim, out_dir, StageState::default(), x0, steps)?;
        d.thermo.write(&d.sim.thermo())?;
        d.dump.write_frame(d.sim.system())?;
        d.write_trace()?;
        d.apply_target()?;
        d.checkpoint()?;
        Ok(d)
    }

    /// Continue a run in `out_dir` from its saved state (read with [`RunState::read`], its
    /// plan built from `saved.config_toml`); `steps` replaces the `run.steps` of a plain run.
    pub fn resume(plan: Plan, saved: RunState, out_dir: &Path, steps: Option<u64>) -> Result<Driver> {
        // cut the appended outputs back to the checkpoint so that no row appears twice
        let mut cut = vec![(files::THERMO.to_string(), saved.outputs.thermo), (files::DUMP.to_string(), saved.outputs.dump)];
        if let Some(t) = &plan.output.trace {
            cut.push((t.file.clone(), saved.outputs.trace));
        }
        if plan.staged() {
            cut.push((files::CURVES.to_string(), saved.outputs.curves));
        }
        for (f, len) in cut {
            let p = out_dir.join(f);
            let file = std::fs::OpenOptions::new().write(true).open(&p).map_err(|e| Error::io(&p, e))?;
            file.set_len(len).map_err(|e| Error::io(&p, e))?;
        }
        let restored = Restored {
            system: saved.system,
            neighbor: saved.neighbor,
            neighbor_builds: saved.neighbor_builds,
            ledger: saved.ledger,
            last_virial: saved.last_virial,
        };
        let sim = Simulation::restore(&plan, restored)?;
        let steps = steps.unwrap_or(plan.steps);
        let mut d = Driver::assemble(plan, sim, out_dir, saved.stage.unwrap_or_default(), saved.trace_x0, steps)?;
        // the stage decides which friction model is on; then its springs come back
        d.apply_target()?;
        d.sim.restore_contacts(&saved.contacts);
        Ok(d)
    }

    /// The one constructor: open the appended outputs of `out_dir` for the plan.
    fn assemble(plan: Plan, sim: Simulation, out_dir: &Path, stage: StageState, x0: DVec3, total_steps: u64) -> Result<Driver> {
        let trace = match &plan.output.trace {
            Some(t) => Some(Trace {
                writer: TraceWriter::open(&out_dir.join(&t.file), crate::io::trace::COLUMNS)?,
                particle: t.particle,
                every: t.every,
                x0,
            }),
            None => None,
        };
        let schedule = if plan.staged() {
            Some(Schedule { state: stage, curves: CurvesWriter::open(&out_dir.join(files::CURVES), crate::io::curves::COLUMNS)? })
        } else {
            None
        };
        Ok(Driver {
            thermo: ThermoWriter::open(&out_dir.join(files::THERMO), crate::io::thermo::COLUMNS)?,
            dump: DumpWriter::open(&out_dir.join(files::DUMP), &plan.output.dump_columns)?,
            trace,
            schedule,
            stage_ended: false,
            sim,
            plan,
            total_steps,
            out_dir: out_dir.to_path_buf(),
        })
    }

    /// The simulation.
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// The plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The last step of the run (for a schedule: an upper bound, every remaining budget spent).
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// Point the servo and the friction at the current target of the schedule (a plain run,
    /// or a finished schedule, keeps the top-level friction).
    fn apply_target(&mut self) -> Result<()> {
        let current =
            self.schedule.as_ref().and_then(|s| self.plan.targets.get(s.state.target).map(|t| (s.state.target, s.state.steps, t)));
        let friction = match current {
            Some((_, _, tg)) => &self.plan.stage_friction[tg.stage],
            None => &self.plan.friction,
        };
        if friction.as_ref() != self.sim.friction() {
            self.sim.set_friction(friction.clone());
        }
        if let Some((k, steps, tg)) = current {
            if let Some(servo) = self.sim.servo_mut() {
                servo.mode = tg.mode;
                servo.target = tg.target;
                servo.inertial_number = tg.inertial_number;
            }
            // upper bound for progress: the steps so far plus every remaining budget
            let remaining: u64 = self.plan.targets[k..].iter().map(|t| t.max_steps).sum::<u64>() - steps;
            self.total_steps = self.sim.system().step + remaining;
        }
        Ok(())
    }

    /// After a step of a staged run: sample the criteria, and close the target when they are
    /// met (or its budget is spent), writing its row of curves.csv. Returns true when the whole
    /// schedule is done.
    fn stage_step(&mut self) -> Result<bool> {
        let Some(sch) = &mut self.schedule else { return Ok(false) };
        let Some(tg) = self.plan.targets.get(sch.state.target) else { return Ok(true) };
        let sim = &self.sim;
        let (diag, ke) = sim.stress_diag_and_kinetic();
        let stress = sim.servo().map_or(0.0, |s| s.measured(diag));
        let sample = WindowSample {
            stress,
            unbalanced: sim.unbalanced(),
            force_sum: sim.last().force_sum,
            kinetic: ke,
            pair_energy: sim.last().energy.abs(),
        };
        let Outcome::Closed { converged, means, steps } = sch.state.record(tg, sample) else { return Ok(false) };
        sch.curves.write(&CurvePoint {
            thermo: sim.thermo(),
            stage: tg.stage,
            target: tg.target,
            steps,
            converged,
            sigma_window: means.stress,
            force_ratio: means.force_ratio,
            ke_ratio: means.ke_ratio,
        })?;
        let next = self.plan.targets.get(sch.state.target);
        self.stage_ended = next.is_none_or(|n| n.stage != tg.stage);
        if next.is_none() {
            return Ok(true);
        }
        self.apply_target()?;
        Ok(false)
    }

    fn write_trace(&mut self) -> Result<()> {
        let Some(t) = &mut self.trace else { return Ok(()) };
        let sim = &self.sim;
        let disp = sim.system().unwrapped(t.particle) - t.x0;
        t.writer.write(&TracePoint { time: sim.system().time, disp, contact: sim.trace_record().unwrap_or_default() })
    }

    /// Write a checkpoint of the current step.
    pub fn checkpoint(&mut self) -> Result<()> {
        let len = |p: &Path| -> Result<u64> { Ok(std::fs::metadata(p).map_err(|e| Error::io(p, e))?.len()) };
        let sim = &self.sim;
        let state = RunState {
            claymd_version: env!("CARGO_PKG_VERSION").to_string(),
            config_toml: self.plan.resolved_toml.clone(),
            system: sim.system().clone(),
            neighbor: sim.neighbor_list().reference.clone(),
            neighbor_builds: sim.neighbor_list().builds,
            ledger: sim.ledger(),
            contacts: sim.contact_records(),
            last_virial: sim.last().virial,
            stage: self.schedule.as_ref().map(|s| s.state.clone()),
            outputs: OutputLengths {
                thermo: len(self.thermo.path())?,
                dump: len(self.dump.path())?,
                trace: match &self.trace {
                    Some(t) => len(t.writer.path())?,
                    None => 0,
                },
                curves: match &self.schedule {
                    Some(s) => len(s.curves.path())?,
                    None => 0,
                },
            },
            trace_x0: self.trace.as_ref().map_or(DVec3::ZERO, |t| t.x0),
        };
        state.write(&self.out_dir.join(files::CHECKPOINT))
    }

    /// Step until the run is done or an interrupt. `progress(step, total)` is called as it goes.
    pub fn run(&mut self, interrupt: &AtomicBool, progress: &mut dyn FnMut(u64, u64)) -> Result<RunSummary> {
        let t0 = std::time::Instant::now();
        let first = self.sim.system().step;
        let out = self.plan.output.clone();
        let mut reason = StopReason::Completed;
        if self.schedule.as_ref().is_some_and(|s| s.state.target >= self.plan.targets.len()) {
            self.total_steps = self.sim.system().step;
        }
        while self.sim.system().step < self.total_steps {
            if interrupt.load(Ordering::Relaxed) {
                reason = StopReason::Interrupted;
                break;
            }
            self.sim.step()?;
            let s = self.sim.system().step;
            if self.stage_step()? {
                self.total_steps = s;
            }
            if s % out.thermo_every == 0 || s == self.total_steps {
                self.thermo.write(&self.sim.thermo())?;
            }
            // a frame at the end of each stage (for its picture) and every `dump_every` steps
            if out.dump_every > 0 && (s % out.dump_every == 0 || std::mem::take(&mut self.stage_ended)) {
                self.dump.write_frame(self.sim.system())?;
            }
            if self.trace.as_ref().is_some_and(|t| s % t.every == 0) {
                self.write_trace()?;
            }
            if out.checkpoint_every > 0 && s % out.checkpoint_every == 0 && s != self.total_steps {
                self.checkpoint()?;
            }
            if s % 16 == 0 || s == self.total_steps {
                progress(s, self.total_steps);
            }
        }
        self.checkpoint()?;
        Ok(RunSummary {
            reason,
            step: self.sim.system().step,
            steps_done: self.sim.system().step - first,
            wall_s: t0.elapsed().as_secs_f64(),
            last: self.sim.thermo(),
        })
    }
}
