//! Generates `examples/lammps-parity/start.data`: random, non-overlapping Gay-Berne discs
//! (shape 2.0 2.0 0.2 µm, density 2.6) with small random velocities and angular momenta.
//!
//! `cargo run --release -p claymd --example make_parity_data -- OUT.data [N] [L] [seed]`

use claymd::interaction::gay_berne::bp_gap;
use claymd::math::{DVec3, Sym3};
use claymd::protocol::prepare::random_orientation;
use claymd::system::{Domain, Particles, Species, System};
use rand::{Rng, SeedableRng};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = args.get(1).expect("usage: make_parity_data OUT.data [N] [L] [seed]");
    let n: usize = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(300);
    let len: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(18.0);
    let seed: u64 = args.get(4).map(|s| s.parse().unwrap()).unwrap_or(2024);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let species = Species::new(DVec3::new(1.0, 1.0, 0.1), 2.6);
    let domain = Domain::new(DVec3::ZERO, DVec3::splat(len));
    let mut p = Particles::default();
    let mut g: Vec<Sym3> = Vec::new();
    let min_gap = 0.1; // µm, Berne–Pechukas gap to every other disc
    while p.len() < n {
        let x = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * len;
        let q = random_orientation(&mut rng);
        let gi = Sym3::rotate_diag(&q.to_mat(), species.radii * species.radii);
        let ok = (0..p.len()).all(|k| {
            let r = domain.minimum_image(x - p.x[k]);
            r.length() > 2.2 || bp_gap(&g[k], &gi, r) > min_gap
        });
        if ok {
            p.push(p.len() as u64 + 1, 0, x, q);
            let k = p.len() - 1;
            p.v[k] = 0.05 * DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5);
            p.angmom[k] = 0.02 * DVec3::new(rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5, rng.gen::<f64>() - 0.5);
            g.push(gi);
        }
    }
    let sys = System { particles: p, species: vec![species], domain, step: 0, time: 0.0 };
    let title =
        format!("claymd LAMMPS-parity sample: {n} random Gay-Berne discs, box {len} um, seed {seed} (atom_style ellipsoid, units micro)");
    std::fs::write(out, claymd::io::lammps_data::write(&sys, &title)).unwrap();
    eprintln!("wrote {out}");
}
