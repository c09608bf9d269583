//! VTK XML trajectories for ParaView: one `UnstructuredGrid` file (`.vtu`) per frame, each
//! particle a vertex, and a `.pvd` collection that lists the frames with their time.
//!
//! Per particle (point data): `id`, `type` (from 1), `shape_tensor` R·diag(a, b, c)·Rᵀ with
//! the semi-axes a, b, c (ParaView's Tensor Glyph filter draws it as the ellipsoid with a
//! sphere glyph, eigenvalue scaling), `normal` (the unit short axis) and `coordination` (its
//! pairs at exact gap ≤ h_assoc). Field data: `TIME` (µs), `STEP` and `box` (lower corner and
//! edge lengths, µm). ASCII, floats in shortest round-trip form. Every file is written
//! atomically; the collection is rewritten after each frame, so it always lists whole frames.

use crate::error::{Error, Result};
use crate::io::fmt_f64;
use crate::math::Sym3;
use crate::system::System;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Folder of the frames, inside the run's output folder.
pub const FRAMES_DIR: &str = "vtu";
/// The collection file, inside the run's output folder.
pub const COLLECTION: &str = "trajectory.pvd";

/// The file name of the frame at `step`.
pub fn frame_name(step: u64) -> String {
    format!("frame_{step:010}.vtu")
}

/// Writes the frames of one run and keeps its collection.
pub struct VtuWriter {
    dir: PathBuf,
    /// (step, time) of the frames written, in order
    frames: Vec<(u64, f64)>,
}

impl VtuWriter {
    /// A writer for the run in `out_dir`. With `resume_at`, the frames already listed up to
    /// that step are kept and later ones (written after the checkpoint) are removed, so that
    /// a resumed run lists each frame once; without it, the run starts with none.
    pub fn open(out_dir: &Path, resume_at: Option<u64>) -> Result<VtuWriter> {
        let frames_dir = out_dir.join(FRAMES_DIR);
        std::fs::create_dir_all(&frames_dir).map_err(|e| Error::io(&frames_dir, e))?;
        let mut frames = Vec::new();
        if let Some(last) = resume_at {
            let path = out_dir.join(COLLECTION);
            if path.exists() {
                let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
                frames = read_collection(&text).into_iter().filter(|&(s, _)| s <= last).collect();
            }
            // frames past the checkpoint will be written again
            let entries = std::fs::read_dir(&frames_dir).map_err(|e| Error::io(&frames_dir, e))?;
            for entry in entries.flatten() {
                let name = entry.file_name();
                let step = name.to_str().and_then(|n| n.strip_prefix("frame_")?.strip_suffix(".vtu")?.parse::<u64>().ok());
                if step.is_some_and(|s| s > last) {
                    std::fs::remove_file(entry.path()).map_err(|e| Error::io(entry.path(), e))?;
                }
            }
        }
        Ok(VtuWriter { dir: out_dir.to_path_buf(), frames })
    }

    /// Write the frame of `sys` (with each particle's `coordination`, in particle order) and
    /// rewrite the collection.
    pub fn write_frame(&mut self, sys: &System, coordination: &[u32]) -> Result<()> {
        let step = sys.step;
        let path = self.dir.join(FRAMES_DIR).join(frame_name(step));
        crate::io::write_atomic(&path, frame(sys, coordination).as_bytes())?;
        self.frames.retain(|&(s, _)| s != step);
        self.frames.push((step, sys.time));
        let pvd = self.dir.join(COLLECTION);
        crate::io::write_atomic(&pvd, collection(&self.frames).as_bytes())
    }
}

