//! The rows of `curves.csv` (read by `io::curves`) and the compression-test indices computed from it ([model: outputs](../../../docs/model.md#observables)):
//! compression index C_c = −Δe/Δlog₁₀σ'_v on first loading (and over the last decade of the
//! normal compression line), swelling index C_s on unloading, the signed hysteresis-loop area
//! of an unload–reload cycle in the e–log₁₀σ'_v plane, and the loop's swelling, ratchet,
//! recompression index and K0 at B.

/// One row of `curves.csv` (the columns the indices and plots need).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CurveRow {
    /// stage number (from 1, as in the file)
    pub stage: usize,
    /// target stress (kPa)
    pub target: f64,
    /// σ'_v = P_zz (kPa)
    pub sigma_v: f64,
    /// K0 = σ'_h/σ'_v
    pub k0: f64,
    /// void ratio
    pub e: f64,
    /// Φ_zz
    pub phi_zz: f64,
    /// converged (not stopped at the step budget)
    pub converged: bool,
    /// time step at which the row was written (0 when the file has no `step` column)
    pub step: u64,
    /// steps (or FIRE iterations) the target took (0 when the file has no `steps` column)
    pub steps: u64,
}

/// The branches of a loading path, by the direction of the targets: first loading up to the
/// first reversal (point A), unloading A → B (the lowest target after A) and reloading from B
/// on (ending at C, the last row). Indices into the rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Branches {
    /// first loading, up to and including A (or the last row without reversal)
    pub loading: Vec<usize>,
    /// A → B (empty without unloading)
    pub unloading: Vec<usize>,
    /// B → C (empty without reloading)
    pub reloading: Vec<usize>,
}

impl Branches {
    /// Point A: start of unloading.
    pub fn a(&self) -> Option<usize> {
        self.unloading.first().copied()
    }
    /// Point B: end of unloading.
    pub fn b(&self) -> Option<usize> {
        self.unloading.last().copied().filter(|_| self.unloading.len() > 1)
    }
    /// Point C: end of reloading.
    pub fn c(&self) -> Option<usize> {
        self.reloading.last().copied().filter(|_| self.reloading.len() > 1)
    }
}

/// Split rows (in order) into loading, unloading and reloading branches by their targets.
pub fn branches(rows: &[CurveRow]) -> Branches {
    let mut b = Branches::default();
    let mut phase = 0;
    for (k, r) in rows.iter().enumerate() {
        let prev = k.checked_sub(1).map(|p| rows[p].target);
        match phase {
            0 => {
                if prev.is_some_and(|p| r.target < p) {
                    phase = 1;
                    b.unloading.push(k - 1);
                    b.unloading.push(k);
                } else {
                    b.loading.push(k);
                }
            }
            1 => {
                if prev.is_some_and(|p| r.target > p) {
                    phase = 2;
                    b.reloading.push(k - 1);
                    b.reloading.push(k);
                } else {
                    b.unloading.push(k);
                }
            }
            _ => {
                if prev.is_some_and(|p| r.target < p) {
                    break; // a second cycle: only the first is analysed
                }
                b.reloading.push(k);
            }
        }
    }
    b
}

