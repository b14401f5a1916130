//! The analytic kernels. Each is a zero-sized struct implementing `Kernel<1>`, `Kernel<2>` and
//! `Kernel<3>`; the shape `f(q)` and its first two derivatives are written out by hand from the
//! references below and multiplied by σ_D. Every σ_D is checked by the normalisation property
//! test (numerical quadrature, rel 1e-6) and every derivative by a finite difference.
//!
//! Wendland kernels (Wendland 1995; normalisations of Dehnen & Aly 2012, Table 1, with
//! H = h, i.e. extent 1): in 1-D the ψ_{2,k} functions, in 2-D and 3-D the ψ_{3,k} functions.
//! B-splines: Monaghan & Lattanzio 1985 (M4) and Price 2012 eq. (7)–(9) (M6), already in the
//! textbook h (support 2h and 3h), which is also Spheral's, so no rescaling is needed.

use crate::Kernel;
use std::f64::consts::PI;

/// Wendland C2 kernel, extent 1 (h is the support radius).
///
/// 1-D: w = (5/4)(1−q)³(1+3q); 2-D/3-D: w = σ_D (1−q)⁴(1+4q), σ₂ = 7/π, σ₃ = 21/(2π).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WendlandC2;

/// Wendland C4 kernel, extent 1 — the paper's "fourth order Wendland" kernel and the project
/// default (spec §5.1).
///
/// 1-D: w = (3/2)(1−q)⁵(1+5q+8q²); 2-D/3-D: w = σ_D (1−q)⁶(1+6q+35q²/3), σ₂ = 9/π,
/// σ₃ = 495/(32π).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WendlandC4;

/// Wendland C6 kernel, extent 1.
///
/// 1-D: w = (55/32)(1−q)⁷(1+7q+19q²+21q³); 2-D/3-D: w = σ_D (1−q)⁸(1+8q+25q²+32q³),
/// σ₂ = 78/(7π), σ₃ = 1365/(64π).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WendlandC6;

/// Cubic B-spline M4, extent 2 (Monaghan & Lattanzio 1985; Spheral's `BSplineKernel`).
///
/// w = σ_D [¼(2−q)³ − (1−q)³] for q < 1, σ_D ¼(2−q)³ for 1 ≤ q < 2;
/// σ₁ = 2/3, σ₂ = 10/(7π), σ₃ = 1/π (so w(0) = σ_D).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CubicSpline;

/// Quintic B-spline M6, extent 3 (Price 2012; Spheral's `NBSplineKernel(5)`).
///
/// w = σ_D [(3−q)⁵₊ − 6(2−q)⁵₊ + 15(1−q)⁵₊], σ₁ = 1/120, σ₂ = 7/(478π), σ₃ = 1/(120π)
/// (so w(0) = 66 σ_D).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QuinticSpline;

/// Implements `Kernel<$d>` for `$ty` from the un-normalised shape `f`, `f'`, `f''`, each valid
/// for `0 ≤ q < extent`. The compact-support cut is a comparison written so that NaN falls
/// through to the formula (and stays NaN).
macro_rules! impl_kernel {
    ($ty:ty, $d:literal, $name:literal, $extent:expr, $sigma:expr,
     f = |$q0:ident| $f:expr, df = |$q1:ident| $df:expr, d2f = |$q2:ident| $d2f:expr) => {
        impl Kernel<$d> for $ty {
            fn name(&self) -> &'static str {
                $name
            }
            fn extent(&self) -> f64 {
                $extent
            }
            fn sigma(&self) -> f64 {
                $sigma
            }
            #[inline]
            fn w(&self, $q0: f64) -> f64 {
                if $q0 >= $extent { 0.0 } else { $sigma * $f }
            }
            #[inline]
            fn dw_dq(&self, $q1: f64) -> f64 {
                if $q1 >= $extent { 0.0 } else { $sigma * $df }
            }
            #[inline]
            fn d2w_dq2(&self, $q2: f64) -> f64 {
                if $q2 >= $extent { 0.0 } else { $sigma * $d2f }
            }
            /// Both with one support test, the same expressions as `w` and `dw_dq` (so the
            /// same bits); inlined into a pair loop, the compiler shares their common powers
            /// of (1 − q).
            #[inline(always)]
            fn w_dw(&self, q: f64) -> (f64, f64) {
                if q >= $extent {
                    (0.0, 0.0)
                } else {
                    #[allow(unused_variables)]
                    let $q0 = q;
                    let $q1 = q;
                    ($sigma * $f, $sigma * $df)
                }
            }
        }
    };
}

