//! Figures of compression runs from `curves.csv` (the paper's Figs. 3–6 and 8–10):
//! e–log σ'_v, K0–σ'_v, Φ_zz–log σ'_v, and for unload–reload paths e–log σ'_v with the points
//! A (start of unloading), B (end of unloading) and C (end of reloading) marked.
//! `claymd plot DIR...` overlays several runs, labelled by the parameters in which their
//! `run.toml` files differ.

use crate::plot::{init_font, segments, PALETTE};
use claymd::analysis::curves::{self, CurveRow};
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `claymd plot`.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// run output folders (each with curves.csv and run.toml)
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// folder for the PNGs (default: the run's folder for one run, ./plots for several)
    #[arg(short, long)]
    output: Option<PathBuf>,
}

/// One run's curve for a figure.
pub struct RunCurve {
    /// legend label
    pub label: String,
    /// its rows
    pub rows: Vec<CurveRow>,
    /// its colour's index in the palette (None: its place in the figure), so that a value
    /// keeps its colour in every panel of a panel figure
    pub color: Option<usize>,
    /// what the run is, for the title when every run of a figure shares it ([`context`])
    pub context: String,
}

/// What the run in `dir` is, from its `run.toml`: the pore water of its preset (`pH 8`) and its
/// number of platelets; empty when neither is known.
pub fn context(dir: &Path) -> String {
    let Some(t) = std::fs::read_to_string(dir.join("run.toml")).ok().and_then(|s| s.parse::<toml::Table>().ok()) else {
        return String::new();
    };
    let mut parts = Vec::new();
    if let Some(p) = t.get("interaction").and_then(|i| i.get("preset")).and_then(|v| v.as_str()) {
        parts.push(preset_name(p));
    }
    if let Some(n) = t.get("system").and_then(|s| s.get("lattice")).and_then(|l| l.get("n")).and_then(|v| v.as_array()) {
        parts.push(format!("{} platelets", n.iter().filter_map(|x| x.as_integer()).product::<i64>()));
    }
    parts.join(", ")
}

/// `kaolinite-ph8` → `pH 8`; another preset by its name.
fn preset_name(p: &str) -> String {
    p.strip_prefix("kaolinite-ph").map_or_else(|| p.to_string(), |ph| format!("pH {ph}"))
}

/// A figure's title with the context its runs share.
fn titled(title: &str, runs: &[&RunCurve]) -> String {
    match runs.first().map(|r| r.context.as_str()) {
        Some(c) if !c.is_empty() && runs.iter().all(|r| r.context == c) => format!("{title} ({c})"),
        _ => title.to_string(),
    }
}

/// File names of the figures.
pub const FIGURES: [&str; 4] = ["e_log_sigma_v.png", "k0_sigma_v.png", "phi_zz_log_sigma_v.png", "unload_reload.png"];

struct Panel<'a> {
    title: &'a str,
    y_label: &'a str,
    y: fn(&CurveRow) -> f64,
    marks: bool,
    /// the least height of the y axis, so that scatter far below what the quantity can
    /// resolve does not fill the panel as if it were a trend
    min_span: f64,
}

/// An axis range (low, high).
type Range = (f64, f64);

/// The points of one run for a panel: (σ'_v, y, converged), rows with σ'_v > 0 only.
fn points(p: &Panel<'_>, r: &RunCurve) -> Vec<(f64, f64, bool)> {
    r.rows.iter().filter(|c| c.sigma_v > 0.0 && (p.y)(c).is_finite()).map(|c| (c.sigma_v, (p.y)(c), c.converged)).collect()
}

