//! Property tests of the `Kernel` contract for every kernel of the crate, analytic and
//! tabulated, in 1, 2 and 3 dimensions (docs: rust-ecosystem §9, the kernel properties).

use nalgebra::Const;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use sph_core::{Dim, Dimension, Tensor, Vector};
use sph_kernels::{
    CubicSpline, Kernel, QuinticSpline, Tabulated, WendlandC2, WendlandC4, WendlandC6,
};

/// ∫_0^{extent·h} W(r, h) S_D r^{D−1} dr by composite Simpson with 6000 intervals. 6000 is
/// divisible by 2·3, so the B-spline knots (q = 1, 2) fall on panel boundaries and every panel
/// integrates one smooth piece; the quadrature error is then ~(extent/6000)⁴·max|f''''|/180,
/// below 1e-12 here, far inside the 1e-6 tolerance.
fn normalisation<K: Kernel<D>, const D: usize>(k: &K, h: f64) -> f64
where
    Dim<D>: Dimension<D>,
{
    let n = 6000;
    let r_max = k.support_radius(h);
    let dr = r_max / n as f64;
    let f = |r: f64| k.value(r, h) * Dim::<D>::UNIT_SPHERE * r.powi(D as i32 - 1);
    let mut s = f(0.0) + f(r_max);
    for i in 1..n {
        let wgt = if i % 2 == 1 { 4.0 } else { 2.0 };
        s += wgt * f(i as f64 * dr);
    }
    s * dr / 3.0
}

fn check_normalisation<K: Kernel<D>, const D: usize>(k: &K, h: f64) -> Result<(), TestCaseError>
where
    Dim<D>: Dimension<D>,
{
    let integral = normalisation(k, h);
    prop_assert!(
        (integral - 1.0).abs() < 1e-6,
        "{} D={D} h={h}: ∫W = {integral}",
        k.name()
    );
    Ok(())
}

/// w ≥ 0, w non-increasing, w' ≤ 0, and w, w', w'' exactly 0 at and beyond the support.
fn check_shape<K: Kernel<D>, const D: usize>(
    k: &K,
    a: f64,
    b: f64,
    beyond: f64,
) -> Result<(), TestCaseError> {
    let e = k.extent();
    let (q1, q2) = if a <= b {
        (a * e, b * e)
    } else {
        (b * e, a * e)
    };
    let (w1, w2) = (k.w(q1), k.w(q2));
    prop_assert!(w1 >= 0.0 && w2 >= 0.0, "{} D={D}: w < 0", k.name());
    prop_assert!(
        w1 >= w2,
        "{} D={D}: w({q1}) = {w1} < w({q2}) = {w2}",
        k.name()
    );
    prop_assert!(
        k.dw_dq(q1) <= 0.0 && k.dw_dq(q2) <= 0.0,
        "{} D={D}: w' > 0",
        k.name()
    );
    for q in [e, e * (1.0 + beyond), e + beyond * 1e6] {
        prop_assert_eq!(k.w(q), 0.0);
        prop_assert_eq!(k.dw_dq(q), 0.0);
        prop_assert_eq!(k.d2w_dq2(q), 0.0);
        prop_assert_eq!(k.w_dw(q), (0.0, 0.0));
    }
    Ok(())
}

