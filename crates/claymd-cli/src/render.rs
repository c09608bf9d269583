//! `claymd render`: the microfabric picture (the paper's Fig. 7) in the x–z plane, each
//! platelet coloured by the angle of its minor axis projected on the x–z plane,
//! θ = atan2(n_x, n_z) folded to [0°, 180°).
//!
//! Two views. The default is a **thin section**, as a petrographic thin section or an SEM
//! image of a cut surface shows clay: the plane y = y₀ (through the particle nearest the
//! middle of the box) cuts each platelet it meets in an ellipse, and only those ellipses are drawn, so that a 2 µm disc seen edge-on is a 0.2 µm
//! sliver and a stack is a row of slivers. With `--slab-um W` every platelet whose centre lies
//! within W/2 of y₀ is drawn as its whole projected outline (the paper's picture).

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
    /// draw a slab of this thickness along y (µm), each platelet as its projected outline,
    /// instead of the thin section at y = y₀
    #[arg(long = "slab-um")]
    slab: Option<f64>,
    /// the plane of the section, or the centre of the slab, along y (µm; default: the centre of
    /// the particle nearest the middle of the box)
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

/// The ellipse {c + u : uᵀ M⁻¹ u = 1} of a symmetric positive 2×2 matrix M = [[a, b], [b, c]]
/// (its semi-axes are the square roots of M's eigenvalues), as a closed outline of `points`
/// segments in (x, z).
fn ellipse(centre: (f64, f64), (a, b, c): (f64, f64, f64), points: usize) -> Vec<(f64, f64)> {
    let tr = 0.5 * (a + c);
    let d = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (l1, l2) = ((tr + d).max(0.0), (tr - d).max(0.0));
    let phi = 0.5 * (2.0 * b).atan2(a - c);
    let (cp, sp) = (phi.cos(), phi.sin());
    (0..=points)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / points as f64;
            let (u, v) = (l1.sqrt() * t.cos(), l2.sqrt() * t.sin());
            (centre.0 + cp * u - sp * v, centre.1 + sp * u + cp * v)
        })
        .collect()
}

/// Outline of the orthographic projection of an ellipsoid on the x–z plane: the ellipse of the
/// (x, z) block of Q = R S² Rᵀ.
pub fn projected_outline(centre: DVec3, q: Quat, radii: DVec3, points: usize) -> Vec<(f64, f64)> {
    let r: DMat3 = q.to_mat();
    let s2 = radii * radii;
    let qm = |a: usize, b: usize| (0..3).map(|m| s2[m] * r.col(m)[a] * r.col(m)[b]).sum::<f64>();
    ellipse((centre.x, centre.z), (qm(0, 0), qm(0, 2), qm(2, 2)), points)
}

/// The section of an ellipsoid by the plane y = `y0`, as a closed outline in (x, z), or `None`
/// when the plane misses it.
///
/// With Q = R S² Rᵀ (S the semi-axes) the ellipsoid is {p : (p − c)ᵀ Q⁻¹ (p − c) ≤ 1}. Its
/// extent along y is √Q_yy, so the plane cuts it iff d² < Q_yy with d = y0 − c_y. Writing
/// A = Q⁻¹, u = (p_x − c_x, p_z − c_z), the Schur complement of the (x, z) block gives the cut
/// ellipse (u − u₀)ᵀ A_uu (u − u₀) = 1 − d²/Q_yy = k, centred at u₀ = −d A_uu⁻¹ (A_xy, A_zy):
/// the ellipse of M = k A_uu⁻¹.
pub fn section_outline(centre: DVec3, q: Quat, radii: DVec3, y0: f64, points: usize) -> Option<Vec<(f64, f64)>> {
    let r: DMat3 = q.to_mat();
    let d = y0 - centre.y;
    let q_yy: f64 = (0..3).map(|k| (radii[k] * r.col(k).y).powi(2)).sum();
    let k = 1.0 - d * d / q_yy;
    if k.is_nan() || k <= 0.0 {
        return None;
    }
    // A = R S⁻² Rᵀ
    let inv = DVec3::new(radii.x.powi(-2), radii.y.powi(-2), radii.z.powi(-2));
    let am = |i: usize, j: usize| (0..3).map(|m| inv[m] * r.col(m)[i] * r.col(m)[j]).sum::<f64>();
    let (a, b, c) = (am(0, 0), am(0, 2), am(2, 2));
    let (bx, bz) = (am(0, 1), am(2, 1));
    let det = a * c - b * b;
    if det.is_nan() || det <= 0.0 {
        return None;
    }
    // u₀ = −d A_uu⁻¹ (A_xy, A_zy)
    let (u0x, u0z) = (-d * (c * bx - b * bz) / det, -d * (a * bz - b * bx) / det);
    Some(ellipse((centre.x + u0x, centre.z + u0z), (k * c / det, -k * b / det, k * a / det), points))
}

