//! The stage schedule: progress through the targets, the window of samples each target is
//! judged on, the equilibrium criteria, and the strain increments of quasi-static (`fire`)
//! targets ([model: equilibrium criteria](../../../docs/model.md#equilibrium-criteria),
//! [model: quasi-static loading](../../../docs/model.md#quasi-static-loading)).

use super::plan::{OnBudget, Target};
use super::simulation::Snapshot;
use crate::integrate::fire::FireState;
use crate::math::{DVec3, Sym3};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Blocks a window is kept in: it slides by ⌈window/64⌉ steps at a time, so that memory and
/// the per-step cost of its means do not grow with its length.
pub const WINDOW_BLOCKS: u64 = 64;

/// One step's sample of the quantities the criteria average over the window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowSample {
    /// the controlled stress: p' (isotropic) or σ'_v (oedometer) (kPa)
    pub stress: f64,
    /// Σ_k |F_k| over particles (1e-9 N)
    pub unbalanced: f64,
    /// Σ_k |τ_k| / a over particles, a the mean platelet radius (1e-9 N)
    pub torque: f64,
    /// Σ_pairs |F_ij| (1e-9 N)
    pub force_sum: f64,
    /// kinetic energy, translational + rotational (1e-15 J)
    pub kinetic: f64,
    /// void ratio e
    pub void_ratio: f64,
    /// stress tensor, kinetic + configurational (kPa)
    pub pressure: Sym3,
    /// fabric tensor Φ
    pub fabric: Sym3,
    /// K0 = σ'_h/σ'_v of the step (0 when σ'_v = 0)
    pub k0: f64,
}

impl WindowSample {
    fn add(&mut self, o: &WindowSample) {
        self.stress += o.stress;
        self.unbalanced += o.unbalanced;
        self.torque += o.torque;
        self.force_sum += o.force_sum;
        self.kinetic += o.kinetic;
        self.void_ratio += o.void_ratio;
        self.pressure = self.pressure.add(&o.pressure);
        self.fabric = self.fabric.add(&o.fabric);
        self.k0 += o.k0;
    }
}

/// Consecutive samples of a window, summed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowBlock {
    /// samples in the block
    pub n: u64,
    /// their sums
    pub sum: WindowSample,
    /// Σ K0²
    pub k0_sq: f64,
    /// void ratio of the first and the last sample
    pub e_first: f64,
    /// void ratio of the last sample
    pub e_last: f64,
}

/// The samples of the last `window` steps (up to ⌈window/64⌉ − 1 more), in blocks.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// blocks, oldest first
    pub blocks: VecDeque<WindowBlock>,
    /// samples in all blocks
    pub count: u64,
}

impl Window {
    /// Add a sample to a window of length `len`, dropping the oldest blocks that are no longer
    /// needed to cover `len` samples.
    pub fn push(&mut self, s: &WindowSample, len: u64) {
        let block = len.div_ceil(WINDOW_BLOCKS).max(1);
        match self.blocks.back_mut() {
            Some(b) if b.n < block => {
                b.n += 1;
                b.sum.add(s);
                b.k0_sq += s.k0 * s.k0;
                b.e_last = s.void_ratio;
            }
            _ => self.blocks.push_back(WindowBlock { n: 1, sum: *s, k0_sq: s.k0 * s.k0, e_first: s.void_ratio, e_last: s.void_ratio }),
        }
        self.count += 1;
        while self.blocks.front().is_some_and(|f| self.count - f.n >= len) {
            let f = self.blocks.pop_front().expect("non-empty");
            self.count -= f.n;
        }
    }

    /// At least `len` samples.
    pub fn full(&self, len: u64) -> bool {
        self.count >= len
    }
}

/// Progress through the schedule (part of the checkpoint).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageState {
    /// index of the current target in the schedule
    pub target: usize,
    /// steps spent on it
    pub steps: u64,
    /// the samples of the last `window` steps
    pub window: Window,
    /// the increments and relaxation of a quasi-static (`fire`) target
    pub quasi_static: QuasiStatic,
    /// the largest controlled stress of the states judged on it so far (kPa; 0 until one is
    /// compressive): every step of `dynamics`, every relaxed state of `fire`, every
    /// iteration of `fire-box`
    pub peak: f64,
    /// the target before this one, reached and now held under its servo (`hold`); its row is
    /// written when the hold ends
    pub held: Option<Held>,
}

