//! Tests of the stress rate, radial return and stress update against independent
//! references: hand-derived components, the full 3-D computation of the embedded plane- or
//! uniaxial-strain problem, exact rotations R S0 Rᵀ, and J2 plasticity theory.

use proptest::prelude::*;
use sph_core::{Dim, Dimension, SymTensor, Tensor};
use sph_strength::{
    StrengthError, advance_stress, advance_stress_all, jaumann_rate, radial_return, von_mises,
};

const EPS: f64 = f64::EPSILON;

fn sym_from<const D: usize>(v: &[f64]) -> SymTensor<D> {
    SymTensor::symmetric_part(&Tensor::<D>::from_fn(|a, b| v[3 * a + b]))
}

fn tensor_from<const D: usize>(v: &[f64]) -> Tensor<D> {
    Tensor::<D>::from_fn(|a, b| v[3 * a + b])
}

/// A D-dimensional deviator made traceless in the 3-D sense for D = 3 (for D < 3 every
/// stored tensor is a valid deviator: the implied components carry the trace).
fn deviator<const D: usize>(v: &[f64]) -> SymTensor<D>
where
    Dim<D>: Dimension<D>,
{
    let s = sym_from::<D>(v);
    if D == 3 {
        s - SymTensor::from_scalar(s.trace() / 3.0)
    } else {
        s
    }
}

/// Embed a D-dimensional deviator in 3-D with its implied diagonal components.
fn embed_deviator<const D: usize>(s: &SymTensor<D>) -> SymTensor<3>
where
    Dim<D>: Dimension<D>,
{
    let mut m = SymTensor::<3>::zeros();
    for a in 0..D {
        for b in a..D {
            m.set(a, b, s.get(a, b));
        }
    }
    for k in D..3 {
        m.set(k, k, Dim::<D>::implied_transverse(s));
    }
    m
}

/// Embed a D-dimensional velocity gradient in 3-D: plane / uniaxial strain means the
/// out-of-plane rows and columns of L are zero.
fn embed_gradient<const D: usize>(l: &Tensor<D>) -> Tensor<3> {
    Tensor::<3>::from_fn(|a, b| if a < D && b < D { l[(a, b)] } else { 0.0 })
}

fn max_abs3(t: &Tensor<3>) -> f64 {
    t.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn comps() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-1.0f64..1.0, 9)
}

// ---------------------------------------------------------------------------------------
// Stress rate: hand-derived components (independent of the implementation's formula).
// ---------------------------------------------------------------------------------------

#[test]
fn uniaxial_strain_rate_in_1d_is_four_thirds_mu() {
    // Uniaxial strain: the longitudinal modulus K + 4μ/3 minus the bulk part K leaves
    // dS_xx/dt = (4/3) μ D_xx, whatever S is (no rotation in 1-D). Exact arithmetic up to
    // two roundings of O(ε), hence 4ε relative.
    let mu = 3.7e10;
    let dxx = -2.5e4;
    for s_xx in [0.0, 1e8, -3e9] {
        let mut s = SymTensor::<1>::zeros();
        s.set(0, 0, s_xx);
        let rate = jaumann_rate(&Tensor::<1>::new(dxx), &s, mu);
        let expected = 4.0 / 3.0 * mu * dxx;
        assert!((rate.get(0, 0) - expected).abs() <= 4.0 * EPS * expected.abs());
        // The implied transverse rates are −(2/3) μ D_xx each (3-D deviator of diag(D,0,0)).
        let implied = Dim::<1>::implied_transverse(&rate);
        assert!((implied + 2.0 / 3.0 * mu * dxx).abs() <= 4.0 * EPS * expected.abs());
    }
}

#[test]
fn plane_strain_pure_shear_rate_is_two_mu_dxy() {
    // Pure shear L = [[0, γ], [γ, 0]]: D_xy = γ, Ω = 0, tr D = 0, so dS_xy/dt = 2 μ D_xy
    // and the diagonal rates vanish, for any S (no spin). Exact to one rounding.
    let mu = 2.2e10;
    let gamma = 7.0e3;
    let l = Tensor::<2>::new(0.0, gamma, gamma, 0.0);
    let s = sym_from::<2>(&[1e8, -4e7, 0.0, -4e7, 3e8, 0.0, 0.0, 0.0, 0.0]);
    let rate = jaumann_rate(&l, &s, mu);
    assert!((rate.get(0, 1) - 2.0 * mu * gamma).abs() <= 2.0 * EPS * 2.0 * mu * gamma);
    assert_eq!(rate.get(0, 0), 0.0);
    assert_eq!(rate.get(1, 1), 0.0);
    assert_eq!(Dim::<2>::implied_transverse(&rate), 0.0);
}