/// The `.pvd` collection of `frames` (step, time).
fn collection(frames: &[(u64, f64)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for &(step, time) in frames {
        let mut t = String::new();
        fmt_f64(time, &mut t);
        let _ = writeln!(s, "    <DataSet timestep=\"{t}\" part=\"0\" file=\"{FRAMES_DIR}/{}\"/>", frame_name(step));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// The (step, time) of the frames a collection written by [`collection`] lists.
fn read_collection(text: &str) -> Vec<(u64, f64)> {
    text.lines()
        .filter_map(|l| {
            let attr = |name: &str| l.split(&format!("{name}=\"")).nth(1)?.split('"').next();
            let time = attr("timestep")?.parse().ok()?;
            let step = attr("file")?.rsplit('/').next()?.strip_prefix("frame_")?.strip_suffix(".vtu")?.parse().ok()?;
            Some((step, time))
        })
        .collect()
}

/// One `DataArray` of `comps` components from the values `fill` appends.
fn data_array(out: &mut String, ty: &str, name: &str, comps: usize, fill: impl FnOnce(&mut String)) {
    let _ = write!(out, "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">\n          ");
    fill(out);
    out.push_str("\n        </DataArray>\n");
}

fn floats(out: &mut String, xs: impl IntoIterator<Item = f64>) {
    for (k, x) in xs.into_iter().enumerate() {
        if k > 0 {
            out.push(' ');
        }
        fmt_f64(x, out);
    }
}

fn ints<T: std::fmt::Display>(out: &mut String, xs: impl IntoIterator<Item = T>) {
    for (k, x) in xs.into_iter().enumerate() {
        if k > 0 {
            out.push(' ');
        }
        let _ = write!(out, "{x}");
    }
}

/// The shape tensor R·diag(a, b, c)·Rᵀ of particle k (µm), row by row.
fn shape_tensor(sys: &System, k: usize) -> [f64; 9] {
    let s = &sys.species[sys.particles.kind[k] as usize];
    let t = Sym3::rotate_diag(&sys.particles.q[k].to_mat(), s.radii);
    [t.xx, t.xy, t.xz, t.xy, t.yy, t.yz, t.xz, t.yz, t.zz]
}

/// The `.vtu` text of one frame.
fn frame(sys: &System, coordination: &[u32]) -> String {
    let n = sys.len();
    let p = &sys.particles;
    let mut s = String::with_capacity(200 * n + 2048);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n    <FieldData>\n");
    let field = |s: &mut String, ty: &str, name: &str, comps: usize, fill: &dyn Fn(&mut String)| {
        let _ = write!(
            s,
            "      <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" NumberOfTuples=\"1\" format=\"ascii\">"
        );
        fill(s);
        s.push_str("</DataArray>\n");
    };
    field(&mut s, "Float64", "TIME", 1, &|s| fmt_f64(sys.time, s));
    field(&mut s, "UInt64", "STEP", 1, &|s| {
        let _ = write!(s, "{}", sys.step);
    });
    let (lo, len) = (sys.domain.lo, sys.domain.len);
    field(&mut s, "Float64", "box", 6, &|s| floats(s, [lo.x, lo.y, lo.z, len.x, len.y, len.z]));
    s.push_str("    </FieldData>\n");
    let _ = writeln!(s, "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    s.push_str("      <PointData Scalars=\"type\" Tensors=\"shape_tensor\" Normals=\"normal\">\n");
    data_array(&mut s, "UInt64", "id", 1, |s| ints(s, p.id.iter()));
    data_array(&mut s, "Int32", "type", 1, |s| ints(s, p.kind.iter().map(|t| t + 1)));
    data_array(&mut s, "Float64", "shape_tensor", 9, |s| floats(s, (0..n).flat_map(|k| shape_tensor(sys, k))));
    data_array(&mut s, "Float64", "normal", 3, |s| floats(s, (0..n).flat_map(|k| sys.normal(k).to_array())));
    data_array(&mut s, "UInt32", "coordination", 1, |s| ints(s, (0..n).map(|k| coordination.get(k).copied().unwrap_or(0))));
    s.push_str("      </PointData>\n      <Points>\n");
    data_array(&mut s, "Float64", "Points", 3, |s| floats(s, p.x.iter().flat_map(|x| x.to_array())));
    s.push_str("      </Points>\n      <Cells>\n");
    data_array(&mut s, "Int64", "connectivity", 1, |s| ints(s, 0..n));
    data_array(&mut s, "Int64", "offsets", 1, |s| ints(s, 1..=n));
    // VTK_VERTEX
    data_array(&mut s, "UInt8", "types", 1, |s| ints(s, std::iter::repeat_n(1, n)));
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{DVec3, Quat};
    use crate::system::{Domain, Particles, Species};

    fn two_platelets() -> System {
        let mut p = Particles::default();
        for (k, (x, q)) in [
            (DVec3::new(1.0, 1.0, 1.0), Quat::IDENTITY),
            (DVec3::new(3.0, 1.0, 1.0), Quat::from_axis_angle(DVec3::X, std::f64::consts::FRAC_PI_2)),
        ]
        .into_iter()
        .enumerate()
        {
            p.push(k as u64 + 7, 0, x, q);
        }
        System {
            particles: p,
            species: vec![Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)],
            domain: Domain::new(DVec3::ZERO, DVec3::splat(5.0)),
            step: 40,
            time: 0.0008,
        }
    }

    /// The values of the point-data array `name` of a frame.
    fn array(text: &str, name: &str) -> Vec<f64> {
        let at = text.find(&format!("Name=\"{name}\"")).unwrap();
        let body = &text[at..];
        let start = body.find('>').unwrap() + 1;
        let end = body.find("</DataArray>").unwrap();
        body[start..end].split_whitespace().map(|v| v.parse().unwrap()).collect()
    }

    #[test]
    fn a_frame_carries_each_platelet_as_a_vertex_with_its_shape_tensor_and_normal() {
        let sys = two_platelets();
        let text = frame(&sys, &[3, 1]);
        assert!(text.contains("NumberOfPoints=\"2\" NumberOfCells=\"2\""));
        assert_eq!(array(&text, "id"), [7.0, 8.0]);
        assert_eq!(array(&text, "coordination"), [3.0, 1.0]);
        assert_eq!(array(&text, "Points"), [1.0, 1.0, 1.0, 3.0, 1.0, 1.0]);
        // semi-axes 1, 1, 0.1: unrotated diag(1, 1, 0.1); turned about x, the short axis is y
        let t = array(&text, "shape_tensor");
        assert_eq!(&t[..9], &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.1]);
        assert!((t[9 + 4] - 0.1).abs() < 1e-12 && (t[9 + 8] - 1.0).abs() < 1e-12 && (t[9] - 1.0).abs() < 1e-12, "{t:?}");
        let nrm = array(&text, "normal");
        assert!((nrm[2] - 1.0).abs() < 1e-12 && (nrm[4].abs() - 1.0).abs() < 1e-12, "{nrm:?}");
        assert_eq!(array(&text, "box"), [0.0, 0.0, 0.0, 5.0, 5.0, 5.0]);
        assert_eq!(array(&text, "offsets"), [1.0, 2.0]);
    }

    #[test]
    fn a_resumed_writer_keeps_the_frames_up_to_its_checkpoint_only() {
        let dir = std::env::temp_dir().join(format!("claymd-vtu-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut sys = two_platelets();
        let mut w = VtuWriter::open(&dir, None).unwrap();
        for step in [0, 100, 200] {
            sys.step = step;
            sys.time = step as f64 * 2e-5;
            w.write_frame(&sys, &[]).unwrap();
        }
        let listed = read_collection(&std::fs::read_to_string(dir.join(COLLECTION)).unwrap());
        assert_eq!(listed, [(0, 0.0), (100, 100.0 * 2e-5), (200, 200.0 * 2e-5)]);
        // resumed from a checkpoint at step 150: frame 200 goes, and is written again
        let mut w = VtuWriter::open(&dir, Some(150)).unwrap();
        assert!(!dir.join(FRAMES_DIR).join(frame_name(200)).exists());
        sys.step = 300;
        w.write_frame(&sys, &[]).unwrap();
        let listed: Vec<u64> = read_collection(&std::fs::read_to_string(dir.join(COLLECTION)).unwrap()).into_iter().map(|f| f.0).collect();
        assert_eq!(listed, [0, 100, 300]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