/// A reached (converged) target held under its servo before its row is written.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Held {
    /// steps of the hold still to go
    pub remaining: u64,
    /// the void ratio when the target was reached
    pub e_reached: f64,
    /// the window means it was reached with
    pub means: Equilibrium,
    /// steps spent reaching it
    pub steps: u64,
    /// the largest controlled stress judged on it (kPa)
    pub peak: f64,
    /// strain increments undone on it because they overshot
    pub retries: u32,
}

/// Window means of the equilibrium criteria.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Equilibrium {
    /// mean controlled stress (kPa)
    pub stress: f64,
    /// mean Σ_k|F_k| / mean Σ_pairs|F_ij|
    pub force_ratio: f64,
    /// mean Σ_k|τ_k| / (a · mean Σ_pairs|F_ij|)
    pub torque_ratio: f64,
    /// (mean kinetic energy − bath equipartition, at least 0) / (N σ_ref d³)
    pub ke_ratio: f64,
    /// |e_last − e_first| across the window
    pub creep: f64,
    /// window means of the stress tensor and the fabric, and the standard deviation of K0
    /// over the window (`None` for a relaxed `fire` state, which is at rest)
    pub state: Option<WindowState>,
}

/// Window means of the state (dynamics targets).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowState {
    /// mean stress tensor (kPa)
    pub pressure: Sym3,
    /// mean fabric tensor
    pub fabric: Sym3,
    /// standard deviation of the per-step K0 over the window
    pub k0_std: f64,
}

impl Equilibrium {
    /// The criteria as `name = value (bound)` for messages.
    pub fn describe(&self, tg: &Target) -> String {
        let bound = |b: f64| if b == 0.0 { "off".to_string() } else { format!("≤ {b:e}") };
        format!(
            "σ = {:.6e} kPa (target {} ± {}), force_ratio = {:.3e} ({}), torque_ratio = {:.3e} ({}), ke_ratio = {:.3e} ({}), creep = {:.3e} ({})",
            self.stress,
            tg.target,
            tg.tolerance * tg.target,
            self.force_ratio,
            bound(tg.force_ratio),
            self.torque_ratio,
            bound(tg.torque_ratio),
            self.ke_ratio,
            bound(tg.ke_ratio),
            self.creep,
            bound(tg.creep),
        )
    }
}

/// How a step left the current target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// still running
    Running,
    /// closed: every criterion met (`converged`) or the budget spent with
    /// `on_budget = "continue"`; the state moved on to the next target
    Closed {
        /// all criteria met
        converged: bool,
        /// the window means it was judged on
        means: Equilibrium,
        /// steps spent on it
        steps: u64,
        /// the largest controlled stress judged on it (kPa; [`StageState::peak`])
        peak: f64,
        /// strain increments undone because they overshot (`overshoot`)
        retries: u32,
    },
    /// the budget is spent and `on_budget = "stop"`: the target stays open (a resumed run
    /// with a larger budget continues it)
    BudgetSpent {
        /// the window means at the end of the budget
        means: Equilibrium,
    },
}

impl StageState {
    /// Window means of the criteria for target `tg`.
    pub fn means(&self, tg: &Target) -> Equilibrium {
        let w = &self.window;
        let mut m = WindowSample::default();
        let mut k0_sq = 0.0;
        for b in &w.blocks {
            m.add(&b.sum);
            k0_sq += b.k0_sq;
        }
        let n = w.count.max(1) as f64;
        use crate::analysis::ratio;
        let creep = match (w.blocks.front(), w.blocks.back()) {
            (Some(a), Some(b)) => (b.e_last - a.e_first).abs(),
            _ => 0.0,
        };
        let scale = |t: &Sym3| Sym3 { xx: t.xx / n, yy: t.yy / n, zz: t.zz / n, xy: t.xy / n, xz: t.xz / n, yz: t.yz / n };
        let k0 = m.k0 / n;
        Equilibrium {
            stress: m.stress / n,
            force_ratio: ratio(m.unbalanced, m.force_sum),
            torque_ratio: ratio(m.torque, m.force_sum),
            ke_ratio: ratio((m.kinetic / n - tg.ke_bath).max(0.0), tg.ke_scale),
            creep,
            state: Some(WindowState {
                pressure: scale(&m.pressure),
                fabric: scale(&m.fabric),
                k0_std: (k0_sq / n - k0 * k0).max(0.0).sqrt(),
            }),
        }
    }

