//! A run attached to its output folder: steps the simulation through its plan (a plain run of
//! `steps`, or the stage schedule), writes the outputs as it goes and checkpoints.
//!
//! Stop reasons are typed; a non-finite or exploding state stops the run with the step and
//! particle id, leaving the last good checkpoint in place. Every file in the output folder is
//! either appended row by row with flushes (thermo, curves, trace, trajectory) or written
//! atomically (run.toml, provenance, checkpoint). A start and a resume build the driver with
//! the same constructor.

use super::plan::Plan;
use super::plan::{OnTension, RelaxMethod, Target};
use super::simulation::{BoxDof, FireIteration, Restored, Simulation};
use super::stage::{Equilibrium, Held, Outcome, StageState, Undo, WindowSample};
use super::state::{OutputLengths, RunState};
use crate::analysis::Thermo;
use crate::control::ControlMode;
use crate::error::{Error, Result};
use crate::integrate::fire::{FireParams, FireState};
use crate::io::curves::{CurvePoint, CurvesWriter};
use crate::io::dump::DumpWriter;
use crate::io::gaps::{GapRow, GapsWriter};
use crate::io::gsd::{FrameLog, GsdWriter};
use crate::io::provenance::Provenance;
use crate::io::thermo::ThermoWriter;
use crate::io::trace::{TracePoint, TraceWriter};
use crate::io::vtu::VtuWriter;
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
    /// gap histogram per stage target
    pub const GAPS: &str = "gaps.csv";
    /// the VTK collection of `[output.vtu]` (its frames are in [`crate::io::vtu::FRAMES_DIR`])
    pub const VTU: &str = crate::io::vtu::COLLECTION;
    /// the GSD trajectory of `[output.gsd]`
    pub const GSD: &str = crate::io::gsd::FILE;
}

/// Where a run is, as [`Driver::run_with`] reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// the current step
    pub step: u64,
    /// the most steps the run can still take to (the targets' budgets for a staged run)
    pub total: u64,
    /// the current stage (from 1, as in curves.csv) and its target (kPa); None for a plain run
    pub target: Option<(usize, f64)>,
    /// the controlled stress of the current target (kPa; p', σ'v, or for an each-axis
    /// target the normal stress farthest from it), or p' for a plain run
    pub stress: f64,
    /// the void ratio
    pub void_ratio: f64,
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// all steps done
    Completed,
    /// interrupted (Ctrl-C); a checkpoint was written
    Interrupted,
    /// a target spent its step budget without meeting its criteria (`on_budget = "stop"`);
    /// a checkpoint was written and [`RunSummary::message`] says which target and why
    BudgetSpent,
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
    /// for [`StopReason::BudgetSpent`]: the target, its criteria and how to continue
    pub message: Option<String>,
    /// where the loop's time went, phase by phase (its `check` holds everything between
    /// steps: the blow-up check, the criteria, strain increments and the output)
    pub profile: Option<super::StepProfile>,
}

/// What a step did to the stage schedule.
enum StageEvent {
    /// the current target goes on (or there is no schedule)
    Running,
    /// the last target closed
    Done,
    /// the budget of the current target is spent and the run stops (the message says why)
    BudgetSpent(String),
}

/// The contact trace of one particle.
struct Trace {
    writer: TraceWriter,
    every: u64,
    x0: DVec3,
}

/// The stage schedule in progress and its curves file.
struct Schedule {
    state: StageState,
    curves: CurvesWriter,
    gaps: GapsWriter,
}

/// A run attached to its output folder.
pub struct Driver {
    sim: Simulation,
    plan: Plan,
    out_dir: PathBuf,
    thermo: ThermoWriter,
    dump: DumpWriter,
    vtu: Option<VtuWriter>,
    gsd: Option<GsdWriter>,
    trace: Option<Trace>,
    schedule: Option<Schedule>,
    total_steps: u64,
    /// the last step closed a stage (a dump frame is due)
    stage_ended: bool,
}