/// The axis ranges that hold every point of `runs`: σ'_v to whole decades, y padded by 8 %.
fn ranges<'a>(p: &Panel<'_>, runs: impl IntoIterator<Item = &'a RunCurve>) -> Result<(Range, Range), String> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for r in runs {
        for (x, y, _) in points(p, r) {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    if !x0.is_finite() {
        return Err("no rows with σ'_v > 0 to plot".into());
    }
    // whole decades, with 2 % of slack so that a measured 1000.003 kPa (a target met within its
    // tolerance) does not open a decade of its own; the axis still holds every point
    let slack = 1.02f64.log10();
    let (d0, d1) = ((x0.log10() + slack).floor(), (x1.log10() - slack).ceil());
    let (x0, x1) = ((10f64.powf(d0)).min(x0), 10f64.powf(d1.max(d0 + 1.0)).max(x1));
    let pad = 0.08 * (y1 - y0).max(1e-3);
    let (mut lo, mut hi) = (y0 - pad, y1 + pad);
    if hi - lo < p.min_span {
        let mid = 0.5 * (lo + hi);
        (lo, hi) = (mid - 0.5 * p.min_span, mid + 0.5 * p.min_span);
    }
    Ok(((x0, x1), (lo, hi)))
}

/// Draw one chart of `runs` into `area`, over the given axis ranges.
fn draw(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    title: &str,
    p: &Panel<'_>,
    runs: &[RunCurve],
    (x0, x1): Range,
    (y0, y1): Range,
) -> Result<(), String> {
    let mut ch = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
        .map_err(|x| x.to_string())?;
    ch.configure_mesh()
        .x_desc("vertical effective stress σ'v (kPa, log scale)")
        .y_desc(p.y_label)
        .x_label_formatter(&|x| short_number(*x))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(|x| x.to_string())?;
    for (k, r) in runs.iter().enumerate() {
        let color = PALETTE[r.color.unwrap_or(k) % PALETTE.len()];
        let pts = points(p, r);
        // segment by segment (`segments`: no miter spike where the path turns back at B); the
        // markers cover the joints
        let line: Vec<(f64, f64)> = pts.iter().map(|&(x, y, _)| (x, y)).collect();
        ch.draw_series(segments(&line, color.stroke_width(2)))
            .map_err(|x| x.to_string())?
            .label(&r.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        // converged targets filled, targets stopped at the step budget hollow
        ch.draw_series(pts.iter().map(|&(x, y, ok)| {
            let style = if ok { color.filled() } else { color.stroke_width(2) };
            Circle::new((x, y), 4, style)
        }))
        .map_err(|x| x.to_string())?;
        if p.marks {
            let b = curves::branches(&r.rows);
            for (name, idx) in [("A", b.a()), ("B", b.b()), ("C", b.c())] {
                if let Some(i) = idx {
                    let c = &r.rows[i];
                    let at = (c.sigma_v, (p.y)(c));
                    ch.draw_series([Cross::new(at, 8, BLACK.stroke_width(2))]).map_err(|x| x.to_string())?;
                    ch.draw_series([Text::new(name.to_string(), at, ("sans-serif", 20).into_font())]).map_err(|x| x.to_string())?;
                }
            }
        }
    }
    let lines: Vec<Vec<(f64, f64, bool)>> = runs.iter().map(|r| points(p, r)).collect();
    ch.configure_series_labels()
        .position(legend_corner(&lines, (x0, x1), (y0, y1)))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|x| x.to_string())
}

/// The corner of the chart for the legend: the one whose corner box (40 % of the width, 30 %
/// of the height, the log σ'_v axis taken as drawn) the runs' lines cross least, sampled at
/// eight points per segment; ties go to upper right, upper left, lower right, lower left.
fn legend_corner(lines: &[Vec<(f64, f64, bool)>], (x0, x1): Range, (y0, y1): Range) -> SeriesLabelPosition {
    let (l0, l1) = (x0.log10(), x1.log10());
    let at = |(x, y): (f64, f64)| ((x.log10() - l0) / (l1 - l0), (y - y0) / (y1 - y0));
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let mut hits = [0usize; 4];
    for line in lines {
        let pts: Vec<(f64, f64)> = line.iter().map(|&(x, y, _)| at((x, y))).collect();
        let segments = pts.windows(2).flat_map(|w| (0..8).map(move |k| (w[0], w[1], k as f64 / 8.0)));
        let samples = segments.map(|((u0, v0), (u1, v1), t)| (u0 + t * (u1 - u0), v0 + t * (v1 - v0))).chain(pts.last().copied());
        for (u, v) in samples {
            for (c, &(_, right, upper)) in corners.iter().enumerate() {
                let in_u = if right { u > 0.6 } else { u < 0.4 };
                let in_v = if upper { v > 0.7 } else { v < 0.3 };
                hits[c] += usize::from(in_u && in_v);
            }
        }
    }
    let best = (0..4).min_by_key(|&c| (hits[c], c)).unwrap_or(0);
    corners[best].0.clone()
}

