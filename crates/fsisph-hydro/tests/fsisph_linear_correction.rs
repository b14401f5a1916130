//! The linear gradient correction (`FsisphConfig::linear_correction`, spec §1.4): with
//! Ĝ_i = M̃_i⁻ᵀ∇W_i the continuity equation ρ̇_i = ρ_i Σ_j V_j (v_i − v_j)·Ĝ_i (same material,
//! v* the mean) is exact for a linear velocity field v = A x + b on any particle arrangement:
//! ρ̇_i = −ρ_i tr A. The independent reference is that analytic divergence. Without the
//! correction the same sums are off by the jitter's and the open edge's kernel error, which
//! the test also checks (so it cannot pass with the correction silently off).

mod fsisph_support;
use fsisph_hydro::{Formulation, Fsisph, FsisphConfig, GhostMap, HydroSystem, Thermo};
use fsisph_support::*;
use proptest::prelude::*;
use sph_core::{Dim, Dimension, MaterialId, ParticleInit, Particles, Tensor, Vector};
use sph_kernels::{Kernel, WendlandC4};
use sph_neighbors::{CellList, Domain, NeighborSearch};

/// A jittered lattice of `n`^D particles in the open unit box, one γ-law gas at uniform
/// ρ = 1, u = 1 (uniform pressure: the velocity-interface stabilisation adds nothing), with
/// h varying by ±`h_var` along x and v = A x + b.
fn particles<const D: usize>(
    n: usize,
    seed: u64,
    h_var: f64,
    a: &Tensor<D>,
    b: &Vector<D>,
) -> Particles<D>
where
    Dim<D>: Dimension<D>,
{
    let dx = 1.0 / n as f64;
    let mut rnd = uniform_centred(seed);
    let mut p = Particles::<D>::new();
    for k in 0..n.pow(D as u32) {
        let mut x = Vector::<D>::zeros();
        let mut rest = k;
        for c in 0..D {
            x[c] = ((rest % n) as f64 + 0.5 + 0.3 * rnd()) * dx;
            rest /= n;
        }
        p.push(ParticleInit {
            pos: x,
            vel: a * x + b,
            mass: dx.powi(D as i32),
            rho: 1.0,
            u: 1.0,
            h: 4.0 * dx * (1.0 + h_var * (std::f64::consts::TAU * x[0]).sin()),
            material: MaterialId(0),
        });
    }
    p
}

/// Which particles the correction applies to, by brute force over all pairs: more than 2^D
/// neighbours (|r_ij| < max(R_i, R_j)) and det M̃_i > 1e-2, M̃_i = −Σ_j V_j r_ij ⊗ ∇W(r_ij, h_i)
/// (spec §1.4; elsewhere the reference code, and this one, fall back to ∇W).
fn corrected_set<const D: usize>(p: &Particles<D>) -> Vec<bool>
where
    Dim<D>: Dimension<D>,
    WendlandC4: Kernel<D>,
{
    let (x, h, m, rho) = (p.pos(), p.h(), p.mass(), p.rho());
    (0..p.len())
        .map(|i| {
            let mut mt = Tensor::<D>::zeros();
            let mut n_nb = 0;
            for j in (0..p.len()).filter(|&j| j != i) {
                let r = x[i] - x[j];
                let reach = WendlandC4
                    .support_radius(h[i])
                    .max(WendlandC4.support_radius(h[j]));
                if r.norm() < reach {
                    n_nb += 1;
                    mt -= r * WendlandC4.gradient(&r, h[i]).transpose() * (m[j] / rho[j]);
                }
            }
            n_nb > (1 << D) && Dim::<D>::determinant(&mt) > 1e-2
        })
        .collect()
}

/// max_i |ρ̇_i + ρ_i tr A| / |tr A| over the particles in `which`, with and without the
/// correction.
fn divergence_error<const D: usize>(p: &Particles<D>, tr: f64, correct: bool, which: &[bool]) -> f64
where
    Dim<D>: Dimension<D>,
    WendlandC4: Kernel<D>,
{
    let mut materials = Materials::new();
    materials.add("gas", gas(1.4)).unwrap();
    let domain = Domain::<D>::open();
    let radii: Vec<f64> = p
        .h()
        .iter()
        .map(|&h| WendlandC4.support_radius(h))
        .collect();
    let mut nl = CellList::default().build(p.pos(), &radii, &domain).unwrap();
    nl.sort_rows();
    let ghosts = GhostMap::default();
    let sys = HydroSystem {
        particles: p,
        n_real: p.len(),
        ghosts: &ghosts,
        neighbors: &nl,
        domain: &domain,
        materials: &materials,
    };
    let mut cfg = FsisphConfig::hllc();
    cfg.linear_correction = correct;
    let mut f = Fsisph::new(WendlandC4, viscosity(3.0), cfg).unwrap();
    let mut th = Thermo::default();
    let mut d = fsisph_hydro::Derivatives::zeros(p.len());
    f.update_aux(&sys, &mut th).unwrap();
    f.evaluate(&sys, &th, &mut d).unwrap();
    (0..p.len())
        .filter(|&i| which[i])
        .map(|i| (d.drhodt[i] + p.rho()[i] * tr).abs() / tr.abs())
        .fold(0.0, f64::max)
}

/// (corrected, uncorrected) errors of one random case in D dimensions over the particles the
/// correction applies to, which must be at least 90 % of them.
fn case<const D: usize>(n: usize, seed: u64, h_var: f64, coef: &[f64]) -> (f64, f64)
where
    Dim<D>: Dimension<D>,
    WendlandC4: Kernel<D>,
{
    let a = Tensor::<D>::from_fn(|r, c| coef[r * D + c]);
    let b = Vector::<D>::from_fn(|r, _| coef[D * D + r] * 0.5);
    let p = particles(n, seed, h_var, &a, &b);
    let tr = a.trace();
    let which = corrected_set(&p);
    let share = which.iter().filter(|&&w| w).count() as f64 / p.len() as f64;
    assert!(
        share >= 0.9,
        "{D}-D: the correction applies to {share:.2} of the particles"
    );
    (
        divergence_error(&p, tr, true, &which),
        divergence_error(&p, tr, false, &which),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Exact to round-off with the correction (1e-9 relative: sums of ~30–100 terms of size
    /// |A| = O(1) each, times the inverse of a moment matrix that stays well conditioned
    /// even at the box corners; measured ≤ 1e-12), and at least 1e-3 off without it (the open
    /// edges alone lose up to half the kernel). 1-D (40 particles), 2-D (16²), 3-D (8³).
    #[test]
    fn corrected_continuity_is_exact_for_a_linear_velocity_field(
        seed in 1u64..1_000_000,
        h_var in 0.0f64..0.4,
        coef in prop::collection::vec(-2.0f64..2.0, 12),
    ) {
        for (d, (with, without)) in [
            (1, {
                prop_assume!(coef[0].abs() > 0.1);
                case::<1>(40, seed, h_var, &coef)
            }),
            (2, {
                prop_assume!((coef[0] + coef[3]).abs() > 0.1);
                case::<2>(16, seed, h_var, &coef)
            }),
            (3, {
                prop_assume!((coef[0] + coef[4] + coef[8]).abs() > 0.1);
                case::<3>(8, seed, h_var, &coef)
            }),
        ] {
            prop_assert!(with < 1e-9, "{d}-D corrected: {with:e}");
            prop_assert!(without > 1e-3, "{d}-D uncorrected: {without:e}");
        }
    }
}