fn prepare_out_dir(dir: &Path, force: bool) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let ours = [
        files::RUN_TOML,
        files::THERMO,
        files::DUMP,
        files::CHECKPOINT,
        files::PROVENANCE,
        files::CURVES,
        files::GAPS,
        files::VTU,
        files::GSD,
    ];
    for f in ours {
        let p = dir.join(f);
        if p.exists() {
            if !force {
                return Err(Error::OutputExists { path: dir.to_path_buf(), found: f.to_string() });
            }
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    let frames = dir.join(crate::io::vtu::FRAMES_DIR);
    if frames.is_dir() {
        if !force {
            return Err(Error::OutputExists { path: dir.to_path_buf(), found: format!("{}/", crate::io::vtu::FRAMES_DIR) });
        }
        std::fs::remove_dir_all(&frames).map_err(|e| Error::io(&frames, e))?;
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
        let mut d = Driver::assemble(plan, sim, out_dir, StageState::default(), x0, steps, None)?;
        d.thermo.write(&d.sim.thermo_with_microfabric())?;
        d.write_frames(true, true, true)?;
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
            cut.push((files::GAPS.to_string(), saved.outputs.gaps));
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
            last: saved.last,
            neighbor_sorted_at: saved.neighbor_sorted_at,
        };
        let sim = Simulation::restore(&plan, restored)?;
        let steps = steps.unwrap_or(plan.steps);
        let at = Some(sim.system().step);
        let mut d = Driver::assemble(plan, sim, out_dir, saved.stage.unwrap_or_default(), saved.trace_x0, steps, at)?;
        // the stage decides which friction model is on; then its springs come back
        d.apply_target()?;
        d.sim.restore_contacts(&saved.contacts);
        Ok(d)
    }

    /// The one constructor: open the appended outputs of `out_dir` for the plan (`resumed_at`:
    /// the checkpoint's step, when the run is resumed).
    fn assemble(
        plan: Plan,
        sim: Simulation,
        out_dir: &Path,
        stage: StageState,
        x0: DVec3,
        total_steps: u64,
        resumed_at: Option<u64>,
    ) -> Result<Driver> {
        let trace = match &plan.output.trace {
            Some(t) => Some(Trace { writer: TraceWriter::open(&out_dir.join(&t.file), crate::io::trace::COLUMNS)?, every: t.every, x0 }),
            None => None,
        };
        let schedule = if plan.staged() {
            Some(Schedule {
                state: stage,
                curves: CurvesWriter::open(&out_dir.join(files::CURVES), crate::io::curves::COLUMNS)?,
                gaps: GapsWriter::open(&out_dir.join(files::GAPS), crate::io::gaps::COLUMNS)?,
            })
        } else {
            None
        };
        Ok(Driver {
            thermo: ThermoWriter::open(&out_dir.join(files::THERMO), crate::io::thermo::COLUMNS)?,
            dump: DumpWriter::open(&out_dir.join(files::DUMP), &plan.output.dump_columns)?,
            vtu: match plan.output.vtu_every {
                Some(_) => Some(VtuWriter::open(out_dir, resumed_at)?),
                None => None,
            },
            gsd: match (plan.output.gsd_every, resumed_at) {
                (None, _) => None,
                (Some(_), None) => Some(GsdWriter::create(&out_dir.join(files::GSD))?),
                (Some(_), Some(step)) => Some(GsdWriter::resume(&out_dir.join(files::GSD), step)?),
            },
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
        // a held target keeps its servo and friction until its hold ends (also on resume)
        let current = self.schedule.as_ref().and_then(|s| {
            let k = s.state.target - usize::from(s.state.held.is_some());
            self.plan.targets.get(k).map(|t| (k, s.state.steps, t))
        });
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
            // upper bound for progress: the steps so far plus every remaining budget (at
            // least one step while a target is open, to close it)
            let held = self.schedule.as_ref().and_then(|s| s.state.held).map_or(0, |h| h.remaining);
            let remaining: u64 = match held {
                0 => self.plan.targets[k..].iter().map(|t| t.max_steps + t.hold).sum::<u64>().saturating_sub(steps),
                h => h + self.plan.targets[k + 1..].iter().map(|t| t.max_steps + t.hold).sum::<u64>(),
            };
            self.total_steps = self.sim.system().step + remaining.max(1);
        }
        Ok(())
    }

    /// The current target when it is reached by FIRE relaxation.
    fn fire_target(&self) -> bool {
        self.schedule
            .as_ref()
            .filter(|s| s.state.held.is_none())
            .and_then(|s| self.plan.targets.get(s.state.target))
            .is_some_and(|t| t.relax.is_fire())
    }

    /// One step of a `fire` target: one iteration of its relaxation (started if none is in
    /// progress).
    fn fire_advance(&mut self) -> Result<FireIteration> {
        let sch = self.schedule.as_mut().expect("a fire target has a schedule");
        let tg = &self.plan.targets[sch.state.target];
        let boxed = tg.relax == RelaxMethod::FireBox || sch.state.quasi_static.boxed;
        let box_dof = boxed.then(|| box_dof(tg)).flatten();
        let (params, dt) = (FireParams { preconditioner: tg.preconditioner, ..self.plan.fire }, self.sim.dt());
        let st = sch.state.quasi_static.fire.get_or_insert_with(|| FireState::new(params, dt));
        self.sim.fire_step(st, box_dof)
    }

    /// After a step of a staged run: sample the criteria, and close the target when they are
    /// met (or its budget is spent), writing its row of curves.csv.
    fn stage_step(&mut self, fire: Option<FireIteration>) -> Result<StageEvent> {
        let Some(sch) = &mut self.schedule else { return Ok(StageEvent::Running) };
        // a reached target held under its servo: its row when the hold ends
        if let Some(h) = &mut sch.state.held {
            h.remaining -= 1;
            if h.remaining > 0 {
                return Ok(StageEvent::Running);
            }
            let h = sch.state.held.take().expect("held");
            let hold = self.plan.targets[sch.state.target - 1].hold;
            // the row reports the held state itself, not the window it was reached with
            let means = Equilibrium { state: None, ..h.means };
            // only a converged target is held
            return self.write_row(true, means, h.steps, (h.peak, h.retries), Some((hold, h.e_reached)));
        }
        let Some(tg) = self.plan.targets.get(sch.state.target) else { return Ok(StageEvent::Done) };
        let outcome = match fire {
            None => {
                let sim = &self.sim;
                let (pressure, ke) = sim.stress_and_kinetic();
                let diag = DVec3::new(pressure.xx, pressure.yy, pressure.zz);
                let sample = WindowSample {
                    stress: sim.servo().map_or(0.0, |s| s.measured(diag)),
                    unbalanced: sim.unbalanced(),
                    torque: sim.unbalanced_torque() / sim.mean_rim(),
                    force_sum: sim.last().force_sum,
                    kinetic: ke,
                    void_ratio: sim.system().void_ratio(),
                    pressure,
                    fabric: crate::analysis::fabric(sim.system()),
                    k0: if pressure.zz != 0.0 { 0.5 * (pressure.xx + pressure.yy) / pressure.zz } else { 0.0 },
                };
                sch.state.record(tg, sample)
            }
            Some(it) if tg.relax == RelaxMethod::FireBox || sch.state.quasi_static.boxed => {
                fire_box_judge(&mut self.sim, &mut sch.state, tg, it)
            }
            Some(it) => fire_judge(&mut self.sim, &mut sch.state, tg, it)?,
        };
        let (converged, means, steps, peak, retries) = match outcome {
            Outcome::Running => return Ok(StageEvent::Running),
            Outcome::BudgetSpent { means } => return Ok(StageEvent::BudgetSpent(self.budget_message(means))),
            Outcome::Closed { converged, means, steps, peak, retries } => (converged, means, steps, peak, retries),
        };
        if converged && tg.hold > 0 {
            let e_reached = self.sim.system().void_ratio();
            sch.state.held = Some(Held { remaining: tg.hold, e_reached, means, steps, peak, retries });
            return Ok(StageEvent::Running);
        }
        self.write_row(converged, means, steps, (peak, retries), None)
    }

    /// The message of a target that spent its budget: which target, its criteria, how to go on.
    fn budget_message(&self, means: Equilibrium) -> String {
        let sch = self.schedule.as_ref().expect("a budget belongs to a schedule");
        let tg = &self.plan.targets[sch.state.target];
        format!(
            "stage {}, target {} kPa (target {} of {}): the step budget of {} steps is spent without equilibrium: {}.\n\
                     The run stopped with a checkpoint; continue this target with a larger budget:\n  \
                     claymd resume {} --set 'stage[{}].max_steps={}'",
            tg.stage + 1,
            tg.target,
            sch.state.target + 1,
            self.plan.targets.len(),
            tg.max_steps,
            means.describe(tg),
            self.out_dir.display(),
            tg.stage,
            2 * tg.max_steps
        )
    }

    /// A target closed: its row of curves.csv, then the next target (or the end). `hold` is
    /// the hold it was held for and the void ratio when it was reached, if it was held.
    /// `judged`: the largest controlled stress judged on the target and the increments undone
    /// on it.
    fn write_row(
        &mut self,
        converged: bool,
        means: Equilibrium,
        steps: u64,
        judged: (f64, u32),
        hold: Option<(u64, f64)>,
    ) -> Result<StageEvent> {
        let Some(sch) = &mut self.schedule else { return Ok(StageEvent::Done) };
        // the state has moved on: the closed target is the one before
        let tg = &self.plan.targets[sch.state.target - 1];
        let sim = &self.sim;
        let mut thermo = sim.thermo_with_microfabric();
        // dynamics targets report the window means of the stress and the fabric
        if let Some(w) = means.state {
            thermo.pressure = w.pressure;
            thermo.fabric = w.fabric;
            thermo.fabric_eig = crate::math::sym_eigen(&w.fabric).0;
        }
        for row in GapRow::rows(tg.stage, tg.target, &thermo.micro) {
            sch.gaps.write(&row)?;
        }
        sch.curves.write(&CurvePoint {
            thermo,
            stage: tg.stage,
            target: tg.target,
            steps,
            converged,
            sigma_window: means.stress,
            force_ratio: means.force_ratio,
            torque_ratio: means.torque_ratio,
            ke_ratio: means.ke_ratio,
            creep: means.creep,
            k0_std: means.state.map_or(0.0, |w| w.k0_std),
            peak: judged.0,
            retries: judged.1,
            hold_steps: hold.map_or(0, |h| h.0),
            e_reached: hold.map(|h| h.1),
        })?;
        let next = self.plan.targets.get(sch.state.target);
        self.stage_ended = next.is_none_or(|n| n.stage != tg.stage);
        if next.is_none() {
            return Ok(StageEvent::Done);
        }
        self.apply_target()?;
        Ok(StageEvent::Running)
    }

    /// A frame of the LAMMPS dump, the VTK output and the GSD trajectory (those on), as asked.
    fn write_frames(&mut self, dump: bool, vtu: bool, gsd: bool) -> Result<()> {
        if dump {
            self.dump.write_frame(self.sim.system())?;
        }
        if let Some(w) = self.vtu.as_mut().filter(|_| vtu) {
            w.write_frame(self.sim.system(), &self.sim.coordination())?;
        }
        if let Some(w) = self.gsd.as_mut().filter(|_| gsd) {
            // the current target (the last one once every target is closed)
            let target = self.schedule.as_ref().and_then(|s| {
                let k = s.state.target.min(self.plan.targets.len().saturating_sub(1));
                self.plan.targets.get(k)
            });
            let log = FrameLog {
                stress: self.sim.stress_and_kinetic().0,
                stage: target.map_or(0, |t| t.stage as u32 + 1),
                target_kpa: target.map_or(f64::NAN, |t| t.target),
            };
            w.write_frame(self.sim.system(), &log)?;
        }
        Ok(())
    }

    fn write_trace(&mut self) -> Result<()> {
        let sim = &self.sim;
        // the simulation keeps the traced particle's index through spatial reorderings
        let (Some(t), Some(k)) = (&mut self.trace, sim.trace_index()) else { return Ok(()) };
        let disp = sim.system().unwrapped(k) - t.x0;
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
            neighbor_sorted_at: sim.sorted_at(),
            ledger: sim.ledger(),
            contacts: sim.contact_records(),
            last: *sim.last(),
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
                gaps: match &self.schedule {
                    Some(s) => len(s.gaps.path())?,
                    None => 0,
                },
            },
            trace_x0: self.trace.as_ref().map_or(DVec3::ZERO, |t| t.x0),
        };
        state.write(&self.out_dir.join(files::CHECKPOINT))
    }

    /// Step until the run is done or an interrupt. `progress(step, total)` is called as it goes.
    pub fn run(&mut self, interrupt: &AtomicBool, progress: &mut dyn FnMut(u64, u64)) -> Result<RunSummary> {
        self.run_with(interrupt, &mut |p| progress(p.step, p.total))
    }

    /// Where the run is now: its step, its bound, the current target, stress and void ratio.
    pub fn progress(&self) -> Progress {
        let target = self.schedule.as_ref().and_then(|s| {
            // a held target is the one before the current index; a finished schedule shows its last
            let k = match s.state.held {
                Some(_) => s.state.target.saturating_sub(1),
                None => s.state.target.min(self.plan.targets.len().saturating_sub(1)),
            };
            self.plan.targets.get(k).map(|t| (t.stage + 1, t.target))
        });
        let diag = self.sim.stress_diag();
        let stress = match self.sim.servo() {
            Some(s) if target.is_some() => s.measured(diag),
            _ => (diag.x + diag.y + diag.z) / 3.0,
        };
        Progress { step: self.sim.system().step, total: self.total_steps, target, stress, void_ratio: self.sim.system().void_ratio() }
    }

    /// [`run`](Self::run), with `progress` given where the run is ([`Progress`]) every 16
    /// steps and at the last.
    pub fn run_with(&mut self, interrupt: &AtomicBool, progress: &mut dyn FnMut(&Progress)) -> Result<RunSummary> {
        let t0 = std::time::Instant::now();
        self.sim.enable_profile();
        let first = self.sim.system().step;
        let out = self.plan.output.clone();
        let mut reason = StopReason::Completed;
        let mut message = None;
        // a finished schedule (not one whose last target is still held) takes no more steps
        if self.schedule.as_ref().is_some_and(|s| s.state.target >= self.plan.targets.len() && s.state.held.is_none()) {
            self.total_steps = self.sim.system().step;
        }
        // a resumed target whose budget is still spent stops again before any step
        if let Some(sch) = &self.schedule {
            if let Some(tg) = self.plan.targets.get(sch.state.target) {
                if sch.state.steps >= tg.max_steps && tg.on_budget == super::plan::OnBudget::Stop {
                    let means = match tg.relax {
                        RelaxMethod::Dynamics => sch.state.means(tg),
                        RelaxMethod::Fire | RelaxMethod::FireBox => {
                            let (force_ratio, torque_ratio) = self.sim.residual_ratios();
                            let stress = self.sim.servo().map_or(0.0, |s| s.measured(self.sim.stress_diag()));
                            Equilibrium { stress, force_ratio, torque_ratio, ke_ratio: 0.0, creep: 0.0, state: None }
                        }
                    };
                    let message = Some(self.budget_message(means));
                    self.checkpoint()?;
                    return Ok(RunSummary {
                        reason: StopReason::BudgetSpent,
                        step: self.sim.system().step,
                        steps_done: 0,
                        wall_s: t0.elapsed().as_secs_f64(),
                        last: self.sim.thermo(),
                        message,
                        profile: self.sim.take_profile(),
                    });
                }
            }
        }
        while self.sim.system().step < self.total_steps {
            if interrupt.load(Ordering::Relaxed) {
                reason = StopReason::Interrupted;
                break;
            }
            let fire = if self.fire_target() {
                Some(self.fire_advance()?)
            } else {
                self.sim.step()?;
                None
            };
            let s = self.sim.system().step;
            match self.stage_step(fire)? {
                StageEvent::Running => {}
                StageEvent::Done => self.total_steps = s,
                StageEvent::BudgetSpent(m) => {
                    reason = StopReason::BudgetSpent;
                    message = Some(m);
                    self.total_steps = s;
                }
            }
            if s % out.thermo_every == 0 || s == self.total_steps {
                self.thermo.write(&self.sim.thermo_with_microfabric())?;
            }
            // a frame at the end of each stage (for its picture) and every `dump_every` steps
            let stage_end = std::mem::take(&mut self.stage_ended);
            let dump = out.dump_every > 0 && (s % out.dump_every == 0 || stage_end);
            let vtu = out.vtu_every.is_some_and(|every| s % every == 0 || stage_end);
            let gsd = out.gsd_every.is_some_and(|every| s % every == 0 || stage_end);
            self.write_frames(dump, vtu, gsd)?;
            if self.trace.as_ref().is_some_and(|t| s % t.every == 0) {
                self.write_trace()?;
            }
            if out.checkpoint_every > 0 && s % out.checkpoint_every == 0 && s != self.total_steps {
                self.checkpoint()?;
            }
            if s % 16 == 0 || s == self.total_steps {
                progress(&self.progress());
            }
            if reason == StopReason::BudgetSpent {
                break;
            }
        }
        self.checkpoint()?;
        Ok(RunSummary {
            reason,
            step: self.sim.system().step,
            steps_done: self.sim.system().step - first,
            wall_s: t0.elapsed().as_secs_f64(),
            last: self.sim.thermo(),
            message,
            profile: self.sim.take_profile(),
        })
    }
}