#[inline]
fn pow3(x: f64) -> f64 {
    x * x * x
}
#[inline]
fn pow4(x: f64) -> f64 {
    let x2 = x * x;
    x2 * x2
}

// ---- Wendland C2 -------------------------------------------------------------------------
// 1-D: f = (1−q)³(1+3q), f' = −12q(1−q)², f'' = −12(1−q)(1−3q).
impl_kernel!(
    WendlandC2,
    1,
    "wendland-c2",
    1.0,
    5.0 / 4.0,
    f = |q| pow3(1.0 - q) * (1.0 + 3.0 * q),
    df = |q| -12.0 * q * (1.0 - q) * (1.0 - q),
    d2f = |q| -12.0 * (1.0 - q) * (1.0 - 3.0 * q)
);
// 2-D/3-D: f = (1−q)⁴(1+4q), f' = −20q(1−q)³, f'' = −20(1−q)²(1−4q).
impl_kernel!(
    WendlandC2,
    2,
    "wendland-c2",
    1.0,
    7.0 / PI,
    f = |q| pow4(1.0 - q) * (1.0 + 4.0 * q),
    df = |q| -20.0 * q * pow3(1.0 - q),
    d2f = |q| -20.0 * (1.0 - q) * (1.0 - q) * (1.0 - 4.0 * q)
);
impl_kernel!(
    WendlandC2,
    3,
    "wendland-c2",
    1.0,
    21.0 / (2.0 * PI),
    f = |q| pow4(1.0 - q) * (1.0 + 4.0 * q),
    df = |q| -20.0 * q * pow3(1.0 - q),
    d2f = |q| -20.0 * (1.0 - q) * (1.0 - q) * (1.0 - 4.0 * q)
);

// ---- Wendland C4 (spec §5.1) ---------------------------------------------------------------
// 1-D: f = (1−q)⁵(1+5q+8q²), f' = −14q(1+4q)(1−q)⁴, f'' = −14(1−q)³(1+3q−24q²).
impl_kernel!(
    WendlandC4,
    1,
    "wendland-c4",
    1.0,
    3.0 / 2.0,
    f = |q| pow4(1.0 - q) * (1.0 - q) * (1.0 + q * (5.0 + 8.0 * q)),
    df = |q| -14.0 * q * (1.0 + 4.0 * q) * pow4(1.0 - q),
    d2f = |q| -14.0 * pow3(1.0 - q) * (1.0 + q * (3.0 - 24.0 * q))
);
// 2-D/3-D: f = (1−q)⁶(1+6q+35q²/3), f' = −(56/3)q(1+5q)(1−q)⁵,
// f'' = −(56/3)(1−q)⁴(1+4q−35q²).
impl_kernel!(
    WendlandC4,
    2,
    "wendland-c4",
    1.0,
    9.0 / PI,
    f = |q| pow3((1.0 - q) * (1.0 - q)) * (1.0 + q * (6.0 + 35.0 / 3.0 * q)),
    df = |q| -56.0 / 3.0 * q * (1.0 + 5.0 * q) * pow4(1.0 - q) * (1.0 - q),
    d2f = |q| -56.0 / 3.0 * pow4(1.0 - q) * (1.0 + q * (4.0 - 35.0 * q))
);
impl_kernel!(
    WendlandC4,
    3,
    "wendland-c4",
    1.0,
    495.0 / (32.0 * PI),
    f = |q| pow3((1.0 - q) * (1.0 - q)) * (1.0 + q * (6.0 + 35.0 / 3.0 * q)),
    df = |q| -56.0 / 3.0 * q * (1.0 + 5.0 * q) * pow4(1.0 - q) * (1.0 - q),
    d2f = |q| -56.0 / 3.0 * pow4(1.0 - q) * (1.0 + q * (4.0 - 35.0 * q))
);

