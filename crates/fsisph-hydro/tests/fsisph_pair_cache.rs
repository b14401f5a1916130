//! The pair caches of FSISPH (`FsisphConfig::pair_cache`) and PSPH (`PsphConfig::pair_cache`)
//! keep exactly the pieces the compatible pass would recompute, so a run with one is bitwise
//! the run without it: both FSISPH presets and energy partitions, PSPH with two gases, RK2 and
//! leapfrog, 1 and 2 threads, and across a restart (whose first compatible pass has no cache
//! and recomputes).

mod fsisph_support;
use fsisph_hydro::{DensityUpdate, EnergyPartition, FsisphConfig};
use fsisph_support::*;
use sph_core::Vector;
use sph_integrators::{IntegratorConfig, IntegratorKind, Simulation};
use sph_neighbors::{CellList, Domain};
use std::sync::Arc;

/// A periodic 16² box: a liquid disk (stiffened gas, continuity, 20:1) in a gas, jittered,
/// with a shearing and compressing velocity field, so the interface state, the viscosity
/// and both diffusions are active.
fn scene(config: FsisphConfig, kind: IntegratorKind) -> Sim<2> {
    let mut materials = Materials::new();
    materials.add("gas", gas(1.4)).unwrap();
    let mut liquid = Material::fluid(Arc::new(sph_eos::StiffenedGas::new(4.4, 1.0).unwrap()));
    liquid.density = DensityUpdate::Continuity;
    materials.add("liquid", liquid).unwrap();
    let tau = std::f64::consts::TAU;
    let p = jittered_box(16, 3.0, |x| {
        let inside = (x - Vector::<2>::new(0.5, 0.5)).norm() < 0.3;
        let rho = if inside { 20.0 } else { 1.0 };
        let u = if inside {
            (1.0 + 4.4) / (3.4 * rho)
        } else {
            1.0 / (0.4 * rho)
        };
        let vel = Vector::<2>::new(
            0.2 * (tau * x.y).sin() + 0.1 * (tau * x.x).cos(),
            0.2 * (tau * x.x).sin(),
        );
        (vel, rho, u, inside as u16)
    });
    let domain = Domain::periodic(Vector::<2>::zeros(), Vector::<2>::new(1.0, 1.0));
    let mut config = config;
    config.smoothing.n_per_h = 3.0;
    let f = AnyForm::with_config(config, viscosity(3.0));
    let ic = IntegratorConfig {
        kind,
        ..IntegratorConfig::default()
    };
    Simulation::new(p, materials, domain, f, CellList::default(), ic).unwrap()
}

fn run(sim: &mut Sim<2>, steps: usize) {
    for _ in 0..steps {
        sim.step(f64::INFINITY).unwrap();
    }
}

fn configs() -> Vec<(&'static str, FsisphConfig)> {
    let mut paper_defect = FsisphConfig::paper();
    paper_defect.energy_partition = EnergyPartition::DefectSplit;
    let mut paper_linear = FsisphConfig::paper();
    paper_linear.linear_correction = true;
    vec![
        ("paper", FsisphConfig::paper()),
        ("hllc", FsisphConfig::hllc()),
        ("paper+defect", paper_defect),
        ("paper+linear-correction", paper_linear),
    ]
}

/// (cache bytes, blocks recomputed) of the simulation's PSPH or FSISPH.
fn cache_stats(sim: &Sim<2>) -> (usize, usize) {
    match sim.formulation() {
        AnyForm::Fsisph(f) => f.pair_cache_stats(),
        AnyForm::Psph(f) => f.pair_cache_stats(),
        AnyForm::Sph(_) => panic!("classic SPH's cache is tested in sph-integrators"),
    }
}

