//! DLVO energies (docs/model.md#surface-potentials).
//!
//! Per unit area of two parallel half-spaces at gap h:
//! * double layer, linear superposition (Gregory 1975): W = (64 n∞ kT/κ) γ₁γ₂ e^(−κh),
//!   γ = tanh(eψ/4kT); or constant potential (Hogg–Healy–Fuerstenau):
//!   W = (ε_rε0κ/2)[(ψ₁² + ψ₂²)(1 − coth κh) + 2ψ₁ψ₂ csch κh];
//! * van der Waals (non-retarded): W = −A_H/(12π h²);
//! * Born: W = A_H σ_B⁶/(360π h⁸).
//!
//! Pair energies: FF (coaxial faces, disc of radius a): U = πa² ΣW. EF (edge against face,
//! b = 2a) and EE (coplanar edges, b = a), Derjaguin over the rim of height t = 2c:
//! U_EDL = t√(πb/κ)(64n∞kT/κ)γ₁γ₂e^(−κh), U_vdW = −A_H t√b/(24h^(3/2)),
//! U_B = A_H σ_B⁶ t√b I₈/(360π h^(15/2)), I₈ = √π Γ(15/2)/Γ(8).

use super::surfaces::{DomainPair, SurfacePotentials};
use super::{Electrolyte, EPS0, E_CHARGE};
use serde::{Deserialize, Serialize};

/// Reference geometry of a domain pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Geometry {
    /// coaxial face to face
    FaceFace,
    /// edge of one platelet against the face of the other (T)
    EdgeFace,
    /// coplanar edge to edge
    EdgeEdge,
}

impl Geometry {
    /// The reference geometry of a domain pair (docs/model.md#pair-energies).
    pub fn of(p: DomainPair) -> Geometry {
        match p {
            DomainPair::AfAf | DomainPair::AfSi | DomainPair::SiSi => Geometry::FaceFace,
            DomainPair::AfE | DomainPair::SiE => Geometry::EdgeFace,
            DomainPair::EE => Geometry::EdgeEdge,
        }
    }
}

/// Double-layer model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EdlModel {
    /// linear superposition approximation (default, as the targets of docs/model.md#dlvo-reference-values)
    #[default]
    LinearSuperposition,
    /// constant surface potential (diverges to −∞ as h → 0 when ψ₁ ≠ ψ₂)
    ConstantPotential,
}

/// I₈ = √π Γ(15/2)/Γ(8) = (13!!/2⁷)·π/7! … evaluated exactly: √π·(135135√π/128)/5040.
pub fn i8_const() -> f64 {
    let sqrt_pi = std::f64::consts::PI.sqrt();
    let gamma_15_2 = 135135.0 / 128.0 * sqrt_pi; // Γ(15/2) = (13·11·9·7·5·3·1)/2⁷ √π
    sqrt_pi * gamma_15_2 / 5040.0
}

/// A fully specified DLVO model of kaolinite platelets (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DlvoModel {
    /// electrolyte
    pub electrolyte: Electrolyte,
    /// surface potentials per domain (V)
    pub psi: SurfacePotentials,
    /// Hamaker constant A_H (J)
    pub hamaker: f64,
    /// Born collision diameter σ_B (m)
    pub sigma_born: f64,
    /// platelet radius a (m)
    pub radius: f64,
    /// platelet thickness t = 2c (m)
    pub thickness: f64,
    /// double-layer model
    pub edl: EdlModel,
}

impl DlvoModel {
    /// docs/model.md#dlvo-reference-values inputs for kaolinite at a pH: 1 mM, 300 K, ε_r = 78.5, A_H = 3.1e-20 J,
    /// σ_B = 0.5 nm, a = 1 µm, t = 0.2 µm, linear superposition.
    pub fn kaolinite(ph: f64) -> DlvoModel {
        DlvoModel {
            electrolyte: Electrolyte::default(),
            psi: SurfacePotentials::kaolinite(ph),
            hamaker: 3.1e-20,
            sigma_born: 0.5e-9,
            radius: 1.0e-6,
            thickness: 0.2e-6,
            edl: EdlModel::LinearSuperposition,
        }
    }

    fn gamma(&self, psi: f64) -> f64 {
        (E_CHARGE * psi / (4.0 * self.electrolyte.kt())).tanh()
    }