/// The box coordinate of a `fire-box` target: the axes its mode controls, and its stress.
fn box_dof(tg: &Target) -> Option<BoxDof> {
    let axes = match tg.mode {
        ControlMode::Isotropic | ControlMode::IsotropicEachAxis => DVec3::ONE,
        ControlMode::Oedometer => DVec3::Z,
        ControlMode::None => return None,
    };
    Some(BoxDof { axes, target: tg.target, each_axis: tg.mode == ControlMode::IsotropicEachAxis })
}

/// Judge a step of a `fire-box` target: one relaxation of the particles and the box
/// together, done when both ratios are within their bounds and the configurational stress
/// within tolerance of the target; the particles then come to rest and the target is met.
/// A relaxation that FIRE gives up on (stuck) starts afresh; the budget as for every target
/// ([model: quasi-static loading](../../../docs/model.md#quasi-static-loading)).
fn fire_box_judge(sim: &mut Simulation, st: &mut StageState, tg: &Target, it: FireIteration) -> Outcome {
    st.steps += 1;
    st.judged(it.stress);
    let means = Equilibrium {
        stress: it.stress,
        force_ratio: it.force_ratio,
        torque_ratio: it.torque_ratio,
        ke_ratio: 0.0,
        creep: 0.0,
        state: None,
    };
    // `met` checks both ratios and the stress (ke_ratio and creep are 0: one state at a time)
    if tg.met(&means, it.stress) {
        sim.come_to_rest();
        return st.close(true, means);
    }
    if it.stuck {
        // a fresh relaxation starts at rest (its masses are estimated anew)
        sim.come_to_rest();
        st.quasi_static.fire = None;
    }
    let out = st.budget(tg, means);
    if matches!(out, Outcome::Closed { .. }) {
        sim.come_to_rest();
    }
    out
}