    /// Add the sample of a step on target `tg` and judge it: the target closes when the window
    /// is full and every criterion is met ([`Target::met`]), or when its budget is spent and
    /// `on_budget = "continue"`. A closed target moves the state on to the next one.
    pub fn record(&mut self, tg: &Target, s: WindowSample) -> Outcome {
        self.steps += 1;
        self.judged(s.stress);
        self.window.push(&s, tg.window);
        let full = self.window.full(tg.window);
        let means = self.means(tg);
        let converged = full && tg.met(&means, s.stress);
        if converged {
            return self.close(true, means);
        }
        self.budget(tg, means)
    }

    /// At the end of a step that did not converge: whether the budget is spent, and what then.
    pub fn budget(&mut self, tg: &Target, means: Equilibrium) -> Outcome {
        if self.steps < tg.max_steps {
            return Outcome::Running;
        }
        match tg.on_budget {
            OnBudget::Continue => self.close(false, means),
            OnBudget::Stop => Outcome::BudgetSpent { means },
        }
    }

    /// Note the controlled stress of a state the target is judged on (its [`peak`](Self::peak)).
    pub fn judged(&mut self, stress: f64) {
        self.peak = self.peak.max(stress);
    }

    /// Close the current target and move on; the stiffness estimate carries over.
    pub fn close(&mut self, converged: bool, means: Equilibrium) -> Outcome {
        let (steps, peak, retries) = (self.steps, self.peak, self.quasi_static.retries);
        let stiffness = self.quasi_static.stiffness;
        *self = StageState {
            target: self.target + 1,
            steps: 0,
            window: Window::default(),
            quasi_static: QuasiStatic { stiffness, ..QuasiStatic::default() },
            peak: 0.0,
            held: None,
        };
        Outcome::Closed { converged, means, steps, peak, retries }
    }
}

/// Progress of a quasi-static (`fire`) target: the relaxation in progress and what the
/// relaxed states so far say about the sample's stiffness.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct QuasiStatic {
    /// the relaxation in progress (None: the next step starts one)
    pub fire: Option<FireState>,
    /// (x, σ) of the last relaxed state judged on this target: x the log strain of the
    /// controlled axes (ln L_z, or ln V / 3), σ the controlled stress (kPa)
    pub last: Option<(f64, f64)>,
    /// the last secant stiffness −Δ ln σ / Δx of relaxed states (carried to the next target)
    pub stiffness: Option<f64>,
    /// strain increments made on this target
    pub increments: u32,
    /// a judged state was under tension (`on_tension = "fire-box"`): the rest of the target
    /// is one `fire-box` relaxation
    pub boxed: bool,
    /// with `overshoot` on, the last increment and the state before it, to undo it
    pub undo: Option<Box<Undo>>,
    /// increments undone on this target because they overshot
    pub retries: u32,
    /// the longest increment (per axis) after an overshoot: the rest of the target steps at
    /// most this far
    pub limit: Option<f64>,
}

/// Halvings of one strain increment that overshoots before its state is kept as it is (an
/// increment of 2⁻¹⁰ of the first that still jumps across the target has met a jump in the
/// stress itself).
pub const MAX_HALVINGS: u32 = 10;

/// The last strain increment of a quasi-static target and the relaxed state it started from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Undo {
    /// the state at rest before the increment
    pub before: Snapshot,
    /// the controlled stress of that state (kPa)
    pub sigma: f64,
    /// the increment (per axis)
    pub eps: DVec3,
    /// times this increment has been halved
    pub halvings: u32,
}