    /// Double-layer energy per area W_EDL(h) (J/m²) between surfaces of potentials ψ₁, ψ₂.
    pub fn w_edl(&self, psi1: f64, psi2: f64, h: f64) -> f64 {
        let k = self.electrolyte.kappa();
        match self.edl {
            EdlModel::LinearSuperposition => {
                64.0 * self.electrolyte.n_inf() * self.electrolyte.kt() / k * self.gamma(psi1) * self.gamma(psi2) * (-k * h).exp()
            }
            EdlModel::ConstantPotential => {
                let x = k * h;
                let eps = self.electrolyte.epsilon_r * EPS0;
                0.5 * eps * k * ((psi1 * psi1 + psi2 * psi2) * (1.0 - 1.0 / x.tanh()) + 2.0 * psi1 * psi2 / x.sinh())
            }
        }
    }

    /// van der Waals energy per area (J/m²).
    pub fn w_vdw(&self, h: f64) -> f64 {
        -self.hamaker / (12.0 * std::f64::consts::PI * h * h)
    }

    /// Born energy per area (J/m²).
    pub fn w_born(&self, h: f64) -> f64 {
        self.hamaker * self.sigma_born.powi(6) / (360.0 * std::f64::consts::PI * h.powi(8))
    }

    /// Pair energy U(h) (J) of a domain pair in its reference geometry.
    pub fn pair_energy(&self, p: DomainPair, h: f64) -> f64 {
        self.energy_in(Geometry::of(p), p, h)
    }

    /// Pair energy (J) of a domain pair in a given geometry.
    pub fn energy_in(&self, g: Geometry, p: DomainPair, h: f64) -> f64 {
        let (d1, d2) = p.domains();
        let (psi1, psi2) = (self.psi.of(d1), self.psi.of(d2));
        match g {
            Geometry::FaceFace => {
                std::f64::consts::PI * self.radius * self.radius * (self.w_edl(psi1, psi2, h) + self.w_vdw(h) + self.w_born(h))
            }
            Geometry::EdgeFace | Geometry::EdgeEdge => {
                let b = if g == Geometry::EdgeFace { 2.0 * self.radius } else { self.radius };
                let t = self.thickness;
                let k = self.electrolyte.kappa();
                let edl = match self.edl {
                    EdlModel::LinearSuperposition => {
                        t * (std::f64::consts::PI * b / k).sqrt() * 64.0 * self.electrolyte.n_inf() * self.electrolyte.kt() / k
                            * self.gamma(psi1)
                            * self.gamma(psi2)
                            * (-k * h).exp()
                    }
                    // Derjaguin integral of the constant-potential law along the rim, numerically
                    EdlModel::ConstantPotential => t * derjaguin_line(|g| self.w_edl(psi1, psi2, g), h, b, 1.0 / k),
                };
                let vdw = -self.hamaker * t * b.sqrt() / (24.0 * h.powf(1.5));
                let born =
                    self.hamaker * self.sigma_born.powi(6) * t * b.sqrt() * i8_const() / (360.0 * std::f64::consts::PI * h.powf(7.5));
                edl + vdw + born
            }
        }
    }

    /// Force along the normal F = −dU/dh (N, positive = repulsive), by a centred difference
    /// with a relative step of 1e-6 (the closed forms are smooth).
    pub fn pair_force(&self, p: DomainPair, h: f64) -> f64 {
        let d = 1e-6 * h;
        -(self.pair_energy(p, h + d) - self.pair_energy(p, h - d)) / (2.0 * d)
    }

    /// Extrema of U(h)/kT on [0.2 nm, 300 nm].
    pub fn extrema(&self, p: DomainPair) -> Extrema {
        let kt = self.electrolyte.kt();
        find_extrema(|h| self.pair_energy(p, h) / kt, 0.2e-9, 300e-9)
    }
}

/// ∫ W(h + s²/b) ds over the line s ∈ (−∞, ∞), by Gauss–Hermite-like substitution: the
/// integrand is sampled on s = √(b u) with u up to 40 decay lengths.
fn derjaguin_line(w: impl Fn(f64) -> f64, h: f64, b: f64, decay: f64) -> f64 {
    // ∫_{-∞}^{∞} W(h + s²/b) ds = √b ∫_0^∞ W(h + u) u^{-1/2} du; substitute u = v², du = 2v dv:
    // = 2√b ∫_0^∞ W(h + v²) dv; Simpson on v ∈ [0, √(40 decay + 40 h)]
    let vmax = (40.0 * decay + 40.0 * h).sqrt();
    let n = 4000;
    let dv = vmax / n as f64;
    let mut sum = 0.0;
    for k in 0..=n {
        let v = k as f64 * dv;
        let wt = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += wt * w(h + v * v);
    }
    2.0 * b.sqrt() * sum * dv / 3.0
}