/// Least-squares slope of e against log₁₀σ'_v over the rows of `idx` with σ'_v in [lo, hi].
fn slope(rows: &[CurveRow], idx: &[usize], lo: f64, hi: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = idx
        .iter()
        .map(|&k| &rows[k])
        .filter(|r| r.sigma_v >= lo * 0.98 && r.sigma_v <= hi * 1.02 && r.sigma_v > 0.0)
        .map(|r| (r.sigma_v.log10(), r.e))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Compression index C_c = −de/dlog₁₀σ'_v (least squares) over [lo, hi] kPa on first loading.
pub fn compression_index(rows: &[CurveRow], b: &Branches, lo: f64, hi: f64) -> Option<f64> {
    slope(rows, &b.loading, lo, hi).map(|s| -s)
}

/// Swelling index C_s = −Δe/Δlog₁₀σ'_v over the unloading branch A → B (positive when the
/// sample swells as it is unloaded).
pub fn swelling_index(rows: &[CurveRow], b: &Branches) -> Option<f64> {
    let (a, bb) = (b.a()?, b.b()?);
    let (ra, rb) = (&rows[a], &rows[bb]);
    let dx = rb.sigma_v.log10() - ra.sigma_v.log10();
    (dx != 0.0).then(|| -(rb.e - ra.e) / dx)
}

/// Signed area of the unload–reload loop in the (log₁₀σ'_v, e) plane: the closed path A → B
/// along unloading, then back along reloading to the stress of A (linearly interpolated),
/// by the shoelace formula. Positive when the unloading branch lies above the reloading branch
/// (the paper's "open" loop), negative for its "closed" loop.
pub fn loop_area(rows: &[CurveRow], b: &Branches) -> Option<f64> {
    let (a, _) = (b.a()?, b.b()?);
    if b.reloading.len() < 2 {
        return None;
    }
    let pt = |k: usize| (rows[k].sigma_v.log10(), rows[k].e);
    let xa = pt(a).0;
    let mut poly: Vec<(f64, f64)> = b.unloading.iter().map(|&k| pt(k)).collect();
    for w in b.reloading.windows(2) {
        let (p, q) = (pt(w[0]), pt(w[1]));
        if q.0 >= xa {
            if q.0 > p.0 {
                let t = ((xa - p.0) / (q.0 - p.0)).clamp(0.0, 1.0);
                poly.push((xa, p.1 + t * (q.1 - p.1)));
            }
            break;
        }
        poly.push(q);
    }
    // shoelace: right-to-left on top and back left-to-right below is counter-clockwise in
    // (x, e), so "unloading above" comes out positive
    let n = poly.len();
    let mut s = 0.0;
    for k in 0..n {
        let (p, q) = (poly[k], poly[(k + 1) % n]);
        s += p.0 * q.1 - q.0 * p.1;
    }
    Some(0.5 * s)
}

/// The indices of an unload–reload loop beyond C_s and the loop area
/// (docs/outputs.md#summarycsv-claymd-sweep).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopIndices {
    /// e(B) − e(A): the swelling on unloading (positive when the sample swells)
    pub swelling: f64,
    /// e(A′) − e(A), A′ the reloading branch at σ'_v of A (interpolated in log σ'_v): what the
    /// cycle left behind (negative: the reloaded sample is denser than at A, a ratchet)
    pub ratchet: f64,
    /// recompression index C_r = −Δe/Δlog₁₀σ'_v from B to A′
    pub c_r: f64,
    /// K0 at B
    pub k0_b: f64,
}

/// The loop indices, where the path has a reloading branch that comes back to σ'_v of A.
pub fn loop_indices(rows: &[CurveRow], b: &Branches) -> Option<LoopIndices> {
    let (a, bb) = (b.a()?, b.b()?);
    let (ra, rb) = (&rows[a], &rows[bb]);
    let xa = ra.sigma_v.log10();
    // A′: the reloading branch where it passes σ'_v of A
    let e_a2 = b.reloading.windows(2).find_map(|w| {
        let (p, q) = (&rows[w[0]], &rows[w[1]]);
        let (xp, xq) = (p.sigma_v.log10(), q.sigma_v.log10());
        (xp <= xa && xq >= xa && xq > xp).then(|| p.e + (xa - xp) / (xq - xp) * (q.e - p.e))
    })?;
    let dx = xa - rb.sigma_v.log10();
    Some(LoopIndices {
        swelling: rb.e - ra.e,
        ratchet: e_a2 - ra.e,
        c_r: if dx != 0.0 { -(e_a2 - rb.e) / dx } else { f64::NAN },
        k0_b: rb.k0,
    })
}

