//! GSD trajectories (HOOMD-blue's format, read by HOOMD, OVITO, freud and the `gsd` Python
//! package), written by claymd itself.
//!
//! The file layer (GSD 2.0): a 256-byte header (magic `0x65DF65DF65DF65DF`, the locations and
//! sizes of the index and of the name list, the versions, application and schema names),
//! an index of 32-byte entries (frame, N, location, M, name id, type, flags = 0) sorted by
//! frame, a name list of NUL-terminated chunk names (the name id is the position in it), and
//! the chunks' data, little endian. Frames are appended: a frame's data first, then its index
//! entries (an index that is full is copied, twice as large, to the end of the file and the
//! header pointed at it), so a file cut short by a crash still reads as its whole frames.
//!
//! The schema is HOOMD's (1.4): per frame `configuration/step`, `configuration/box` (L_x, L_y,
//! L_z and zero tilts: positions are about the box centre), `particles/N`, `particles/typeid`,
//! `particles/position` and `particles/orientation` (float32, particles in id order, whatever
//! order the engine keeps them in); in the first frame also `configuration/dimensions`,
//! `particles/types` and `particles/type_shapes` (`{"type": "Ellipsoid", "a", "b", "c"}`, the
//! semi-axes, which OVITO draws). Per frame under `log/claymd/`: `time` (µs), `void_ratio`,
//! `stress_kpa` (xx, yy, zz, xy, xz, yz), `stage` (from 1; 0 without stages) and `target_kpa`
//! (NaN without a target).

use crate::error::{Error, Result};
use crate::math::Sym3;
use crate::system::System;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The file name in a run's output folder.
pub const FILE: &str = "trajectory.gsd";

const MAGIC: u64 = 0x65DF_65DF_65DF_65DF;
const GSD_VERSION: u32 = 2 << 16;
const SCHEMA_VERSION: u32 = (1 << 16) | 4;
const HEADER: u64 = 256;
const ENTRY: u64 = 32;
/// index entries allocated at first (the index grows by doubling)
const INDEX_START: u64 = 256;
/// name-list bytes (64 per allocated entry, as the header counts them)
const NAME_ENTRIES: u64 = 16;

/// The chunk names, in name-id order (the order of a frame's chunks, so that each frame's
/// index entries are sorted by id too).
const NAMES: [&str; 14] = [
    "configuration/step",
    "configuration/dimensions",
    "configuration/box",
    "particles/N",
    "particles/types",
    "particles/type_shapes",
    "particles/typeid",
    "particles/position",
    "particles/orientation",
    "log/claymd/time",
    "log/claymd/void_ratio",
    "log/claymd/stress_kpa",
    "log/claymd/stage",
    "log/claymd/target_kpa",
];

/// GSD element types.
#[derive(Clone, Copy)]
enum Ty {
    U8 = 1,
    U32 = 3,
    U64 = 4,
    I8 = 5,
    F32 = 9,
    F64 = 10,
}

/// What a frame logs beside the particles.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameLog {
    /// the stress tensor (kPa, compression positive)
    pub stress: Sym3,
    /// the stage (from 1), 0 without stages
    pub stage: u32,
    /// the target of the stage (kPa), NaN without one
    pub target_kpa: f64,
}

struct Entry {
    frame: u64,
    n: u64,
    location: u64,
    m: u32,
    id: u16,
    ty: u8,
}

/// Appends frames to one GSD file.
pub struct GsdWriter {
    path: PathBuf,
    file: File,
    index_location: u64,
    index_capacity: u64,
    entries: Vec<Entry>,
    frames: u64,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, e)
}

impl GsdWriter {
    /// A new file at `path` (replacing one there).
    pub fn create(path: &Path) -> Result<GsdWriter> {
        let file = OpenOptions::new().read(true).write(true).create(true).truncate(true).open(path).map_err(io(path))?;
        let mut w = GsdWriter {
            path: path.to_path_buf(),
            file,
            index_location: HEADER,
            index_capacity: INDEX_START,
            entries: Vec::new(),
            frames: 0,
        };
        let mut names = Vec::with_capacity((NAME_ENTRIES * 64) as usize);
        for n in NAMES {
            names.extend_from_slice(n.as_bytes());
            names.push(0);
        }
        names.resize((NAME_ENTRIES * 64) as usize, 0);
        let mut start = w.header();
        start.resize((HEADER + INDEX_START * ENTRY) as usize, 0);
        start.extend_from_slice(&names);
        w.file.write_all(&start).map_err(io(path))?;
        w.file.sync_all().map_err(io(path))?;
        Ok(w)
    }

