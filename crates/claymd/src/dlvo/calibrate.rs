//! Calibration of the three-term radial functions to DLVO targets (docs/model.md#calibration).
//!
//! For each domain pair, U(h) = K12/(h+δ)¹² − K6/(h+δ)⁶ + K3/(h+δ)³ is fitted by weighted least
//! squares to the target U*(h) = U_DLVO(h)/(η_ref χ_ref) at 400 points uniform in h ∈ [h_th, h_max] (residual
//! (U − U*)/(|U*| + U_floor)). For fixed δ the problem is linear in (K12, K6, K3) and is solved
//! exactly (K12 ≥ 0 enforced: the core carries the Born repulsion); δ is found by a
//! log-grid scan refined by golden-section search (variable projection). Then σ is fixed
//! (any σ gives the same U), γ = δ/σ, C_n = K_n/σⁿ, and the quadratic core below h_th
//! follows the C¹ + curvature rule (default; or C¹ + vertex, C¹ + depth).
//!
//! Results are in claymd's internal units: µm and 1e-15 J.

use super::energy::{DlvoModel, Extrema};
use super::surfaces::DomainPair;
pub use crate::interaction::clay::RadialParams;
use serde::{Deserialize, Serialize};

/// How the quadratic core below h_th is built.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "kebab-case")]
pub enum CoreRule {
    /// C¹ at h_th with the parabola's vertex at `h_v_nm` (docs/model.md#calibration step 4; usually 0.357 nm,
    /// the DLVO primary-minimum position for faces; the presets' rule before 2026-12-18)
    Vertex {
        /// vertex position (nm)
        h_v_nm: f64,
    },
    /// C¹ at h_th with the DLVO primary-minimum depth imposed
    Depth,
    /// C¹ at h_th with the stiffness 2a_q of the DLVO primary minimum, U''(h_pm) (central
    /// differences of the target energy), but kept within [a_vertex, a_max]: never softer than
    /// the vertex rule (0.357 nm) gives this pair, never stiffer than the stiffest core the
    /// vertex rule gives any of the six pairs, so the time-step bound (docs/model.md#time-step)
    /// is unchanged. With the kaolinite tables the face pairs take that largest core (their
    /// primary minima are ≈ 100× stiffer than the bound allows) and the edge pairs' cores
    /// stiffen to their DLVO values, 50–300× the vertex rule's (docs/model.md#calibration).
    /// The default, and the presets' rule (docs/model.md#true-overlaps-and-the-core-rule)
    Curvature,
}

/// How the radial function is fitted above h_th.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitRule {
    /// where the target has a barrier, K12 = 0 and (K6, K3) are fixed by the barrier height
    /// U_b and position h_b (U(h_b) = U_b, U'(h_b) = 0: K6 = U_b(h_b+δ)⁶, K3 = 2U_b(h_b+δ)³);
    /// δ by weighted least squares. Pairs without a barrier fall back to `least-squares`.
    #[default]
    BarrierMatched,
    /// plain weighted least squares in (δ, K12 ≥ 0, K6, K3) (docs/model.md#calibration step 3)
    LeastSquares,
}

/// Settings of a calibration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSettings {
    /// start of the fitted range and of the core (nm)
    pub h_th_nm: f64,
    /// end of the fitted range (nm)
    pub h_max_nm: f64,
    /// weight floor U_floor (kT)
    pub u_floor_kt: f64,
    /// σ of the output parameters (µm); only δ = γσ and K_n = C_n σⁿ matter
    pub sigma_um: f64,
    /// core rule
    pub core: CoreRule,
    /// fit rule above the core
    pub fit: FitRule,
    /// product η_ref χ_ref of the reference configurations (1 for υ = 0 and unit wells)
    pub eta_chi_ref: f64,
}

