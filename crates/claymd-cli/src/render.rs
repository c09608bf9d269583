//! `claymd render`: the microfabric picture (the paper's Fig. 7): a slab of the sample in the
//! x–z plane, each platelet drawn as its projected outline, coloured by the angle of its minor
//! axis projected on the x–z plane, θ = atan2(n_x, n_z) folded to [0°, 180°).

use claymd::io::dump::read_frame;
use claymd::math::{DMat3, DVec3, Quat};
use plotters::prelude::*;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `claymd render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// a run's output folder (reads DIR/dump.lammpstrj) or a dump file
    dir: PathBuf,
    /// time step of the frame (default: the last)
    #[arg(long)]
    step: Option<u64>,
    /// slab thickness along y, centred in the box (µm; default: one platelet diameter)
    #[arg(long = "slab-um")]
    slab: Option<f64>,
    /// centre of the slab along y (µm; default: the particle nearest the middle of the box)
    #[arg(long = "y-um")]
    y_centre: Option<f64>,
    /// output PNG (default: DIR/fabric_step<S>.png)
    #[arg(short, long)]
    output: Option<PathBuf>,
}

/// Cyclic colour of an angle in [0°, 180°) (0° and 180° are the same axis).
fn hue(theta_deg: f64) -> RGBColor {
    let h = (theta_deg / 180.0).rem_euclid(1.0) * 6.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    RGBColor((r * 220.0) as u8 + 20, (g * 220.0) as u8 + 20, (b * 220.0) as u8 + 20)
}

/// Angle of the normal projected on x–z, folded to [0°, 180°).
pub fn fabric_angle(n: DVec3) -> f64 {
    n.x.atan2(n.z).to_degrees().rem_euclid(180.0)
}

/// Outline of the orthographic projection of an ellipsoid on the x–z plane: the ellipse of the
/// (x, z) block of Q = R S² Rᵀ.
pub fn projected_outline(centre: DVec3, q: Quat, radii: DVec3, points: usize) -> Vec<(f64, f64)> {
    let r: DMat3 = q.to_mat();
    let s2 = radii * radii;
    let qm = |a: usize, b: usize| s2.x * r.x_axis[a] * r.x_axis[b] + s2.y * r.y_axis[a] * r.y_axis[b] + s2.z * r.z_axis[a] * r.z_axis[b];
    let (a, b, c) = (qm(0, 0), qm(0, 2), qm(2, 2));
    // eigen-decomposition of [[a, b], [b, c]]
    let tr = 0.5 * (a + c);
    let d = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (l1, l2) = ((tr + d).max(0.0), (tr - d).max(0.0));
    let phi = 0.5 * (2.0 * b).atan2(a - c);
    let (cp, sp) = (phi.cos(), phi.sin());
    (0..=points)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / points as f64;
            let (u, v) = (l1.sqrt() * t.cos(), l2.sqrt() * t.sin());
            (centre.x + cp * u - sp * v, centre.z + sp * u + cp * v)
        })
        .collect()
}

/// Draw the frame at `step` (default: the last) of the run in `dir` into `output` (default:
/// `DIR/fabric_step<S>.png`); returns the file written.
pub fn picture(dir: &std::path::Path, step: Option<u64>, output: Option<PathBuf>) -> Result<PathBuf, claymd::Error> {
    draw(&RenderArgs { dir: dir.to_path_buf(), step, slab: None, y_centre: None, output })
}

pub fn run(a: RenderArgs) -> Result<ExitCode, claymd::Error> {
    draw(&a)?;
    Ok(ExitCode::SUCCESS)
}

fn draw(a: &RenderArgs) -> Result<PathBuf, claymd::Error> {
    let dump = if a.dir.is_dir() { a.dir.join("dump.lammpstrj") } else { a.dir.clone() };
    let f = read_frame(&dump, a.step)?;
    let col = |n: &str| f.column(n);
    let (cx, cy, cz) = (col("x")?, col("y")?, col("z")?);
    let (qw, qi, qj, qk) = (col("quatw")?, col("quati")?, col("quatj")?, col("quatk")?);
    let (sx, sy, sz) = (col("shapex")?, col("shapey")?, col("shapez")?);
    let len = f.hi - f.lo;
    let slab = a.slab.unwrap_or_else(|| f.rows.iter().map(|r| r[sx].max(r[sy]).max(r[sz])).fold(0.0, f64::max));
    let mid = f.lo.y + 0.5 * len.y;
    let ymid = a
        .y_centre
        .unwrap_or_else(|| f.rows.iter().map(|r| r[cy]).min_by(|p, q| (p - mid).abs().total_cmp(&(q - mid).abs())).unwrap_or(mid));
    let out =
        a.output.clone().unwrap_or_else(|| dump.parent().unwrap_or(std::path::Path::new(".")).join(format!("fabric_step{}.png", f.step)));
    crate::plot::init_font();
    let width = 1000u32;
    let plot_h = ((width as f64 - 140.0) * len.z / len.x).clamp(200.0, 2400.0) as u32;
    let tmp = out.with_extension("tmp.png");
    let e = |x: String| claymd::Error::Unsupported(x);
    let mut drawn = 0;
    {
        let root = BitMapBackend::new(&tmp, (width, plot_h + 150)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
        let (top, bar) = root.split_vertically(plot_h + 80);
        let mut chart = ChartBuilder::on(&top)
            .caption(format!("Microfabric, step {} (x–z slab, |y − {:.2} µm| ≤ {:.2} µm)", f.step, ymid, 0.5 * slab), ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(f.lo.x..f.hi.x, f.lo.z..f.hi.z)
            .map_err(|x| e(x.to_string()))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x [µm]")
            .y_desc("z [µm]")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|x| e(x.to_string()))?;
        for r in &f.rows {
            let mut y = r[cy] - ymid;
            y -= len.y * (y / len.y).round();
            if y.abs() > 0.5 * slab {
                continue;
            }
            let q = Quat::new(r[qw], r[qi], r[qj], r[qk]).normalize();
            let radii = 0.5 * DVec3::new(r[sx], r[sy], r[sz]);
            // the minor axis is the body axis of the smallest radius
            let minor = if radii.z <= radii.x && radii.z <= radii.y {
                2
            } else if radii.y <= radii.x {
                1
            } else {
                0
            };
            let n = q.to_mat().col(minor);
            let colour = hue(fabric_angle(n));
            let pts = projected_outline(DVec3::new(r[cx], r[cy], r[cz]), q, radii, 48);
            chart.draw_series(std::iter::once(Polygon::new(pts.clone(), colour.mix(0.75).filled()))).map_err(|x| e(x.to_string()))?;
            chart.draw_series(std::iter::once(PathElement::new(pts, BLACK.mix(0.6).stroke_width(1)))).map_err(|x| e(x.to_string()))?;
            drawn += 1;
        }
        // colour bar
        let (x0, x1) = (100i32, width as i32 - 100);
        for px in x0..x1 {
            let th = 180.0 * (px - x0) as f64 / (x1 - x0) as f64;
            bar.draw(&Rectangle::new([(px, 10), (px + 1, 35)], hue(th).filled())).map_err(|x| e(x.to_string()))?;
        }
        for k in 0..=4 {
            let px = x0 + (x1 - x0) * k / 4;
            bar.draw(&Text::new(format!("{}°", 45 * k), (px - 10, 42), ("sans-serif", 14))).map_err(|x| e(x.to_string()))?;
        }
        bar.draw(&Text::new(
            "angle of the platelet normal in the x–z plane, atan2(n_x, n_z) (0° = horizontal platelet)",
            (x0, 62),
            ("sans-serif", 14),
        ))
        .map_err(|x| e(x.to_string()))?;
        root.present().map_err(|x| e(x.to_string()))?;
    }
    std::fs::rename(&tmp, &out).map_err(|x| claymd::Error::io(&out, x))?;
    eprintln!("drew {drawn} platelets of {} → {}", f.rows.len(), out.display());
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_of_flat_and_edge_on_platelets() {
        // flat platelet: its shadow on x–z is 2a wide and 2c tall
        let pts = projected_outline(DVec3::ZERO, Quat::IDENTITY, DVec3::new(1.0, 1.0, 0.1), 360);
        let (xmax, zmax) = pts.iter().fold((0.0f64, 0.0f64), |m, p| (m.0.max(p.0.abs()), m.1.max(p.1.abs())));
        assert!((xmax - 1.0).abs() < 1e-9 && (zmax - 0.1).abs() < 1e-4, "{xmax} {zmax}");
        // turned 90° about x (normal along y): its shadow is a disc of radius a
        let q = Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2);
        let pts = projected_outline(DVec3::ZERO, q, DVec3::new(1.0, 1.0, 0.1), 360);
        assert!(pts.iter().all(|p| ((p.0 * p.0 + p.1 * p.1).sqrt() - 1.0).abs() < 1e-9));
        // angles fold n and −n together
        assert!((fabric_angle(DVec3::Z) - 0.0).abs() < 1e-12 && (fabric_angle(-DVec3::Z) - 0.0).abs() < 1e-9);
        assert!((fabric_angle(DVec3::new(1.0, 0.0, 1.0)) - 45.0).abs() < 1e-9);
        assert!((fabric_angle(DVec3::new(-1.0, 0.0, 1.0)) - 135.0).abs() < 1e-9);
    }
}