    /// Reopen a file this writer made, for a run resumed at step `last`: the frames after it
    /// (written after the checkpoint) are cut off, and the next frame follows the ones kept.
    /// A missing file is created.
    pub fn resume(path: &Path, last: u64) -> Result<GsdWriter> {
        if !path.exists() {
            return GsdWriter::create(path);
        }
        let mut file = OpenOptions::new().read(true).write(true).open(path).map_err(io(path))?;
        let bad = |m: &str| Error::Unsupported(format!("{}: {m}; remove it to start the trajectory anew", path.display()));
        let mut h = [0u8; HEADER as usize];
        file.read_exact(&mut h).map_err(io(path))?;
        let u64_at = |b: &[u8], k: usize| u64::from_le_bytes(b[k..k + 8].try_into().expect("8 bytes"));
        if u64_at(&h, 0) != MAGIC {
            return Err(bad("not a GSD file"));
        }
        let (index_location, index_capacity) = (u64_at(&h, 8), u64_at(&h, 16));
        let mut raw = vec![0u8; (index_capacity * ENTRY) as usize];
        file.seek(SeekFrom::Start(index_location)).map_err(io(path))?;
        file.read_exact(&mut raw).map_err(io(path))?;
        let mut entries = Vec::new();
        for e in raw.chunks_exact(ENTRY as usize) {
            let location = u64_at(e, 16);
            if location == 0 {
                break;
            }
            let m = u32::from_le_bytes(e[24..28].try_into().expect("4 bytes"));
            let id = u16::from_le_bytes(e[28..30].try_into().expect("2 bytes"));
            entries.push(Entry { frame: u64_at(e, 0), n: u64_at(e, 8), location, m, id, ty: e[30] });
        }
        // the first frame whose step is past the checkpoint
        let mut cut = None;
        for e in entries.iter().filter(|e| e.id == 0) {
            let mut b = [0u8; 8];
            file.seek(SeekFrom::Start(e.location)).map_err(io(path))?;
            file.read_exact(&mut b).map_err(io(path))?;
            if u64::from_le_bytes(b) > last {
                cut = Some(e.frame);
                break;
            }
        }
        let frames = cut.unwrap_or_else(|| entries.last().map_or(0, |e| e.frame + 1));
        let mut w = GsdWriter { path: path.to_path_buf(), file, index_location, index_capacity, entries, frames };
        if let Some(f) = cut {
            let end = w.entries.iter().filter(|e| e.frame >= f).map(|e| e.location).min().expect("a frame to cut");
            let first = w.entries.iter().position(|e| e.frame >= f).expect("a frame to cut");
            let dropped = w.entries.len() - first;
            w.entries.truncate(first);
            let at = w.index_location + first as u64 * ENTRY;
            w.file.seek(SeekFrom::Start(at)).map_err(io(path))?;
            w.file.write_all(&vec![0u8; dropped * ENTRY as usize]).map_err(io(path))?;
            // the index may lie after the data (grown): keep it whole
            let keep = end.max(w.index_location + w.index_capacity * ENTRY);
            w.file.set_len(keep).map_err(io(path))?;
            w.file.sync_all().map_err(io(path))?;
        }
        Ok(w)
    }

    fn header(&self) -> Vec<u8> {
        let mut h = Vec::with_capacity(HEADER as usize);
        h.extend_from_slice(&MAGIC.to_le_bytes());
        h.extend_from_slice(&self.index_location.to_le_bytes());
        h.extend_from_slice(&self.index_capacity.to_le_bytes());
        h.extend_from_slice(&(HEADER + INDEX_START * ENTRY).to_le_bytes());
        h.extend_from_slice(&NAME_ENTRIES.to_le_bytes());
        h.extend_from_slice(&SCHEMA_VERSION.to_le_bytes());
        h.extend_from_slice(&GSD_VERSION.to_le_bytes());
        let mut text = |s: &str| {
            let mut b = [0u8; 64];
            b[..s.len()].copy_from_slice(s.as_bytes());
            h.extend_from_slice(&b);
        };
        text(concat!("claymd ", env!("CARGO_PKG_VERSION")));
        text("hoomd");
        h.resize(HEADER as usize, 0);
        h
    }

