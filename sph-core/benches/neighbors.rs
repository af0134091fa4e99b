//! Benchmark of the fast neighbour searches (uniform grid, k-d tree) on a
//! fluid block: a slightly jittered lattice of spacing 2r with search radius
//! 4r (about 33 neighbours per particle), r = 0.01, queried on itself.
//!
//! `build+find` is one neighbour-search step of a simulation; `find` alone
//! separates the query cost from the indexing cost; `reuse` is a step whose
//! lists are filtered from candidates kept within the default skin (the
//! points here do not move, so every call after the first reuses them).
//! Measurement times are short so that the whole run takes well under two
//! minutes.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use sph_core::neighbors::{
    KdTreeSearch, NeighborSearch, SearchKind, SkinnedSearch, UniformGrid, DEFAULT_SKIN,
};
use sph_core::Vector3;
use std::time::Duration;

/// Particle radius of the sampled fluid.
const R: f64 = 0.01;

/// `n` particles of a block filled layer by layer: a lattice of spacing 2r,
/// each particle moved by up to 0.1 spacing per axis, as in a settled fluid.
fn fluid_block(n: usize) -> Vec<Vector3<f64>> {
    let spacing = 2.0 * R;
    let side = (n as f64).cbrt().ceil() as usize;
    let mut rng = StdRng::seed_from_u64(42);
    let jitter = 0.1 * spacing;
    (0..n)
        .map(|k| {
            let (i, j, l) = (k % side, (k / side) % side, k / (side * side));
            Vector3::new(i as f64, j as f64, l as f64) * spacing
                + Vector3::new(
                    rng.gen_range(-jitter..jitter),
                    rng.gen_range(-jitter..jitter),
                    rng.gen_range(-jitter..jitter),
                )
        })
        .collect()
}

fn searches() -> Vec<Box<dyn NeighborSearch>> {
    vec![
        Box::new(UniformGrid::default()),
        Box::new(KdTreeSearch::default()),
    ]
}

fn bench_neighbors(c: &mut Criterion) {
    let radius = 4.0 * R;
    for &n in &[10_000usize, 100_000] {
        let points = fluid_block(n);

        let mut group = c.benchmark_group("build+find");
        group.sample_size(10);
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(3));
        for mut search in searches() {
            let name = search.name();
            group.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter(|| {
                    search.build(black_box(&points), radius);
                    black_box(search.find(&points, true))
                })
            });
        }
        group.finish();

        let mut group = c.benchmark_group("find");
        group.sample_size(10);
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(3));
        for mut search in searches() {
            search.build(&points, radius);
            let pairs = search.find(&points, true).pairs();
            println!(
                "{} n={n}: {:.1} neighbours per particle",
                search.name(),
                pairs as f64 / n as f64
            );
            group.bench_function(BenchmarkId::new(search.name(), n), |b| {
                b.iter(|| black_box(search.find(black_box(&points), true)))
            });
        }
        group.finish();

        let mut group = c.benchmark_group("reuse");
        group.sample_size(10);
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(3));
        let mut lists = SkinnedSearch::new(SearchKind::Grid, DEFAULT_SKIN);
        lists.find(&points, None, radius);
        group.bench_function(BenchmarkId::new("grid", n), |b| {
            b.iter(|| black_box(lists.find(black_box(&points), None, radius)))
        });
        assert_eq!(lists.searches(), 1, "the candidates were not reused");
        group.finish();
    }
}

criterion_group!(benches, bench_neighbors);
criterion_main!(benches);
