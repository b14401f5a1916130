//! Cost of a full classic-SPH step (neighbours + derivatives + update) on a 2-D periodic
//! lattice with ~50 neighbours per particle (Wendland C4, n_perh 4), RK2 with compatible
//! energy.
//!
//! `cargo run --release -p sph-integrators --example step_cost -- N STEPS [THREADS] [cache]`
//! runs an N² lattice (with `cache`: `SphConfig::pair_cache` on) and prints:
//!
//! * wall time per step and core-microseconds per particle-step (wall × threads / (N² steps));
//! * CPU-microseconds per particle-step, from the CPU time the process's threads were actually
//!   scheduled (`/proc/self/task/*/schedstat`): on a machine shared with other builds the wall
//!   clock includes time the threads waited for a core, the CPU time does not;
//! * the phase split of the timed steps (initialisation excluded);
//! * memory per particle: the simulation's own accounting of its per-particle arrays
//!   (particles, integrator state and scratch, thermodynamics, neighbour table, formulation
//!   fields), and the peak resident set of the steps (VmHWM after resetting it once the
//!   simulation is initialised), which also counts transient buffers and the allocator.

use fsisph_hydro::{
    AnyViscosity, ClassicSph, LimitedMonaghanGingold, Material, Materials, MonaghanGingold,
    SphConfig,
};
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_eos::GammaLawGas;
use sph_integrators::{IntegratorConfig, PhaseTimes, Simulation};
use sph_kernels::KernelKind;
use sph_neighbors::{CellList, Domain};
use std::f64::consts::TAU;
use std::sync::Arc;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(256);
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let threads: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0);
    let cache = args.get(4).is_some_and(|s| s == "cache");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("rayon pool");
    let threads = pool.current_num_threads();
    pool.install(|| run(n, steps, threads, cache));
}

/// CPU time (s) of every thread of this process so far, or `None` off Linux.
fn process_cpu_seconds() -> Option<f64> {
    let mut ns = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let path = task.ok()?.path().join("schedstat");
        let s = std::fs::read_to_string(path).ok()?;
        ns += s.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// A `/proc/self/status` entry in bytes (e.g. "VmHWM"), or `None` off Linux.
fn status_bytes(key: &str) -> Option<usize> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    let kib: usize = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn phase_delta(a: &PhaseTimes, b: &PhaseTimes) -> PhaseTimes {
    PhaseTimes {
        neighbors: a.neighbors - b.neighbors,
        summation: a.summation - b.summation,
        aux: a.aux - b.aux,
        evaluate: a.evaluate - b.evaluate,
        compatible: a.compatible - b.compatible,
        update: a.update - b.update,
    }
}

fn run(n: usize, steps: usize, threads: usize, pair_cache: bool) {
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
    let rss_before = status_bytes("VmRSS").unwrap_or(0);
    let mut sim = Simulation::new(
        p,
        materials,
        domain,
        sph,
        CellList::default(),
        IntegratorConfig::default(),
    )
    .expect("simulation");
    let t0 = Instant::now();
    sim.initialize().expect("initialise");
    let t_init = t0.elapsed().as_secs_f64();
    // Reset the peak-RSS counter so that VmHWM covers the steps only.
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    let phases0 = *sim.phase_times();
    let builds0 = sim.neighbor_builds();
    let cpu0 = process_cpu_seconds();
    let t1 = Instant::now();
    for _ in 0..steps {
        sim.step(f64::INFINITY).expect("step");
    }
    let wall = t1.elapsed().as_secs_f64();
    let cpu = process_cpu_seconds().zip(cpu0).map(|(a, b)| a - b);
    let np = n * n;
    let ps = (np * steps) as f64;
    let pt = phase_delta(sim.phase_times(), &phases0);
    let total = pt.total();
    println!(
        "N = {np} ({n}^2), {steps} steps, {threads} threads, pair cache {pair_cache}, load {}",
        std::fs::read_to_string("/proc/loadavg")
            .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
            .unwrap_or_default()
    );
    println!(
        "  init {t_init:.2} s; {:.4} s/step; {:.3e} particle-steps/s; {:.3} core-us/particle-step (wall x threads); {} neighbour builds in the steps",
        wall / steps as f64,
        ps / wall,
        wall * threads as f64 / ps * 1e6,
        sim.neighbor_builds() - builds0
    );
    if let Some(c) = cpu {
        println!(
            "  CPU time {c:.3} s = {:.3} CPU-us/particle-step ({:.2} cores busy on average)",
            c / ps * 1e6,
            c / wall
        );
    }
    let pct = |x: f64| 100.0 * x / total.max(1e-300);
    println!(
        "  phases per step (ms): neighbours {:.2} ({:.0}%), summation {:.2} ({:.0}%), aux {:.2} ({:.0}%), evaluate {:.2} ({:.0}%), compatible {:.2} ({:.0}%), update {:.2} ({:.0}%)",
        pt.neighbors * 1e3 / steps as f64,
        pct(pt.neighbors),
        pt.summation * 1e3 / steps as f64,
        pct(pt.summation),
        pt.aux * 1e3 / steps as f64,
        pct(pt.aux),
        pt.evaluate * 1e3 / steps as f64,
        pct(pt.evaluate),
        pt.compatible * 1e3 / steps as f64,
        pct(pt.compatible),
        pt.update * 1e3 / steps as f64,
        pct(pt.update),
    );
    let per = |b: usize| b as f64 / np as f64;
    let mut parts = sim.memory_bytes();
    parts.push(("formulation", sim.formulation().memory_bytes()));
    let total: usize = parts.iter().map(|p| p.1).sum();
    let list: Vec<String> = parts
        .iter()
        .map(|(name, b)| format!("{name} {:.0}", per(*b)))
        .collect();
    println!(
        "  memory B/particle: {}; total {:.0} ({:.1} neighbour entries per row)",
        list.join(", "),
        per(total),
        sim.neighbor_list().mean_row_len()
    );
    if let (Some(hwm), Some(rss)) = (status_bytes("VmHWM"), status_bytes("VmRSS")) {
        println!(
            "  resident: peak during the steps {:.0} B/particle, now {:.0} B/particle (process before the simulation: {:.1} MiB)",
            per(hwm.saturating_sub(rss_before)),
            per(rss.saturating_sub(rss_before)),
            rss_before as f64 / (1 << 20) as f64
        );
    }
}