/// Write one figure of `runs` to `path` (atomically: drawn to a temporary file, then renamed).
fn chart(path: &Path, p: &Panel<'_>, runs: &[RunCurve]) -> Result<(), String> {
    init_font();
    let (xr, yr) = ranges(p, runs)?;
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (1000, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| x.to_string())?;
        draw(&root, &titled(p.title, &runs.iter().collect::<Vec<_>>()), p, runs, xr, yr)?;
        root.present().map_err(|x| x.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|x| x.to_string())
}

/// One group of runs drawn as a panel of a multi-panel figure, with its title.
pub struct PanelGroup {
    /// the panel's title (for example `friction.h_f = 0.02`)
    pub title: String,
    /// its runs, one line each
    pub runs: Vec<RunCurve>,
}

/// Write one figure of `p` with a panel per group in `path`: `rows` rows of panels filled row
/// by row, every panel on the same axes so that the panels compare by eye.
fn panel_chart(path: &Path, p: &Panel<'_>, groups: &[PanelGroup], rows: usize) -> Result<(), String> {
    init_font();
    let (xr, yr) = ranges(p, groups.iter().flat_map(|g| &g.runs))?;
    let rows = rows.clamp(1, groups.len().max(1));
    let cols = groups.len().div_ceil(rows);
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, panel_size(rows, cols)).into_drawing_area();
        draw_panels(&root, p, groups, (rows, cols), xr, yr)?;
        root.present().map_err(|x| x.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|x| x.to_string())
}

/// The pixel size of a figure of `rows` × `cols` panels.
fn panel_size(rows: usize, cols: usize) -> (u32, u32) {
    (800 * cols as u32, 620 * rows as u32 + 40)
}

/// Draw the panels of [`panel_chart`] into `root`.
fn draw_panels(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    p: &Panel<'_>,
    groups: &[PanelGroup],
    (rows, cols): (usize, usize),
    xr: Range,
    yr: Range,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|x| x.to_string())?;
    let all: Vec<&RunCurve> = groups.iter().flat_map(|g| &g.runs).collect();
    let body = root.titled(&titled(p.title, &all), ("sans-serif", 26)).map_err(|x| x.to_string())?;
    for (area, g) in body.split_evenly((rows, cols)).iter().zip(groups) {
        draw(area, &g.title, p, &g.runs, xr, yr)?;
    }
    Ok(())
}

/// A tick label with two significant digits (0.00003, 0.5, 20, 1000).
fn short_number(x: f64) -> String {
    let r: f64 = format!("{x:.1e}").parse().unwrap_or(x);
    format!("{r}")
}

/// The figures, in the order of [`FIGURES`].
fn panels() -> [Panel<'static>; 4] {
    [
        // e over at least 0.05, K0 over 0.2, Φzz over 0.05 (it lies in [0, 1], 1/3 isotropic)
        Panel { title: "Compression curve", y_label: "void ratio e", y: |c| c.e, marks: false, min_span: 0.05 },
        Panel { title: "Coefficient of earth pressure at rest", y_label: "K0 = σ'h / σ'v", y: |c| c.k0, marks: false, min_span: 0.2 },
        Panel { title: "Fabric", y_label: "fabric tensor Φzz", y: |c| c.phi_zz, marks: false, min_span: 0.05 },
        Panel {
            title: "Unload–reload (A: start of unloading, B: end of unloading, C: end of reloading)",
            y_label: "void ratio e",
            y: |c| c.e,
            marks: true,
            // the loop's own scale: its swelling may be 1e-3 in e
            min_span: 0.0,
        },
    ]
}