impl Default for CalibrationSettings {
    /// docs/model.md#calibration: h_th = 0.5 nm, fit to 30 nm, U_floor = 100 kT, σ = 0.01 µm, the curvature core.
    fn default() -> Self {
        CalibrationSettings {
            h_th_nm: 0.5,
            h_max_nm: 30.0,
            u_floor_kt: 100.0,
            sigma_um: 0.01,
            core: CoreRule::Curvature,
            fit: FitRule::default(),
            eta_chi_ref: 1.0,
        }
    }
}

/// Result of fitting one domain pair.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairFit {
    /// the pair
    pub pair: DomainPair,
    /// fitted parameters
    pub params: RadialParams,
    /// extrema of the fit (kT, m)
    pub fit: Extrema,
    /// extrema of the DLVO target (kT, m)
    pub target: Extrema,
    /// minimum of the core well (kT)
    pub well_kt: f64,
}

const KT_PER_UNIT: fn(f64) -> f64 = |kt_j| crate::units::ENERGY_J / kt_j;

/// Weighted linear least squares for fixed δ (nm); returns (K12, K6, K3) in kT·nmⁿ and the cost.
fn solve_fixed_delta(hs: &[f64], target: &[f64], weights: &[f64], delta: f64) -> ([f64; 3], f64) {
    // basis: b12 = (h+δ)^-12, b6 = −(h+δ)^-6, b3 = (h+δ)^-3, each scaled to max 1
    let basis = |h: f64| {
        let x = 1.0 / (h + delta);
        let x3 = x * x * x;
        let x6 = x3 * x3;
        [x6 * x6, -x6, x3]
    };
    let x0 = 1.0 / (hs[0] + delta);
    let scale = [x0.powi(12), x0.powi(6), x0.powi(3)];
    let solve = |active: &[usize]| -> (Vec<f64>, f64) {
        let m = active.len();
        let mut a = vec![vec![0.0; m]; m];
        let mut b = vec![0.0; m];
        for ((&h, &t), &w) in hs.iter().zip(target).zip(weights) {
            let f = basis(h);
            let g: Vec<f64> = active.iter().map(|&k| f[k] / scale[k] * w).collect();
            for p in 0..m {
                b[p] += g[p] * t * w;
                for q in 0..m {
                    a[p][q] += g[p] * g[q];
                }
            }
        }
        let coef = gauss(a, b);
        let mut cost = 0.0;
        for ((&h, &t), &w) in hs.iter().zip(target).zip(weights) {
            let f = basis(h);
            let u: f64 = active.iter().zip(&coef).map(|(&k, c)| f[k] / scale[k] * c).sum();
            cost += ((u - t) * w).powi(2);
        }
        (coef, cost)
    };
    let (c, cost) = solve(&[0, 1, 2]);
    if c[0] >= 0.0 {
        return ([c[0] / scale[0], c[1] / scale[1], c[2] / scale[2]], cost);
    }
    let (c, cost) = solve(&[1, 2]);
    ([0.0, c[0] / scale[1], c[1] / scale[2]], cost)
}

fn gauss(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs())).unwrap();
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x
}

/// Fit one domain pair's radial function to the DLVO model.
pub fn fit_pair(model: &DlvoModel, pair: DomainPair, s: &CalibrationSettings) -> PairFit {
    fit_with_cap(model, pair, s, core_cap(model, s))
}

/// The largest core coefficient a_q the `curvature` rule allows: the stiffest core of the
/// vertex rule (0.357 nm) over the six domain pairs (∞ for the other rules).
fn core_cap(model: &DlvoModel, s: &CalibrationSettings) -> f64 {
    match s.core {
        CoreRule::Curvature => {
            let v = CalibrationSettings { core: CoreRule::Vertex { h_v_nm: 0.357 }, ..s.clone() };
            DomainPair::ALL.iter().map(|&p| fit_with_cap(model, p, &v, f64::INFINITY).params.a_q).fold(0.0, f64::max)
        }
        _ => f64::INFINITY,
    }
}

