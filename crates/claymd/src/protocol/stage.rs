//! The stage schedule: progress through the targets, the window of samples each target is
//! judged on, and the equilibrium criteria
//! ([model: equilibrium criteria](../../../docs/model.md#equilibrium-criteria)).

use super::plan::Target;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// One step's sample of the quantities the criteria average over the window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowSample {
    /// the controlled stress: p' (isotropic) or σ'_v (oedometer) (kPa)
    pub stress: f64,
    /// Σ_k |F_k| over particles (1e-9 N)
    pub unbalanced: f64,
    /// Σ_pairs |F_ij| (1e-9 N)
    pub force_sum: f64,
    /// kinetic energy, translational + rotational (1e-15 J)
    pub kinetic: f64,
    /// |pair energy| (1e-15 J)
    pub pair_energy: f64,
}

/// Progress through the schedule (part of the checkpoint).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageState {
    /// index of the current target in the schedule
    pub target: usize,
    /// steps spent on it
    pub steps: u64,
    /// the samples of the last `window` steps
    pub window: VecDeque<WindowSample>,
}

/// Window means of the equilibrium criteria.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Equilibrium {
    /// mean controlled stress (kPa)
    pub stress: f64,
    /// mean Σ_k|F_k| / mean Σ_pairs|F_ij|
    pub force_ratio: f64,
    /// mean kinetic energy / mean |pair energy|
    pub ke_ratio: f64,
}

/// How a step left the current target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// still running
    Running,
    /// closed: every criterion met (`converged`) or the budget spent; the window means
    Closed {
        /// all criteria met
        converged: bool,
        /// the window means it was judged on
        means: Equilibrium,
        /// steps spent on it
        steps: u64,
    },
}

impl StageState {
    /// Window means of the criteria.
    pub fn means(&self) -> Equilibrium {
        let n = self.window.len().max(1) as f64;
        let mut m = WindowSample::default();
        for w in &self.window {
            m.stress += w.stress;
            m.unbalanced += w.unbalanced;
            m.force_sum += w.force_sum;
            m.kinetic += w.kinetic;
            m.pair_energy += w.pair_energy;
        }
        use crate::analysis::ratio;
        Equilibrium { stress: m.stress / n, force_ratio: ratio(m.unbalanced, m.force_sum), ke_ratio: ratio(m.kinetic, m.pair_energy) }
    }

    /// Add the sample of a step on target `tg` and judge it: the target closes when the window
    /// is full and the window mean and the final stress (the one `curves.csv` reports) are both
    /// within tolerance and every force and energy criterion is met, or when its budget is spent.
    /// A closed target moves the state on to the next one.
    pub fn record(&mut self, tg: &Target, s: WindowSample) -> Outcome {
        self.steps += 1;
        self.window.push_back(s);
        if self.window.len() as u64 > tg.window {
            self.window.pop_front();
        }
        let full = self.window.len() as u64 == tg.window;
        let means = self.means();
        let within = |x: f64| (x - tg.target).abs() <= tg.tolerance * tg.target;
        let converged = full
            && within(means.stress)
            && within(s.stress)
            && (tg.force_ratio == 0.0 || means.force_ratio <= tg.force_ratio)
            && (tg.ke_ratio == 0.0 || means.ke_ratio <= tg.ke_ratio);
        if converged || self.steps >= tg.max_steps {
            let steps = self.steps;
            *self = StageState { target: self.target + 1, steps: 0, window: VecDeque::new() };
            return Outcome::Closed { converged, means, steps };
        }
        Outcome::Running
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ControlMode;

    fn target(window: u64, max_steps: u64) -> Target {
        Target {
            stage: 1,
            mode: ControlMode::Oedometer,
            target: 10.0,
            tolerance: 0.01,
            window,
            max_steps,
            force_ratio: 1e-3,
            ke_ratio: 1e-4,
            inertial_number: 0.1,
        }
    }

    fn sample(stress: f64, unbalanced: f64) -> WindowSample {
        WindowSample { stress, unbalanced, force_sum: 1.0, kinetic: 0.0, pair_energy: 1.0 }
    }

    #[test]
    fn a_target_closes_only_on_a_full_window_with_every_criterion_met() {
        let tg = target(3, 100);
        let mut st = StageState::default();
        assert_eq!(st.record(&tg, sample(10.0, 0.0)), Outcome::Running, "window not full");
        assert_eq!(st.record(&tg, sample(10.0, 0.0)), Outcome::Running);
        // the final stress is outside tolerance although the mean is inside
        assert_eq!(st.record(&tg, sample(10.2, 0.0)), Outcome::Running);
        // unbalanced force ratio 5e-3 in the window mean
        assert_eq!(st.record(&tg, sample(10.0, 0.015)), Outcome::Running);
        // the unbalanced sample stays in the window for two more steps
        assert_eq!(st.record(&tg, sample(10.0, 0.0)), Outcome::Running);
        assert_eq!(st.record(&tg, sample(10.0, 0.0)), Outcome::Running);
        match st.record(&tg, sample(10.0, 0.0)) {
            Outcome::Closed { converged, steps, means } => {
                assert!(converged);
                assert_eq!(steps, 7);
                assert_eq!(means.force_ratio, 0.0);
            }
            o => panic!("not closed: {o:?}"),
        }
        assert_eq!((st.target, st.steps, st.window.len()), (1, 0, 0), "moved on to the next target");
    }

    #[test]
    fn a_spent_budget_closes_the_target_as_not_converged() {
        let tg = target(2, 3);
        let mut st = StageState::default();
        st.record(&tg, sample(5.0, 0.0));
        st.record(&tg, sample(5.0, 0.0));
        assert!(matches!(st.record(&tg, sample(5.0, 0.0)), Outcome::Closed { converged: false, steps: 3, .. }));
    }
}