    /// Append the frame of `sys` with `log`.
    pub fn write_frame(&mut self, sys: &System, log: &FrameLog) -> Result<()> {
        let n = sys.len();
        let p = &sys.particles;
        let first = self.frames == 0;
        // particles in id order, so that index k is the same particle in every frame
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&k| p.id[k]);
        let centre = sys.domain.lo + 0.5 * sys.domain.len;
        let l = sys.domain.len;
        let mut chunks: Vec<(usize, Ty, u64, u32, Vec<u8>)> = Vec::new();
        let bytes_f32 = |xs: &mut dyn Iterator<Item = f64>| xs.flat_map(|x| (x as f32).to_le_bytes()).collect::<Vec<u8>>();
        chunks.push((0, Ty::U64, 1, 1, sys.step.to_le_bytes().to_vec()));
        if first {
            chunks.push((1, Ty::U8, 1, 1, vec![3]));
        }
        // a one-dimensional array is N values of M = 1
        chunks.push((2, Ty::F32, 6, 1, bytes_f32(&mut [l.x, l.y, l.z, 0.0, 0.0, 0.0].into_iter())));
        chunks.push((3, Ty::U32, 1, 1, (n as u32).to_le_bytes().to_vec()));
        if first {
            let types: Vec<String> = (1..=sys.species.len()).map(|t| t.to_string()).collect();
            let shapes: Vec<String> = sys
                .species
                .iter()
                .map(|s| {
                    let f = |x: f64| {
                        let mut t = String::new();
                        crate::io::fmt_f64(x, &mut t);
                        t
                    };
                    format!("{{\"type\": \"Ellipsoid\", \"a\": {}, \"b\": {}, \"c\": {}}}", f(s.radii.x), f(s.radii.y), f(s.radii.z))
                })
                .collect();
            for (id, strings) in [(4, types), (5, shapes)] {
                let width = strings.iter().map(String::len).max().unwrap_or(0) + 1;
                let mut b = vec![0u8; width * strings.len()];
                for (k, s) in strings.iter().enumerate() {
                    b[k * width..k * width + s.len()].copy_from_slice(s.as_bytes());
                }
                chunks.push((id, Ty::I8, strings.len() as u64, width as u32, b));
            }
        }
        chunks.push((6, Ty::U32, n as u64, 1, order.iter().flat_map(|&k| p.kind[k].to_le_bytes()).collect()));
        chunks.push((7, Ty::F32, n as u64, 3, bytes_f32(&mut order.iter().flat_map(|&k| (p.x[k] - centre).to_array()))));
        chunks.push((8, Ty::F32, n as u64, 4, bytes_f32(&mut order.iter().flat_map(|&k| p.q[k].to_array()))));
        let f64s = |xs: &[f64]| xs.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let s = &log.stress;
        chunks.push((9, Ty::F64, 1, 1, f64s(&[sys.time])));
        chunks.push((10, Ty::F64, 1, 1, f64s(&[sys.void_ratio()])));
        chunks.push((11, Ty::F64, 6, 1, f64s(&[s.xx, s.yy, s.zz, s.xy, s.xz, s.yz])));
        chunks.push((12, Ty::U32, 1, 1, log.stage.to_le_bytes().to_vec()));
        chunks.push((13, Ty::F64, 1, 1, f64s(&[log.target_kpa])));
        // the data, appended
        let path = self.path.clone();
        let mut at = self.file.seek(SeekFrom::End(0)).map_err(io(&path))?;
        let mut data = Vec::new();
        let first_new = self.entries.len();
        for (id, ty, rows, m, bytes) in chunks {
            self.entries.push(Entry { frame: self.frames, n: rows, location: at, m, id: id as u16, ty: ty as u8 });
            at += bytes.len() as u64;
            data.extend_from_slice(&bytes);
        }
        self.file.write_all(&data).map_err(io(&path))?;
        // then the index entries that make the frame part of the file
        if (self.entries.len() as u64) > self.index_capacity {
            let capacity = (2 * self.index_capacity).max(self.entries.len() as u64);
            let mut index = Vec::with_capacity((capacity * ENTRY) as usize);
            for e in &self.entries {
                index.extend_from_slice(&entry_bytes(e));
            }
            index.resize((capacity * ENTRY) as usize, 0);
            self.file.write_all(&index).map_err(io(&path))?;
            self.file.sync_data().map_err(io(&path))?;
            (self.index_location, self.index_capacity) = (at, capacity);
            let h = self.header();
            self.file.seek(SeekFrom::Start(0)).map_err(io(&path))?;
            self.file.write_all(&h).map_err(io(&path))?;
        } else {
            let mut index = Vec::new();
            for e in &self.entries[first_new..] {
                index.extend_from_slice(&entry_bytes(e));
            }
            self.file.seek(SeekFrom::Start(self.index_location + first_new as u64 * ENTRY)).map_err(io(&path))?;
            self.file.write_all(&index).map_err(io(&path))?;
        }
        self.file.sync_data().map_err(io(&path))?;
        self.frames += 1;
        Ok(())
    }
}

