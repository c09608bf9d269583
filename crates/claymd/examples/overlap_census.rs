//! Where the true overlaps of a saved state are: every pair of the checkpoint in DIR whose
//! exact ellipsoid gap is negative, by closest-point class (face–face, edge–face, edge–edge),
//! with its depth and the Berne–Pechukas gap the potential sees for it
//! (docs/model.md#microfabric; issue: contacts and fabric).
//!
//! `cargo run --release -p claymd --example overlap_census -- DIR`

use claymd::analysis::microfabric::{classify, percentile, PairClass};
use claymd::interaction::geometry::BpGeometry;
use claymd::math::Sym3;
use claymd::protocol::state::RunState;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).ok_or("usage: overlap_census DIR")?);
    let saved = RunState::read(&dir.join("checkpoint.bin"))?;
    let sys = &saved.system;
    let p = &sys.particles;
    let n = sys.len();
    let shape = |k: usize| {
        let s = &sys.species[p.kind[k] as usize];
        Sym3::rotate_diag(&p.q[k].to_mat(), s.radii * s.radii)
    };
    let rim = |k: usize| sys.species[p.kind[k] as usize].radii.max_element();
    // per class: (depth, BP gap) of overlapping pairs, in nm
    let mut found: [Vec<(f64, f64)>; 3] = Default::default();
    for i in 0..n {
        for j in i + 1..n {
            let r = sys.domain.minimum_image(p.x[j] - p.x[i]);
            if r.length() > rim(i) + rim(j) {
                continue;
            }
            let (gi, gj) = (shape(i), shape(j));
            let g = classify(&gi, &gj, sys.normal(i), sys.normal(j), r);
            if g.d < 0.0 {
                let bp = BpGeometry::new(&gi, &gj, r).gap();
                let c = match g.class {
                    PairClass::FaceFace => 0,
                    PairClass::EdgeFace => 1,
                    PairClass::EdgeEdge => 2,
                };
                found[c].push((-g.d * 1e3, bp * 1e3));
            }
        }
    }
    println!("{n} particles");
    println!("class      pairs  depth p50   p99    max (nm)   BP gap at them: min  median  max (nm)");
    for (name, f) in ["face-face", "edge-face", "edge-edge"].iter().zip(found.iter()) {
        let mut d: Vec<f64> = f.iter().map(|x| x.0).collect();
        let mut h: Vec<f64> = f.iter().map(|x| x.1).collect();
        d.sort_by(f64::total_cmp);
        h.sort_by(f64::total_cmp);
        println!(
            "{name:<10} {:>5}  {:>8.2} {:>6.2} {:>6.2}      {:>8.2} {:>7.2} {:>6.2}",
            f.len(),
            percentile(&d, 50.0),
            percentile(&d, 99.0),
            d.last().copied().unwrap_or(0.0),
            h.first().copied().unwrap_or(0.0),
            percentile(&h, 50.0),
            h.last().copied().unwrap_or(0.0)
        );
    }
    Ok(())
}