impl Undo {
    /// Whether the state `sigma` that the increment led to overshoots the target: it lies
    /// across the target from the state before, by more than the factor `overshoot` (above
    /// `overshoot`·σ_t coming from below, below σ_t/`overshoot` coming from above). 0: never.
    /// Never once the increment has been halved [`MAX_HALVINGS`] times.
    pub fn overshot(&self, sigma: f64, target: f64, overshoot: f64) -> bool {
        self.halvings < MAX_HALVINGS && jumped_across(self.sigma, sigma, target, overshoot)
    }
}

/// Whether a step from the stress `before` to `after` jumped across `target` by more than the
/// factor `overshoot` (0: never).
pub fn jumped_across(before: f64, after: f64, target: f64, overshoot: f64) -> bool {
    overshoot > 0.0 && ((before < target && after > overshoot * target) || (before > target && after < target / overshoot))
}

impl QuasiStatic {
    /// The strain of the next increment (per controlled axis, positive = extension) from the
    /// relaxed state (x, σ) towards the target σ_t: a secant step on ln σ against x with the
    /// stiffness k = −Δ ln σ / Δx of the last two relaxed states (or the previous target's),
    /// ε = (ln σ − ln σ_t)/k, limited to ±`max`; without a usable stiffness (no contacts, σ ≤ 0,
    /// the first increment) a full step `max` towards the target.
    ///
    /// With `bracket` (`on_tension = "bracket"`), once there is a last state (x₀, σ₀): if the
    /// target lies between σ₀ and σ, the step is half the last one back, ε = (x₀ − x)/2;
    /// otherwise the step above, limited to the last one's length |x − x₀|. Each crossing
    /// halves the step, and between crossings the box walks towards the target at the last
    /// step's length, so the target stays bracketed within two steps: where the stress jumps
    /// across the target within one increment (a cohesive network in tension on one side, its
    /// cores pressed on the other, the secant on ln σ not defined across σ = 0), the box
    /// closes in on the crossing instead of jumping between the two sides.
    pub fn next_increment(&mut self, x: f64, sigma: f64, target: f64, max: f64, bracket: bool) -> f64 {
        let previous = self.last;
        if let Some((x0, s0)) = previous {
            if sigma > 0.0 && s0 > 0.0 && x != x0 {
                let k = -(sigma.ln() - s0.ln()) / (x - x0);
                if k.is_finite() && k > 0.0 {
                    self.stiffness = Some(k);
                }
            }
        }
        self.last = Some((x, sigma));
        self.increments += 1;
        let towards = if sigma < target { -max } else { max };
        let step = match self.stiffness {
            Some(k) if sigma > 0.0 => ((sigma.ln() - target.ln()) / k).clamp(-max, max),
            _ => towards,
        };
        match previous {
            Some((x0, s0)) if bracket && (x - x0).abs() > 0.0 && (x - x0).is_finite() => {
                if (sigma < target) != (s0 < target) {
                    (x0 - x) / 2.0
                } else {
                    let h = (x - x0).abs().min(max);
                    step.clamp(-h, h)
                }
            }
            _ => step,
        }
    }
}

