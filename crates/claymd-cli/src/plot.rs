//! PNG figures with plotters and an embedded font (DejaVu Sans), so no system fonts are needed.

use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

/// A line through `pts` as separate two-point segments. plotters strokes a polyline wider than
/// one pixel with unlimited miter joins, so where a path turns back on itself (a loop's
/// unloading to B, then reloading; a noisy series' zigzag) the join runs out as a spike across
/// the figure; segments have no joins.
pub fn segments(pts: &[(f64, f64)], style: ShapeStyle) -> impl Iterator<Item = PathElement<(f64, f64)>> + '_ {
    pts.windows(2).map(move |w| PathElement::new(vec![w[0], w[1]], style))
}

/// Register the embedded font as "sans-serif" (once).
pub fn init_font() {
    FONT.call_once(|| {
        let _ =
            plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, include_bytes!("../assets/DejaVuSans.ttf"));
    });
}

/// Symmetric log transform y ↦ sign(y)·log10(1 + |y|/c), readable for energies spanning
/// barriers (1e2–1e5 kT) and wells (1e3–1e6 kT) with sign.
pub fn symlog(y: f64, c: f64) -> f64 {
    y.signum() * (1.0 + y.abs() / c).log10()
}

fn symlog_inv(t: f64, c: f64) -> f64 {
    t.signum() * c * (10f64.powf(t.abs()) - 1.0)
}

/// The tick label of a symmetric-log coordinate `t`: the value it stands for, in one digit.
pub fn symlog_label(t: f64, c: f64) -> String {
    let v = symlog_inv(t, c);
    if v.abs() < 0.5 {
        "0".into()
    } else {
        format!("{v:.0e}")
    }
}

/// One curve.
pub struct Series {
    /// legend label
    pub label: String,
    /// (x, y) points
    pub points: Vec<(f64, f64)>,
    /// colour
    pub color: RGBColor,
    /// dashed (drawn as points) instead of a line
    pub dashed: bool,
}

/// Palette for up to eight curves.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Draw curves on a log-x, symmetric-log-y chart into `area`.
pub fn symlog_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    x_range: (f64, f64),
    c: f64,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(_, y) in &s.points {
            let t = symlog(y, c);
            if t.is_finite() {
                lo = lo.min(t);
                hi = hi.max(t);
            }
        }
    }
    let pad = 0.05 * (hi - lo).max(1.0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d((x_range.0..x_range.1).log_scale(), (lo - pad)..(hi + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|x| format!("{x}"))
        .y_label_formatter(&|t| symlog_label(*t, c))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(e)?;
    for s in series {
        let pts: Vec<(f64, f64)> = s.points.iter().map(|&(x, y)| (x, symlog(y, c))).filter(|p| p.1.is_finite()).collect();
        let color = s.color;
        if s.dashed {
            chart
                .draw_series(pts.iter().step_by(6).map(|&p| Circle::new(p, 2, color.filled())))
                .map_err(e)?
                .label(&s.label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
        } else {
            chart
                .draw_series(segments(&pts, color.stroke_width(2)))
                .map_err(e)?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    Ok(())
}

/// A whole PNG with one chart.
pub fn symlog_png(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    x_range: (f64, f64),
    c: f64,
) -> Result<(), String> {
    init_font();
    let tmp = path.with_extension("png.tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (1000, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        symlog_chart(&root, title, x_label, y_label, series, x_range, c)?;
        root.present().map_err(|e| e.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|e| e.to_string())
}