/// Judge a step of a `fire` target: while the relaxation goes on, only the budget; when it
/// has ended (both ratios within their bounds, or FIRE stuck) the particles come to rest and
/// the stress is read. Within tolerance and relaxed: the target is met. Otherwise the box takes
/// the next strain increment towards the target (or, with the stress already within tolerance
/// but FIRE stuck, a fresh relaxation starts) ([model: quasi-static loading](../../../docs/model.md#quasi-static-loading)).
fn fire_judge(sim: &mut Simulation, st: &mut StageState, tg: &Target, it: FireIteration) -> Result<Outcome> {
    st.steps += 1;
    let ok = |x: f64, bound: f64| bound == 0.0 || x <= bound;
    let relaxed = ok(it.force_ratio, tg.force_ratio) && ok(it.torque_ratio, tg.torque_ratio);
    let measured = |sim: &Simulation| sim.servo().map_or(0.0, |s| s.measured(sim.stress_diag()));
    let mut means = Equilibrium {
        stress: measured(sim),
        force_ratio: it.force_ratio,
        torque_ratio: it.torque_ratio,
        ke_ratio: 0.0,
        creep: 0.0,
        state: None,
    };
    let within = |s: f64| (s - tg.target).abs() <= tg.tolerance * tg.target;
    let iterations = st.quasi_static.fire.as_ref().map_or(0, |f| f.iteration);
    // far from the target (ten tolerances) a relaxation may be cut short; near it, only a
    // relaxed state is judged and measured for the secant
    let far = (means.stress - tg.target).abs() > 10.0 * tg.tolerance * tg.target;
    let cut_short = iterations >= tg.relax_iterations && far;
    if !(relaxed || it.stuck || cut_short) {
        return Ok(match st.budget(tg, means) {
            // a target closed unconverged (`on_budget = "continue"`) is reported at rest
            Outcome::Closed { converged, steps, peak, retries, .. } => {
                sim.come_to_rest();
                means.stress = measured(sim);
                Outcome::Closed { converged, means, steps, peak: peak.max(means.stress), retries }
            }
            o => o,
        });
    }
    sim.come_to_rest();
    means.stress = measured(sim);
    if relaxed && tg.met(&means, means.stress) {
        st.judged(means.stress);
        return Ok(st.close(true, means));
    }
    st.quasi_static.fire = None;
    let qs = &mut st.quasi_static;
    if let Some(u) = qs.undo.as_mut().filter(|u| u.overshot(means.stress, tg.target, tg.overshoot)) {
        // the increment jumped across the target: back to the state before it, and the
        // increment again at half its length (this state is not judged: it is undone)
        sim.return_to(&u.before)?;
        u.eps *= 0.5;
        u.halvings += 1;
        qs.retries += 1;
        qs.limit = Some(u.eps.abs().max_element());
        sim.strain_box(u.eps)?;
        return Ok(st.budget(tg, means));
    }
    st.judged(means.stress);
    if tg.on_tension == OnTension::FireBox && means.stress < -tg.tolerance * tg.target {
        // a cohesive network under tension at this box: compressive increments cannot find
        // the target (the secant needs σ > 0), the box follows the network instead
        st.quasi_static.boxed = true;
        return Ok(st.budget(tg, means));
    }
    if !within(means.stress) {
        let l = sim.system().domain.len;
        let bracket = tg.on_tension == OnTension::Bracket;
        let eps = match tg.mode {
            ControlMode::Isotropic => {
                DVec3::ONE
                    * st.quasi_static.next_increment((l.x * l.y * l.z).ln() / 3.0, means.stress, tg.target, tg.strain_increment, bracket)
            }
            ControlMode::IsotropicEachAxis => {
                // the volumetric secant on the mean stress, then each axis by its own stress
                // with the same stiffness (docs/model.md#quasi-static-loading)
                let d = sim.stress_diag();
                let mean = (d.x + d.y + d.z) / 3.0;
                let vol = st.quasi_static.next_increment((l.x * l.y * l.z).ln() / 3.0, mean, tg.target, tg.strain_increment, bracket);
                st.quasi_static.each_axis(d, tg.target, vol, tg.strain_increment)
            }
            _ => DVec3::Z * st.quasi_static.next_increment(l.z.ln(), means.stress, tg.target, tg.strain_increment, bracket),
        };
        let eps = match st.quasi_static.limit {
            Some(h) => eps.clamp(DVec3::splat(-h), DVec3::splat(h)),
            None => eps,
        };
        st.quasi_static.undo =
            (tg.overshoot > 0.0).then(|| Box::new(Undo { before: sim.snapshot(), sigma: means.stress, eps, halvings: 0 }));
        sim.strain_box(eps)?;
    }
    Ok(st.budget(tg, means))
}