// ---- Wendland C6 -------------------------------------------------------------------------
// 1-D: f = (1−q)⁷(1+7q+19q²+21q³), f' = −6q(1−q)⁶(3+18q+35q²),
// f'' = −6(1−q)⁵(3+15q−39q²−315q³).
impl_kernel!(
    WendlandC6,
    1,
    "wendland-c6",
    1.0,
    55.0 / 32.0,
    f = |q| pow3((1.0 - q) * (1.0 - q)) * (1.0 - q) * (1.0 + q * (7.0 + q * (19.0 + 21.0 * q))),
    df = |q| -6.0 * q * pow3((1.0 - q) * (1.0 - q)) * (3.0 + q * (18.0 + 35.0 * q)),
    d2f = |q| -6.0 * pow4(1.0 - q) * (1.0 - q) * (3.0 + q * (15.0 - q * (39.0 + 315.0 * q)))
);
// 2-D/3-D: f = (1−q)⁸(1+8q+25q²+32q³), f' = −22q(1−q)⁷(1+7q+16q²),
// f'' = −22(1−q)⁶(1+6q−15q²−160q³).
impl_kernel!(
    WendlandC6,
    2,
    "wendland-c6",
    1.0,
    78.0 / (7.0 * PI),
    f = |q| pow4((1.0 - q) * (1.0 - q)) * (1.0 + q * (8.0 + q * (25.0 + 32.0 * q))),
    df = |q| -22.0 * q * pow3((1.0 - q) * (1.0 - q)) * (1.0 - q) * (1.0 + q * (7.0 + 16.0 * q)),
    d2f = |q| -22.0 * pow3((1.0 - q) * (1.0 - q)) * (1.0 + q * (6.0 - q * (15.0 + 160.0 * q)))
);
impl_kernel!(
    WendlandC6,
    3,
    "wendland-c6",
    1.0,
    1365.0 / (64.0 * PI),
    f = |q| pow4((1.0 - q) * (1.0 - q)) * (1.0 + q * (8.0 + q * (25.0 + 32.0 * q))),
    df = |q| -22.0 * q * pow3((1.0 - q) * (1.0 - q)) * (1.0 - q) * (1.0 + q * (7.0 + 16.0 * q)),
    d2f = |q| -22.0 * pow3((1.0 - q) * (1.0 - q)) * (1.0 + q * (6.0 - q * (15.0 + 160.0 * q)))
);

// ---- Cubic B-spline M4 ---------------------------------------------------------------------
// f = ¼(2−q)³ − (1−q)³ on [0,1) (= 1 − 3q²/2 + 3q³/4), ¼(2−q)³ on [1,2).
#[inline]
fn m4(q: f64) -> f64 {
    let a = 2.0 - q;
    let b = (1.0 - q).max(0.0);
    0.25 * pow3(a) - pow3(b)
}
#[inline]
fn m4_d(q: f64) -> f64 {
    let a = 2.0 - q;
    let b = (1.0 - q).max(0.0);
    -0.75 * a * a + 3.0 * b * b
}
#[inline]
fn m4_d2(q: f64) -> f64 {
    let a = 2.0 - q;
    let b = (1.0 - q).max(0.0);
    1.5 * a - 6.0 * b
}
impl_kernel!(
    CubicSpline,
    1,
    "cubic-spline",
    2.0,
    2.0 / 3.0,
    f = |q| m4(q),
    df = |q| m4_d(q),
    d2f = |q| m4_d2(q)
);
impl_kernel!(
    CubicSpline,
    2,
    "cubic-spline",
    2.0,
    10.0 / (7.0 * PI),
    f = |q| m4(q),
    df = |q| m4_d(q),
    d2f = |q| m4_d2(q)
);
impl_kernel!(
    CubicSpline,
    3,
    "cubic-spline",
    2.0,
    1.0 / PI,
    f = |q| m4(q),
    df = |q| m4_d(q),
    d2f = |q| m4_d2(q)
);

