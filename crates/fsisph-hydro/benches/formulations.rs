//! One derivative evaluation (update_aux excluded) of SPH, PSPH and FSISPH (one and two
//! materials) on a 2-D periodic 256² lattice (65 536 particles, n_perh = 4 ⇒ ≈ 50 neighbours
//! with Wendland C4). Besides criterion's timing, prints core-microseconds per particle-step
//! (wall time × rayon threads / N).

use criterion::{Criterion, criterion_group, criterion_main};
use fsisph_hydro::{
    AnyViscosity, ClassicSph, Derivatives, Formulation, Fsisph, FsisphConfig, GhostMap,
    HydroSystem, LimitedMonaghanGingold, Material, Materials, MonaghanGingold, Psph, PsphConfig,
    SphConfig, Thermo,
};
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_eos::GammaLawGas;
use sph_kernels::WendlandC4;
use sph_neighbors::{CellList, Domain, NeighborList, NeighborSearch};
use std::sync::Arc;
use std::time::Instant;

const N_SIDE: usize = 256;
const N_PER_H: f64 = 4.0;

struct Scene {
    particles: Particles<2>,
    materials: Materials,
    domain: Domain<2>,
    neighbors: NeighborList,
    ghosts: GhostMap,
}

/// A lattice of one gas, or with a disk of radius 0.25 of a second gas 10× denser in
/// pressure equilibrium.
fn scene(two: bool) -> Scene {
    let mut materials = Materials::new();
    let g = || Material::fluid(Arc::new(GammaLawGas::new(1.4).unwrap()));
    materials.add("light", g()).unwrap();
    materials.add("dense", g()).unwrap();
    let dx = 1.0 / N_SIDE as f64;
    let mut p = Particles::<2>::new();
    for b in 0..N_SIDE {
        for a in 0..N_SIDE {
            let x = Vector::<2>::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dx);
            let inside = two && (x - Vector::<2>::new(0.5, 0.5)).norm() < 0.25;
            let rho = if inside { 10.0 } else { 1.0 };
            p.push(ParticleInit {
                pos: x,
                vel: Vector::<2>::new(0.1 * (6.0 * x.y).sin(), 0.05 * (4.0 * x.x).cos()),
                mass: rho * dx * dx,
                rho,
                u: 1.0 / (0.4 * rho),
                h: N_PER_H * dx,
                material: MaterialId(inside as u16),
            });
        }
    }
    let domain = Domain::periodic(Vector::<2>::zeros(), Vector::<2>::new(1.0, 1.0));
    let radii: Vec<f64> = p.h().to_vec();
    let mut neighbors = CellList::default().build(p.pos(), &radii, &domain).unwrap();
    neighbors.sort_rows();
    Scene {
        particles: p,
        materials,
        domain,
        neighbors,
        ghosts: GhostMap::default(),
    }
}

fn q() -> AnyViscosity {
    AnyViscosity::Limited(LimitedMonaghanGingold::new(
        MonaghanGingold::default(),
        N_PER_H,
    ))
}

fn bench_one<F: Formulation<2>>(c: &mut Criterion, name: &str, s: &Scene, mut f: F) {
    let sys = HydroSystem {
        particles: &s.particles,
        n_real: s.particles.len(),
        ghosts: &s.ghosts,
        neighbors: &s.neighbors,
        domain: &s.domain,
        materials: &s.materials,
    };
    let mut thermo = Thermo::default();
    let mut out = Derivatives::zeros(sys.n_real);
    // Two passes so the lagged fields (velocity gradient, normals) are populated.
    for _ in 0..2 {
        f.update_aux(&sys, &mut thermo).unwrap();
        f.evaluate(&sys, &thermo, &mut out).unwrap();
    }
    f.update_aux(&sys, &mut thermo).unwrap();
    let reps = 5;
    let t0 = Instant::now();
    for _ in 0..reps {
        f.evaluate(&sys, &thermo, &mut out).unwrap();
    }
    let wall = t0.elapsed().as_secs_f64() / reps as f64;
    let threads = rayon::current_num_threads() as f64;
    println!(
        "{name}: {:.1} ms per evaluation, {:.3} core-µs per particle-step ({} threads, {:.1} neighbours)",
        wall * 1e3,
        wall * threads * 1e6 / sys.n_real as f64,
        threads,
        s.neighbors.mean_row_len()
    );
    c.bench_function(name, |b| {
        b.iter(|| f.evaluate(&sys, &thermo, &mut out).unwrap())
    });
}

fn formulations(c: &mut Criterion) {
    let one = scene(false);
    let two = scene(true);
    let mut sc = SphConfig::default();
    sc.smoothing.n_per_h = N_PER_H;
    bench_one(c, "sph", &one, ClassicSph::new(WendlandC4, q(), sc));
    let mut pc = PsphConfig::default();
    pc.smoothing.n_per_h = N_PER_H;
    bench_one(c, "psph", &one, Psph::new(WendlandC4, q(), pc));
    for (label, cfg) in [
        ("hllc", FsisphConfig::hllc()),
        ("paper", FsisphConfig::paper()),
    ] {
        let mut cfg = cfg;
        cfg.smoothing.n_per_h = N_PER_H;
        let f = Fsisph::new(WendlandC4, q(), cfg.clone()).unwrap();
        bench_one(c, &format!("fsisph-{label} one material"), &one, f);
        let f = Fsisph::new(WendlandC4, q(), cfg).unwrap();
        bench_one(c, &format!("fsisph-{label} two materials"), &two, f);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = formulations
}
criterion_main!(benches);
