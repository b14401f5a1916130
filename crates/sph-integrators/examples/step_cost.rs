//! Cost of a full classic-SPH step (neighbours + derivatives + update) on a 2-D periodic
//! lattice with ~50 neighbours per particle (Wendland C4, n_perh 4).
//!
//! `cargo run --release -p sph-integrators --example step_cost -- N STEPS [THREADS]`
//! prints particle-steps per second and core-microseconds per particle-step.

use fsisph_hydro::{
    AnyViscosity, ClassicSph, LimitedMonaghanGingold, Material, Materials, MonaghanGingold,
    SphConfig,
};
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_eos::GammaLawGas;
use sph_integrators::{IntegratorConfig, Simulation};
use sph_kernels::KernelKind;
use sph_neighbors::{CellList, Domain};
use std::sync::Arc;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(256);
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let threads: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let threads = pool.current_num_threads();
    pool.install(|| run(n, steps, threads));
}

fn run(n: usize, steps: usize, threads: usize) {
    let mut materials = Materials::new();
    materials
        .add(
            "gas",
            Material::fluid(Arc::new(GammaLawGas::new(5.0 / 3.0).unwrap())),
        )
        .unwrap();
    let dx = 1.0 / n as f64;
    let n_per_h = 4.0;
    let mut p = Particles::<2>::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
            p.push(ParticleInit {
                pos: Vector::<2>::new(x, y),
                vel: Vector::<2>::new(0.1 * (6.283 * y).sin(), 0.1 * (6.283 * x).sin()),
                mass: dx * dx,
                rho: 1.0,
                u: 1.5,
                h: n_per_h * dx,
                material: MaterialId(0),
            });
        }
    }
    let mut cfg = SphConfig::default();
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
    .unwrap();
    let t0 = Instant::now();
    sim.initialize().unwrap();
    let t_init = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    for _ in 0..steps {
        sim.step(f64::INFINITY).unwrap();
    }
    let wall = t1.elapsed().as_secs_f64();
    let pt = sim.phase_times();
    println!("phases (s, including initialisation): {pt:?}");
    let ps = (n * n * steps) as f64;
    println!(
        "N = {} ({}^2), {} steps, {} threads: init {:.2} s, {:.3} s/step, {:.3e} particle-steps/s, {:.3} core-us per particle-step, {} neighbour builds",
        n * n,
        n,
        steps,
        threads,
        t_init,
        wall / steps as f64,
        ps / wall,
        wall * threads as f64 / ps * 1e6,
        sim.neighbor_builds()
    );
}