/// Write the figures of `runs` into `out`; returns the files written.
pub fn figures(out: &Path, runs: &[RunCurve]) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let has_loop = runs.iter().any(|r| curves::branches(&r.rows).b().is_some());
    let mut written = Vec::new();
    for (p, name) in panels().iter().zip(FIGURES) {
        if p.marks && !has_loop {
            continue;
        }
        let path = out.join(name);
        chart(&path, p, runs)?;
        written.push(path);
    }
    Ok(written)
}

/// Write the figures of [`FIGURES`] with one panel per group into `out`, each named after its
/// figure with `_by_{suffix}` before the extension (`k0_sigma_v_by_h_f.png`); `rows` rows of
/// panels. Returns the files written.
pub fn panel_figures(out: &Path, groups: &[PanelGroup], rows: usize, suffix: &str) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let has_loop = groups.iter().flat_map(|g| &g.runs).any(|r| curves::branches(&r.rows).b().is_some());
    let mut written = Vec::new();
    for (p, name) in panels().iter().zip(FIGURES) {
        if p.marks && !has_loop {
            continue;
        }
        let path = out.join(name.replace(".png", &format!("_by_{suffix}.png")));
        panel_chart(&path, p, groups, rows)?;
        written.push(path);
    }
    Ok(written)
}

/// Flatten a TOML value into dotted keys (arrays of tables as `stage[2].friction.mu`).
fn flatten(prefix: &str, v: &toml::Value, out: &mut Vec<(String, String)>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten(&key, x, out);
            }
        }
        toml::Value::Array(a) if a.iter().all(|x| x.is_table()) && !a.is_empty() => {
            for (k, x) in a.iter().enumerate() {
                flatten(&format!("{prefix}[{k}]"), x, out);
            }
        }
        toml::Value::String(s) => out.push((prefix.to_string(), s.clone())),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

/// Legend labels: the parameters in which the runs' `run.toml` differ (paths and output
/// settings left out), else the folder names.
pub fn labels(dirs: &[PathBuf]) -> Vec<String> {
    let name = |d: &Path| d.file_name().map_or_else(|| d.display().to_string(), |s| s.to_string_lossy().into_owned());
    let flat: Vec<Option<std::collections::BTreeMap<String, String>>> = dirs
        .iter()
        .map(|d| {
            let text = std::fs::read_to_string(d.join("run.toml")).ok()?;
            let v: toml::Value = text.parse::<toml::Table>().ok()?.into();
            let mut out = Vec::new();
            flatten("", &v, &mut out);
            Some(out.into_iter().collect())
        })
        .collect();
    if dirs.len() < 2 || flat.iter().any(Option::is_none) {
        return dirs.iter().map(|d| name(d)).collect();
    }
    let flat: Vec<_> = flat.into_iter().flatten().collect();
    let mut keys: Vec<&String> = flat.iter().flat_map(|m| m.keys()).collect();
    keys.sort();
    keys.dedup();
    // the clay tables are summarised by `interaction.source` (the preset or file they came from)
    let skip = |k: &str| {
        k.starts_with("output")
            || k.ends_with(".from")
            || k == "system.data"
            || k.starts_with("run.")
            || k.starts_with("interaction.domain_pair")
            || k.starts_with("interaction.wells")
    };
    let differing: Vec<&String> =
        keys.into_iter().filter(|k| !skip(k)).filter(|k| flat.iter().any(|m| m.get(*k) != flat[0].get(*k))).collect();
    if differing.is_empty() {
        return dirs.iter().map(|d| name(d)).collect();
    }
    flat.iter()
        .map(|m| differing.iter().take(4).map(|k| pretty(k, m.get(*k).map_or("–", |s| s.as_str()))).collect::<Vec<_>>().join(", "))
        .collect()
}