/// Central differences: dw/dq against w and d²w/dq² against dw/dq, at step δ = 1e-5·extent.
/// Truncation δ²|f'''|/6 ≲ 1e-9·σ and round-off ε·σ/δ ≲ 1e-11·σ·extent, so a tolerance of
/// 1e-7 of the kernel's scale (w(0)/extent for w', w(0)/extent² for w'') has a wide margin
/// while still catching any wrong coefficient (those give O(1) relative errors).
fn check_derivatives<K: Kernel<D>, const D: usize>(k: &K, u: f64) -> Result<(), TestCaseError> {
    let e = k.extent();
    let d = 1e-5 * e;
    let q = d + u * (e - 2.0 * d);
    let w0 = k.w(0.0);
    let fd1 = (k.w(q + d) - k.w(q - d)) / (2.0 * d);
    let fd2 = (k.dw_dq(q + d) - k.dw_dq(q - d)) / (2.0 * d);
    prop_assert!(
        (fd1 - k.dw_dq(q)).abs() <= 1e-7 * w0 / e,
        "{} D={D} q={q}: w' = {} vs fd {fd1}",
        k.name(),
        k.dw_dq(q)
    );
    prop_assert!(
        (fd2 - k.d2w_dq2(q)).abs() <= 1e-7 * w0 / (e * e),
        "{} D={D} q={q}: w'' = {} vs fd {fd2}",
        k.name(),
        k.d2w_dq2(q)
    );
    // w_dw is the pair (w, w') bit for bit.
    prop_assert_eq!(k.w_dw(q), (k.w(q), k.dw_dq(q)));
    Ok(())
}

/// Dimensional forms: W(r, h) = w(r/h)/h^D and dW/dr = w'/h^{D+1} against a central
/// difference of W in r (same tolerance reasoning as above, scaled by h).
fn check_dimensional<K: Kernel<D>, const D: usize>(
    k: &K,
    u: f64,
    h: f64,
) -> Result<(), TestCaseError> {
    let e = k.extent();
    let dq = 1e-5 * e;
    let r = h * (dq + u * (e - 2.0 * dq));
    let dr = dq * h;
    let fd = (k.value(r + dr, h) - k.value(r - dr, h)) / (2.0 * dr);
    let scale = k.w(0.0) / (e * h.powi(D as i32 + 1));
    prop_assert!(
        (fd - k.radial_derivative(r, h)).abs() <= 1e-7 * scale,
        "{} D={D}: dW/dr {} vs fd {fd}",
        k.name(),
        k.radial_derivative(r, h)
    );
    let rel = (k.value(r, h) * h.powi(D as i32) - k.w(r / h)).abs();
    prop_assert!(rel <= 1e-14 * k.w(0.0));
    Ok(())
}

/// Bitwise antisymmetry, direction (from i towards j: ∇ᵢW·r_ij ≤ 0) and magnitude |dW/dr|.
fn check_gradient<K: Kernel<D>, const D: usize>(
    k: &K,
    r: Vector<D>,
    h: f64,
) -> Result<(), TestCaseError> {
    let r = r * h;
    let g = k.gradient(&r, h);
    prop_assert_eq!(k.gradient(&(-r), h), -g);
    prop_assert!(g.dot(&r) <= 0.0);
    let mag = k.radial_derivative(r.norm(), h).abs();
    prop_assert!((g.norm() - mag).abs() <= 1e-14 * mag.max(f64::MIN_POSITIVE));
    prop_assert_eq!(k.gradient(&Vector::<D>::zeros(), h), Vector::<D>::zeros());
    Ok(())
}

fn vec_strategy<const D: usize>() -> impl Strategy<Value = Vector<D>> {
    // Components in [-3.5, 3.5] cover the inside and the outside of every support (≤ 3h).
    nalgebra::proptest::vector(-3.5f64..3.5, Const::<D>)
}

