//! Planar Noh implosion (validation.md §3): cold gas at v = −1 against a reflecting wall at
//! x = 0, γ = 5/3, N = 100 on [0, 1], t = 0.6. Exact: shock at t/3 = 0.2, post-shock ρ = 4.

mod common;
use sph_analysis::noh::NohSolution;
use sph_analysis::norms::spheral_gridpnorm;
use sph_analysis::sedov::Geometry;
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_integrators::{IntegratorConfig, ReflectingWall, Simulation, WallSide};
use sph_neighbors::{CellList, Domain};

/// Run planar Noh at N = 100; returns (L1(ρ) in the reference code's windowed-mean norm over
/// [0.05, 0.35], mean post-shock density over [0.05, 0.15]).
fn run_noh(kernel: sph_kernels::KernelKind, n_per_h: f64, c_l: f64, c_q: f64) -> (f64, f64) {
    let gamma = 5.0 / 3.0;
    let n = 100;
    let dx = 1.0 / n as f64;
    let mut p = Particles::<1>::new();
    for k in 0..n {
        p.push(ParticleInit {
            pos: Vector::<1>::new((k as f64 + 0.5) * dx),
            vel: Vector::<1>::new(-1.0),
            mass: dx,
            rho: 1.0,
            // Cold gas: P = 1e-6 (validation.md §1.2's Mach ~10³ variant) keeps c > 0.
            u: 1e-6 / ((gamma - 1.0) * 1.0),
            h: n_per_h * dx,
            material: MaterialId(0),
        });
    }
    let mut sim = Simulation::new(
        p,
        common::gas(gamma),
        Domain::open(),
        common::sph_with::<1>(kernel, n_per_h, c_l, c_q),
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap();
    sim.add_wall(ReflectingWall {
        axis: 0,
        position: 0.0,
        side: WallSide::Lower,
    });
    let t_end = 0.6;
    while sim.time() < t_end {
        sim.step(t_end).unwrap();
    }
    let parts = sim.real_particles();
    let exact = NohSolution::new(Geometry::Planar, gamma, 1.0, 1.0).unwrap();
    let x: Vec<f64> = parts.pos().iter().map(|v| v.x).collect();
    let rho_exact: Vec<f64> = x
        .iter()
        .map(|&r| exact.state(r, t_end).unwrap().rho)
        .collect();
    let norms = spheral_gridpnorm(&x, parts.rho(), &rho_exact, 0.05, 0.35).unwrap();
    let post: Vec<f64> = x
        .iter()
        .zip(parts.rho())
        .filter(|(x, _)| **x > 0.05 && **x < 0.15)
        .map(|(_, r)| *r)
        .collect();
    let mean_post = post.iter().sum::<f64>() / post.len() as f64;
    if std::env::var("NOH_DUMP").is_ok() {
        for (xi, (r, e)) in x.iter().zip(parts.rho().iter().zip(&rho_exact)) {
            eprintln!("{xi:.4} {r:.4} {e:.4}");
        }
    }
    (norms.l1, mean_post)
}

#[test]
fn noh_planar_reproduces_the_reference_code() {
    // The reference code's set-up (validation.md §3.2): quintic spline, n_perh 1.35, limited
    // viscosity C_l = C_q = 2, scatter density sum. Its classic-SPH regression value is
    // 0.053764 (§3.3, the same windowed-mean norm); we measured 0.05381. The 1 % tolerance is
    // the size of the differences left between the two codes (h update, time-step rules).
    let (l1, post) = run_noh(sph_kernels::KernelKind::QuinticSpline, 1.35, 2.0, 2.0);
    eprintln!(
        "Noh planar SPH (reference set-up) N=100: L1(rho) = {l1:.5}, <rho>(0.05-0.15) = {post:.4}"
    );
    assert!((l1 / 0.053764 - 1.0).abs() < 0.01, "L1(rho) = {l1}");
    assert!((post / 4.0 - 1.0).abs() < 0.03, "post-shock rho = {post}");
}

#[test]
fn noh_planar_default_kernel_beats_the_reference_norm() {
    // Wendland C4 at n_perh 2.5 (the project's default kernel): L1(ρ) must be below the
    // reference code's classic-SPH value 0.0538 (the gate); measured 0.0482.
    // Post-shock density 4 within 3 % (validation.md §3.4).
    let (l1, post) = run_noh(sph_kernels::KernelKind::WendlandC4, 2.5, 1.0, 2.0);
    eprintln!(
        "Noh planar SPH (Wendland C4, n_perh 2.5) N=100: L1(rho) = {l1:.5}, <rho>(0.05-0.15) = {post:.4}"
    );
    assert!(l1 < 0.0538, "L1(rho) = {l1}");
    assert!((post / 4.0 - 1.0).abs() < 0.03, "post-shock rho = {post}");
}