/// C_c over the last decade of virgin loading: −de/dlog₁₀σ'_v (least squares) over
/// [σ_max/10, σ_max] of the rows on the normal compression line (first loading, and reloading
/// beyond the largest stress of first loading).
pub fn compression_index_last_decade(rows: &[CurveRow], b: &Branches) -> Option<f64> {
    let s_a = b.a().map_or(f64::INFINITY, |a| rows[a].sigma_v);
    let mut virgin: Vec<usize> = b.loading.clone();
    virgin.extend(b.reloading.iter().copied().filter(|&k| rows[k].sigma_v > s_a * 1.02));
    let s_max = virgin.iter().map(|&k| rows[k].sigma_v).fold(f64::NEG_INFINITY, f64::max);
    slope(rows, &virgin, s_max / 10.0, s_max).map(|s| -s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(target: f64, sigma_v: f64, e: f64) -> CurveRow {
        CurveRow { stage: 3, target, sigma_v, e, ..Default::default() }
    }

    #[test]
    fn branches_and_indices_of_a_known_loop() {
        // loading along e = 3 − log σ (C_c = 1), unloading to 10 kPa along e = 1.3 − 0.1 (log σ − log 200)
        // i.e. C_s = 0.1, reloading along a straight line back to σ_A that lies below unloading
        let l = |s: f64| 3.0 - s.log10();
        let ea = l(200.0);
        let u = |s: f64| ea - 0.1 * (s.log10() - 200f64.log10());
        let eb = u(10.0);
        // reloading: straight chord from B to (log 200, ea − 0.05)
        let xb = 10f64.log10();
        let xa = 200f64.log10();
        let r = |s: f64| eb + (s.log10() - xb) / (xa - xb) * (ea - 0.05 - eb);
        let mut rows = vec![row(1.0, 1.0, l(1.0)), row(10.0, 10.0, l(10.0)), row(100.0, 100.0, l(100.0)), row(200.0, 200.0, ea)];
        rows.push(row(50.0, 50.0, u(50.0)));
        rows.push(row(10.0, 10.0, eb));
        rows.push(row(100.0, 100.0, r(100.0)));
        rows.push(row(200.0, 200.0, r(200.0)));
        // beyond A the reloading rejoins the first-loading line
        rows.push(row(1000.0, 1000.0, l(1000.0)));
        rows[5].k0 = 0.83;
        let b = branches(&rows);
        assert_eq!(b.loading, vec![0, 1, 2, 3]);
        assert_eq!(b.unloading, vec![3, 4, 5]);
        assert_eq!(b.reloading, vec![5, 6, 7, 8]);
        assert_eq!((b.a(), b.b(), b.c()), (Some(3), Some(5), Some(8)));
        assert!((compression_index(&rows, &b, 1.0, 200.0).unwrap() - 1.0).abs() < 1e-12);
        assert!((swelling_index(&rows, &b).unwrap() - 0.1).abs() < 1e-12);
        // unloading is a straight line from A to B, reloading a straight line B → (xa, ea − 0.05)
        // through the point at 100 kPa: the loop is the triangle A, B, (xa, ea − 0.05)
        let area = loop_area(&rows, &b).unwrap();
        let want = 0.5 * (xa - xb) * 0.05;
        assert!((area - want).abs() < 1e-12, "{area} vs {want}");
        // mirrored (reloading above unloading): negative area
        let mut m = rows.clone();
        for k in [6, 7] {
            m[k].e = 2.0 * u(m[k].sigma_v) - m[k].e;
        }
        assert!((loop_area(&m, &b).unwrap() + want).abs() < 1e-12);
        // swelling e(B) − e(A) = 0.1 · log(200/10), the ratchet e(A′) − e(A) = −0.05, C_r the
        // chord's slope, K0 at B; C_c over the last decade 100–1000 on the virgin line = 1
        let li = loop_indices(&rows, &b).unwrap();
        assert!((li.swelling - 0.1 * (xa - xb)).abs() < 1e-12, "{li:?}");
        assert!((li.ratchet + 0.05).abs() < 1e-12 && (li.c_r + (ea - 0.05 - eb) / (xa - xb)).abs() < 1e-12, "{li:?}");
        assert_eq!(li.k0_b, 0.83);
        assert!((compression_index_last_decade(&rows, &b).unwrap() - 1.0).abs() < 1e-12);
        // without reloading back to σ'_v of A there is no A′
        assert!(loop_indices(&rows[..7], &branches(&rows[..7])).is_none());
    }

    #[test]
    fn monotonic_path_has_no_unloading() {
        let rows: Vec<CurveRow> = [1.0, 10.0, 100.0].iter().map(|&s| row(s, s, 2.0 - 0.3 * s.log10())).collect();
        let b = branches(&rows);
        assert_eq!(b.loading.len(), 3);
        assert!(b.a().is_none() && swelling_index(&rows, &b).is_none() && loop_area(&rows, &b).is_none());
        assert!(loop_indices(&rows, &b).is_none());
        assert!((compression_index_last_decade(&rows, &b).unwrap() - 0.3).abs() < 1e-12);
        assert!((compression_index(&rows, &b, 1.0, 100.0).unwrap() - 0.3).abs() < 1e-12);
    }
}
