//! The ideal-lattice W-sum of the IdealH smoothing-length update (spec §5.3).
//!
//! The update measures, per particle, the zeroth moment Z_i = (Σ_j |w'(q_ij)|)^{1/D} over its
//! neighbours and converts it into an "effective nPerh" by inverting the same sum taken on an
//! ideal lattice of spacing Δ = h/n, approximated by shells: the shell at distance kΔ holds
//! S_D k^{D−1} neighbours (2, 2πk, 4πk² for D = 1, 2, 3; S_D = `Dim::<D>::UNIT_SPHERE`), so
//!
//! Wsum(n) = (Σ_{k ≥ 1, k/n < extent} S_D k^{D−1} |w'(k/n)|)^{1/D}.

use crate::{Kernel, KernelError};
use sph_core::{Dim, Dimension};

/// Upper end of the nPerh search range of [`lattice_n_per_h`] (spec §5.3).
pub const N_PER_H_MAX: f64 = 64.0;

/// The nPerh range `[max(0.25, 1.1/extent), 64]` over which [`lattice_n_per_h`] searches
/// (spec §5.3).
pub fn n_per_h_search_range(extent: f64) -> (f64, f64) {
    ((1.1 / extent).max(0.25), N_PER_H_MAX)
}

fn d_root<const D: usize>(s: f64) -> f64 {
    match D {
        1 => s,
        2 => s.sqrt(),
        3 => s.cbrt(),
        _ => s.powf(1.0 / D as f64),
    }
}

/// Wsum(n) for `n_per_h` = n = h/Δ on an ideal lattice (spec §5.3). `n_per_h` must be finite
/// and in (0, 1e4] (beyond that the sum has more than 10⁴·extent shells and is no longer a
/// sensible lookup).
///
/// ```
/// use sph_kernels::{lattice_n_per_h, lattice_w_sum, WendlandC4};
/// let w = lattice_w_sum::<_, 2>(&WendlandC4, 4.0).unwrap();
/// let n = lattice_n_per_h::<_, 2>(&WendlandC4, w).unwrap();
/// assert!((n - 4.0).abs() < 1e-9);
/// assert!(lattice_w_sum::<_, 2>(&WendlandC4, -1.0).is_err());
/// ```
pub fn lattice_w_sum<K: Kernel<D>, const D: usize>(
    kernel: &K,
    n_per_h: f64,
) -> Result<f64, KernelError>
where
    Dim<D>: Dimension<D>,
{
    if !(n_per_h > 0.0 && n_per_h <= 1e4) {
        return Err(KernelError::OutOfRange {
            parameter: "n_per_h",
            value: n_per_h,
            allowed: "(0, 1e4]",
        });
    }
    Ok(w_sum_unchecked(kernel, n_per_h))
}

fn w_sum_unchecked<K: Kernel<D>, const D: usize>(kernel: &K, n: f64) -> f64
where
    Dim<D>: Dimension<D>,
{
    let extent = kernel.extent();
    let mut sum = 0.0;
    let mut k = 1usize;
    loop {
        let q = k as f64 / n;
        if q >= extent {
            break;
        }
        let kf = k as f64;
        sum += Dim::<D>::UNIT_SPHERE * kf.powi(D as i32 - 1) * kernel.dw_dq(q).abs();
        k += 1;
    }
    d_root::<D>(sum)
}