#[test]
fn plane_strain_dilatation_keeps_the_one_third() {
    // L = diag(e, e) in 2-D with D_zz = 0: the 3-D deviator of diag(e, e, 0) is
    // e·(1/3, 1/3, −2/3), so Ṡ = 2μe/3 in plane and the implied Ṡ_zz = −4μe/3.
    // Paper eq. 7 without the 1/3 would give 2μ(e − 2e) = −2μe in plane instead.
    let (mu, e) = (1.0e10, 3.0e2);
    let rate = jaumann_rate(&Tensor::<2>::new(e, 0.0, 0.0, e), &SymTensor::zeros(), mu);
    let tol = 4.0 * EPS * mu * e;
    assert!((rate.get(0, 0) - 2.0 * mu * e / 3.0).abs() <= tol);
    assert!((rate.get(1, 1) - 2.0 * mu * e / 3.0).abs() <= tol);
    assert!((Dim::<2>::implied_transverse(&rate) + 4.0 * mu * e / 3.0).abs() <= tol);
}

#[test]
fn simple_shear_spin_term_matches_hand_derivation() {
    // Simple shear L = [[0, γ], [0, 0]]: D_xy = γ/2 and Ω = [[0, w], [−w, 0]] with w = γ/2.
    // By hand, for S = [[a, b], [b, c]]: ΩS − SΩ = [[2wb, w(c − a)], [w(c − a), −2wb]].
    // So Ṡ_xx = 2wb, Ṡ_yy = −2wb, Ṡ_xy = μγ + w(c − a). This pins the sign of the spin term.
    let (mu, gamma) = (5.0e9, 40.0);
    let (a, b, c) = (3.0e8, -1.0e8, -5.0e7);
    let s = sym_from::<2>(&[a, b, 0.0, b, c, 0.0, 0.0, 0.0, 0.0]);
    let rate = jaumann_rate(&Tensor::<2>::new(0.0, gamma, 0.0, 0.0), &s, mu);
    let w = gamma / 2.0;
    let scale = mu * gamma + w * (a.abs() + b.abs() + c.abs());
    let tol = 8.0 * EPS * scale;
    assert!((rate.get(0, 0) - 2.0 * w * b).abs() <= tol);
    assert!((rate.get(1, 1) + 2.0 * w * b).abs() <= tol);
    assert!((rate.get(0, 1) - (mu * gamma + w * (c - a))).abs() <= tol);
}

// ---------------------------------------------------------------------------------------
// Objectivity: rigid rotation integrated with RK4 against the exact R(t) S0 R(t)ᵀ.
// ---------------------------------------------------------------------------------------

/// Classic RK4 for dS/dt = jaumann_rate(L, S, μ) with constant L.
fn rk4<const D: usize>(
    l: &Tensor<D>,
    s0: &SymTensor<D>,
    mu: f64,
    dt: f64,
    steps: usize,
) -> SymTensor<D>
where
    Dim<D>: Dimension<D>,
{
    let mut s = *s0;
    for _ in 0..steps {
        let k1 = jaumann_rate(l, &s, mu);
        let k2 = jaumann_rate(l, &(s + k1 * (0.5 * dt)), mu);
        let k3 = jaumann_rate(l, &(s + k2 * (0.5 * dt)), mu);
        let k4 = jaumann_rate(l, &(s + k3 * dt), mu);
        s += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
    }
    s
}