/// One module of property tests per (kernel, dimension): the analytic kernel and its
/// default tabulation run the same checks.
macro_rules! kernel_props {
    ($modname:ident, $kernel:expr, $d:literal) => {
        mod $modname {
            use super::*;

            proptest! {
                #![proptest_config(ProptestConfig::with_cases(24))]

                #[test]
                fn normalised(logh in -3.0f64..3.0) {
                    let h = 10f64.powf(logh);
                    check_normalisation::<_, $d>(&$kernel, h)?;
                    let t: Tabulated<_, $d> = Tabulated::new($kernel);
                    check_normalisation::<_, $d>(&t, h)?;
                }

                #[test]
                fn shape(a in 0.0f64..1.2, b in 0.0f64..1.2, beyond in 0.0f64..10.0) {
                    check_shape::<_, $d>(&$kernel, a, b, beyond)?;
                    let t: Tabulated<_, $d> = Tabulated::new($kernel);
                    check_shape::<_, $d>(&t, a, b, beyond)?;
                }

                #[test]
                fn derivatives(u in 0.0f64..1.0) {
                    check_derivatives::<_, $d>(&$kernel, u)?;
                    let t: Tabulated<_, $d> = Tabulated::new($kernel);
                    check_derivatives::<_, $d>(&t, u)?;
                }

                #[test]
                fn dimensional(u in 0.0f64..1.0, logh in -2.0f64..2.0) {
                    let h = 10f64.powf(logh);
                    check_dimensional::<_, $d>(&$kernel, u, h)?;
                    let t: Tabulated<_, $d> = Tabulated::new($kernel);
                    check_dimensional::<_, $d>(&t, u, h)?;
                }

                #[test]
                fn gradient(r in vec_strategy::<$d>(), logh in -2.0f64..2.0) {
                    let h = 10f64.powf(logh);
                    check_gradient::<_, $d>(&$kernel, r, h)?;
                    let t: Tabulated<_, $d> = Tabulated::new($kernel);
                    check_gradient::<_, $d>(&t, r, h)?;
                }
            }
        }
    };
}

kernel_props!(wendland_c2_1d, WendlandC2, 1);
kernel_props!(wendland_c2_2d, WendlandC2, 2);
kernel_props!(wendland_c2_3d, WendlandC2, 3);
kernel_props!(wendland_c4_1d, WendlandC4, 1);
kernel_props!(wendland_c4_2d, WendlandC4, 2);
kernel_props!(wendland_c4_3d, WendlandC4, 3);
kernel_props!(wendland_c6_1d, WendlandC6, 1);
kernel_props!(wendland_c6_2d, WendlandC6, 2);
kernel_props!(wendland_c6_3d, WendlandC6, 3);
kernel_props!(cubic_1d, CubicSpline, 1);
kernel_props!(cubic_2d, CubicSpline, 2);
kernel_props!(cubic_3d, CubicSpline, 3);
kernel_props!(quintic_1d, QuinticSpline, 1);
kernel_props!(quintic_2d, QuinticSpline, 2);
kernel_props!(quintic_3d, QuinticSpline, 3);

// ---- Lattice consistency ---------------------------------------------------------------------

/// On the cubic lattice x_j = Δ·k (k ∈ Z^D), V_j = Δ^D, Δ = h/nPerh, evaluated at an
/// arbitrary point x (offset `s`·Δ from a lattice site; s = 0 is a particle position):
/// returns (Σ_j V_j W(x − x_j), Σ_j V_j (x_j − x) ⊗ ∇ₓW(x − x_j)).
///
/// The continuum limits are 1 and +I: ∫ (x' − x) ⊗ ∇ₓW(x − x') dx' = +I (integrate by parts
/// in x'; ∇ₓ = −∇ₓ'). In the project's notation, with ∇W_ij = ∇ᵢW (spec §0) and
/// r_ij = x_i − x_j, this is Σ_j V_j r_ij ⊗ ∇W_ij = −I.
fn lattice_sums<K: Kernel<D>, const D: usize>(
    k: &K,
    n_per_h: f64,
    s: Vector<D>,
) -> (f64, Tensor<D>) {
    let h = 1.0;
    let dx = h / n_per_h;
    let x = s * dx;
    let kmax = (k.extent() * n_per_h).ceil() as i64 + 1;
    let side = (2 * kmax + 1) as usize;
    let mut sum_w = 0.0;
    let mut sum_m = Tensor::<D>::zeros();
    let vol = dx.powi(D as i32);
    for idx in 0..side.pow(D as u32) {
        let mut xj = Vector::<D>::zeros();
        let mut rem = idx;
        for c in 0..D {
            xj[c] = ((rem % side) as i64 - kmax) as f64 * dx;
            rem /= side;
        }
        let r_ij = x - xj;
        sum_w += vol * k.value(r_ij.norm(), h);
        sum_m += (xj - x) * k.gradient(&r_ij, h).transpose() * vol;
    }
    (sum_w, sum_m)
}