/// Inverse of [`lattice_w_sum`] by bisection over [`n_per_h_search_range`]: the effective
/// nPerh whose ideal-lattice sum equals `w_sum`. Values below Wsum(n_min) or above
/// Wsum(64) give the end of the range (as the reference code's lookup does: too few or too
/// many neighbours pin nPerh to the bound). `w_sum` must be finite and ≥ 0.
///
/// Wsum is continuous in n (w' vanishes at the support edge, so shells enter at zero) and
/// increasing over the search range for the kernels of this crate (tested on a fine grid), so
/// the bisection converges to the unique root; it stops when the bracket is below 1e-12·n.
pub fn lattice_n_per_h<K: Kernel<D>, const D: usize>(
    kernel: &K,
    w_sum: f64,
) -> Result<f64, KernelError>
where
    Dim<D>: Dimension<D>,
{
    if !(w_sum >= 0.0 && w_sum.is_finite()) {
        return Err(KernelError::OutOfRange {
            parameter: "w_sum",
            value: w_sum,
            allowed: "[0, +inf)",
        });
    }
    let (mut lo, mut hi) = n_per_h_search_range(kernel.extent());
    if w_sum <= w_sum_unchecked(kernel, lo) {
        return Ok(lo);
    }
    if w_sum >= w_sum_unchecked(kernel, hi) {
        return Ok(hi);
    }
    // 64 halvings of a bracket of width < 64 reach below 1e-12 relative well before the cap.
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if w_sum_unchecked(kernel, mid) < w_sum {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CubicSpline, QuinticSpline, WendlandC2, WendlandC4, WendlandC6};

    /// Wsum is strictly increasing on a grid of 2000 points over the search range, and the
    /// inverse round-trips to 1e-9 relative (bisection stops at 1e-12; the slack covers the
    /// flat slope of Wsum near the lower end of the range).
    fn check<K: Kernel<D>, const D: usize>(k: K)
    where
        Dim<D>: Dimension<D>,
    {
        let (lo, hi) = n_per_h_search_range(k.extent());
        let mut prev = lattice_w_sum::<K, D>(&k, lo).unwrap();
        for i in 1..=2000 {
            let n = lo + (hi - lo) * i as f64 / 2000.0;
            let w = lattice_w_sum::<K, D>(&k, n).unwrap();
            assert!(w > prev, "{} D={D}: Wsum not increasing at n={n}", k.name());
            prev = w;
            if i % 37 == 0 {
                let back = lattice_n_per_h::<K, D>(&k, w).unwrap();
                assert!(
                    (back - n).abs() <= 1e-9 * n,
                    "{} D={D}: {n} -> {w} -> {back}",
                    k.name()
                );
            }
        }
        // Out-of-range sums pin to the ends; bad input is an error.
        assert_eq!(lattice_n_per_h::<K, D>(&k, 0.0).unwrap(), lo);
        assert_eq!(lattice_n_per_h::<K, D>(&k, 1e30).unwrap(), hi);
        assert!(lattice_n_per_h::<K, D>(&k, f64::NAN).is_err());
        assert!(lattice_n_per_h::<K, D>(&k, -1.0).is_err());
        assert!(lattice_w_sum::<K, D>(&k, 0.0).is_err());
        assert!(lattice_w_sum::<K, D>(&k, f64::INFINITY).is_err());
    }

    #[test]
    fn monotone_and_round_trips() {
        macro_rules! all {
            ($($k:expr),*) => { $( check::<_, 1>($k); check::<_, 2>($k); check::<_, 3>($k); )* };
        }
        all!(
            WendlandC2,
            WendlandC4,
            WendlandC6,
            CubicSpline,
            QuinticSpline
        );
    }

    /// For large n the 1-D shell sum is a Riemann sum of f = |w'| = −w' (both sides of the
    /// particle). Euler–Maclaurin with f(0) = f(1) = 0 and all derivatives of f vanishing at
    /// q = 1 (w' ∝ (1−q)⁴ for Wendland C4) gives
    /// Σ_{k≥1} f(k/n) = n w(0) − f'(0)/(12 n) + f'''(0)/(720 n³) − …, with, from the expansion
    /// w = (3/2)(1 − 7q² + 35q⁴ − 56q⁵ + …): w(0) = 3/2, f'(0) = −w''(0) = 21,
    /// f'''(0) = −w''''(0) = −1260. The next term, 2·f⁽⁵⁾(0)/(30240 n⁵) ≈ 2.3e-9 at n = 64, sets
    /// the 1e-8 tolerance.
    #[test]
    fn one_d_riemann_limit() {
        let k = WendlandC4;
        let n: f64 = 64.0;
        let w = lattice_w_sum::<_, 1>(&k, n).unwrap();
        let expected = 2.0 * (n * 1.5 - 21.0 / (12.0 * n) - 1260.0 / (720.0 * n.powi(3)));
        assert!((w - expected).abs() < 1e-8, "{w} vs {expected}");
    }
}