/// Error bounds for `steps` RK4 steps of a linear rotation problem whose fastest
/// frequency is ν (S rotates as a rank-2 tensor: frequencies 0, ω, 2ω, so ν = 2ω).
/// Per step the RK4 amplification of e^{iθ}, θ = ν dt, is the 4th-order Taylor polynomial:
/// its phase error is θ⁵/120 and its modulus² is 1 − θ⁶/72 + O(θ⁸). Summed over the steps
/// (×2 safety) plus a worst-case linear round-off allowance of 8 ε per step.
fn rk4_bounds(nu: f64, dt: f64, steps: usize) -> (f64, f64) {
    let theta = nu * dt;
    let n = steps as f64;
    let roundoff = 8.0 * EPS * n;
    let tensor_tol = 2.0 * n * theta.powi(5) / 120.0 + roundoff;
    let j2_tol = 2.0 * n * theta.powi(6) / 72.0 + roundoff;
    (tensor_tol, j2_tol)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn rigid_rotation_3d_is_objective(
        v in comps(),
        axis in prop::collection::vec(-1.0f64..1.0, 3),
        omega in 0.5f64..3.0,
        mu in 0.0f64..1e3,
    ) {
        let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        prop_assume!(norm > 0.1);
        let k = [axis[0] / norm, axis[1] / norm, axis[2] / norm];
        // Skew K with K x = k × x; rigid spin L = ω K (D = 0, Ω = ω K).
        let kx = Tensor::<3>::new(0.0, -k[2], k[1], k[2], 0.0, -k[0], -k[1], k[0], 0.0);
        let l = kx * omega;
        let s0 = deviator::<3>(&v);
        let t_end = 1.0;
        let steps = 2000;
        let dt = t_end / steps as f64;
        let s = rk4(&l, &s0, mu, dt, steps);
        // Exact rotation by Rodrigues: R = I + sin(ωt) K + (1 − cos(ωt)) K².
        let th = omega * t_end;
        let r = Tensor::<3>::identity() + kx * th.sin() + kx * kx * (1.0 - th.cos());
        let exact = r * s0.as_tensor() * r.transpose();
        let (tensor_tol, j2_tol) = rk4_bounds(2.0 * omega, dt, steps);
        let scale = s0.max_abs().max(1e-3);
        prop_assert!(max_abs3(&(s.as_tensor() - exact)) <= tensor_tol * 3.0 * scale,
            "S(t) differs from R S0 Rᵀ by {}", max_abs3(&(s.as_tensor() - exact)));
        let j2_0 = Dim::<3>::j2(&s0);
        prop_assert!((Dim::<3>::j2(&s) - j2_0).abs() <= j2_tol * 9.0 * scale * scale);
        // The rotated deviator stays traceless.
        prop_assert!(s.trace().abs() <= 1e-12 * scale);
    }

    #[test]
    fn rigid_rotation_2d_is_objective_and_leaves_szz(
        v in comps(),
        omega in -3.0f64..3.0,
        mu in 0.0f64..1e3,
    ) {
        prop_assume!(omega.abs() > 0.1);
        // v = ω ẑ × x: L = [[0, −ω], [ω, 0]].
        let l = Tensor::<2>::new(0.0, -omega, omega, 0.0);
        let s0 = deviator::<2>(&v);
        let t_end = 1.0;
        let steps = 2000;
        let dt = t_end / steps as f64;
        let s = rk4(&l, &s0, mu, dt, steps);
        let (c, sn) = ((omega * t_end).cos(), (omega * t_end).sin());
        let r = Tensor::<2>::new(c, -sn, sn, c);
        let exact = r * s0.as_tensor() * r.transpose();
        let (tensor_tol, j2_tol) = rk4_bounds(2.0 * omega.abs(), dt, steps);
        let scale = s0.max_abs().max(1e-3);
        let diff = (s.as_tensor() - exact).iter().fold(0.0f64, |m, x| m.max(x.abs()));
        prop_assert!(diff <= tensor_tol * 2.0 * scale, "S(t) − R S0 Rᵀ = {diff}");
        // 2-D J2 includes the implied S_zz² term.
        prop_assert!((Dim::<2>::j2(&s) - Dim::<2>::j2(&s0)).abs() <= j2_tol * 6.0 * scale * scale);
        // The implied S_zz = −tr S is not rotated: the spin term is traceless in plane.
        let szz0 = Dim::<2>::implied_transverse(&s0);
        let szz = Dim::<2>::implied_transverse(&s);
        prop_assert!((szz - szz0).abs() <= 64.0 * EPS * steps as f64 * scale,
            "S_zz changed from {szz0} to {szz}");
    }

    // -----------------------------------------------------------------------------------
    // Symmetry and tracelessness of the rate (in the 3-D sense).
    // -----------------------------------------------------------------------------------

    #[test]
    fn rate_is_symmetric_and_3d_traceless(l in comps(), v in comps(), mu in 0.0f64..10.0) {
        let l3 = tensor_from::<3>(&l);
        let s3 = deviator::<3>(&v);
        let rate = jaumann_rate(&l3, &s3, mu);
        prop_assert_eq!(rate.as_tensor(), &rate.as_tensor().transpose());
        // The unsymmetrised spin term is symmetric up to round-off (ΩS − SΩ is symmetric
        // for symmetric S, skew Ω): 3 products of O(1) numbers summed, ≲ 8ε.
        let w = (l3 - l3.transpose()) * 0.5;
        let spin = w * s3.as_tensor() - s3.as_tensor() * w;
        prop_assert!(max_abs3(&(spin - spin.transpose())) <= 8.0 * EPS);
        // 3-D: the rate of a deviator is itself traceless (round-off of O(10 ε)).
        prop_assert!(rate.trace().abs() <= 32.0 * EPS * (1.0 + mu));
    }

    #[test]
    fn plane_and_uniaxial_strain_rates_match_the_embedded_3d_rate(
        l in comps(), v in comps(), mu in 0.0f64..10.0
    ) {
        // Independent reference: do the whole calculation in 3-D with zero out-of-plane
        // velocity-gradient rows/columns and the implied diagonal stress components. The
        // D-dimensional rate plus its implied components must equal it, i.e. the stored
        // trace plus implied components of the rate is zero in the 3-D sense, and the
        // implied S_zz rate in 2-D has no rotation contribution.
        let l2 = tensor_from::<2>(&l);
        let s2 = sym_from::<2>(&v);
        let r2 = embed_deviator(&jaumann_rate(&l2, &s2, mu));
        let r3 = jaumann_rate(&embed_gradient(&l2), &embed_deviator(&s2), mu);
        prop_assert!(max_abs3(&(r2.as_tensor() - r3.as_tensor())) <= 32.0 * EPS * (1.0 + mu));
        prop_assert!(r3.trace().abs() <= 32.0 * EPS * (1.0 + mu));

        let l1 = tensor_from::<1>(&l);
        let s1 = sym_from::<1>(&v);
        let r1 = embed_deviator(&jaumann_rate(&l1, &s1, mu));
        let r3 = jaumann_rate(&embed_gradient(&l1), &embed_deviator(&s1), mu);
        prop_assert!(max_abs3(&(r1.as_tensor() - r3.as_tensor())) <= 32.0 * EPS * (1.0 + mu));
    }

    // -----------------------------------------------------------------------------------
    // Radial return (spec §6).
    // -----------------------------------------------------------------------------------

    #[test]
    fn radial_return_contract_1d(v in comps(), mu in 0.0f64..1e3, y in -0.5f64..3.0) {
        check_radial_return::<1>(&deviator::<1>(&v), mu, y)?;
    }

    #[test]
    fn radial_return_contract_2d(v in comps(), mu in 0.0f64..1e3, y in -0.5f64..3.0) {
        check_radial_return::<2>(&deviator::<2>(&v), mu, y)?;
    }

    #[test]
    fn radial_return_contract_3d(v in comps(), mu in 0.0f64..1e3, y in -0.5f64..3.0) {
        check_radial_return::<3>(&deviator::<3>(&v), mu, y)?;
    }

    #[test]
    fn advance_stress_removes_3d_round_off_trace(
        v in comps(), rate in comps(), dt in 0.0f64..2.0, y in 0.0f64..3.0
    ) {
        // A rate with an arbitrary (not only round-off) isotropic part: the 3-D update must
        // remove it before the return, so the stored trace is zero to the round-off of
        // subtracting tr/3 from three numbers of size ≤ 2·scale (≤ 16 ε · scale).
        let s0 = deviator::<3>(&v);
        let s_dot = sym_from::<3>(&rate);
        let r = advance_stress(&s0, &s_dot, dt, 1.0, y);
        let scale = s0.max_abs() + dt * s_dot.max_abs() + 1e-300;
        prop_assert!(r.stress.trace().abs() <= 16.0 * EPS * scale);
        // The return acts on the traceless trial stress (reference built independently).
        let trial = s0 + s_dot * dt;
        let dev = trial - SymTensor::from_scalar(trial.trace() / 3.0);
        prop_assert!(von_mises(&r.stress) <= y.max(0.0) * (1.0 + 1e-12) + 1e-300);
        prop_assert_eq!(r.yielded, von_mises(&dev) > y);

        // In 1-D and 2-D the stored trace is minus the implied components and is kept.
        let s2 = sym_from::<2>(&v);
        let d2 = sym_from::<2>(&rate);
        let r2 = advance_stress(&s2, &d2, dt, 1.0, f64::INFINITY);
        prop_assert_eq!(r2.stress, s2 + d2 * dt);
    }
}

