//! Criterion benchmarks: the Gay-Berne pair kernel, the neighbour-list build and a whole
//! MD step of the disc benchmark (N = 1,000 and 10,648).
#![allow(missing_docs)] // criterion_group! generates undocumented items

use claymd::bench::gb_disc;
use claymd::interaction::gay_berne::{GayBerne, GbPairCoeff, GbType};
use claymd::interaction::PairInteraction;
use claymd::math::{DVec3, Quat};
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};

fn pair_kernel(c: &mut Criterion) {
    let gb = GayBerne::new(
        1.0,
        1.0,
        1.0,
        2.5,
        &[GbType { radii: DVec3::new(1.0, 1.0, 0.1), wells: DVec3::new(0.2, 0.2, 1.0) }],
        vec![GbPairCoeff { epsilon: 1.0, sigma: 0.2 }],
    )
    .unwrap();
    let si = gb.site(0, Quat::new(0.9, 0.1, -0.3, 0.2).normalize());
    let sj = gb.site(0, Quat::new(0.2, 0.7, 0.1, -0.4).normalize());
    let r = DVec3::new(1.2, 0.9, 0.4);
    let mut g = c.benchmark_group("gay_berne");
    g.throughput(Throughput::Elements(1));
    g.bench_function("pair", |b| b.iter(|| gb.evaluate(0, 0, black_box(&si), black_box(&sj), black_box(r))));
    g.finish();
}

fn clay_kernel(c: &mut Criterion) {
    let sim = claymd::bench::clay_dense(5, 40, 300.0, &[]).unwrap();
    let claymd::interaction::model::Model::Clay { pot, .. } = sim.model() else { unreachable!() };
    let q = Quat::from_axis_angle(DVec3::new(0.3, 0.9, 0.0).normalize(), 0.03);
    let si = pot.site(0, Quat::IDENTITY);
    let sj = pot.site(0, q);
    let mut g = c.benchmark_group("clay");
    g.throughput(Throughput::Elements(1));
    // inside the centre cut-off but beyond the gap cut-off: the screen (BP gap only)
    g.bench_function("pair_screened_out", |b| {
        b.iter(|| pot.pair(0, 0, black_box(&si), black_box(&sj), black_box(DVec3::new(2.05, 0.4, 0.1))))
    });
    // a stacked neighbour 50 nm away: full evaluation with forces and torques
    g.bench_function("pair_evaluated", |b| {
        b.iter(|| pot.pair(0, 0, black_box(&si), black_box(&sj), black_box(DVec3::new(0.1, 0.05, 0.25))))
    });
    g.finish();
}

fn neighbour_build(c: &mut Criterion) {
    let sim = gb_disc(22).unwrap();
    let mut nl = claymd::neighbor::NeighborList::new(sim.model().cutoff(), sim.neighbor_list().skin);
    let mut sys = sim.system().clone();
    let mut g = c.benchmark_group("neighbor");
    g.throughput(Throughput::Elements(sys.len() as u64));
    g.sample_size(20);
    g.bench_function("build_10648", |b| b.iter(|| nl.build(&mut sys).unwrap()));
    g.finish();
}

fn whole_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("md_step");
    for n in [10usize, 22] {
        let mut sim = gb_disc(n).unwrap();
        g.throughput(Throughput::Elements(sim.system().len() as u64));
        g.sample_size(20);
        g.bench_function(format!("gb_discs_{}", n * n * n), |b| b.iter(|| sim.step().unwrap()));
    }
    g.finish();
}

criterion_group!(benches, pair_kernel, clay_kernel, neighbour_build, whole_step);
criterion_main!(benches);
