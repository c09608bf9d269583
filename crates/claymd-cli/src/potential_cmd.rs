//! `claymd check-potential`: the clay potential against DLVO for offset and tilted platelets
//! (docs/clay.md#beyond-the-calibration), for each gap model and weight direction.

use crate::plot::{init_font, segments, symlog, symlog_label, PALETTE};
use claymd::analysis::potential_survey::{balance_gap, gaps, load_per_platelet, survey, Arrangement, Curve, Faces, Variant};
use claymd::config::LoadedConfig;
use claymd::dlvo::DlvoModel;
use claymd::math::DVec3;
use claymd::system::Species;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Options of `claymd check-potential`.
#[derive(clap::Args)]
pub struct CheckPotentialArgs {
    /// pH of the built-in preset and of DLVO (4 or 8; repeat for both)
    #[arg(long, num_args = 1.., default_values_t = [4.0, 8.0])]
    ph: Vec<f64>,
    /// sideways offsets of parallel platelets (µm)
    #[arg(long, value_delimiter = ',', default_value = "0,0.1,0.2,0.3,0.45,0.6,0.8,1,1.25,1.5,1.75")]
    offsets: Vec<f64>,
    /// tilts of platelet j about an axis in i's face plane (degrees)
    #[arg(long = "tilts-deg", value_delimiter = ',', default_value = "0,1,2,5,10,20,30")]
    tilts: Vec<f64>,
    /// output folder
    #[arg(long, default_value = ".")]
    out: PathBuf,
}

const RADII: DVec3 = DVec3::new(1.0, 1.0, 0.1);

fn preset(ph: f64) -> Result<claymd::interaction::clay::ClayParams, claymd::Error> {
    let name = if ph == 4.0 {
        "kaolinite-ph4"
    } else if ph == 8.0 {
        "kaolinite-ph8"
    } else {
        return Err(claymd::Error::Argument(format!("--ph {ph}: must be 4 or 8 (the built-in presets)")));
    };
    let text = format!("[system.lattice]\nn = [3, 3, 3]\nspacing = 2.05\n[interaction]\nkind = \"clay\"\npreset = \"{name}\"\n");
    let lc = LoadedConfig::from_str(&text, "<check-potential>", Path::new("."), "check-potential", &[])?;
    Ok(claymd::config::clay_potential(&lc, &[Species::new(RADII, 2.6)])?.params().clone())
}

fn arrangement_cols(a: Arrangement) -> (&'static str, f64, f64) {
    match a {
        Arrangement::Offset(s) => ("offset", s, 0.0),
        Arrangement::Tilt(t) => ("tilt", 0.0, t.to_degrees()),
    }
}

fn faces_name(f: Faces) -> &'static str {
    f.pair().label()
}

fn variant_name(c: &Curve) -> String {
    c.variant.map_or("dlvo".to_string(), |v| v.name())
}

