//! LAMMPS data files, `atom_style ellipsoid`, `units micro`.
//!
//! Read: header (`N atoms`, `N ellipsoids`, `N atom types`, `xlo xhi`, `ylo yhi`, `zlo zhi`),
//! `Atoms` (`id type ellipsoidflag density x y z [ix iy iz]`), `Ellipsoids`
//! (`id shapex shapey shapez quatw quati quatj quatk`, shapes as diameters) and optional
//! `Velocities` (`id vx vy vz lx ly lz`, angular momentum in the lab frame). Particles of
//! one type must share shape and density (claymd stores them per type).

use crate::error::{Error, Result};
use crate::io::fmt_f64;
use crate::math::{DVec3, Quat};
use crate::system::{Domain, Particles, Species, System};
use std::collections::HashMap;
use std::path::Path;

struct Reader<'a> {
    path: &'a Path,
}

impl Reader<'_> {
    fn err(&self, line: usize, message: impl Into<String>) -> Error {
        Error::DataFile { path: self.path.to_path_buf(), line, message: message.into() }
    }
}

fn strip(line: &str) -> &str {
    line.split('#').next().unwrap_or("").trim()
}

const SECTIONS: &[&str] =
    &["Atoms", "Velocities", "Ellipsoids", "Masses", "Bonds", "Angles", "Dihedrals", "Impropers", "Pair Coeffs", "PairIJ Coeffs"];

/// Read a LAMMPS data file into a system.
pub fn read(path: &Path) -> Result<System> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, path)
}