/// [`fit_pair`] with the largest core coefficient a_q of the `curvature` rule given.
fn fit_with_cap(model: &DlvoModel, pair: DomainPair, s: &CalibrationSettings, a_max: f64) -> PairFit {
    let kt = model.electrolyte.kt();
    let n = 400;
    // uniform in h (the far range, where the barrier sits, then weighs as much as the near one)
    let hs: Vec<f64> = (0..n).map(|k| s.h_th_nm + (s.h_max_nm - s.h_th_nm) * k as f64 / (n - 1) as f64).collect();
    let target: Vec<f64> = hs.iter().map(|&h| model.pair_energy(pair, h * 1e-9) / kt / s.eta_chi_ref).collect();
    let weights: Vec<f64> = target.iter().map(|t| 1.0 / (t.abs() + s.u_floor_kt)).collect();
    let barrier = model.extrema(pair).barrier.filter(|_| s.fit == FitRule::BarrierMatched);
    let coeffs = |delta: f64| -> ([f64; 3], f64) {
        match barrier {
            None => solve_fixed_delta(&hs, &target, &weights, delta),
            Some(b) => {
                let ub = b.value / s.eta_chi_ref;
                let xb = 1.0 / (b.h * 1e9 + delta);
                let k = [0.0, ub / xb.powi(6), 2.0 * ub / xb.powi(3)];
                let cost = hs
                    .iter()
                    .zip(&target)
                    .zip(&weights)
                    .map(|((&h, &t), &w)| {
                        let x = 1.0 / (h + delta);
                        (((-k[1] * x.powi(6) + k[2] * x.powi(3)) - t) * w).powi(2)
                    })
                    .sum();
                (k, cost)
            }
        }
    };
    let cost = |ld: f64| coeffs(ld.exp()).1;
    // scan ln δ on [ln 0.05 nm, ln 100 nm], then golden-section refine around the best
    let (lo, hi) = (0.05f64.ln(), 100f64.ln());
    let m = 200;
    let grid: Vec<f64> = (0..=m).map(|k| lo + (hi - lo) * k as f64 / m as f64).collect();
    let best = (0..=m).min_by(|&a, &b| cost(grid[a]).total_cmp(&cost(grid[b]))).unwrap();
    let (mut a, mut b) = (grid[best.saturating_sub(1)], grid[(best + 1).min(m)]);
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let c = b - phi * (b - a);
        let d = a + phi * (b - a);
        if cost(c) < cost(d) {
            b = d
        } else {
            a = c
        }
    }
    let delta_nm = (0.5 * (a + b)).exp();
    let (k, _) = coeffs(delta_nm);
    // to internal units: kT·nmⁿ → 1e-15 J·µmⁿ, then C_n = K_n / σⁿ
    let to_e = 1.0 / KT_PER_UNIT(kt);
    let sigma = s.sigma_um;
    let k_um = |kn: f64, p: i32| kn * to_e * 1e-3f64.powi(p);
    let mut params = RadialParams {
        gamma_sb: delta_nm * 1e-3 / sigma,
        sigma,
        c12: k_um(k[0], 12) / sigma.powi(12),
        c6: k_um(k[1], 6) / sigma.powi(6),
        c3: k_um(k[2], 3) / sigma.powi(3),
        h_th: s.h_th_nm * 1e-3,
        a_q: 0.0,
        b_q: 0.0,
        c_q: 0.0,
    };
    // quadratic core: C¹ at h_th
    let (u_th, du_th) = {
        let mut p = params;
        p.h_th = 0.0;
        p.eval(params.h_th)
    };
    let h_th = params.h_th;
    let (a_q, b_q, c_q) = match s.core {
        CoreRule::Vertex { h_v_nm } => {
            let a_q = du_th / (2.0 * (h_th - h_v_nm * 1e-3));
            let b_q = du_th - 2.0 * a_q * h_th;
            (a_q, b_q, u_th - a_q * h_th * h_th - b_q * h_th)
        }
        CoreRule::Curvature => {
            let a_vertex = du_th / (2.0 * (h_th - 0.357e-3));
            let a_q = match model.extrema(pair).primary {
                Some(pm) => {
                    // U'' in J/m² → 1e-15 J/µm² (×1e-12/1e-15)
                    let e = 1e-12;
                    let u = |h: f64| model.pair_energy(pair, h) / s.eta_chi_ref;
                    let upp = (u(pm.h + e) - 2.0 * u(pm.h) + u(pm.h - e)) / (e * e);
                    (0.5 * upp * 1e-12 / crate::units::ENERGY_J).min(a_max).max(a_vertex)
                }
                None => a_vertex,
            };
            let b_q = du_th - 2.0 * a_q * h_th;
            (a_q, b_q, u_th - a_q * h_th * h_th - b_q * h_th)
        }
        CoreRule::Depth => {
            let pm = model.extrema(pair).primary.map(|p| p.value * kt / crate::units::ENERGY_J).unwrap_or(u_th - 1.0);
            let a_q = du_th * du_th / (4.0 * (u_th - pm));
            let b_q = du_th - 2.0 * a_q * h_th;
            (a_q, b_q, u_th - a_q * h_th * h_th - b_q * h_th)
        }
    };
    params.a_q = a_q;
    params.b_q = b_q;
    params.c_q = c_q;
    let per_kt = KT_PER_UNIT(kt);
    let fit = super::energy::find_extrema(|h| params.eval(h * 1e6).0 * per_kt * s.eta_chi_ref, 0.2e-9, 300e-9);
    let target = model.extrema(pair);
    let well_kt = (c_q - b_q * b_q / (4.0 * a_q)) * per_kt;
    PairFit { pair, params, fit, target, well_kt }
}