/// `make(cache, kind)` builds the scene. With the cache the run is bitwise the run without
/// it (RK2 and leapfrog, 1 and 2 threads); the cache was filled (at least `min_bytes`) and,
/// under RK2 (every compatible pass right after its evaluation), read every time — otherwise
/// this would compare the recomputation with itself; and a restart from a checkpoint (whose
/// first compatible pass has no cache) continues bitwise. The compatible update the cache
/// feeds keeps total energy to round-off.
fn check(name: &str, make: impl Fn(bool, IntegratorKind) -> Sim<2>, min_bytes: usize) {
    for kind in [IntegratorKind::Rk2, IntegratorKind::LeapfrogKdk] {
        let mut reference = make(false, kind);
        reference.initialize().unwrap();
        let e0 = reference.total_energy();
        run(&mut reference, 10);
        assert!(
            ((reference.total_energy() - e0) / e0).abs() < 1e-12,
            "{name}, {kind:?}: energy"
        );
        for threads in [1, 2] {
            let pool = pool(threads);
            let mut with = make(true, kind);
            pool.install(|| {
                with.initialize().unwrap();
                run(&mut with, 10);
            });
            assert!(
                with.state_bits() == reference.state_bits(),
                "{name}, {kind:?}, {threads} threads"
            );
            let (bytes, recomputed) = cache_stats(&with);
            assert!(bytes > min_bytes, "{name}: cache {bytes} B");
            if kind == IntegratorKind::Rk2 {
                assert_eq!(recomputed, 0, "{name}: {recomputed} blocks recomputed");
            }
        }
        let mut first = make(true, kind);
        first.initialize().unwrap();
        run(&mut first, 4);
        let (particles, state) = first.checkpoint();
        let mut resumed = make(true, kind);
        resumed.restore(particles, state).unwrap();
        run(&mut first, 4);
        run(&mut resumed, 4);
        assert!(
            first.state_bits() == resumed.state_bits(),
            "{name}, {kind:?}: restart"
        );
    }
}

#[test]
fn fsisph_pair_cache_changes_no_bit_and_restarts_bitwise() {
    for (name, c) in configs() {
        let make = |cache: bool, kind| {
            let mut c = c.clone();
            c.pair_cache = cache;
            scene(c, kind)
        };
        // 256 particles × ≥ 20 pairs × 32 B.
        check(name, make, 256 * 20 * 32);
    }
}

/// Both presets keep the cache by default (since 2026-12-19), so a run from a preset fills it
/// during its steps and the compatible pass reads it (no block recomputed under RK2);
/// `pair_cache = false` keeps nothing.
#[test]
fn fsisph_presets_cache_the_pairs_by_default() {
    for name in ["fsisph-hllc", "fsisph-paper"] {
        for cache in [None, Some(false)] {
            let mut c = FsisphConfig::preset(name).unwrap();
            if let Some(on) = cache {
                c.pair_cache = on;
            }
            let mut sim = scene(c, IntegratorKind::Rk2);
            sim.initialize().unwrap();
            run(&mut sim, 3);
            let (bytes, recomputed) = cache_stats(&sim);
            if cache.is_none() {
                // 256 particles × ≥ 20 pairs × 32 B, as in the bitwise test.
                assert!(bytes >= 256 * 20 * 32, "{name}: {bytes} B cached");
                assert_eq!(recomputed, 0, "{name}");
            } else {
                assert_eq!(bytes, 0, "{name}: {bytes} B cached with the cache off");
            }
        }
    }
}

/// PSPH: two γ-law gases (ratio 4) in the same box; the cached Δ_ij give the same bits.
fn psph_scene(cache: bool, kind: IntegratorKind) -> Sim<2> {
    let mut materials = Materials::new();
    materials.add("light", gas(1.4)).unwrap();
    materials.add("heavy", gas(5.0 / 3.0)).unwrap();
    let tau = std::f64::consts::TAU;
    let p = jittered_box(16, 3.0, |x| {
        let inside = (x.y - 0.5).abs() < 0.25;
        let (rho, gm1) = if inside { (4.0, 2.0 / 3.0) } else { (1.0, 0.4) };
        let vel = Vector::<2>::new(0.3 * (tau * x.y).sin(), 0.2 * (tau * x.x).sin());
        (vel, rho, 1.0 / (gm1 * rho), inside as u16)
    });
    let domain = Domain::periodic(Vector::<2>::zeros(), Vector::<2>::new(1.0, 1.0));
    let mut c = fsisph_hydro::PsphConfig {
        pair_cache: cache,
        ..Default::default()
    };
    c.smoothing.n_per_h = 3.0;
    let f = AnyForm::Psph(fsisph_hydro::Psph::new(
        sph_kernels::KernelKind::WendlandC4,
        viscosity(3.0),
        c,
    ));
    let ic = IntegratorConfig {
        kind,
        ..IntegratorConfig::default()
    };
    Simulation::new(p, materials, domain, f, CellList::default(), ic).unwrap()
}

#[test]
fn psph_pair_cache_changes_no_bit_and_restarts_bitwise() {
    // 256 particles × ≥ 20 pairs × 16 B, halved: PSPH's symmetric passes cache a pair inside
    // a chunk (all 256 particles here) once.
    check("psph", psph_scene, 256 * 20 * 16 / 2);
}
