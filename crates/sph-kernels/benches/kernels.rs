//! Analytic versus tabulated Wendland C4 in 3-D, per evaluation (docs/kernels.md,
//! "Performance"). Each iteration evaluates 1024 values of q spread over [0, 1.2) (so about
//! a sixth fall outside the support, as in a neighbour list built with a larger search radius);
//! criterion's figure divided by 1024 is the cost of one call.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sph_core::Vector;
use sph_kernels::{Kernel, Tabulated, WendlandC4};
use std::hint::black_box;

const N: usize = 1024;

fn qs() -> Vec<f64> {
    // A fixed low-discrepancy sequence: deterministic, not sorted (so no branch pattern).
    let g = 0.5 * (5f64.sqrt() - 1.0);
    (0..N).map(|i| 1.2 * ((i as f64 * g) % 1.0)).collect()
}

fn sum_w_dw<K: Kernel<3>>(k: &K, qs: &[f64]) -> f64 {
    qs.iter().fold(0.0, |acc, &q| {
        let (w, dw) = k.w_dw(q);
        acc + w + dw
    })
}

fn sum_w<K: Kernel<3>>(k: &K, qs: &[f64]) -> f64 {
    qs.iter().fold(0.0, |acc, &q| acc + k.w(q))
}

fn sum_grad<K: Kernel<3>>(k: &K, rs: &[Vector<3>]) -> Vector<3> {
    rs.iter()
        .fold(Vector::<3>::zeros(), |acc, r| acc + k.gradient(r, 0.7))
}

fn bench(c: &mut Criterion) {
    let q = qs();
    let rs: Vec<Vector<3>> = q
        .iter()
        .enumerate()
        .map(|(i, &qq)| {
            let a = i as f64 * 2.399963;
            let z = ((i as f64 * 0.618034) % 1.0) * 2.0 - 1.0;
            let s = (1.0 - z * z).sqrt();
            Vector::<3>::new(s * a.cos(), s * a.sin(), z) * (0.7 * qq)
        })
        .collect();
    let analytic = WendlandC4;
    let table: Tabulated<WendlandC4, 3> = Tabulated::new(WendlandC4);

    let mut g = c.benchmark_group("wendland_c4_3d");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("w/analytic", |b| b.iter(|| sum_w(&analytic, black_box(&q))));
    g.bench_function("w/tabulated", |b| b.iter(|| sum_w(&table, black_box(&q))));
    g.bench_function("w_dw/analytic", |b| {
        b.iter(|| sum_w_dw(&analytic, black_box(&q)))
    });
    g.bench_function("w_dw/tabulated", |b| {
        b.iter(|| sum_w_dw(&table, black_box(&q)))
    });
    g.bench_function("gradient/analytic", |b| {
        b.iter(|| sum_grad(&analytic, black_box(&rs)))
    });
    g.bench_function("gradient/tabulated", |b| {
        b.iter(|| sum_grad(&table, black_box(&rs)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