impl QuasiStatic {
    /// The increment per axis of an `isotropic-each-axis` target: the volumetric strain
    /// `vol` of [`QuasiStatic::next_increment`] on the mean stress σ̄, plus for each axis the
    /// deviatoric part (σ_aa − σ̄)/(k max(σ̄, σ_t)) with the secant stiffness k of the
    /// volumetric steps (without one, `max`·(σ_aa − σ̄)/σ_t), each limited to ±`max`: an
    /// axis pressed harder than the others is let out, one pressed less is closed in.
    pub fn each_axis(&self, diag: crate::math::DVec3, target: f64, vol: f64, max: f64) -> crate::math::DVec3 {
        let mean = (diag.x + diag.y + diag.z) / 3.0;
        let dev = |s: f64| match self.stiffness {
            Some(k) => (s - mean) / (k * mean.max(target)),
            None => max * ((s - mean) / target).clamp(-1.0, 1.0),
        };
        diag.to_array().map(|s| (vol + dev(s)).clamp(-max, max)).into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ControlMode;

    #[test]
    fn an_overshoot_is_a_jump_across_the_target_by_more_than_the_factor() {
        // from below: above 1.1 σ_t overshoots, up to it does not
        assert!(jumped_across(0.05, 0.111, 0.1, 1.1));
        assert!(!jumped_across(0.05, 0.109, 0.1, 1.1));
        // from above (unloading): below σ_t / 1.1, and tension too
        assert!(jumped_across(0.2, 0.09, 0.1, 1.1) && jumped_across(0.2, -0.01, 0.1, 1.1));
        assert!(!jumped_across(0.2, 0.095, 0.1, 1.1));
        // a state on the same side as the one before is no overshoot, however far
        assert!(!jumped_across(0.5, 0.4, 0.1, 1.1) && !jumped_across(0.0, 0.05, 0.1, 1.1));
        // off
        assert!(!jumped_across(0.05, 10.0, 0.1, 0.0));
    }

    #[test]
    fn each_axis_increments_let_out_the_hardest_axis_and_close_in_the_softest() {
        let mut q = QuasiStatic::default();
        // no stiffness yet: the deviatoric part is max·(σ_aa − σ̄)/σ_t
        let d = crate::math::DVec3::new(0.05, 0.10, 0.15);
        let e = q.each_axis(d, 0.1, 0.0, 0.01);
        assert!((e.x + 0.005).abs() < 1e-15 && e.y.abs() < 1e-15 && (e.z - 0.005).abs() < 1e-15, "{e:?}");
        // with a stiffness k: (σ_aa − σ̄)/(k σ̄), limited to ±max; the volumetric part added
        q.stiffness = Some(50.0);
        let e = q.each_axis(d, 0.1, -0.002, 0.02);
        assert!((e.x - (-0.002 - 0.05 / (50.0 * 0.1))).abs() < 1e-15 && (e.z - 0.008).abs() < 1e-15, "{e:?}");
        let e = q.each_axis(crate::math::DVec3::new(-1.0, 0.1, 1.0), 0.1, 0.0, 0.01);
        assert_eq!((e.x, e.z), (-0.01, 0.01), "limited to ±max");
    }

    fn target(window: u64, max_steps: u64) -> Target {
        Target {
            stage: 1,
            mode: ControlMode::Oedometer,
            target: 10.0,
            tolerance: 0.01,
            window,
            max_steps,
            force_ratio: 1e-3,
            torque_ratio: 0.0,
            ke_ratio: 1e-4,
            creep: 0.0,
            ke_scale: 1.0,
            ke_bath: 0.0,
            inertial_number: 0.1,
            relax: crate::config::RelaxMethod::Dynamics,
            preconditioner: crate::integrate::fire::Preconditioner::None,
            on_budget: OnBudget::Continue,
            strain_increment: 0.01,
            relax_iterations: 100,
            on_tension: crate::config::OnTension::FireBox,
            overshoot: 0.0,
            hold: 0,
        }
    }

    fn sample(stress: f64, unbalanced: f64) -> WindowSample {
        WindowSample { stress, unbalanced, force_sum: 1.0, ..WindowSample::default() }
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
            Outcome::Closed { converged, steps, means, .. } => {
                assert!(converged);
                assert_eq!(steps, 7);
                assert_eq!(means.force_ratio, 0.0);
            }
            o => panic!("not closed: {o:?}"),
        }
        assert_eq!((st.target, st.steps, st.window.count), (1, 0, 0), "moved on to the next target");
    }

