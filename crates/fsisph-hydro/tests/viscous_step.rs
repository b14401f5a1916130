//! The viscous-diffusion time-step limit (`VISCOUS_DIFFUSION_NUMBER`, `viscous_stiffness`).
//!
//! Without it, classic SPH on planar Noh with Wendland C4 at n_per_h 2.5 and C_l = 2 rang
//! at the default CFL 0.25: L1(ρ) 0.305 in this norm, against 0.0503 at CFL 0.05; with the
//! limit 0.0512 (measured 2026-12-18, docs/validation.md "Viscous time-step limit"). The
//! linear viscous term is a momentum diffusion whose explicit stability limit scales with
//! h/(C_l c), not with the particle spacing the sound-speed limit uses.

mod fsisph_support;
use fsisph_hydro::{AnyViscosity, MonaghanGingold, VISCOUS_DIFFUSION_NUMBER, viscous_stiffness};
use fsisph_support::*;
use sph_kernels::{Kernel, KernelKind};

/// The stiffness per unit C_l c/h as a brute-force sum over a cubic lattice (spacing h/32,
/// h/24, h/16 in 1, 2, 3-D):
/// Σ_j V h |r·∇W|/(r² + ε²h²) / D, the quantity `viscous_stiffness` integrates radially.
fn lattice_sum<const D: usize>(kind: KernelKind, eps2: f64) -> f64
where
    KernelKind: Kernel<D>,
{
    let h = 1.0;
    let dx = h / [32.0, 24.0, 16.0][D - 1];
    let reach = (Kernel::<D>::extent(&kind) * h / dx).ceil() as i64;
    let vol = dx.powi(D as i32);
    let mut sum = 0.0;
    let n = (2 * reach + 1) as usize;
    for k in 0..n.pow(D as u32) {
        let mut r2 = 0.0;
        let mut rest = k;
        for _ in 0..D {
            let o = (rest % n) as i64 - reach;
            rest /= n;
            r2 += (o as f64 * dx).powi(2);
        }
        if r2 == 0.0 {
            continue;
        }
        let r = r2.sqrt();
        // |r·∇W| = r |w'(q)| / h^(D+1).
        let rdw = r * Kernel::<D>::dw_dq(&kind, r / h).abs() / h.powi(D as i32 + 1);
        sum += vol * h * rdw / (r2 + eps2 * h * h);
    }
    sum / D as f64
}

/// Plain Monaghan–Gingold with linear coefficient `c_l` (C_q 2, ε² 0.01, no Balsara).
fn mg(c_l: f64) -> AnyViscosity {
    AnyViscosity::MonaghanGingold(MonaghanGingold {
        c_l,
        c_q: 2.0,
        balsara: false,
        epsilon2: 1e-2,
    })
}

#[test]
fn the_stiffness_integral_matches_a_lattice_sum() {
    let q = mg(1.0);
    // 0.5 %: the integrand varies on the scale ε h = 0.1 h near the origin, which these
    // lattices resolve to ~1e-3; the radial rule (4096 cells) is far finer.
    for kind in [
        KernelKind::WendlandC2,
        KernelKind::WendlandC4,
        KernelKind::WendlandC6,
        KernelKind::CubicSpline,
        KernelKind::QuinticSpline,
    ] {
        let pairs = [
            (
                viscous_stiffness::<1, _, _>(&kind, &q),
                lattice_sum::<1>(kind, 1e-2),
            ),
            (
                viscous_stiffness::<2, _, _>(&kind, &q),
                lattice_sum::<2>(kind, 1e-2),
            ),
            (
                viscous_stiffness::<3, _, _>(&kind, &q),
                lattice_sum::<3>(kind, 1e-2),
            ),
        ];
        for (d, (integral, lattice)) in pairs.iter().enumerate() {
            assert!(
                (integral / lattice - 1.0).abs() < 5e-3,
                "{kind:?} {}-D: {integral} vs {lattice}",
                d + 1
            );
        }
    }
    // It scales with C_l and vanishes without a linear term.
    let q2 = mg(2.0);
    let k = KernelKind::WendlandC4;
    let ratio = viscous_stiffness::<2, _, _>(&k, &q2) / viscous_stiffness::<2, _, _>(&k, &q);
    assert!((ratio - 2.0).abs() < 1e-12, "{ratio}");
    let q0 = mg(0.0);
    assert_eq!(viscous_stiffness::<2, _, _>(&k, &q0), 0.0);
}

#[test]
fn strong_viscosity_no_longer_rings_at_the_default_cfl() {
    // Wendland C4, n_per_h 2.5, C_l = C_q = 2: K′C_l/n_per_h = 7.2 > 3, so the limit binds.
    let (n_per_h, c_l, c_q) = (2.5, 2.0, 2.0);
    let run = |cfl: f64| {
        let f = AnyForm::with_kernel(
            Form::Sph,
            KernelKind::WendlandC4,
            n_per_h,
            noh_viscosity(n_per_h, c_l, c_q),
        );
        run_noh_cfl(f, 100, n_per_h, cfl)
    };
    let (l1_default, steps, limited) = run(0.25);
    let (l1_small, _, _) = run(0.05);
    eprintln!("CFL 0.25: L1 {l1_default:.5} in {steps} steps; CFL 0.05: {l1_small:.5}");
    assert!(limited, "the viscous limit never set the step");
    // 10 %: the two step sizes differ by 5×, and a stable run's L1 moves by ~2 % between
    // them (docs/validation.md); the ringing run was 5× above.
    assert!(
        (l1_default / l1_small - 1.0).abs() < 0.10,
        "{l1_default} vs {l1_small}"
    );
    // The limit is inactive for the reference set-up (quintic spline, n_per_h 1.35, C_l 2:
    // K′C_l/n_per_h = 2.35 < 3), whose step count the reproduction tests rely on.
    let q = noh_viscosity(1.35, 2.0, 2.0);
    let k = viscous_stiffness::<1, _, _>(&KernelKind::QuinticSpline, &q) / 1.35;
    assert!(k < VISCOUS_DIFFUSION_NUMBER, "{k}");
}