// ---- Quintic B-spline M6 -------------------------------------------------------------------
// f = (3−q)⁵₊ − 6(2−q)⁵₊ + 15(1−q)⁵₊. The truncated powers are formed with max(0, ·) so the
// three pieces need no branches; q < 3 is guaranteed by the support cut.
#[inline]
fn m6(q: f64) -> f64 {
    let a = 3.0 - q;
    let b = (2.0 - q).max(0.0);
    let c = (1.0 - q).max(0.0);
    pow4(a) * a - 6.0 * pow4(b) * b + 15.0 * pow4(c) * c
}
#[inline]
fn m6_d(q: f64) -> f64 {
    let a = 3.0 - q;
    let b = (2.0 - q).max(0.0);
    let c = (1.0 - q).max(0.0);
    -5.0 * pow4(a) + 30.0 * pow4(b) - 75.0 * pow4(c)
}
#[inline]
fn m6_d2(q: f64) -> f64 {
    let a = 3.0 - q;
    let b = (2.0 - q).max(0.0);
    let c = (1.0 - q).max(0.0);
    20.0 * pow3(a) - 120.0 * pow3(b) + 300.0 * pow3(c)
}
impl_kernel!(
    QuinticSpline,
    1,
    "quintic-spline",
    3.0,
    1.0 / 120.0,
    f = |q| m6(q),
    df = |q| m6_d(q),
    d2f = |q| m6_d2(q)
);
impl_kernel!(
    QuinticSpline,
    2,
    "quintic-spline",
    3.0,
    7.0 / (478.0 * PI),
    f = |q| m6(q),
    df = |q| m6_d(q),
    d2f = |q| m6_d2(q)
);
impl_kernel!(
    QuinticSpline,
    3,
    "quintic-spline",
    3.0,
    1.0 / (120.0 * PI),
    f = |q| m6(q),
    df = |q| m6_d(q),
    d2f = |q| m6_d2(q)
);

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1-D and 3-D Wendland C4 formulas of spec §5.1, typed in independently, agree with
    /// the implementation to round-off (1e-14 relative: a few operations' worth of rounding).
    #[test]
    fn wendland_c4_matches_spec_5_1() {
        for i in 0..100 {
            let q = i as f64 / 100.0;
            let w1 = 1.5 * (1.0 - q).powi(5) * (1.0 + 5.0 * q + 8.0 * q * q);
            let dw1 = -1.5 * 14.0 * q * (1.0 + 4.0 * q) * (1.0 - q).powi(4);
            let s3 = 495.0 / (32.0 * PI);
            let w3 = s3 * (1.0 - q).powi(6) * (1.0 + 6.0 * q + 35.0 * q * q / 3.0);
            let dw3 = -s3 * 56.0 / 3.0 * q * (1.0 + 5.0 * q) * (1.0 - q).powi(5);
            let k = WendlandC4;
            let tol = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1e-300);
            assert!(tol(Kernel::<1>::w(&k, q), w1), "q={q}");
            assert!(tol(Kernel::<1>::dw_dq(&k, q), dw1), "q={q}");
            assert!(tol(Kernel::<3>::w(&k, q), w3), "q={q}");
            assert!(tol(Kernel::<3>::dw_dq(&k, q), dw3), "q={q}");
        }
    }

    /// The fused `w_dw` of every analytic kernel returns bitwise `(w, dw_dq)` on and off the
    /// support (pair loops use it, tests and tables use the separate calls), NaN included.
    #[test]
    fn fused_w_dw_equals_the_separate_calls_bitwise() {
        fn check<const D: usize, K: Kernel<D>>(k: K) {
            let e = k.extent();
            for n in 0..=1000 {
                let q = 1.1 * e * n as f64 / 1000.0;
                let (w, dw) = k.w_dw(q);
                assert_eq!(w.to_bits(), k.w(q).to_bits(), "{} D={D} q={q}", k.name());
                assert_eq!(
                    dw.to_bits(),
                    k.dw_dq(q).to_bits(),
                    "{} D={D} q={q}",
                    k.name()
                );
            }
            let (w, dw) = k.w_dw(f64::NAN);
            assert!(
                w.is_nan() && dw.is_nan(),
                "{} D={D}: NaN in, NaN out",
                k.name()
            );
        }
        macro_rules! all {
            ($($k:expr),*) => {$(
                check::<1, _>($k);
                check::<2, _>($k);
                check::<3, _>($k);
            )*};
        }
        all!(
            WendlandC2,
            WendlandC4,
            WendlandC6,
            CubicSpline,
            QuinticSpline
        );
    }

    /// The spec §5.1 inflection points (w'' = 0): 0.275978 in 1-D, 0.235571 in 2-D/3-D, to the
    /// six digits quoted there.
    #[test]
    fn wendland_c4_inflection_points() {
        // Roots of 1 + 3q − 24q² and 1 + 4q − 35q² on (0, 1).
        let r1 = (3.0 + (9.0f64 + 96.0).sqrt()) / 48.0;
        let r3 = (4.0 + (16.0f64 + 140.0).sqrt()) / 70.0;
        assert!((r1 - 0.275978).abs() < 5e-7, "{r1}");
        assert!((r3 - 0.235571).abs() < 5e-7, "{r3}");
        assert!(Kernel::<1>::d2w_dq2(&WendlandC4, r1).abs() < 1e-12);
        assert!(Kernel::<3>::d2w_dq2(&WendlandC4, r3).abs() < 1e-12);
        assert!(Kernel::<1>::d2w_dq2(&WendlandC4, r1 - 1e-3) < 0.0);
        assert!(Kernel::<1>::d2w_dq2(&WendlandC4, r1 + 1e-3) > 0.0);
    }

    /// The textbook forms of the splines: M4 = 1 − 3q²/2 + 3q³/4 on [0,1) and M6(0) = 66.
    #[test]
    fn spline_textbook_forms() {
        for i in 0..50 {
            let q = i as f64 / 50.0;
            let m = 1.0 - 1.5 * q * q + 0.75 * q * q * q;
            assert!((m4(q) - m).abs() < 1e-15);
        }
        assert_eq!(m6(0.0), 66.0);
        assert_eq!(m4(1.0), 0.25);
    }
}
