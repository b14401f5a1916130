//! Sedov–Taylor blast wave (validation.md §2.2–2.3): γ = 5/3, ρ0 = 1, P0 = 1e-6, E = 1 in the
//! central particles of a periodic unit box, run to t = 0.05 (shock well inside the box).

mod common;
use sph_analysis::norms::{peak, radial_bins};
use sph_analysis::sedov::{Geometry, SedovSolution};
use sph_core::{Dim, Dimension, MaterialId, ParticleInit, Particles, Vector};
use sph_integrators::{IntegratorConfig, Simulation};
use sph_kernels::{Kernel, KernelKind};
use sph_neighbors::{CellList, Domain};
use sph_problems::cubic_lattice;

struct SedovResult {
    r_shock: f64,
    r_exact: f64,
    rho_peak: f64,
    energy_drift: f64,
}

fn run_sedov<const D: usize>(n: usize, n_per_h: f64, inject: usize, t_end: f64) -> SedovResult
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let gamma = 5.0 / 3.0;
    let lo = Vector::<D>::from_element(-0.5);
    let hi = Vector::<D>::from_element(0.5);
    let pts = cubic_lattice::<D>(lo, hi, [n; D]).unwrap();
    let dx = 1.0 / n as f64;
    let m = dx.powi(D as i32);
    let u0 = 1e-6 / ((gamma - 1.0) * 1.0);
    // Deposit E = 1 equally into the `inject` particles nearest the centre (SWIFT's set-up
    // uses 21 in 2-D and 15 in 3-D; validation.md §2.2).
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_by(|&a, &b| pts[a].norm().total_cmp(&pts[b].norm()).then(a.cmp(&b)));
    let mut u = vec![u0; pts.len()];
    for &k in &order[..inject] {
        u[k] += 1.0 / (inject as f64 * m);
    }
    let mut p = Particles::<D>::new();
    for (k, x) in pts.iter().enumerate() {
        p.push(ParticleInit {
            pos: *x,
            vel: Vector::<D>::zeros(),
            mass: m,
            rho: 1.0,
            u: u[k],
            h: n_per_h * dx,
            material: MaterialId(0),
        });
    }
    let mut sim = Simulation::new(
        p,
        common::gas(gamma),
        Domain::periodic(lo, hi),
        common::sph::<D>(n_per_h),
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap();
    sim.initialize().unwrap();
    let e0 = sim.total_energy();
    while sim.time() < t_end {
        sim.step(t_end).unwrap();
    }
    let parts = sim.real_particles();
    let geometry = if D == 2 {
        Geometry::Cylindrical
    } else {
        Geometry::Spherical
    };
    let exact = SedovSolution::new(geometry, gamma, 1.0, 1.0).unwrap();
    let r_exact = exact.shock_radius(t_end).unwrap();
    // Radially binned density, bin width dx (≤ h); the shock radius is the peak's radius.
    let bins = radial_bins(parts.pos(), parts.rho(), &Vector::<D>::zeros(), 0.5, n / 2).unwrap();
    let filled: Vec<_> = bins
        .iter()
        .filter_map(|b| Some((b.r_mean?, b.mean?)))
        .collect();
    let r: Vec<f64> = filled.iter().map(|b| b.0).collect();
    let rho: Vec<f64> = filled.iter().map(|b| b.1).collect();
    let (r_shock, rho_peak) = peak(&r, &rho).unwrap();
    SedovResult {
        r_shock,
        r_exact,
        rho_peak,
        energy_drift: ((sim.total_energy() - e0) / e0).abs(),
    }
}

#[test]
#[ignore = "128² to t = 0.05 takes ~1 min in release; run with `cargo test --release -p sph-integrators --test sedov -- --ignored`"]
fn sedov_2d_shock_radius_and_peak_density() {
    let s = run_sedov::<2>(128, 4.0, 21, 0.05);
    eprintln!(
        "Sedov 2-D 128^2: R_shock {:.4} (exact {:.4}, {:+.2} %), peak rho {:.3}, |dE/E| {:.1e}",
        s.r_shock,
        s.r_exact,
        100.0 * (s.r_shock / s.r_exact - 1.0),
        s.rho_peak,
        s.energy_drift
    );
    // validation.md §2.3: shock radius within 3 % at 128², peak density in [1.8, 4.2].
    assert!((s.r_shock / s.r_exact - 1.0).abs() < 0.03);
    assert!(
        s.rho_peak <= 4.2 && s.rho_peak >= 1.8,
        "peak {}",
        s.rho_peak
    );
    assert!(s.energy_drift < 1e-10);
}

#[test]
#[ignore = "32³ to t = 0.05 takes ~1 min in release; run with `cargo test --release -p sph-integrators --test sedov -- --ignored`"]
fn sedov_3d_shock_radius() {
    let s = run_sedov::<3>(32, 2.5, 15, 0.05);
    eprintln!(
        "Sedov 3-D 32^3: R_shock {:.4} (exact {:.4}, {:+.2} %), peak rho {:.3}, |dE/E| {:.1e}",
        s.r_shock,
        s.r_exact,
        100.0 * (s.r_shock / s.r_exact - 1.0),
        s.rho_peak,
        s.energy_drift
    );
    // validation.md §2.3: within 5 % at 32³ (the same code, D = 3).
    assert!((s.r_shock / s.r_exact - 1.0).abs() < 0.05);
    assert!(s.rho_peak <= 4.2, "peak {}", s.rho_peak);
    assert!(s.energy_drift < 1e-10);
}

#[test]
fn sedov_2d_coarse() {
    // CI-sized: 48², E in the 9 central particles. The binned peak sits about half a kernel
    // support behind or ahead of the true shock; at this resolution that is ≲ 4 % of R_s, so
    // the gate is 6 %. Peak density must stay below the strong-shock limit 4 (+5 %).
    let s = run_sedov::<2>(48, 4.0, 9, 0.05);
    eprintln!(
        "Sedov 2-D 48^2: R_shock {:.4} (exact {:.4}), peak rho {:.3}, |dE/E| {:.1e}",
        s.r_shock, s.r_exact, s.rho_peak, s.energy_drift
    );
    assert!(
        (s.r_shock / s.r_exact - 1.0).abs() < 0.06,
        "R = {}",
        s.r_shock
    );
    assert!(s.rho_peak <= 4.2, "peak {}", s.rho_peak);
    assert!(s.energy_drift < 1e-10);
}
