//! Protocols: the checked plan of a run, sample preparation, the step, the stage schedule and
//! its criteria, the saved run state, and the driver that wires the outputs.

pub mod driver;
pub mod plan;
pub mod prepare;
pub mod simulation;
pub mod stage;
pub mod state;

pub use driver::{files, Driver, Progress, RunSummary, StopReason};
pub use plan::{Motion, OutputPlan, Plan, Target, TracePlan};
pub use simulation::{Ledger, RelaxOutcome, RelaxTolerance, Simulation, Snapshot, StepProfile};
pub use stage::{Equilibrium, StageState, Undo, WindowSample, MAX_HALVINGS};
pub use state::RunState;
