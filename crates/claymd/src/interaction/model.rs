//! The interaction a run uses, chosen once from the plan: an enum over the pair potentials,
//! so the force loop is monomorphised per variant (no virtual call per pair).

use super::clay::{Clay, ClaySite, DomainPair};
use super::gay_berne::{GayBerne, GbSite};
use super::{compute_forces, friction::FrictionStep, ForcePhases, ForceWork, PairSums};
use crate::math::DVec3;
use crate::neighbor::NeighborList;
use crate::system::{ContactHistory, Species, System};

/// The gap up to which a pair counts as associated (µm, 20 nm) unless `[interaction] h_assoc`
/// says otherwise ([model: observables](../../../docs/model.md#observables)).
pub const DEFAULT_H_ASSOC: f64 = 0.02;

/// The pair interaction of a run, with its force-loop buffers.
#[derive(Clone)]
pub enum Model {
    /// LAMMPS-compatible Gay-Berne
    GayBerne {
        /// the potential
        pot: GayBerne,
        /// force-loop buffers
        work: ForceWork<GbSite>,
        /// force-loop buffers of the closed form's compact sites (bodies of revolution)
        axial_work: Box<ForceWork<DVec3>>,
    },
    /// the three-domain clay potential
    Clay {
        /// the potential (boxed: its parameter tables make it much larger than the others)
        pot: Box<Clay>,
        /// force-loop buffers
        work: ForceWork<ClaySite>,
    },
}

impl Model {
    /// The Gay-Berne interaction.
    pub fn gay_berne(pot: GayBerne) -> Model {
        Model::GayBerne { pot, work: ForceWork::default(), axial_work: Box::default() }
    }

    /// The clay interaction.
    pub fn clay(pot: Clay) -> Model {
        Model::Clay { pot: Box::new(pot), work: ForceWork::default() }
    }

    /// The clay potential, when the run uses it.
    pub fn clay_potential(&self) -> Option<&Clay> {
        match self {
            Model::GayBerne { .. } => None,
            Model::Clay { pot, .. } => Some(pot),
        }
    }

    /// Largest centre–centre cut-off (µm).
    pub fn cutoff(&self) -> f64 {
        match self {
            Model::GayBerne { pot, .. } => pot.cutoff_distance(),
            Model::Clay { pot, .. } => pot.params().cutoff,
        }
    }

    /// The largest gap cut-off h_c of the potential (µm), for the gap-aware neighbour list;
    /// None for Gay-Berne, whose pairs interact at any gap within the centre cut-off.
    pub fn gap_cutoff(&self) -> Option<f64> {
        match self {
            Model::GayBerne { .. } => None,
            Model::Clay { pot, .. } => Some(pot.max_gap_cutoff()),
        }
    }

    /// True when the pairs interact by their Berne–Pechukas gap (the clay potential's default
    /// gap model), so that the gap-aware list may bound that gap.
    pub fn gap_is_berne_pechukas(&self) -> bool {
        match self {
            Model::GayBerne { .. } => false,
            Model::Clay { pot, .. } => pot.params().gap == super::clay::GapModel::BernePechukas,
        }
    }

    /// Gap up to which a pair counts as associated (µm): the clay potential's `h_assoc`,
    /// [`DEFAULT_H_ASSOC`] for Gay-Berne (which has no such parameter).
    pub fn h_assoc(&self) -> f64 {
        match self {
            Model::GayBerne { .. } => DEFAULT_H_ASSOC,
            Model::Clay { pot, .. } => pot.params().h_assoc,
        }
    }

    /// The force loop's phase timer: `Some` (from zero) to start profiling, `None` to stop.
    pub fn force_phases_mut(&mut self) -> &mut Option<ForcePhases> {
        match self {
            Model::GayBerne { pot, work, axial_work } => {
                if pot.axial_view().is_some() {
                    &mut axial_work.phases
                } else {
                    &mut work.phases
                }
            }
            Model::Clay { work, .. } => &mut work.phases,
        }
    }

    /// Per-particle stiffness bounds K_k (see [`super::pair_stiffness`]) into `out`.
    pub fn stiffness(&mut self, sys: &System, nl: &NeighborList, out: &mut Vec<f64>) {
        match self {
            Model::GayBerne { pot, work, axial_work } => match pot.axial_view() {
                Some(ax) => super::pair_stiffness(&ax, sys, nl, &mut axial_work.sites, &mut axial_work.pair_k, out),
                None => super::pair_stiffness(pot, sys, nl, &mut work.sites, &mut work.pair_k, out),
            },
            Model::Clay { pot, work } => super::pair_stiffness(&**pot, sys, nl, &mut work.sites, &mut work.pair_k, out),
        }
    }

    /// Pair forces and torques into the system, with friction (and its contact history) when given.
    pub fn compute(&mut self, sys: &mut System, nl: &NeighborList, friction: Option<(&FrictionStep<'_>, &mut ContactHistory)>) -> PairSums {
        match self {
            Model::GayBerne { pot, work, axial_work } => match pot.axial_view() {
                Some(ax) => compute_forces(&ax, sys, nl, axial_work, friction),
                None => compute_forces(pot, sys, nl, work, friction),
            },
            Model::Clay { pot, work } => compute_forces(&**pot, sys, nl, work, friction),
        }
    }

    /// Warnings about settings that are allowed but risky: the time step against the stiffest
    /// core, Δt ≤ (2π/50) √(m_red / k_max) with m_red = m/2
    /// ([model: time step](../../../docs/model.md#time-step)).
    pub fn warnings(&self, species: &[Species], dt: f64) -> Vec<String> {
        let mut w = Vec::new();
        if let Model::Clay { pot, .. } = self {
            let p = pot.params();
            let (k, pair) = p.radial.iter().zip(DomainPair::ALL).map(|(r, d)| (2.0 * r.a_q, d)).fold((0.0, DomainPair::AfAf), |a, b| {
                if b.0 > a.0 {
                    b
                } else {
                    a
                }
            });
            let m = species.iter().map(|s| s.mass).fold(f64::INFINITY, f64::min);
            if k > 0.0 {
                let dt_max = std::f64::consts::TAU / 50.0 * (0.5 * m / k).sqrt();
                if dt > dt_max {
                    w.push(format!(
                        "integrator.timestep = {dt} µs exceeds (2π/50)√(m_red/k_core) = {dt_max:.3e} µs for the stiffest core ({} k = {:.3e} N/m, docs/model.md#time-step): the run may blow up",
                        pair.label(),
                        k * crate::units::STIFFNESS_N_PER_M
                    ));
                }
            }
        }
        w
    }
}