/// Run the survey, write the CSV files and figures and print the barrier table.
pub fn run(a: CheckPotentialArgs) -> Result<ExitCode, claymd::Error> {
    for &s in &a.offsets {
        if !(s.is_finite() && (0.0..2.0).contains(&s)) {
            return Err(claymd::Error::Argument(format!("--offsets {s}: each must be in [0, 2) µm")));
        }
    }
    for &t in &a.tilts {
        if !(t.is_finite() && (0.0..=60.0).contains(&t)) {
            return Err(claymd::Error::Argument(format!("--tilts-deg {t}: each must be in [0, 60]")));
        }
    }
    std::fs::create_dir_all(&a.out).map_err(|e| claymd::Error::io(&a.out, e))?;
    let h = gaps(0.5e-9, 60e-9, 400);
    let mut arrangements: Vec<Arrangement> = a.offsets.iter().map(|&s| Arrangement::Offset(s)).collect();
    arrangements.extend(a.tilts.iter().filter(|&&t| t > 0.0).map(|&t| Arrangement::Tilt(t.to_radians())));
    let mut curves_csv = "ph,arrangement,offset_um,tilt_deg,faces,variant,facing_fraction,h_nm,h_model_nm,w_i,w_j,u_kt\n".to_string();
    let mut barriers_csv =
        "ph,arrangement,offset_um,tilt_deg,faces,variant,facing_fraction,u_max_kt,h_at_max_nm,f_max_nn,h_at_f_max_nm,u_5nm_kt,u_10nm_kt\n"
            .to_string();
    let mut balance_csv = "ph,arrangement,offset_um,tilt_deg,faces,variant,facing_fraction,sigma_kpa,load_nn,h_balance_nm\n".to_string();
    let mut report = String::new();
    for &ph in &a.ph {
        let params = preset(ph)?;
        let m = DlvoModel::kaolinite(ph);
        let kt = m.electrolyte.kt();
        let curves = survey(&m, &params, RADII, &arrangements, &h);
        let at = |c: &Curve, x: f64| {
            let k = c.h.iter().position(|&g| g >= x).unwrap_or(c.h.len() - 1);
            c.u[k] / kt
        };
        for c in &curves {
            let (arr, s, t) = arrangement_cols(c.arrangement);
            let (f, v) = (faces_name(c.faces), variant_name(c));
            let lead = format!("{ph},{arr},{s},{t},{f},{v},{}", c.facing_fraction);
            // every fourth gap of the approach's grid
            for k in (0..c.h.len()).step_by(4) {
                let _ = writeln!(curves_csv, "{lead},{},{},{},{},{}", c.h[k] * 1e9, c.h_model[k] * 1e3, c.w[k].0, c.w[k].1, c.u[k] / kt);
            }
            let ap = c.approach;
            let _ = writeln!(
                barriers_csv,
                "{lead},{},{},{},{},{},{}",
                ap.u_max / kt,
                ap.h_at_max * 1e9,
                ap.f_max * 1e9,
                ap.h_at_f_max * 1e9,
                at(c, 5e-9),
                at(c, 10e-9)
            );
        }
        write_table(&mut report, ph, &curves, kt, m.radius);
        // where a load per platelet σ'πa² comes to rest, on a grid that reaches the double
        // layer's range at 0.1 kPa
        let wide = survey(&m, &params, RADII, &arrangements, &gaps(0.5e-9, 300e-9, 1200));
        for c in &wide {
            let (arr, s, t) = arrangement_cols(c.arrangement);
            for sigma in BALANCE_KPA {
                let load = load_per_platelet(sigma, m.radius);
                let hb = balance_gap(&c.h, &c.u, load);
                let _ = writeln!(
                    balance_csv,
                    "{ph},{arr},{s},{t},{},{},{},{sigma},{},{}",
                    faces_name(c.faces),
                    variant_name(c),
                    c.facing_fraction,
                    load * 1e9,
                    if hb.is_nan() { String::new() } else { (hb * 1e9).to_string() }
                );
            }
        }
        write_balance_table(&mut report, ph, &wide, m.radius);
        figure(&a.out.join(format!("potential_barriers_ph{ph}.png")), ph, &curves, kt)?;
    }
    claymd::io::write_atomic(&a.out.join("potential_check.csv"), curves_csv.as_bytes())?;
    claymd::io::write_atomic(&a.out.join("potential_barriers.csv"), barriers_csv.as_bytes())?;
    claymd::io::write_atomic(&a.out.join("potential_balance.csv"), balance_csv.as_bytes())?;
    print!("{report}");
    println!(
        "wrote {}, {}, {} and potential_barriers_ph*.png",
        a.out.join("potential_check.csv").display(),
        a.out.join("potential_barriers.csv").display(),
        a.out.join("potential_balance.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The loads (kPa) of `potential_balance.csv`: the end of the isotropic preparation, the first
/// oedometer target, and the last.
const BALANCE_KPA: [f64; 3] = [0.1, 10.0, 1000.0];

/// The gap (nm) where a load per platelet σ'πa² comes to rest against the repulsion of each
/// arrangement (`over` where it pushes the pair over its barrier), a Markdown table per load
/// for the Af–Si faces: DLVO's flat plates beside the four variants.
fn write_balance_table(out: &mut String, ph: f64, curves: &[Curve], a: f64) {
    for sigma in BALANCE_KPA {
        let load = load_per_platelet(sigma, a);
        let _ = writeln!(
            out,
            "\npH {ph}, Af–Si faces: exact gap (nm) where a load of σ'πa² = {:.3} nN ({sigma} kPa) comes to rest (`over`: it pushes the pair over its barrier):\n",
            load * 1e9
        );
        let mut head = "| arrangement | facing | DLVO plates |".to_string();
        for v in Variant::ALL {
            head += &format!(" {} |", v.name());
        }
        let _ = writeln!(out, "{head}\n|---|---|---|---|---|---|---|");
        let cell = |c: &Curve| {
            let h = balance_gap(&c.h, &c.u, load);
            if h.is_nan() {
                "over".to_string()
            } else {
                format!("{:.1}", h * 1e9)
            }
        };
        let mut rows: Vec<&Curve> = curves.iter().filter(|c| c.faces == Faces::AfSi && c.variant.is_none()).collect();
        rows.dedup_by_key(|c| format!("{:?}", c.arrangement));
        for d in rows {
            let label = match d.arrangement {
                Arrangement::Offset(s) => format!("offset {s} µm"),
                Arrangement::Tilt(t) => format!("tilt {:.0}°", t.to_degrees()),
            };
            let mut line = format!("| {label} | {:.2} | {} |", d.facing_fraction, cell(d));
            for v in Variant::ALL {
                if let Some(c) = curves.iter().find(|c| c.faces == Faces::AfSi && c.arrangement == d.arrangement && c.variant == Some(v)) {
                    line += &format!(" {} |", cell(c));
                }
            }
            let _ = writeln!(out, "{line}");
        }
    }
}

/// The largest energy (kT) and repulsive force (nN) of each approach, a Markdown table per
/// face pair: DLVO's flat plates beside the four variants.
fn write_table(out: &mut String, ph: f64, curves: &[Curve], kt: f64, a: f64) {
    let _ = writeln!(
        out,
        "\npH {ph}: largest energy (kT) / largest repulsive force (nN) beyond it on the approach from 60 to 0.5 nm (exact gap; the cores begin at 0.5 nm); \
         the load per platelet σ'πa² is {:.2} nN at 0.1 kPa, {:.0} nN at 10 kPa",
        load_per_platelet(0.1, a) * 1e9,
        load_per_platelet(10.0, a) * 1e9
    );
    for faces in [Faces::AfSi, Faces::SiSi] {
        let _ = writeln!(out, "\n{}:\n", faces_name(faces));
        let mut head = "| arrangement | facing | DLVO plates |".to_string();
        for v in Variant::ALL {
            head += &format!(" {} |", v.name());
        }
        let _ = writeln!(out, "{head}\n|---|---|---|---|---|---|---|");
        let mut rows: Vec<&Curve> = curves.iter().filter(|c| c.faces == faces && c.variant.is_none()).collect();
        rows.dedup_by_key(|c| format!("{:?}", c.arrangement));
        for d in rows {
            let label = match d.arrangement {
                Arrangement::Offset(s) => format!("offset {s} µm"),
                Arrangement::Tilt(t) => format!("tilt {:.0}°", t.to_degrees()),
            };
            let cell = |c: &Curve| {
                let ap = c.approach;
                if ap.f_max <= 0.0 {
                    "attractive".to_string()
                } else {
                    format!("{:.3} / {:.3}", ap.u_max / kt, ap.f_max * 1e9).replace(".000", "")
                }
            };
            let mut line = format!("| {label} | {:.2} | {} |", d.facing_fraction, cell(d));
            for v in Variant::ALL {
                if let Some(c) = curves.iter().find(|c| c.faces == faces && c.arrangement == d.arrangement && c.variant == Some(v)) {
                    line += &format!(" {} |", cell(c));
                }
            }
            let _ = writeln!(out, "{line}");
        }
    }
}

/// One line of a panel: its legend, points, colour and whether it is drawn wide.
struct Line {
    label: String,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    wide: bool,
}

/// Largest energy on the approach against offset and tilt, DLVO's plates and the variants,
/// one panel per arrangement kind and face pair.
fn figure(path: &Path, ph: f64, curves: &[Curve], kt: f64) -> Result<(), claymd::Error> {
    init_font();
    let err = |e: String| claymd::Error::Unsupported(format!("{}: {e}", path.display()));
    let tmp = path.with_extension("png.tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (1400, 1000)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let panels = root.split_evenly((2, 2));
        let c = 100.0;
        for (k, area) in panels.iter().enumerate() {
            let faces = if k < 2 { Faces::AfSi } else { Faces::SiSi };
            let offset = k % 2 == 0;
            // the coaxial pair is both the offset's and the tilt's zero
            let x_of = |a: Arrangement| match a {
                Arrangement::Offset(s) if offset || s == 0.0 => Some(s),
                Arrangement::Tilt(t) if !offset => Some(t.to_degrees()),
                _ => None,
            };
            let mut lines: Vec<Line> = Vec::new();
            for (n, v) in std::iter::once(None).chain(Variant::ALL.iter().map(|&v| Some(v))).enumerate() {
                let pts: Vec<(f64, f64)> = curves
                    .iter()
                    .filter(|c| c.faces == faces && c.variant == v)
                    .filter_map(|c| x_of(c.arrangement).map(|x| (x, symlog(c.approach.u_max / kt, 100.0))))
                    .collect();
                let color = if n == 0 { BLACK } else { PALETTE[n - 1] };
                let label = v.map_or("DLVO, flat plates × facing area".to_string(), |v| v.name());
                // the Berne–Pechukas lines wide, so that an exact-gap line on top leaves them seen
                let wide = v.is_some_and(|v| v.gap == claymd::interaction::clay::GapModel::BernePechukas);
                lines.push(Line { label, points: pts, color, wide });
            }
            let (lo, hi) = lines.iter().flat_map(|l| l.points.iter().map(|p| p.1)).fold((0.0f64, 1.0f64), |(a, b), y| (a.min(y), b.max(y)));
            let xmax = lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)).fold(0.0f64, f64::max).max(1e-9);
            let title = format!(
                "pH {ph}, {} faces: {}",
                faces_name(faces),
                if offset { "parallel, offset sideways" } else { "tilted, centres on one axis" }
            );
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..xmax * 1.02, (lo - 0.2)..(hi + 0.2))
                .map_err(|e| err(e.to_string()))?;
            chart
                .configure_mesh()
                .x_desc(if offset { "sideways offset (µm)" } else { "tilt (degrees)" })
                .y_desc("largest energy on the approach (kT)")
                .y_label_formatter(&|t| symlog_label(*t, c))
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 16))
                .draw()
                .map_err(|e| err(e.to_string()))?;
            for Line { label, points: pts, color, wide } in &lines {
                let (color, width) = (*color, if *wide { 6 } else { 2 });
                chart
                    .draw_series(segments(pts, color.mix(if *wide { 0.6 } else { 1.0 }).stroke_width(width)))
                    .map_err(|e| err(e.to_string()))?
                    .label(label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(width)));
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled()))).map_err(|e| err(e.to_string()))?;
            }
            chart
                .configure_series_labels()
                .position(if offset { SeriesLabelPosition::LowerLeft } else { SeriesLabelPosition::UpperLeft })
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| claymd::Error::io(path, e))?;
    Ok(())
}