/// Parse the text of a LAMMPS data file (`path` is for messages).
pub fn parse(text: &str, path: &Path) -> Result<System> {
    let rd = Reader { path };
    let lines: Vec<&str> = text.lines().collect();
    let (mut natoms, mut nell, mut ntypes) = (None, None, None);
    let mut bounds: [Option<(f64, f64)>; 3] = [None; 3];
    let num = |s: &str, ln: usize, what: &str| -> Result<f64> {
        let v: f64 = s.parse().map_err(|_| rd.err(ln, format!("{what}: `{s}` is not a number")))?;
        if !v.is_finite() {
            return Err(rd.err(ln, format!("{what}: `{s}` is not finite")));
        }
        Ok(v)
    };
    let int =
        |s: &str, ln: usize, what: &str| -> Result<i64> { s.parse().map_err(|_| rd.err(ln, format!("{what}: `{s}` is not an integer"))) };
    // header: from line 2 until the first section keyword
    let mut k = 1;
    while k < lines.len() {
        let l = strip(lines[k]);
        let ln = k + 1;
        if l.is_empty() {
            k += 1;
            continue;
        }
        if SECTIONS.contains(&l) {
            break;
        }
        let w: Vec<&str> = l.split_whitespace().collect();
        match w.as_slice() {
            [n, "atoms"] => natoms = Some(int(n, ln, "atoms")?),
            [n, "ellipsoids"] => nell = Some(int(n, ln, "ellipsoids")?),
            [n, "atom", "types"] => ntypes = Some(int(n, ln, "atom types")?),
            [lo, hi, axis @ ("xlo" | "ylo" | "zlo"), _] => {
                let a = match *axis {
                    "xlo" => 0,
                    "ylo" => 1,
                    _ => 2,
                };
                let (lo, hi) = (num(lo, ln, "box bound")?, num(hi, ln, "box bound")?);
                if hi <= lo {
                    return Err(rd.err(ln, format!("box bounds {lo} {hi}: hi must exceed lo")));
                }
                bounds[a] = Some((lo, hi));
            }
            [_, _, _, "xy", "xz", "yz"] => return Err(rd.err(ln, "triclinic boxes are not supported (claymd boxes are orthorhombic)")),
            [n, kind @ ("bonds" | "angles" | "dihedrals" | "impropers")] if *n != "0" => {
                return Err(rd.err(ln, format!("{kind}: molecular topology is not supported (atom_style ellipsoid)")))
            }
            [_, "bonds" | "angles" | "dihedrals" | "impropers" | "extra"] | [_, _, "types"] | [_, "extra", ..] => {}
            _ => return Err(rd.err(ln, format!("unrecognised header line `{l}`"))),
        }
        k += 1;
    }
    let natoms = natoms.ok_or_else(|| rd.err(0, "header lacks `N atoms`"))?;
    let ntypes = ntypes.ok_or_else(|| rd.err(0, "header lacks `N atom types`"))?;
    if natoms <= 0 {
        return Err(rd.err(0, format!("{natoms} atoms: need at least one")));
    }
    if ntypes <= 0 {
        return Err(rd.err(0, format!("{ntypes} atom types: need at least one")));
    }
    if let Some(ne) = nell {
        if ne != natoms {
            return Err(rd.err(0, format!("{ne} ellipsoids for {natoms} atoms: every particle must be an ellipsoid")));
        }
    } else {
        return Err(rd.err(0, "header lacks `N ellipsoids` (atom_style ellipsoid)"));
    }
    let mut lo = DVec3::ZERO;
    let mut hi = DVec3::ZERO;
    for (a, b) in bounds.iter().enumerate() {
        let (l, h) = b.ok_or_else(|| rd.err(0, format!("header lacks `{0}lo {0}hi`", ["x", "y", "z"][a])))?;
        lo[a] = l;
        hi[a] = h;
    }
    let natoms = natoms as usize;

    struct Atom {
        kind: u32,
        density: f64,
        x: DVec3,
        image: [i32; 3],
        line: usize,
    }
    let mut atoms: HashMap<u64, Atom> = HashMap::new();
    let mut order: Vec<u64> = Vec::new();
    let mut ell: HashMap<u64, (DVec3, Quat, usize)> = HashMap::new();
    let mut vel: HashMap<u64, (DVec3, DVec3)> = HashMap::new();
    let mut seen_atoms = false;
    while k < lines.len() {
        let head = strip(lines[k]);
        let head_ln = k + 1;
        if head.is_empty() {
            k += 1;
            continue;
        }
        if !SECTIONS.contains(&head) {
            return Err(rd.err(head_ln, format!("expected a section keyword (Atoms, Ellipsoids, Velocities), found `{head}`")));
        }
        k += 1;
        // one blank line, then the body up to the next keyword
        let mut body = Vec::new();
        while k < lines.len() {
            let l = strip(lines[k]);
            if SECTIONS.contains(&l) {
                break;
            }
            if !l.is_empty() {
                body.push((k + 1, l));
            }
            k += 1;
        }
        let want = natoms;
        if body.len() != want {
            return Err(rd.err(head_ln, format!("section {head} has {} lines, expected {want}", body.len())));
        }
        match head {
            "Atoms" => {
                seen_atoms = true;
                for (ln, l) in body {
                    let w: Vec<&str> = l.split_whitespace().collect();
                    if w.len() != 7 && w.len() != 10 {
                        return Err(rd.err(
                            ln,
                            format!("Atoms line has {} fields; expected `id type ellipsoidflag density x y z [ix iy iz]`", w.len()),
                        ));
                    }
                    let id = int(w[0], ln, "atom id")?;
                    if id <= 0 {
                        return Err(rd.err(ln, format!("atom id {id}: ids count from 1")));
                    }
                    let t = int(w[1], ln, "atom type")?;
                    if t < 1 || t > ntypes {
                        return Err(rd.err(ln, format!("atom type {t} is outside 1…{ntypes}")));
                    }
                    let flag = int(w[2], ln, "ellipsoidflag")?;
                    if flag != 1 {
                        return Err(
                            rd.err(ln, format!("ellipsoidflag {flag}: only ellipsoids (flag 1) are supported, not point particles"))
                        );
                    }
                    let density = num(w[3], ln, "density")?;
                    if density <= 0.0 {
                        return Err(rd.err(ln, format!("density {density} must be > 0")));
                    }
                    let x = DVec3::new(num(w[4], ln, "x")?, num(w[5], ln, "y")?, num(w[6], ln, "z")?);
                    let image = if w.len() == 10 {
                        [int(w[7], ln, "ix")? as i32, int(w[8], ln, "iy")? as i32, int(w[9], ln, "iz")? as i32]
                    } else {
                        [0; 3]
                    };
                    if atoms.insert(id as u64, Atom { kind: t as u32 - 1, density, x, image, line: ln }).is_some() {
                        return Err(rd.err(ln, format!("atom id {id} appears twice")));
                    }
                    order.push(id as u64);
                }
            }
            "Ellipsoids" => {
                for (ln, l) in body {
                    let w: Vec<&str> = l.split_whitespace().collect();
                    if w.len() != 8 {
                        return Err(rd.err(
                            ln,
                            format!("Ellipsoids line has {} fields; expected `id shapex shapey shapez quatw quati quatj quatk`", w.len()),
                        ));
                    }
                    let id = int(w[0], ln, "atom id")? as u64;
                    let shape = DVec3::new(num(w[1], ln, "shapex")?, num(w[2], ln, "shapey")?, num(w[3], ln, "shapez")?);
                    if shape.min_element() <= 0.0 {
                        return Err(rd.err(ln, format!("shape {} {} {} must be > 0 (diameters, µm)", shape.x, shape.y, shape.z)));
                    }
                    let q = Quat::new(num(w[4], ln, "quatw")?, num(w[5], ln, "quati")?, num(w[6], ln, "quatj")?, num(w[7], ln, "quatk")?);
                    if q.norm_sq() < 1e-20 {
                        return Err(rd.err(ln, "quaternion has zero norm"));
                    }
                    if ell.insert(id, (0.5 * shape, q.normalize(), ln)).is_some() {
                        return Err(rd.err(ln, format!("ellipsoid for atom id {id} appears twice")));
                    }
                }
            }
            "Velocities" => {
                for (ln, l) in body {
                    let w: Vec<&str> = l.split_whitespace().collect();
                    if w.len() != 7 {
                        return Err(rd.err(ln, format!("Velocities line has {} fields; expected `id vx vy vz lx ly lz`", w.len())));
                    }
                    let id = int(w[0], ln, "atom id")? as u64;
                    let v = DVec3::new(num(w[1], ln, "vx")?, num(w[2], ln, "vy")?, num(w[3], ln, "vz")?);
                    let l = DVec3::new(num(w[4], ln, "lx")?, num(w[5], ln, "ly")?, num(w[6], ln, "lz")?);
                    if vel.insert(id, (v, l)).is_some() {
                        return Err(rd.err(ln, format!("velocity for atom id {id} appears twice")));
                    }
                }
            }
            "Masses" => return Err(rd.err(head_ln, "Masses section: atom_style ellipsoid takes each mass from its density and shape")),
            other => return Err(rd.err(head_ln, format!("section {other} is not supported"))),
        }
    }
    if !seen_atoms {
        return Err(rd.err(0, "no Atoms section"));
    }
    for (id, (_, _, ln)) in &ell {
        if !atoms.contains_key(id) {
            return Err(rd.err(*ln, format!("ellipsoid for atom id {id}, which is not in Atoms")));
        }
    }
    for id in vel.keys() {
        if !atoms.contains_key(id) {
            return Err(rd.err(0, format!("velocity for atom id {id}, which is not in Atoms")));
        }
    }
    let domain = Domain::new(lo, hi);
    let mut species: Vec<Option<(Species, u64)>> = vec![None; ntypes as usize];
    let mut p = Particles::default();
    for id in order {
        let a = &atoms[&id];
        let (radii, q, _) = *ell.get(&id).ok_or_else(|| rd.err(a.line, format!("atom id {id} has no line in the Ellipsoids section")))?;
        let s = Species::new(radii, a.density);
        match &species[a.kind as usize] {
            None => species[a.kind as usize] = Some((s, id)),
            Some((s0, id0)) => {
                if s0.radii != s.radii || s0.density != s.density {
                    return Err(rd.err(
                        a.line,
                        format!("atom {id} of type {} differs in shape or density from atom {id0} of the same type; give each shape its own type", a.kind + 1),
                    ));
                }
            }
        }
        p.push(id, a.kind, a.x, q);
        let k = p.len() - 1;
        p.image[k] = a.image;
        if let Some((v, l)) = vel.get(&id) {
            p.v[k] = *v;
            p.angmom[k] = *l;
        }
    }
    // a type with no particles still needs a species; give it the first type's
    let first = species.iter().flatten().next().map(|(s, _)| s.clone()).expect("at least one atom");
    let species = species.into_iter().map(|s| s.map(|(s, _)| s).unwrap_or_else(|| first.clone())).collect();
    let mut sys = System { particles: p, species, domain, step: 0, time: 0.0 };
    sys.wrap_all();
    Ok(sys)
}