/// Fit all six domain pairs.
pub fn calibrate(model: &DlvoModel, s: &CalibrationSettings) -> Vec<PairFit> {
    let cap = core_cap(model, s);
    DomainPair::ALL.iter().map(|&p| fit_with_cap(model, p, s, cap)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_example_numbers_are_reproduced_by_the_radial_function() {
        // docs/model.md#reference-values: pH 8 Si–Si at h = 5 nm with γ_sb = 0.8546, σ = 0.01 µm, C6 = 3.3599,
        // C3 = 3.2993 gives U = 0.78353e-15 J; core C¹+vertex from h_th = 0.5 nm
        let p = RadialParams {
            gamma_sb: 0.8546,
            sigma: 0.01,
            c12: 0.0,
            c6: 3.3599,
            c3: 3.2993,
            h_th: 0.0005,
            a_q: 9.0491e6,
            b_q: -6.4610e3,
            c_q: -0.70547,
        };
        let (u, _) = p.eval(0.005);
        assert!((u - 0.78353).abs() < 2e-4, "U(5 nm) = {u}");
        let (u_th, _) = RadialParams { h_th: 0.0, ..p }.eval(0.0005);
        assert!((u_th + 1.6747).abs() < 1e-3, "U(0.5 nm) = {u_th}");
        assert!((p.core_stiffness_n_per_m() - 1.81e4).abs() < 100.0);
    }

    #[test]
    fn curvature_rule_stiffens_the_edge_cores_to_the_dlvo_minimum_within_the_time_step_bound() {
        let curv = CalibrationSettings { core: CoreRule::Curvature, ..Default::default() };
        let vertex = CalibrationSettings { core: CoreRule::Vertex { h_v_nm: 0.357 }, ..Default::default() };
        for ph in [4.0, 8.0] {
            let model = DlvoModel::kaolinite(ph);
            let (v, c) = (calibrate(&model, &vertex), calibrate(&model, &curv));
            let max = |f: &[PairFit]| f.iter().map(|f| f.params.a_q).fold(0.0, f64::max);
            assert_eq!(max(&v), max(&c), "pH {ph}: the stiffest core, hence the time-step bound, is unchanged");
            for (v, c) in v.iter().zip(&c) {
                let label = format!("pH {ph} {}", c.pair.label());
                // the fit above the core is untouched
                assert_eq!((v.params.gamma_sb, v.params.c6, v.params.c3), (c.params.gamma_sb, c.params.c6, c.params.c3), "{label}");
                assert!(c.params.a_q >= v.params.a_q, "{label}: never softer than the vertex rule");
                // C¹ at h_th
                let h = c.params.h_th;
                let (below, above) = (c.params.eval(h * (1.0 - 1e-9)), c.params.eval(h * (1.0 + 1e-9)));
                assert!((below.0 - above.0).abs() < 1e-6 * above.0.abs().max(1.0), "{label}: U {below:?} vs {above:?}");
                assert!((below.1 - above.1).abs() < 1e-4 * above.1.abs().max(1.0), "{label}: U' {below:?} vs {above:?}");
                if c.pair.label().contains('E') {
                    // the DLVO primary-minimum stiffness, here by a central difference of half the step
                    let pm = c.target.primary.expect("edge pairs have a primary minimum").h;
                    let e = 0.5e-12;
                    let u = |x: f64| model.pair_energy(c.pair, x);
                    let k = (u(pm + e) - 2.0 * u(pm) + u(pm - e)) / (e * e) * 1e-12 / crate::units::ENERGY_J;
                    assert!((2.0 * c.params.a_q - k).abs() < 1e-3 * k, "{label}: 2a_q = {} vs U'' = {k}", 2.0 * c.params.a_q);
                    assert!(c.params.a_q > 50.0 * v.params.a_q, "{label}: {} vs vertex {}", c.params.a_q, v.params.a_q);
                }
            }
        }
    }

    #[test]
    fn least_squares_rule_meets_the_acceptance_bounds() {
        let s = CalibrationSettings { fit: FitRule::LeastSquares, ..Default::default() };
        check(&s, 0.20, 1.5);
    }

    #[test]
    fn barrier_matched_rule_does_at_least_as_well_as_the_spec_example() {
        check(&CalibrationSettings::default(), 0.15, 1.0);
    }

    fn check(settings: &CalibrationSettings, max_rel: f64, max_dh_nm: f64) {
        let mut table = String::new();
        for ph in [4.0, 8.0] {
            let model = DlvoModel::kaolinite(ph);
            for f in calibrate(&model, settings) {
                let label = format!("pH {ph} {}", f.pair.label());
                match (f.target.barrier, f.fit.barrier) {
                    (Some(t), Some(b)) => {
                        let rel = (b.value - t.value) / t.value;
                        let dh = (b.h - t.h).abs() * 1e9;
                        table.push_str(&format!("{label}: barrier {:+.1} %, {:+.2} nm; ", rel * 100.0, (b.h - t.h) * 1e9));
                        assert!(rel.abs() <= max_rel, "{label}: barrier {:.4e} vs {:.4e} ({:+.1} %)", b.value, t.value, rel * 100.0);
                        assert!(dh <= max_dh_nm, "{label}: barrier at {:.2} nm vs {:.2} nm", b.h * 1e9, t.h * 1e9);
                    }
                    (None, None) => {}
                    (t, b) => panic!("{label}: target barrier {t:?}, fit barrier {b:?}"),
                }
                // the core joins C¹ and is a well
                let (u0, d0) = f.params.eval(f.params.h_th * (1.0 - 1e-9));
                let (u1, d1) = f.params.eval(f.params.h_th * (1.0 + 1e-9));
                assert!((u0 - u1).abs() <= 1e-6 * u1.abs().max(1e-9) && (d0 - d1).abs() <= 1e-5 * d1.abs(), "{label}: core not C¹");
                assert!(f.params.a_q > 0.0 && f.well_kt < 0.0, "{label}: core is a well");
            }
        }
        eprintln!("{table}");
    }
}
