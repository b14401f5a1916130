//! Throughput of batched `evaluate` over 1e5 particles (docs/eos.md, "Performance").

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sph_eos::{EquationOfState, library};

const N: usize = 100_000;

fn bench_eos(c: &mut Criterion, name: &str, eos: &dyn EquationOfState, rho0: f64, u0: f64) {
    // Deterministic spread of states around (rho0, u0): ±20 % in ρ and 0..2 u0, so Tillotson
    // visits its compressed, cold-expanded, blended and hot-expanded branches.
    let rho: Vec<f64> = (0..N)
        .map(|i| rho0 * (0.8 + 0.4 * ((i * 7919) % N) as f64 / N as f64))
        .collect();
    let u: Vec<f64> = (0..N)
        .map(|i| u0 * 2.0 * ((i * 104_729) % N) as f64 / N as f64)
        .collect();
    let mut p = vec![0.0; N];
    let mut cs = vec![0.0; N];
    let mut group = c.benchmark_group("evaluate_1e5");
    group.throughput(Throughput::Elements(N as u64));
    group.bench_function(name, |b| {
        b.iter(|| {
            eos.evaluate(black_box(&rho), black_box(&u), &mut p, &mut cs);
            black_box((&p, &cs));
        })
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    bench_eos(c, "gamma-law", &library::air(), 1.2, 2.5e5);
    bench_eos(c, "stiffened-gas", &library::water_stiffened(), 1000.0, 5e5);
    let granite = library::tillotson("granite").expect("library material");
    // u0 = ε_cv so the spread 0..2ε_cv covers all four regimes.
    bench_eos(c, "tillotson", &granite, 2680.0, 1.8e7);
}

criterion_group!(eos, benches);
criterion_main!(eos);