fn check_radial_return<const D: usize>(
    s: &SymTensor<D>,
    mu: f64,
    y: f64,
) -> Result<(), TestCaseError>
where
    Dim<D>: Dimension<D>,
{
    let r = radial_return(s, mu, y);
    let y_eff = y.max(0.0);
    let before = von_mises(s);
    // Independent σ_eq from the 3-D embedding, J2 = ½ S:S of the full deviator.
    let e = embed_deviator(s);
    let sigma_ref = (1.5 * e.double_dot(&e)).sqrt();
    prop_assert!((before - sigma_ref).abs() <= 1e-14 * sigma_ref.max(1e-300));
    let after = von_mises(&r.stress);
    // On or inside the yield surface, to 1e-12 relative (the scaling costs a few ulps).
    prop_assert!(after <= y_eff * (1.0 + 1e-12), "σ_eq {after} > Y {y_eff}");
    if before <= y_eff {
        // Inside the yield surface: bitwise unchanged, no plastic strain.
        prop_assert!(!r.yielded);
        prop_assert_eq!(r.stress, *s);
        prop_assert_eq!(r.plastic_strain_increment, 0.0);
    } else {
        prop_assert!(r.yielded);
        // Lands on the surface and keeps the direction: S_new = (Y/σ_eq) S.
        prop_assert!((after - y_eff).abs() <= 1e-12 * before);
        let f = y_eff / before;
        for a in 0..D {
            for b in 0..D {
                prop_assert!(
                    (r.stress.get(a, b) - f * s.get(a, b)).abs() <= 4.0 * EPS * s.max_abs()
                );
            }
        }
        // J2 flow theory: Δε_p = (σ_eq − Y)/(3μ), and none if μ = 0.
        let expected = if mu > 0.0 {
            (before - y_eff) / (3.0 * mu)
        } else {
            0.0
        };
        prop_assert!(
            (r.plastic_strain_increment - expected).abs() <= 1e-12 * expected.abs() + 1e-300
        );
        prop_assert!(r.plastic_strain_increment >= 0.0);
    }
    Ok(())
}

