//! One full classic-SPH RK2 step (neighbour check or rebuild, density sum, grad-h, force
//! loop, compatible energy, update) on a 2-D periodic lattice with ~50 neighbours per
//! particle (Wendland C4, n_perh 4, limited Monaghan–Gingold viscosity with Balsara), at 64²
//! and 256² particles, on 1 and 2 threads (a rayon pool per case), with and without the pair
//! cache of the compatible pass.
//!
//! `cargo bench -p sph-integrators --bench step`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fsisph_hydro::{
    AnyViscosity, ClassicSph, LimitedMonaghanGingold, Material, Materials, MonaghanGingold,
    SphConfig,
};
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_eos::GammaLawGas;
use sph_integrators::{IntegratorConfig, Simulation};
use sph_kernels::KernelKind;
use sph_neighbors::{CellList, Domain};
use std::f64::consts::TAU;
use std::sync::Arc;
use std::time::Duration;

type Sim = Simulation<2, ClassicSph<2, KernelKind, AnyViscosity>, CellList>;

/// An initialised n² lattice (ρ = 1, u = 1.5, γ = 5/3, h = 4Δx) with a smooth shearing
/// velocity field v = 0.1 (sin 2πy, sin 2πx).
fn lattice(n: usize, pair_cache: bool) -> Sim {
    let mut materials = Materials::new();
    materials
        .add(
            "gas",
            Material::fluid(Arc::new(GammaLawGas::new(5.0 / 3.0).expect("gamma"))),
        )
        .expect("material");
    let dx = 1.0 / n as f64;
    let n_per_h = 4.0;
    let mut p = Particles::<2>::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
            p.push(ParticleInit {
                pos: Vector::<2>::new(x, y),
                vel: Vector::<2>::new(0.1 * (TAU * y).sin(), 0.1 * (TAU * x).sin()),
                mass: dx * dx,
                rho: 1.0,
                u: 1.5,
                h: n_per_h * dx,
                material: MaterialId(0),
            });
        }
    }
    let mut cfg = SphConfig {
        pair_cache,
        ..SphConfig::default()
    };
    cfg.smoothing.n_per_h = n_per_h;
    let q = AnyViscosity::Limited(LimitedMonaghanGingold::new(
        MonaghanGingold::default(),
        n_per_h,
    ));
    let sph = ClassicSph::new(KernelKind::WendlandC4, q, cfg);
    let domain = Domain::periodic(Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 1.0));
    let mut sim = Simulation::new(
        p,
        materials,
        domain,
        sph,
        CellList::default(),
        IntegratorConfig::default(),
    )
    .expect("simulation");
    sim.initialize().expect("initialise");
    sim
}

fn bench_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("sph_rk2_step_2d");
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(4));
    for n in [64usize, 256] {
        g.throughput(Throughput::Elements((n * n) as u64));
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("rayon pool");
            for cache in [false, true] {
                let mut sim = pool.install(|| lattice(n, cache));
                let id = format!("{n}x{n}/threads={threads}/pair_cache={cache}");
                g.bench_function(BenchmarkId::from_parameter(id), |b| {
                    b.iter(|| pool.install(|| sim.step(f64::INFINITY).expect("step")))
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