/// Location (m) and value of one extremum.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Extremum {
    /// gap (m)
    pub h: f64,
    /// value (in the unit of the function, e.g. kT)
    pub value: f64,
}

/// Primary minimum, barrier and secondary minimum of an interaction curve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Extrema {
    /// deepest minimum at small gap
    pub primary: Option<Extremum>,
    /// largest maximum beyond the primary minimum
    pub barrier: Option<Extremum>,
    /// minimum beyond the barrier
    pub secondary: Option<Extremum>,
}

/// Find the extrema of f on [lo, hi] (log-spaced scan of 4000 points, then golden-section
/// refinement of each bracket).
pub fn find_extrema(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> Extrema {
    let n = 4000;
    let hs: Vec<f64> = (0..=n).map(|k| lo * (hi / lo).powf(k as f64 / n as f64)).collect();
    let ys: Vec<f64> = hs.iter().map(|&h| f(h)).collect();
    let refine = |k: usize, maximise: bool| -> Extremum {
        let (mut a, mut b) = (hs[k - 1].ln(), hs[k + 1].ln());
        let g = |x: f64| if maximise { -f(x.exp()) } else { f(x.exp()) };
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..100 {
            let c = b - phi * (b - a);
            let d = a + phi * (b - a);
            if g(c) < g(d) {
                b = d
            } else {
                a = c
            }
        }
        let x = (0.5 * (a + b)).exp();
        Extremum { h: x, value: f(x) }
    };
    let mut minima = Vec::new();
    let mut maxima = Vec::new();
    for k in 1..n {
        if ys[k] < ys[k - 1] && ys[k] <= ys[k + 1] {
            minima.push(refine(k, false));
        } else if ys[k] > ys[k - 1] && ys[k] >= ys[k + 1] {
            maxima.push(refine(k, true));
        }
    }
    let primary = minima.first().copied();
    let barrier = maxima.iter().copied().find(|m| primary.is_none_or(|p| m.h > p.h));
    let secondary = barrier.and_then(|b| minima.iter().copied().find(|m| m.h > b.h));
    Extrema { primary, barrier, secondary }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kt() -> f64 {
        Electrolyte::default().kt()
    }

    #[test]
    fn i8_constant_matches_spec() {
        assert!((i8_const() - 0.658078).abs() < 1e-6);
    }

    /// docs/model.md#dlvo-reference-values table: (pH, pair, primary min U/kT @ nm, barrier U/kT @ nm or None).
    #[allow(clippy::type_complexity)]
    #[allow(clippy::approx_constant)] // 6.28 nm is a barrier position, not 2π
    const TABLE: &[(f64, DomainPair, (f64, f64), Option<(f64, f64)>, Option<(f64, f64)>)] = &[
        (4.0, DomainPair::AfAf, (-3.57e6, 0.357), Some((3.27e4, 6.28)), Some((-74.1, 80.0))),
        (4.0, DomainPair::AfSi, (-3.75e6, 0.357), None, None),
        (4.0, DomainPair::SiSi, (-3.57e6, 0.357), Some((3.27e4, 6.28)), Some((-74.1, 80.0))),
        (4.0, DomainPair::AfE, (-1.13e4, 0.321), Some((342.0, 5.55)), Some((-4.15, 65.0))),
        (4.0, DomainPair::SiE, (-1.32e4, 0.321), None, None),
        (4.0, DomainPair::EE, (-8.22e3, 0.321), Some((122.0, 6.85)), Some((-3.31, 59.0))),
        (8.0, DomainPair::AfAf, (-3.57e6, 0.357), Some((3.27e4, 6.28)), Some((-74.1, 80.0))),
        (8.0, DomainPair::AfSi, (-3.5e6, 0.357), Some((7.78e4, 4.87)), Some((-61.7, 89.0))),
        (8.0, DomainPair::SiSi, (-3.35e6, 0.357), Some((1.72e5, 3.83)), Some((-52.5, 98.0))),
        (8.0, DomainPair::AfE, (-1.04e4, 0.321), Some((910.0, 4.00)), Some((-3.49, 75.0))),
        (8.0, DomainPair::SiE, (-8.86e3, 0.321), Some((2.05e3, 3.00)), Some((-3.04, 83.0))),
        (8.0, DomainPair::EE, (-6.98e3, 0.321), Some((923.0, 3.53)), Some((-2.32, 78.0))),
    ];

    #[test]
    fn pair_table_of_spec_is_reproduced() {
        for &(ph, pair, (pm, pm_h), barrier, secondary) in TABLE {
            let m = DlvoModel::kaolinite(ph);
            let ex = m.extrema(pair);
            let p = ex.primary.unwrap();
            let label = format!("pH {ph} {}", pair.label());
            // values are given to 3 significant figures: within 1 %
            assert!((p.value - pm).abs() / pm.abs() < 0.01, "{label}: primary {} vs {pm}", p.value);
            assert!((p.h * 1e9 - pm_h).abs() / pm_h < 0.01, "{label}: primary at {} nm vs {pm_h}", p.h * 1e9);
            match (barrier, ex.barrier) {
                (None, None) => {}
                (Some((b, bh)), Some(x)) => {
                    assert!((x.value - b).abs() / b < 0.01, "{label}: barrier {} vs {b}", x.value);
                    assert!((x.h * 1e9 - bh).abs() / bh < 0.01, "{label}: barrier at {} nm vs {bh}", x.h * 1e9);
                }
                (want, got) => panic!("{label}: barrier {want:?}, found {got:?}"),
            }
            if let Some((s, sh)) = secondary {
                let x = ex.secondary.unwrap();
                assert!((x.value - s).abs() / s.abs() < 0.01, "{label}: secondary {} vs {s}", x.value);
                // positions given to 2 significant figures
                assert!((x.h * 1e9 - sh).abs() / sh < 0.02, "{label}: secondary at {} nm vs {sh}", x.h * 1e9);
            }
        }
    }

    #[test]
    fn ph4_af_si_and_si_e_have_no_barrier_and_all_ph8_pairs_do() {
        for p in DomainPair::ALL {
            let e4 = DlvoModel::kaolinite(4.0).extrema(p);
            let e8 = DlvoModel::kaolinite(8.0).extrema(p);
            assert!(e8.barrier.is_some(), "pH 8 {} has a barrier", p.label());
            let none = matches!(p, DomainPair::AfSi | DomainPair::SiE);
            assert_eq!(e4.barrier.is_none(), none, "pH 4 {}", p.label());
        }
    }

    #[test]
    fn sampled_values_match_the_table_row() {
        // docs/model.md#dlvo-reference-values, pH 8 Si–Si: U/kT at h = 0.5, 1, 2, 5, 10, 20, 50, 100, 200 nm
        let m = DlvoModel::kaolinite(8.0);
        let want = [-2.11e6, -3.35e5, 1.04e5, 1.65e5, 1.07e5, 3.86e4, 1.55e3, -52.3, -15.6];
        for (h, w) in [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0].iter().zip(want) {
            let u = m.pair_energy(DomainPair::SiSi, h * 1e-9) / kt();
            assert!((u - w).abs() / w.abs() < 0.01, "h = {h} nm: {u} vs {w}");
        }
        // force is −dU/dh: repulsive just beyond the barrier
        assert!(m.pair_force(DomainPair::SiSi, 5e-9) > 0.0);
    }

    #[test]
    fn constant_potential_model_agrees_with_lsa_at_large_gap() {
        let mut m = DlvoModel::kaolinite(8.0);
        let lsa = m.w_edl(-0.06, -0.06, 50e-9);
        m.edl = EdlModel::ConstantPotential;
        let cp = m.w_edl(-0.06, -0.06, 50e-9);
        // both decay as e^(−κh); at κh ≈ 5 the low-potential constant-ψ law is within ≈ 20 %
        assert!(cp > 0.0 && (cp / lsa - 1.0).abs() < 0.3, "cp {cp} lsa {lsa}");
        // edge–face constant potential: numerical Derjaguin integral close to LSA shape
        let u = m.pair_energy(DomainPair::SiE, 20e-9);
        assert!(u.is_finite());
    }
}
