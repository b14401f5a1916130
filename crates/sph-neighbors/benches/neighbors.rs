//! Criterion benchmarks: full neighbour-table builds.
//!
//! 2-D (~50 neighbours, π R² n = 50) and 3-D (~60), uniform (periodic unit box) and clustered
//! (open box, radii from the local density), cell list and k-d tree, 1 and 2 threads,
//! Morton-sorted memory, plus the cell list on its own cell order (`CellList::cell_order`,
//! the half-stencil path) as "cell-ordered". N = 1e4 and 1e5 for every case; N = 1e6 only for the cell list on
//! uniform clouds (the target case) unless `NEIGHBOR_BENCH_FULL=1`, because criterion's ten
//! samples of the 1e6 tree builds take minutes on two cores. The complete 1e6 matrix, with
//! peak memory, comes from `examples/neighbor_timing.rs` (see docs/performance.md).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sph_core::{Dim, Dimension, Vector};
use sph_neighbors::cloud::{clustered, uniform};
use sph_neighbors::{
    CellList, Domain, KdTree, NeighborList, NeighborSearch, morton_order, permute,
};
use std::time::Duration;

fn cloud<const D: usize>(n: usize, dist: &str) -> (Vec<Vector<D>>, Vec<f64>, Domain<D>)
where
    Dim<D>: Dimension<D>,
{
    let nn = if D == 2 { 50.0 } else { 60.0 };
    let (pos, radii, domain) = if dist == "clustered" {
        let (p, r) = clustered::<D>(n, nn, 42);
        (p, r, Domain::open())
    } else {
        let (p, r) = uniform::<D>(n, nn, 42);
        (
            p,
            r,
            Domain::periodic(Vector::<D>::zeros(), Vector::<D>::repeat(1.0)),
        )
    };
    let perm = morton_order(&pos, &domain).unwrap();
    (permute(&pos, &perm), permute(&radii, &perm), domain)
}

/// A benchmark line: its name, the search, and the cloud (positions, radii) it builds on.
type BenchCase<'a, const D: usize> = (
    &'a str,
    &'a Box<dyn NeighborSearch<D>>,
    &'a [Vector<D>],
    &'a [f64],
);

fn bench_dim<const D: usize>(c: &mut Criterion)
where
    Dim<D>: Dimension<D>,
{
    let full = std::env::var("NEIGHBOR_BENCH_FULL").is_ok_and(|v| v == "1");
    for dist in ["uniform", "clustered"] {
        let mut group = c.benchmark_group(format!("build_{D}d_{dist}"));
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(3));
        for n in [10_000usize, 100_000, 1_000_000] {
            let (pos, radii, domain) = cloud::<D>(n, dist);
            // Throughput in stored neighbour entries, so criterion reports pairs per second.
            let pairs = CellList::default()
                .build(&pos, &radii, &domain)
                .unwrap()
                .total_pairs();
            group.throughput(Throughput::Elements(pairs as u64));
            let searches: [(&str, Box<dyn NeighborSearch<D>>); 2] = [
                ("cell", Box::new(CellList::default())),
                ("tree", Box::new(KdTree::default())),
            ];
            // The same cloud in the cell list's own order, for the half-stencil path.
            let cell_perm = CellList::default()
                .cell_order(&pos, &radii, &domain)
                .unwrap();
            let (cpos, cradii) = (permute(&pos, &cell_perm), permute(&radii, &cell_perm));
            let ordered: [BenchCase<'_, D>; 3] = [
                ("cell", &searches[0].1, &pos, &radii),
                ("tree", &searches[1].1, &pos, &radii),
                ("cell-ordered", &searches[0].1, &cpos, &cradii),
            ];
            for (name, s, pos, radii) in ordered {
                if n == 1_000_000 && !full && (name == "tree" || dist == "clustered") {
                    continue;
                }
                for threads in [1usize, 2] {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .unwrap();
                    let id = BenchmarkId::new(format!("{name}/{threads}t"), n);
                    group.bench_function(id, |bch| {
                        let mut out = NeighborList::new();
                        bch.iter(|| {
                            pool.install(|| s.build_into(pos, radii, &domain, &mut out).unwrap())
                        })
                    });
                }
            }
        }
        group.finish();
    }
}

fn benches(c: &mut Criterion) {
    bench_dim::<2>(c);
    bench_dim::<3>(c);
}

criterion_group!(neighbor_benches, benches);
criterion_main!(neighbor_benches);