    #[test]
    fn creep_torque_and_kinetic_energy_each_hold_a_target_open() {
        let mut tg = target(2, 100);
        tg.torque_ratio = 1e-3;
        tg.creep = 1e-3;
        tg.ke_bath = 0.5;
        tg.ke_scale = 1e3;
        let run = |samples: &[WindowSample]| {
            let mut st = StageState::default();
            samples.iter().map(|s| st.record(&tg, *s)).last().unwrap()
        };
        let ok = WindowSample { stress: 10.0, force_sum: 1.0, void_ratio: 2.0, kinetic: 0.5, ..WindowSample::default() };
        assert!(matches!(run(&[ok, ok]), Outcome::Closed { converged: true, .. }), "the bath's equipartition energy is not excess");
        let creeping = WindowSample { void_ratio: 2.002, ..ok };
        assert_eq!(run(&[ok, creeping]), Outcome::Running, "e changed by 2e-3 across the window");
        let turning = WindowSample { torque: 0.004, ..ok };
        assert_eq!(run(&[ok, turning]), Outcome::Running, "torque ratio 2e-3");
        let hot = WindowSample { kinetic: 0.8, ..ok };
        assert_eq!(run(&[ok, hot]), Outcome::Running, "excess kinetic energy 0.15 / 1e3");
    }

    #[test]
    fn a_long_window_slides_in_blocks_and_gives_exact_means() {
        // window 640: blocks of 10; after 1000 samples it holds the last 640 to 649
        let tg = target(640, 10_000);
        let mut st = StageState::default();
        for k in 0..1000u64 {
            // unbalanced: the target stays open
            let mut s = sample(10.0, 1.0);
            s.k0 = if k % 2 == 0 { 0.4 } else { 0.6 };
            s.void_ratio = k as f64;
            s.pressure.zz = k as f64;
            st.record(&tg, s);
        }
        let w = &st.window;
        assert!(w.count >= 640 && w.count < 650 && w.blocks.len() <= 65, "{} samples in {} blocks", w.count, w.blocks.len());
        let first = 1000 - w.count;
        let m = st.means(&tg);
        let ws = m.state.unwrap();
        assert_eq!(m.creep, (999 - first) as f64, "e of the last sample minus e of the first");
        assert!((ws.pressure.zz - (first + 999) as f64 / 2.0).abs() < 1e-9, "mean of an arithmetic series");
        assert!((ws.k0_std - 0.1).abs() < 1e-9, "K0 alternating 0.4 / 0.6: σ = 0.1, got {}", ws.k0_std);
        // memory does not grow with the window: a window of 1e7 steps keeps ≤ 65 blocks
        let tg = target(10_000_000, 20_000_000);
        let mut st = StageState::default();
        for _ in 0..200_000 {
            st.record(&tg, sample(10.0, 1.0));
        }
        assert!(st.window.blocks.len() <= 2);
    }

    #[test]
    fn a_spent_budget_stops_by_default_and_keeps_the_target_open() {
        let mut tg = target(2, 3);
        tg.on_budget = OnBudget::Stop;
        let mut st = StageState::default();
        st.record(&tg, sample(5.0, 0.0));
        st.record(&tg, sample(5.0, 0.0));
        match st.record(&tg, sample(5.0, 0.0)) {
            Outcome::BudgetSpent { means } => {
                assert_eq!(means.stress, 5.0);
                let m = means.describe(&tg);
                assert!(m.contains("σ = 5.000000e0 kPa (target 10 ± 0.1)") && m.contains("force_ratio = 0.000e0 (≤ 1e-3)"), "{m}");
            }
            o => panic!("{o:?}"),
        }
        assert_eq!((st.target, st.steps), (0, 3), "still on the first target");
        // a larger budget continues it
        tg.max_steps = 4;
        assert_eq!(st.record(&tg, sample(5.0, 0.0)), Outcome::BudgetSpent { means: st.means(&tg) });
    }

    #[test]
    fn increments_step_fully_without_stiffness_then_follow_the_log_secant() {
        let mut q = QuasiStatic::default();
        // no contacts yet: a full step in compression
        assert_eq!(q.next_increment(0.0, 0.0, 1.0, 0.01, false), -0.01);
        // σ = 0.5 at x = −0.01: still no secant (σ was 0), full step
        assert_eq!(q.next_increment(-0.01, 0.5, 1.0, 0.01, false), -0.01);
        // σ = 0.8 at x = −0.02: k = ln(1.6)/0.01 = 47; ε = ln(0.8)/k = −0.00475
        let e = q.next_increment(-0.02, 0.8, 1.0, 0.01, false);
        let k = (1.6f64).ln() / 0.01;
        assert!((e - 0.8f64.ln() / k).abs() < 1e-12 && e < 0.0 && e > -0.01, "{e}");
        // overshot to σ = 100: the secant of the last two states, an extension
        let e = q.next_increment(-0.025, 100.0, 1.0, 0.01, false);
        let k2 = (100.0f64 / 0.8).ln() / 0.005;
        assert!((e - 100.0f64.ln() / k2).abs() < 1e-12 && e > 0.0, "{e}");
        assert_eq!(q.increments, 4);
        // a soft sample far from its target: limited to the maximum
        let mut soft = QuasiStatic { stiffness: Some(1.0), ..QuasiStatic::default() };
        assert_eq!(soft.next_increment(0.0, 100.0, 1.0, 0.01, false), 0.01, "clamped");
    }