#[test]
fn radial_return_edge_cases() {
    // S = 0, Y = 0: unchanged, no division by zero.
    let r = radial_return(&SymTensor::<3>::zeros(), 1.0, 0.0);
    assert!(!r.yielded && r.stress == SymTensor::zeros());
    // Y = 0 with μ = 0 (a fully damaged material): the deviator is removed, no plastic
    // strain is booked (spec: only if μ > 0).
    let mut s = SymTensor::<2>::zeros();
    s.set(0, 1, 5.0);
    let r = radial_return(&s, 0.0, 0.0);
    assert!(r.yielded);
    assert_eq!(r.stress, SymTensor::zeros());
    assert_eq!(r.plastic_strain_increment, 0.0);
    // A NaN yield strength is treated as 0 rather than producing a NaN stress.
    let r = radial_return(&s, 1.0, f64::NAN);
    assert!(r.stress.is_finite() && r.stress == SymTensor::zeros());
    // 2-D pure shear: σ_eq = √3 |S_xy| (J2 = S_xy²), a textbook identity.
    assert!((von_mises(&s) - 3f64.sqrt() * 5.0).abs() <= 4.0 * EPS * 5.0);
}

// ---------------------------------------------------------------------------------------
// Elastic–perfectly-plastic loading paths against J2 plasticity theory.
// ---------------------------------------------------------------------------------------