fn entry_bytes(e: &Entry) -> [u8; ENTRY as usize] {
    let mut b = [0u8; ENTRY as usize];
    b[0..8].copy_from_slice(&e.frame.to_le_bytes());
    b[8..16].copy_from_slice(&e.n.to_le_bytes());
    b[16..24].copy_from_slice(&e.location.to_le_bytes());
    b[24..28].copy_from_slice(&e.m.to_le_bytes());
    b[28..30].copy_from_slice(&e.id.to_le_bytes());
    b[30] = e.ty;
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{DVec3, Quat};
    use crate::system::{Domain, Particles, Species};

    /// The chunks of frame `f` as (name, N, M, type, bytes), read back by the layout above.
    fn chunks(path: &Path, f: u64) -> Vec<(String, u64, u32, u8, Vec<u8>)> {
        let b = std::fs::read(path).unwrap();
        let u64_at = |k: usize| u64::from_le_bytes(b[k..k + 8].try_into().unwrap());
        assert_eq!(u64_at(0), MAGIC);
        let (loc, cap, names) = (u64_at(8) as usize, u64_at(16) as usize, u64_at(24) as usize);
        let name_list: Vec<String> = b[names..names + 64 * u64_at(32) as usize]
            .split(|&c| c == 0)
            .filter(|s| !s.is_empty())
            .map(|s| String::from_utf8(s.to_vec()).unwrap())
            .collect();
        let size = |ty: u8| match ty {
            1 | 5 => 1,
            3 | 9 => 4,
            4 | 10 => 8,
            _ => panic!("type {ty}"),
        };
        let mut out = Vec::new();
        for k in 0..cap {
            let e = loc + 32 * k;
            let location = u64_at(e + 16) as usize;
            if location == 0 {
                break;
            }
            let (frame, n) = (u64_at(e), u64_at(e + 8));
            let m = u32::from_le_bytes(b[e + 24..e + 28].try_into().unwrap());
            let id = u16::from_le_bytes(b[e + 28..e + 30].try_into().unwrap()) as usize;
            assert_eq!(b[e + 31], 0, "flags");
            if frame == f {
                let len = n as usize * m as usize * size(b[e + 30]);
                out.push((name_list[id].clone(), n, m, b[e + 30], b[location..location + len].to_vec()));
            }
        }
        out
    }

    fn system(step: u64) -> System {
        let mut p = Particles::default();
        // stored out of id order, as a spatial sort leaves them
        p.push(9, 0, DVec3::new(4.0, 1.0, 1.0), Quat::from_axis_angle(DVec3::X, 0.5));
        p.push(2, 0, DVec3::new(1.0, 2.0, 3.0), Quat::IDENTITY);
        System {
            particles: p,
            species: vec![Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)],
            domain: Domain::new(DVec3::ZERO, DVec3::splat(5.0)),
            step,
            time: step as f64 * 2e-5,
        }
    }

    #[test]
    fn frames_carry_the_hoomd_chunks_in_id_order_and_a_resume_cuts_the_frames_after_its_checkpoint() {
        let dir = std::env::temp_dir().join(format!("claymd-gsd-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(FILE);
        let mut w = GsdWriter::create(&path).unwrap();
        // enough frames to outgrow the first index (14 + 11 per frame > 256 entries)
        for step in 0..30 {
            w.write_frame(&system(step * 100), &FrameLog { stage: 2, target_kpa: 0.1, ..FrameLog::default() }).unwrap();
        }
        drop(w);
        let f0 = chunks(&path, 0);
        let names: Vec<&str> = f0.iter().map(|c| c.0.as_str()).collect();
        assert_eq!(names, NAMES, "every chunk in frame 0, in id order");
        let get = |f: &[(String, u64, u32, u8, Vec<u8>)], name: &str| f.iter().find(|c| c.0 == name).unwrap().4.clone();
        let pos: Vec<f32> = get(&f0, "particles/position").chunks(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect();
        // id 2 first, about the box centre (2.5, 2.5, 2.5)
        assert_eq!(pos, [-1.5, -0.5, 0.5, 1.5, -1.5, -1.5]);
        let shapes = String::from_utf8(get(&f0, "particles/type_shapes")).unwrap();
        assert!(shapes.starts_with("{\"type\": \"Ellipsoid\", \"a\": 1.0, \"b\": 1.0, \"c\": 0.1}"), "{shapes}");
        let f29 = chunks(&path, 29);
        assert_eq!(f29.len(), 11, "later frames leave out the first frame's constants");
        assert_eq!(u64::from_le_bytes(get(&f29, "configuration/step").try_into().unwrap()), 2900);
        // resumed from a checkpoint at step 1450: frames 15.. go, the next one is frame 15
        let mut w = GsdWriter::resume(&path, 1450).unwrap();
        assert!(chunks(&path, 15).is_empty() && !chunks(&path, 14).is_empty());
        w.write_frame(&system(1500), &FrameLog::default()).unwrap();
        assert_eq!(u64::from_le_bytes(get(&chunks(&path, 15), "configuration/step").try_into().unwrap()), 1500);
        assert!(chunks(&path, 16).is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