    /// The stress of a cohesive network against the box's log strain x: in tension (−0.5) above
    /// the strain `r` where its cores touch, steeply compressed below it (as the pH 4 flocs'
    /// compaction, where one increment of 1 % went from −0.5 kPa to 6.5 MPa).
    fn cohesive(x: f64, r: f64) -> f64 {
        if x > r {
            -0.5
        } else {
            0.1 * ((r - x) * 2.0e4).exp()
        }
    }

    #[test]
    fn plain_increments_jump_across_a_cohesive_threshold_for_ever() {
        let (r, target, max) = (-0.0537, 0.1, 0.01);
        let mut q = QuasiStatic::default();
        let mut x = 0.0;
        let mut xs = Vec::new();
        for _ in 0..200 {
            x += q.next_increment(x, cohesive(x, r), target, max, false);
            xs.push(x);
        }
        // a two-state cycle, a full increment apart, never nearer the threshold
        let tail = &xs[150..];
        assert!(tail.iter().all(|&x| (x - r).abs() > 1e-3), "{tail:?}");
        assert!(tail.windows(2).all(|w| ((w[1] - w[0]).abs() - max).abs() < 1e-12), "{tail:?}");
    }

    #[test]
    fn bracketed_increments_close_in_on_a_cohesive_threshold() {
        let (r, target, max) = (-0.0537, 0.1, 0.01);
        let mut q = QuasiStatic::default();
        let mut x = 0.0;
        let mut n = 0;
        // met where the stress is within 1 % of the target
        while (cohesive(x, r) - target).abs() > 0.01 * target {
            let eps = q.next_increment(x, cohesive(x, r), target, max, true);
            assert!(eps.abs() <= max && eps != 0.0, "{eps}");
            x += eps;
            n += 1;
            assert!(n < 200, "not bracketed after {n} increments: x = {x}");
        }
        // within 1 % of the target is a band 5e-7 wide just below r: found by halving 0.01
        assert!((x - r).abs() < 1e-3 && cohesive(x, r) > 0.0, "x = {x}");
        assert!(n < 80, "{n} increments");
    }

    #[test]
    fn bracketed_increments_keep_the_secant_on_a_smooth_sample() {
        // σ = σ₀ exp(−k x), k = 30: the secant reaches the target in a few increments
        // either way, and bracketing never makes the step longer than the last
        let law = |x: f64| 0.02 * (-30.0 * x).exp();
        for bracket in [false, true] {
            let mut q = QuasiStatic::default();
            let mut x = 0.0;
            let mut last = f64::INFINITY;
            let mut n = 0;
            while (law(x) - 1.0).abs() > 0.01 {
                let eps = q.next_increment(x, law(x), 1.0, 0.05, bracket);
                if bracket {
                    assert!(eps.abs() <= last + 1e-15, "{eps} after {last}");
                }
                last = eps.abs();
                x += eps;
                n += 1;
                assert!(n < 20, "bracket {bracket}: {n} increments, σ = {}", law(x));
            }
        }
    }

    #[test]
    fn a_spent_budget_with_continue_closes_the_target_as_not_converged() {
        let tg = target(2, 3);
        let mut st = StageState::default();
        st.record(&tg, sample(5.0, 0.0));
        st.record(&tg, sample(5.0, 0.0));
        assert!(matches!(st.record(&tg, sample(5.0, 0.0)), Outcome::Closed { converged: false, steps: 3, .. }));
    }
}