/// Write a system as a LAMMPS data file (atom_style ellipsoid, with Velocities).
pub fn write(sys: &System, title: &str) -> String {
    let mut s = String::new();
    let p = &sys.particles;
    let lo = sys.domain.lo;
    let hi = sys.domain.hi();
    s.push_str(&format!("{title}\n\n{} atoms\n{} ellipsoids\n{} atom types\n\n", p.len(), p.len(), sys.species.len()));
    for (a, n) in ["x", "y", "z"].iter().enumerate() {
        fmt_f64(lo[a], &mut s);
        s.push(' ');
        fmt_f64(hi[a], &mut s);
        s.push_str(&format!(" {n}lo {n}hi\n"));
    }
    s.push_str("\nAtoms # ellipsoid\n\n");
    let nums = |s: &mut String, vals: &[f64]| {
        for v in vals {
            s.push(' ');
            fmt_f64(*v, s);
        }
    };
    for k in 0..p.len() {
        let sp = &sys.species[p.kind[k] as usize];
        s.push_str(&format!("{} {} 1", p.id[k], p.kind[k] + 1));
        nums(&mut s, &[sp.density, p.x[k].x, p.x[k].y, p.x[k].z]);
        s.push_str(&format!(" {} {} {}\n", p.image[k][0], p.image[k][1], p.image[k][2]));
    }
    s.push_str("\nEllipsoids\n\n");
    for k in 0..p.len() {
        let d = 2.0 * sys.species[p.kind[k] as usize].radii;
        let q = p.q[k];
        s.push_str(&p.id[k].to_string());
        nums(&mut s, &[d.x, d.y, d.z, q.w, q.x, q.y, q.z]);
        s.push('\n');
    }
    s.push_str("\nVelocities\n\n");
    for k in 0..p.len() {
        s.push_str(&p.id[k].to_string());
        let (v, l) = (p.v[k], p.angmom[k]);
        nums(&mut s, &[v.x, v.y, v.z, l.x, l.y, l.z]);
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_then_read_round_trips_bitwise() {
        use rand::SeedableRng;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        use rand::Rng;
        let mut p = crate::system::Particles::default();
        for k in 0..27 {
            let x = DVec3::new((k % 3) as f64, ((k / 3) % 3) as f64, (k / 9) as f64) * 2.05;
            p.push(k as u64 + 1, 0, x, crate::math::random_orientation(&mut rng));
            p.v[k] = DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5) * 1e-3;
        }
        let mut sys = System {
            particles: p,
            species: vec![Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6)],
            domain: crate::system::Domain::new(DVec3::ZERO, DVec3::splat(3.0 * 2.05)),
            step: 0,
            time: 0.0,
        };
        sys.particles.angmom[3] = DVec3::new(1e-3, -2e-4, 0.1);
        let text = write(&sys, "test");
        let back = parse(&text, Path::new("mem.data")).unwrap();
        assert_eq!(back.particles.x, sys.particles.x);
        assert_eq!(back.particles.v, sys.particles.v);
        assert_eq!(back.particles.angmom, sys.particles.angmom);
        assert_eq!(back.species, sys.species);
        // quaternions are normalised on reading: equal to round-off
        for (a, b) in back.particles.q.iter().zip(&sys.particles.q) {
            assert!((a.w - b.w).abs() + (a.x - b.x).abs() + (a.y - b.y).abs() + (a.z - b.z).abs() < 1e-15);
        }
    }
}