/// A legend entry for the key `k` at value `v`, as a physicist writes it: `μ = 0.25`,
/// `h_f = 20 nm`, `pH 4`, `seed 2`, `1000 platelets`; other keys as `friction.cap = …`.
pub fn pretty(k: &str, v: &str) -> String {
    let num = v.parse::<f64>().ok();
    match (short(k).as_str(), num) {
        ("friction.mu", _) => format!("μ = {v}"),
        ("friction.h_f", Some(h)) => format!("h_f = {} nm", short_number(h * 1e3)),
        ("interaction.preset", _) => preset_name(v.trim_matches('"')),
        ("lattice.seed", _) => format!("seed {v}"),
        ("lattice.n", _) => {
            let n: i64 = v.trim_matches(|c| c == '[' || c == ']').split(',').filter_map(|x| x.trim().parse::<i64>().ok()).product();
            format!("{n} platelets")
        }
        (s, _) => format!("{s} = {v}"),
    }
}

/// The last two components of a dotted key (`stage[2].friction.mu` → `friction.mu`).
pub fn short(k: &str) -> String {
    let parts: Vec<&str> = k.split('.').collect();
    parts[parts.len().saturating_sub(2)..].join(".")
}

/// Read the runs of `dirs` for plotting.
pub fn load(dirs: &[PathBuf]) -> Result<Vec<RunCurve>, String> {
    let labels = labels(dirs);
    dirs.iter()
        .zip(labels)
        .map(|(d, label)| {
            let rows = claymd::io::curves::read(&d.join("curves.csv")).map_err(|e| e.to_string())?;
            Ok(RunCurve { label, rows, color: None, context: context(d) })
        })
        .collect()
}

/// Read runs whose labels and colours are given: (folder, legend label, palette index).
pub fn load_labelled(items: &[(PathBuf, String, usize)]) -> Result<Vec<RunCurve>, String> {
    items
        .iter()
        .map(|(d, label, color)| {
            let rows = claymd::io::curves::read(&d.join("curves.csv")).map_err(|e| e.to_string())?;
            Ok(RunCurve { label: label.clone(), rows, color: Some(*color), context: context(d) })
        })
        .collect()
}