/// Sutherland–Hodgman clipping of a closed outline to the rectangle [lo, hi] (so that the
/// periodic images drawn across the box edges stop at them).
pub fn clip_to_box(pts: &[(f64, f64)], lo: (f64, f64), hi: (f64, f64)) -> Vec<(f64, f64)> {
    type Inside = fn(&(f64, f64), f64) -> bool;
    let edges: [(usize, f64, Inside); 4] =
        [(0, lo.0, |p, v| p.0 >= v), (0, hi.0, |p, v| p.0 <= v), (1, lo.1, |p, v| p.1 >= v), (1, hi.1, |p, v| p.1 <= v)];
    let mut out: Vec<(f64, f64)> = pts.to_vec();
    for (axis, v, inside) in edges {
        let inp = std::mem::take(&mut out);
        if inp.is_empty() {
            break;
        }
        let cut = |p: &(f64, f64), q: &(f64, f64)| {
            let (pa, qa) = if axis == 0 { (p.0, q.0) } else { (p.1, q.1) };
            let t = (v - pa) / (qa - pa);
            (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1))
        };
        for i in 0..inp.len() {
            let (p, q) = (&inp[(i + inp.len() - 1) % inp.len()], &inp[i]);
            match (inside(p, v), inside(q, v)) {
                (true, true) => out.push(*q),
                (true, false) => out.push(cut(p, q)),
                (false, true) => {
                    out.push(cut(p, q));
                    out.push(*q);
                }
                (false, false) => {}
            }
        }
    }
    out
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
    let mid = f.lo.y + 0.5 * len.y;
    let slab = a.slab;
    // default: through the centre of the particle nearest the middle of the box, so that the
    // plane cuts at least one platelet (the mid-plane of a lattice may fall between layers)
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
            .caption(
                match slab {
                    Some(w) => format!("Microfabric, step {} (x–z slab, |y − {:.2} µm| ≤ {:.2} µm)", f.step, ymid, 0.5 * w),
                    None => format!("Microfabric, step {} (thin section at y = {:.2} µm)", f.step, ymid),
                },
                ("sans-serif", 20),
            )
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
            if slab.is_some_and(|w| y.abs() > 0.5 * w) {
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
            // the image nearest the plane along y; in x and z every image that reaches the box
            let centre = DVec3::new(r[cx], ymid + y, r[cz]);
            let outline = match slab {
                Some(_) => Some(projected_outline(centre, q, radii, 48)),
                None => section_outline(centre, q, radii, ymid, 48),
            };
            let Some(outline) = outline else { continue };
            let mut any = false;
            for (ix, iz) in (-1..=1).flat_map(|i| (-1..=1).map(move |k| (i as f64, k as f64))) {
                let shifted: Vec<(f64, f64)> = outline.iter().map(|p| (p.0 + ix * len.x, p.1 + iz * len.z)).collect();
                let pts = clip_to_box(&shifted, (f.lo.x, f.lo.z), (f.hi.x, f.hi.z));
                if pts.len() < 3 {
                    continue;
                }
                let mut closed = pts.clone();
                closed.push(pts[0]);
                chart.draw_series(std::iter::once(Polygon::new(pts, colour.mix(0.75).filled()))).map_err(|x| e(x.to_string()))?;
                chart
                    .draw_series(std::iter::once(PathElement::new(closed, BLACK.mix(0.6).stroke_width(1))))
                    .map_err(|x| e(x.to_string()))?;
                any = true;
            }
            drawn += usize::from(any);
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
    let how = if slab.is_some() { "drew" } else { "the section cuts" };
    eprintln!("{how} {drawn} platelets of {} → {}", f.rows.len(), out.display());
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

    /// (p − c)ᵀ Q⁻¹ (p − c) of a point: 1 on the surface of the ellipsoid.
    fn surface_value(p: DVec3, centre: DVec3, q: Quat, radii: DVec3) -> f64 {
        let body = q.to_mat().transpose() * (p - centre);
        (body / radii).length_squared()
    }

    #[test]
    fn sections_lie_on_the_ellipsoid_and_exist_only_within_its_extent() {
        let radii = DVec3::new(1.0, 1.0, 0.1);
        // flat platelet cut through its centre: 2a wide and 2c tall; 0.6 off centre: × 0.8
        for (y0, scale) in [(0.0, 1.0), (0.6, 0.8)] {
            let pts = section_outline(DVec3::ZERO, Quat::IDENTITY, radii, y0, 360).unwrap();
            let (xmax, zmax) = pts.iter().fold((0.0f64, 0.0f64), |m, p| (m.0.max(p.0.abs()), m.1.max(p.1.abs())));
            assert!((xmax - scale).abs() < 1e-9 && (zmax - 0.1 * scale).abs() < 1e-4, "{y0}: {xmax} {zmax}");
        }
        assert!(section_outline(DVec3::ZERO, Quat::IDENTITY, radii, 1.0001, 36).is_none());
        // normal along y: the mid-plane is the whole disc, and 0.1 µm off it nothing is cut
        let q = Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2);
        let pts = section_outline(DVec3::ZERO, q, radii, 0.0, 360).unwrap();
        assert!(pts.iter().all(|p| ((p.0 * p.0 + p.1 * p.1).sqrt() - 1.0).abs() < 1e-9));
        assert!(section_outline(DVec3::ZERO, q, radii, 0.1001, 36).is_none());
        // tilted platelets off the origin: every outline point is on the surface, in the plane;
        // a plane just inside the y-extent cuts, just outside does not
        let centre = DVec3::new(0.3, -0.7, 2.0);
        for (axis, angle) in [(DVec3::new(1.0, 2.0, 3.0), 0.7), (DVec3::new(-2.0, 0.5, 1.0), 2.1), (DVec3::Y, 1.0)] {
            let q = Quat::from_axis_angle(axis.normalize(), angle);
            let m = q.to_mat();
            let extent = (0..3).map(|k| (radii[k] * m.col(k).y).powi(2)).sum::<f64>().sqrt();
            for frac in [0.0, 0.3, -0.8, 0.99] {
                let y0 = centre.y + frac * extent;
                let pts = section_outline(centre, q, radii, y0, 64).unwrap();
                for p in &pts {
                    let v = surface_value(DVec3::new(p.0, y0, p.1), centre, q, radii);
                    assert!((v - 1.0).abs() < 1e-9, "{axis} {frac}: {v}");
                }
            }
            assert!(section_outline(centre, q, radii, centre.y + 1.001 * extent, 36).is_none());
        }
    }

    #[test]
    fn outlines_are_clipped_to_the_box() {
        let square = [(-1.0, -1.0), (3.0, -1.0), (3.0, 3.0), (-1.0, 3.0)];
        let c = clip_to_box(&square, (0.0, 0.0), (2.0, 2.0));
        assert_eq!(c.len(), 4);
        assert!(c.iter().all(|p| (0.0..=2.0).contains(&p.0) && (0.0..=2.0).contains(&p.1)));
        let area: f64 = (0..c.len()).map(|i| c[i].0 * c[(i + 1) % c.len()].1 - c[(i + 1) % c.len()].0 * c[i].1).sum::<f64>() * 0.5;
        assert!((area.abs() - 4.0).abs() < 1e-12, "{area}");
        // wholly outside: nothing
        assert!(clip_to_box(&[(5.0, 5.0), (6.0, 5.0), (6.0, 6.0)], (0.0, 0.0), (2.0, 2.0)).is_empty());
    }
}