#[test]
fn uniaxial_strain_loading_saturates_at_two_thirds_y() {
    // 1-D uniaxial strain at constant D_xx: elastic S_xx = (4/3) μ D t until σ_eq =
    // (3/2)|S_xx| = Y, i.e. S_xx = 2Y/3 (the deviatoric part of the Hugoniot elastic limit).
    // Afterwards all deviatoric strain is plastic: equivalent plastic strain rate
    // √(2/3 ε̇ᵖ:ε̇ᵖ) with ε̇ᵖ = D(2/3, −1/3, −1/3) gives (2/3) D. Forward Euler is exact for a
    // constant rate and the return lands on the surface, so only round-off remains
    // (1e-9 relative leaves room for 4000 accumulated roundings).
    let (mu, y, dxx) = (26.5e9, 1.0e9, 1.0e4);
    let dt = 1e-9;
    let steps = 4000;
    let l = Tensor::<1>::new(dxx);
    let mut s = SymTensor::<1>::zeros();
    let mut eps_p = 0.0;
    let t_yield = (2.0 * y / 3.0) / (4.0 / 3.0 * mu * dxx);
    for n in 1..=steps {
        let r = advance_stress(&s, &jaumann_rate(&l, &s, mu), dt, mu, y);
        s = r.stress;
        eps_p += r.plastic_strain_increment;
        let t = n as f64 * dt;
        let s_exact = (4.0 / 3.0 * mu * dxx * t).min(2.0 * y / 3.0);
        let eps_exact = 2.0 / 3.0 * dxx * (t - t_yield).max(0.0);
        assert!((s.get(0, 0) - s_exact).abs() <= 1e-9 * y, "step {n}");
        assert!((eps_p - eps_exact).abs() <= 1e-9 * dxx * t, "step {n}");
    }
    assert!(
        steps as f64 * dt > 2.0 * t_yield,
        "the test must reach the plastic regime"
    );
}

#[test]
fn plane_strain_shear_loading_saturates_at_y_over_root3() {
    // 2-D pure shear at constant D_xy = γ: S_xy = 2μγt up to the von Mises shear yield
    // stress τ_y = Y/√3; then ε̇_p = √(2/3 · 2γ²) = (2/√3) γ. Same exactness argument.
    let (mu, y, gamma) = (22.7e9, 3.5e9, 5.0e4);
    let dt = 1e-9;
    let steps = 3000;
    let l = Tensor::<2>::new(0.0, gamma, gamma, 0.0);
    let tau_y = y / 3f64.sqrt();
    let t_yield = tau_y / (2.0 * mu * gamma);
    let mut s = SymTensor::<2>::zeros();
    let mut eps_p = 0.0;
    for n in 1..=steps {
        let r = advance_stress(&s, &jaumann_rate(&l, &s, mu), dt, mu, y);
        s = r.stress;
        eps_p += r.plastic_strain_increment;
        let t = n as f64 * dt;
        assert!((s.get(0, 1) - (2.0 * mu * gamma * t).min(tau_y)).abs() <= 1e-9 * y);
        assert_eq!(s.get(0, 0), 0.0);
        let eps_exact = 2.0 / 3f64.sqrt() * gamma * (t - t_yield).max(0.0);
        assert!((eps_p - eps_exact).abs() <= 1e-9 * gamma * t);
    }
    assert!(steps as f64 * dt > 2.0 * t_yield);
}

#[test]
fn advance_stress_all_matches_per_particle_and_checks_input() {
    let stress0: Vec<SymTensor<2>> = (0..5)
        .map(|i| sym_from::<2>(&[i as f64, 0.5, 0.0, 0.5, -1.0, 0.0, 0.0, 0.0, 0.0]))
        .collect();
    let rate: Vec<SymTensor<2>> = (0..5)
        .map(|i| sym_from::<2>(&[0.0, i as f64, 0.0, i as f64, 1.0, 0.0, 0.0, 0.0, 0.0]))
        .collect();
    let mu = vec![2.0; 5];
    let y = [0.5, 1.0, 2.0, 4.0, 100.0];
    let mut stress = stress0.clone();
    let mut eps = vec![0.1; 5];
    let yielded = advance_stress_all(&mut stress, &mut eps, &rate, &mu, &y, 0.3).unwrap();
    let mut count = 0;
    for i in 0..5 {
        let r = advance_stress(&stress0[i], &rate[i], 0.3, mu[i], y[i]);
        assert_eq!(stress[i], r.stress);
        assert_eq!(eps[i], 0.1 + r.plastic_strain_increment);
        count += usize::from(r.yielded);
    }
    assert_eq!(yielded, count);
    assert!(
        count > 0 && count < 5,
        "the data should mix elastic and plastic particles"
    );

    let err = advance_stress_all(&mut stress, &mut eps, &rate, &mu, &y[..4], 0.3).unwrap_err();
    assert_eq!(
        err,
        StrengthError::LengthMismatch {
            field: "y",
            expected: 5,
            found: 4
        }
    );
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let err = advance_stress_all(&mut stress, &mut eps, &rate, &mu, &y, bad).unwrap_err();
        assert!(matches!(
            err,
            StrengthError::InvalidParameter { name: "dt", .. }
        ));
        assert!(err.to_string().contains("dt"));
    }
}
