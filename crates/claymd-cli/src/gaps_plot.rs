//! Figures of `gaps.csv`: per stage, the gap histogram of every target (pairs per nm of exact
//! gap over its bins of 1 nm below 20 nm and 10 nm above, on a log axis to 200 nm) in three panels by the places of the closest points (face–face, edge–face,
//! edge–edge), one line per target. A dispersed fabric held apart by the double layer shows
//! as a face–face peak at tens of nanometres; a flocculated one as edge–face pairs in the
//! first bins.

use crate::plot::{init_font, PALETTE};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One row of gaps.csv.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bin {
    stage: usize,
    target: f64,
    lo: f64,
    hi: f64,
    counts: [f64; 3],
}

/// Left end of the log gap axis (nm): the first bin, 0–1 nm, is drawn from here.
const X0: f64 = 0.5;

impl Bin {
    /// The bin's width (nm).
    fn width(&self) -> f64 {
        self.hi - self.lo
    }
}

fn read(path: &Path) -> Result<Vec<Bin>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("empty gaps.csv")?.split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).ok_or(format!("gaps.csv has no column {n}"));
    let cols = [col("stage")?, col("target_kpa")?, col("h_lo_nm")?, col("h_hi_nm")?, col("ff")?, col("ef")?, col("ee")?];
    let mut out = Vec::new();
    for (n, l) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let f: Vec<&str> = l.split(',').collect();
        let v: Vec<f64> = cols
            .iter()
            .map(|&k| {
                f.get(k).and_then(|s| s.parse::<f64>().ok()).ok_or(format!("gaps.csv line {}: column {} is not a number", n + 2, header[k]))
            })
            .collect::<Result<_, _>>()?;
        out.push(Bin { stage: v[0] as usize, target: v[1], lo: v[2], hi: v[3], counts: [v[4], v[5], v[6]] });
    }
    Ok(out)
}

/// The targets of one stage in file order, each with its bins.
fn targets(bins: &[Bin], stage: usize) -> Vec<(f64, Vec<Bin>)> {
    let mut out: Vec<(f64, Vec<Bin>)> = Vec::new();
    for b in bins.iter().filter(|b| b.stage == stage) {
        match out.last_mut() {
            // a new target starts where the bins start again
            Some(last) if last.0 == b.target && last.1.last().is_some_and(|p| p.lo < b.lo) => last.1.push(*b),
            _ => out.push((b.target, vec![*b])),
        }
    }
    out
}

fn figure(path: &Path, stage: usize, series: &[(f64, Vec<Bin>)]) -> Result<(), String> {
    init_font();
    let x1 = series.iter().flat_map(|s| s.1.iter().map(|b| b.hi)).fold(1.0, f64::max);
    let y1 = series.iter().flat_map(|s| s.1.iter().flat_map(|b| b.counts.map(|c| c / b.width()))).fold(0.0, f64::max).max(1.0) * 1.08;
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (1500, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| x.to_string())?;
        let (title, body) = root.split_vertically(40);
        title
            .draw(&Text::new(
                format!("stage {stage}: pairs per nm of exact surface gap, by closest points"),
                (16, 8),
                ("sans-serif", 22).into_font(),
            ))
            .map_err(|x| x.to_string())?;
        for (k, area) in body.split_evenly((1, 3)).iter().enumerate() {
            let name = ["face–face", "edge–face", "edge–edge"][k];
            let mut ch = ChartBuilder::on(area)
                .caption(name, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(44)
                .y_label_area_size(56)
                .build_cartesian_2d((X0..x1).log_scale(), 0.0..y1)
                .map_err(|x| x.to_string())?;
            ch.configure_mesh()
                .x_desc("gap h (nm; 0–1 nm and overlaps in the first bin)")
                .y_desc("pairs per nm")
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .draw()
                .map_err(|x| x.to_string())?;
            for (n, (target, bins)) in series.iter().enumerate() {
                let color = PALETTE[n % PALETTE.len()];
                // a step line over the bins
                let pts: Vec<(f64, f64)> =
                    bins.iter().flat_map(|b| [(b.lo.max(X0), b.counts[k] / b.width()), (b.hi, b.counts[k] / b.width())]).collect();
                let s = ch.draw_series(LineSeries::new(pts, color.stroke_width(2))).map_err(|x| x.to_string())?;
                if k == 2 {
                    s.label(format!("{} ({target} kPa)", n + 1))
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                }
            }
            if k == 2 {
                ch.configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 13))
                    .draw()
                    .map_err(|x| x.to_string())?;
            }
        }
        root.present().map_err(|x| x.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|x| x.to_string())
}

/// Draw `gaps_stage{N}.png` in `dir` for every stage of `dir/gaps.csv`; returns the files.
pub fn figures(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let bins = read(&dir.join("gaps.csv"))?;
    let mut stages: Vec<usize> = bins.iter().map(|b| b.stage).collect();
    stages.dedup();
    let mut out = Vec::new();
    for s in stages {
        let path = dir.join(format!("gaps_stage{s}.png"));
        figure(&path, s, &targets(&bins, s))?;
        out.push(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_split_where_the_bins_start_again() {
        let b = |stage, target, lo: f64| Bin { stage, target, lo, hi: lo + 10.0, counts: [1.0, 0.0, 0.0] };
        // two visits of the same target (10 kPa on unloading and again) stay two series
        let bins =
            [b(2, 10.0, 0.0), b(2, 10.0, 10.0), b(2, 50.0, 0.0), b(2, 50.0, 10.0), b(2, 10.0, 0.0), b(2, 10.0, 10.0), b(3, 1.0, 0.0)];
        let t = targets(&bins, 2);
        assert_eq!(t.iter().map(|s| (s.0, s.1.len())).collect::<Vec<_>>(), vec![(10.0, 2), (50.0, 2), (10.0, 2)]);
    }
}