/// Worst deviation of the lattice sums from 1 and +I over a few evaluation points (the
/// lattice site, the cell centre and an irrational offset).
fn lattice_errors<K: Kernel<D>, const D: usize>(k: &K, n_per_h: f64) -> (f64, f64) {
    let mut ew = 0.0f64;
    let mut em = 0.0f64;
    for s in [0.0, 0.5, 0.2360679] {
        let mut v = Vector::<D>::zeros();
        for c in 0..D {
            v[c] = s * (1.0 + 0.3 * c as f64);
        }
        let (w, m) = lattice_sums(k, n_per_h, v);
        ew = ew.max((w - 1.0).abs());
        em = em.max((m - Tensor::<D>::identity()).abs().max());
    }
    (ew, em)
}

/// Lattice partition of unity and gradient consistency at each kernel's typical nPerh
/// (docs/kernels.md). These are discretisation errors, not round-off, so each tolerance is
/// the measured error with a factor ~2 margin (the figures are printed with --nocapture and
/// listed in docs/kernels.md); they pin down regressions in the kernels and show the order
/// of magnitude a user can expect at these resolutions.
#[test]
fn lattice_partition_of_unity_and_gradient() {
    fn check<K: Kernel<D>, const D: usize>(k: K, n_per_h: f64, tol_w: f64, tol_m: f64) {
        let (ew, em) = lattice_errors(&k, n_per_h);
        println!(
            "{:<15} D={D} nPerh={n_per_h:<5}: |ΣVW − 1| = {ew:.2e}, |ΣV (x_j−x)⊗∇W − I| = {em:.2e}",
            k.name()
        );
        assert!(ew <= tol_w, "{} D={D}: ΣVW error {ew} > {tol_w}", k.name());
        assert!(
            em <= tol_m,
            "{} D={D}: gradient moment error {em} > {tol_m}",
            k.name()
        );
        let t: Tabulated<K, D> = Tabulated::new(k.clone());
        let (tw, tm) = lattice_errors(&t, n_per_h);
        // The table changes the sums by at most its peak-relative error times the sum of
        // weights (~1e-11), so its errors equal the analytic ones to 1e-9.
        assert!((tw - ew).abs() <= 1e-9 && (tm - em).abs() <= 1e-9);
    }
    macro_rules! dims {
        ($k:expr, $n:expr, $tw:expr, $tm:expr) => {
            check::<_, 1>($k, $n, $tw, $tm);
            check::<_, 2>($k, $n, $tw, $tm);
            check::<_, 3>($k, $n, $tw, $tm);
        };
    }
    // Tolerances: ~2x the worst measured dimension (figures in docs/kernels.md).
    dims!(WendlandC2, 3.0, 1e-2, 2.5e-2);
    dims!(WendlandC4, 4.0, 1e-3, 3e-3);
    dims!(WendlandC6, 4.5, 2e-4, 7e-4);
    dims!(CubicSpline, 2.01, 2e-4, 2e-3);
    dims!(QuinticSpline, 1.33, 3.5e-4, 3.5e-3);
}

/// Convergence of the lattice sums with resolution: for smooth kernels the error falls
/// rapidly as nPerh grows (here C4 in 2-D from nPerh 2 to 4: at least tenfold).
#[test]
fn lattice_errors_fall_with_resolution() {
    let (w2, m2) = lattice_errors::<_, 2>(&WendlandC4, 2.0);
    let (w4, m4) = lattice_errors::<_, 2>(&WendlandC4, 4.0);
    assert!(w4 * 10.0 <= w2, "{w2} -> {w4}");
    assert!(m4 * 10.0 <= m2, "{m2} -> {m4}");
}