/// `claymd plot DIR...`.
pub fn run(args: PlotArgs) -> Result<ExitCode, claymd::Error> {
    let out = args.output.clone().unwrap_or_else(|| if args.dirs.len() == 1 { args.dirs[0].clone() } else { PathBuf::from("plots") });
    let runs = match load(&args.dirs) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::FAILURE);
        }
    };
    match figures(&out, &runs) {
        Ok(files) => {
            for f in files {
                println!("{}", f.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::FAILURE)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_quantity_is_drawn_on_an_axis_of_its_least_height() {
        let run = |ys: &[f64]| RunCurve {
            label: "r".into(),
            rows: ys
                .iter()
                .zip([10.0, 100.0, 1000.0])
                .map(|(&y, s)| CurveRow { sigma_v: s, phi_zz: y, e: y, ..CurveRow::default() })
                .collect(),
            color: None,
            context: String::new(),
        };
        let [_, _, fabric, lp] = panels();
        // Φzz scattered over 0.236–0.242 is drawn over 0.05, centred on it
        let (_, (lo, hi)) = ranges(&fabric, [&run(&[0.236, 0.242, 0.239])]).unwrap();
        assert!((hi - lo - 0.05).abs() < 1e-12 && (0.5 * (lo + hi) - 0.239).abs() < 1e-12, "{lo} … {hi}");
        // a quantity that moves more keeps its padded range
        let (_, (lo, hi)) = ranges(&fabric, [&run(&[0.2, 0.4, 0.3])]).unwrap();
        assert!(lo < 0.2 && hi > 0.4 && hi - lo < 0.25, "{lo} … {hi}");
        // the unload–reload panel zooms to the loop
        let (_, (lo, hi)) = ranges(&lp, [&run(&[0.8400, 0.8410, 0.8405])]).unwrap();
        assert!(hi - lo < 0.002, "{lo} … {hi}");
    }

    #[test]
    fn legends_name_the_parameters_as_physicists_write_them() {
        assert_eq!(pretty("friction.mu", "0.25"), "μ = 0.25");
        assert_eq!(pretty("stage[2].friction.h_f", "0.02"), "h_f = 20 nm");
        assert_eq!(pretty("friction.h_f", "0.2"), "h_f = 200 nm");
        assert_eq!(pretty("interaction.preset", "\"kaolinite-ph4\""), "pH 4");
        assert_eq!(pretty("system.lattice.seed", "2"), "seed 2");
        assert_eq!(pretty("system.lattice.n", "[10, 10, 10]"), "1000 platelets");
        assert_eq!(pretty("friction.cap", "\"repulsive\""), "friction.cap = \"repulsive\"");
    }

    #[test]
    fn the_legend_goes_to_the_corner_the_lines_leave_free() {
        use SeriesLabelPosition as P;
        let line = |pts: &[(f64, f64)]| pts.iter().map(|&(x, y)| (x, y, true)).collect::<Vec<_>>();
        let (xr, yr) = ((10.0, 1000.0), (0.0, 1.0));
        // a line along the top (the frictionless K0 of the monotonic grid) leaves the bottom
        let top = [line(&[(10.0, 0.9), (100.0, 0.95), (1000.0, 0.95)])];
        assert!(matches!(legend_corner(&top, xr, yr), P::LowerRight));
        // a line rising to the upper right and one low on the left leave the upper left
        let rising = [line(&[(10.0, 0.5), (100.0, 0.7), (1000.0, 0.95)]), line(&[(10.0, 0.1), (30.0, 0.15)])];
        assert!(matches!(legend_corner(&rising, xr, yr), P::UpperLeft));
        // nothing in any corner: upper right, as before
        let middle = [line(&[(30.0, 0.5), (300.0, 0.5)])];
        assert!(matches!(legend_corner(&middle, xr, yr), P::UpperRight));
    }

    fn row(stage: usize, target: f64, e: f64) -> CurveRow {
        CurveRow { stage, target, sigma_v: target, k0: 0.6, e, phi_zz: 0.3, converged: true, ..Default::default() }
    }

    #[test]
    fn the_stress_axis_spans_whole_decades_without_opening_one_for_a_target_met_just_above() {
        let p = &panels()[0];
        let run = |s: &[f64]| RunCurve {
            label: "r".into(),
            rows: s.iter().map(|&x| row(2, x, 0.8)).collect(),
            color: None,
            context: String::new(),
        };
        let (x, _) = ranges(p, [&run(&[9.97, 100.0, 1000.003])]).unwrap();
        assert_eq!(x, (9.97, 1000.003), "within 2 % of a decade: the decade, stretched to the point");
        let (x, _) = ranges(p, [&run(&[15.8, 1100.0])]).unwrap();
        assert_eq!(x, (10.0, 10000.0), "past it: the next decade");
        let (x, _) = ranges(p, [&run(&[0.1, 1000.0])]).unwrap();
        assert!((x.0 - 0.1).abs() < 1e-15 && x.1 == 1000.0, "{x:?}");
    }

    /// The frictionless pH 4 loop of studies/paper/loops-ph4 (1,000 platelets, seed 1): at B the
    /// path turns back on itself (10 → 50 kPa within 0.002 in e). Drawn as one polyline of width
    /// 2, plotters joins its segments with unlimited miters, and the miter at that near-reversal
    /// ran as a spike across the rest of the figure. No pixel of the line's colour may lie right
    /// of the plotting area (the panel's width less its margin, and the markers' radius).
    #[test]
    fn a_path_that_turns_back_draws_no_spike_beyond_its_points() {
        init_font();
        let p = &panels()[3];
        let run = |label: &str, pts: &[(f64, f64)]| {
            let targets = [10.0, 100.0, 200.0, 50.0, 10.0, 50.0, 200.0, 1000.0];
            let rows = pts.iter().zip(targets).map(|(&(s, e), t)| CurveRow { sigma_v: s, ..row(2, t, e) }).collect();
            RunCurve { label: label.into(), rows, color: Some(0), context: String::new() }
        };
        let groups = [
            PanelGroup {
                title: "mu = 0.0".into(),
                runs: vec![run(
                    "lattice.seed = 1",
                    &[
                        (10.00181370482846, 1.5401503084317114),
                        (99.97318583089681, 1.0633932128585628),
                        (200.04235591670033, 0.9858086599072271),
                        (50.00909817292022, 0.9861321895114366),
                        (10.005537481401573, 0.9878295549236447),
                        (49.98682946585076, 0.9863132646125747),
                        (200.04362530218987, 0.9851437619365986),
                        (999.8150915542427, 0.9076768734223566),
                    ],
                )],
            },
            PanelGroup {
                title: "mu = 1.0".into(),
                runs: vec![run(
                    "lattice.seed = 1",
                    &[
                        (9.995301375311586, 1.839222999645381),
                        (99.99235684412949, 1.8385641526265664),
                        (199.92388601867796, 1.8381523582992534),
                        (49.999807084354444, 1.8385227662359775),
                        (9.996045518231067, 1.8386593520337255),
                        (49.999766034220144, 1.838498466263263),
                        (199.896099262012, 1.8379343889415911),
                        (999.949631974772, 1.8351911398309833),
                    ],
                )],
            },
        ];
        let (xr, yr) = ranges(p, groups.iter().flat_map(|g| &g.runs)).unwrap();
        let (w, h) = panel_size(1, 2);
        let (w, h) = (w as usize, h as usize);
        let mut buf = vec![255u8; w * h * 3];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
            draw_panels(&root, p, &groups, (1, 2), xr, yr).unwrap();
            root.present().unwrap();
        }
        // the left panel's right margin: right of its plotting area (800 − 14 px) and of the
        // markers at 1000 kPa (4 px), before the right panel begins
        let c = PALETTE[0];
        let stray: Vec<(usize, usize)> = (0..h)
            .flat_map(|y| (792..800).map(move |x| (x, y)))
            .filter(|&(x, y)| buf[3 * (y * w + x)..3 * (y * w + x) + 3] == [c.0, c.1, c.2])
            .collect();
        assert!(stray.is_empty(), "{} pixels of the line in the margin, e.g. {:?}", stray.len(), &stray[..stray.len().min(5)]);
    }

    #[test]
    fn panel_figures_draw_every_panel_and_leave_an_empty_one_in_place() {
        let dir = std::env::temp_dir().join(format!("claymd-panels-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let run = |label: &str, e0: f64| RunCurve {
            label: label.into(),
            rows: vec![row(2, 10.0, e0), row(2, 100.0, e0 - 0.01), row(2, 1000.0, e0 - 0.03)],
            color: Some(if label.ends_with("0.0") { 0 } else { 1 }),
            context: String::new(),
        };
        let groups = vec![
            PanelGroup { title: "h_f = 0.02".into(), runs: vec![run("mu = 0.0", 0.80), run("mu = 1.0", 0.82)] },
            PanelGroup { title: "h_f = 0.2".into(), runs: Vec::new() },
            PanelGroup { title: "h_f = 2".into(), runs: vec![run("mu = 1.0", 0.85)] },
        ];
        let files = panel_figures(&dir, &groups, 1, "h_f").unwrap();
        let names: Vec<String> = files.iter().map(|f| f.file_name().unwrap().to_string_lossy().into_owned()).collect();
        // no unload–reload figure without a loop
        assert_eq!(names, ["e_log_sigma_v_by_h_f.png", "k0_sigma_v_by_h_f.png", "phi_zz_log_sigma_v_by_h_f.png"]);
        for f in &files {
            assert!(std::fs::metadata(f).unwrap().len() > 10_000, "{} is not a drawn figure", f.display());
        }
        assert!(!dir.join("e_log_sigma_v_by_h_f.tmp.png").exists(), "the temporary file is renamed");
        // no panel with a point: an error, not an empty figure
        let empty = [PanelGroup { title: "a".into(), runs: Vec::new() }, PanelGroup { title: "b".into(), runs: Vec::new() }];
        assert!(panel_figures(&dir, &empty, 1, "x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
