//! Conservation, determinism and restart (issue: "Classic SPH end to end", Tests).

mod common;
use fsisph_hydro::{AnyViscosity, ClassicSph};
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_integrators::{IntegratorConfig, IntegratorKind, Simulation};
use sph_kernels::KernelKind;
use sph_neighbors::{CellList, Domain};

type Sim = Simulation<2, Box<dyn fsisph_hydro::Formulation<2>>, CellList>;

/// The formulations under test: classic SPH, PSPH and both FSISPH presets, behind one box.
fn formulation(name: &str) -> Box<dyn fsisph_hydro::Formulation<2>> {
    let sph: ClassicSph<2, KernelKind, AnyViscosity> = common::sph::<2>(4.0);
    let q = fsisph_hydro::AnyViscosity::Limited(fsisph_hydro::LimitedMonaghanGingold::new(
        fsisph_hydro::MonaghanGingold {
            c_l: 1.0,
            c_q: 2.0,
            balsara: true,
            epsilon2: 1e-2,
        },
        4.0,
    ));
    let smoothing = fsisph_hydro::SmoothingConfig {
        n_per_h: 4.0,
        ..Default::default()
    };
    match name {
        "sph" => Box::new(sph),
        "psph" => Box::new(fsisph_hydro::Psph::<2, _, _>::new(
            KernelKind::WendlandC4,
            q,
            fsisph_hydro::PsphConfig {
                smoothing,
                ..Default::default()
            },
        )),
        preset => {
            let mut cfg = fsisph_hydro::FsisphConfig::preset(preset).unwrap();
            cfg.smoothing = smoothing;
            Box::new(fsisph_hydro::Fsisph::<2, _, _>::new(KernelKind::WendlandC4, q, cfg).unwrap())
        }
    }
}

/// A periodic 2-D gas with a density wave and a random-looking (deterministic) velocity field:
/// shocks form quickly, so viscosity, limiter and h update all act.
fn periodic_scene(n: usize, kind: IntegratorKind) -> Sim {
    periodic_scene_with(n, kind, "sph")
}

fn periodic_scene_with(n: usize, kind: IntegratorKind, form: &str) -> Sim {
    let gamma = 5.0 / 3.0;
    let dx = 1.0 / n as f64;
    let mut p = Particles::<2>::new();
    for j in 0..n {
        for i in 0..n {
            let x = (i as f64 + 0.5) * dx;
            let y = (j as f64 + 0.5) * dx;
            let s = ((i * 7919 + j * 104729) % 1000) as f64 / 1000.0 - 0.5;
            p.push(ParticleInit {
                pos: Vector::<2>::new(x, y),
                vel: Vector::<2>::new(
                    0.5 * (2.0 * std::f64::consts::PI * y).sin() + 0.1 * s,
                    0.3 * (2.0 * std::f64::consts::PI * x).cos() - 0.1 * s,
                ),
                mass: dx * dx * (1.0 + 0.2 * (2.0 * std::f64::consts::PI * x).sin()),
                rho: 1.0,
                u: 1.0 + 0.3 * s,
                h: 4.0 * dx,
                material: MaterialId(0),
            });
        }
    }
    let domain = Domain::periodic(Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 1.0));
    let cfg = IntegratorConfig {
        kind,
        ..Default::default()
    };
    Simulation::new(
        p,
        common::gas(gamma),
        domain,
        formulation(form),
        CellList::default(),
        cfg,
    )
    .unwrap()
}

fn run_steps(sim: &mut Sim, steps: usize) {
    for _ in 0..steps {
        sim.step(f64::INFINITY).unwrap();
    }
}

fn check_conservation(kind: IntegratorKind) {
    let mut sim = periodic_scene(16, kind);
    sim.initialize().unwrap();
    let e0 = sim.total_energy();
    let m0: f64 = sim.real_particles().mass().iter().sum();
    let scale: f64 = sim
        .real_particles()
        .mass()
        .iter()
        .zip(sim.real_particles().vel())
        .map(|(m, v)| m * v.norm())
        .sum();
    let p0 = sim.total_momentum();
    let mut worst_step = 0.0f64;
    let mut e_prev = e0;
    for _ in 0..1000 {
        sim.step(f64::INFINITY).unwrap();
        let e = sim.total_energy();
        worst_step = worst_step.max(((e - e_prev) / e0).abs());
        e_prev = e;
    }
    let de = ((sim.total_energy() - e0) / e0).abs();
    let dp = (sim.total_momentum() - p0).norm() / scale;
    let m1: f64 = sim.real_particles().mass().iter().sum();
    eprintln!(
        "{kind:?}: 1000 steps to t = {:.4}: |dE/E| = {de:.2e}, worst step {worst_step:.2e}, |dP|/sum m|v| = {dp:.2e}",
        sim.time()
    );
    // Compatible energy: exact up to round-off, ~1e-16 per step (validation.md §10.1 gates).
    assert!(de < 1e-12, "energy drift {de}");
    assert!(worst_step < 1e-14, "per-step energy change {worst_step}");
    // Pair forces are antisymmetric bitwise; the per-particle sums leave round-off.
    assert!(dp < 1e-12, "momentum drift {dp}");
    assert_eq!(m0.to_bits(), m1.to_bits(), "mass changed");
}

#[test]
fn energy_and_momentum_are_conserved_rk2() {
    check_conservation(IntegratorKind::Rk2);
}

#[test]
fn energy_and_momentum_are_conserved_leapfrog() {
    check_conservation(IntegratorKind::LeapfrogKdk);
}

const FORMULATIONS: [&str; 4] = ["sph", "psph", "fsisph-hllc", "fsisph-paper"];

#[test]
fn results_do_not_depend_on_the_thread_count() {
    for form in FORMULATIONS {
        for kind in [IntegratorKind::Rk2, IntegratorKind::LeapfrogKdk] {
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| {
                    let mut sim = periodic_scene_with(12, kind, form);
                    run_steps(&mut sim, 40);
                    sim.state_bits()
                })
            };
            let one = run(1);
            assert_eq!(one, run(2), "{form} {kind:?}: 1 and 2 threads differ");
            assert_eq!(one, run(3), "{form} {kind:?}: 1 and 3 threads differ");
        }
    }
}

#[test]
fn a_restarted_run_equals_the_uninterrupted_one() {
    for form in FORMULATIONS {
        for kind in [IntegratorKind::Rk2, IntegratorKind::LeapfrogKdk] {
            let mut full = periodic_scene_with(12, kind, form);
            run_steps(&mut full, 40);
            let mut first = periodic_scene_with(12, kind, form);
            run_steps(&mut first, 17);
            let (particles, state) = first.checkpoint();
            // A fresh simulation built from the same scene, restored from the checkpoint.
            let mut resumed = periodic_scene_with(12, kind, form);
            resumed.restore(particles, state).unwrap();
            run_steps(&mut resumed, 23);
            assert_eq!(
                full.state_bits(),
                resumed.state_bits(),
                "{form} {kind:?}: restart differs"
            );
            assert_eq!(full.steps(), resumed.steps());
        }
    }
}
