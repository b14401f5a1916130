use crate::{Kernel, KernelError};
use std::fmt;
use std::sync::Arc;

/// Default number of samples on `[0, extent]`: 1200 intervals. 1200 is divisible by 1, 2 and
/// 3, so the knots of the B-splines (q = 1, 2) fall on nodes and every cell sees one smooth
/// polynomial piece. With it the worst-case error is below 1e-11 of the peak for every
/// kernel in this crate (see [`Tabulated`] and `docs/kernels.md`).
pub const DEFAULT_SAMPLES: usize = 1201;

/// Fewest samples [`Tabulated::with_samples`] accepts.
pub const MIN_SAMPLES: usize = 16;

/// Most samples [`Tabulated::with_samples`] accepts (2^24 + 1; 1 GiB of table).
pub const MAX_SAMPLES: usize = (1 << 24) + 1;

/// A kernel evaluated from a table: any [`Kernel<D>`] sampled at `N` equally spaced nodes on
/// `[0, extent]`, with `w` and `dw/dq` each interpolated by a cubic Hermite polynomial per
/// cell — on `w` using the exact `w'` at the nodes, on `w'` using the exact `w''`. Both
/// interpolants are O(Δq⁴) accurate and C¹ across nodes.
///
/// **Accuracy** (default [`DEFAULT_SAMPLES`]): measured over q ∈ [0, 0.99·extent] and
/// reported by [`Tabulated::error_vs_exact`]; relative to the peak (max|w|, max|w'|) the error
/// is ≤ 1e-11 for every kernel and dimension in this crate (worst: 9.0e-12, w' of Wendland
/// C4 in 2-D/3-D; the cubic spline is exact to round-off); pointwise (relative to |w(q)|
/// itself) it grows like (extent − q)⁻⁴ towards the edge of the support where w → 0, and at
/// 0.99·extent reaches 1.8e-4 (Wendland C6), 3.8e-5 (C4). Figures per kernel are in
/// `docs/kernels.md` and pinned by tests.
///
/// **Lookup.** Each cell stores the 4 + 4 polynomial coefficients in one 64-byte row, so
/// `w_dw` touches one cache line. The only data-dependent choices are the index clamp (`min`)
/// and the support cut and sign clamps, which compile to selects. Values are exactly 0 for
/// `q ≥ extent`; `w` is clamped to ≥ 0 and `dw/dq` to ≤ 0 because the Hermite cubic of the
/// last cell undershoots by ~Δq⁶ (NaN still propagates).
///
/// **Speed.** For the short polynomial kernels of this crate the analytic evaluation is 2–3×
/// faster than this lookup (Wendland C4, 3-D, `benches/kernels.rs`); tabulate kernels that are
/// expensive to evaluate.
///
/// The table depends on `D` (σ_D and, for the Wendland kernels, the polynomial), so the
/// dimension is a type parameter: `Tabulated<WendlandC4, 3>` implements `Kernel<3>`.
/// Cloning shares the table.
///
/// ```
/// use sph_kernels::{Kernel, Tabulated, WendlandC4};
/// let t: Tabulated<WendlandC4, 2> = Tabulated::with_samples(WendlandC4, 2001).unwrap();
/// let exact = <WendlandC4 as Kernel<2>>::w(&WendlandC4, 0.3);
/// assert!((t.w(0.3) - exact).abs() < 1e-12 * t.w(0.0));
/// assert_eq!(t.w(1.0), 0.0);
/// assert!(Tabulated::<WendlandC4, 2>::with_samples(WendlandC4, 3).is_err());
/// ```
#[derive(Clone)]
pub struct Tabulated<K, const D: usize> {
    kernel: K,
    extent: f64,
    inv_dq: f64,
    /// Per cell k (q ∈ [kΔ, (k+1)Δ), t = q/Δ − k): coefficients a₀..a₃ of w(t) and b₀..b₃ of
    /// w'(t), lowest power first.
    cells: Arc<[[f64; 8]]>,
}

/// Worst-case differences between a [`Tabulated`] kernel and the kernel it wraps, from
/// [`Tabulated::error_vs_exact`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TabulationError {
    /// max |w_tab − w| / max |w| over the probes.
    pub w_rel_peak: f64,
    /// max |w'_tab − w'| / max |w'| over the probes.
    pub dw_rel_peak: f64,
    /// max |w_tab − w| / |w| over the probes where w ≠ 0.
    pub w_rel_pointwise: f64,
    /// max |w'_tab − w'| / |w'| over the probes where w' ≠ 0.
    pub dw_rel_pointwise: f64,
}

/// Cubic Hermite coefficients on t ∈ [0, 1] for end values p0, p1 and end slopes (per unit t)
/// m0, m1: p(t) = p0 + m0 t + (3(p1−p0) − 2m0 − m1) t² + (2(p0−p1) + m0 + m1) t³.
fn hermite(p0: f64, p1: f64, m0: f64, m1: f64) -> [f64; 4] {
    [
        p0,
        m0,
        3.0 * (p1 - p0) - 2.0 * m0 - m1,
        2.0 * (p0 - p1) + m0 + m1,
    ]
}

#[inline(always)]
fn horner(c0: f64, c1: f64, c2: f64, c3: f64, t: f64) -> f64 {
    c0 + t * (c1 + t * (c2 + t * c3))
}

impl<K: Kernel<D>, const D: usize> Tabulated<K, D> {
    /// Tabulate `kernel` with [`DEFAULT_SAMPLES`] samples.
    pub fn new(kernel: K) -> Self {
        Self::build(kernel, DEFAULT_SAMPLES)
    }

    /// Tabulate `kernel` with `samples` equally spaced nodes on `[0, extent]` (both ends
    /// included). Errors if `samples` is outside [[`MIN_SAMPLES`], [`MAX_SAMPLES`]].
    pub fn with_samples(kernel: K, samples: usize) -> Result<Self, KernelError> {
        if !(MIN_SAMPLES..=MAX_SAMPLES).contains(&samples) {
            return Err(KernelError::OutOfRange {
                parameter: "samples",
                value: samples as f64,
                allowed: "[16, 2^24 + 1]",
            });
        }
        Ok(Self::build(kernel, samples))
    }

    fn build(kernel: K, samples: usize) -> Self {
        let extent = kernel.extent();
        let intervals = samples - 1;
        let dq = extent / intervals as f64;
        // Node k at extent·k/intervals, so the last node is exactly `extent`.
        let node = |k: usize| extent * k as f64 / intervals as f64;
        let vals: Vec<(f64, f64, f64)> = (0..samples)
            .map(|k| {
                let q = node(k);
                let (w, dw) = kernel.w_dw(q);
                (w, dw, kernel.d2w_dq2(q))
            })
            .collect();
        let cells: Arc<[[f64; 8]]> = vals
            .windows(2)
            .map(|p| {
                let ((w0, d0, s0), (w1, d1, s1)) = (p[0], p[1]);
                // Slopes per unit t are Δq times the slopes per unit q.
                let a = hermite(w0, w1, dq * d0, dq * d1);
                let b = hermite(d0, d1, dq * s0, dq * s1);
                [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
            })
            .collect();
        Self {
            kernel,
            extent,
            inv_dq: intervals as f64 / extent,
            cells,
        }
    }

    /// The wrapped kernel.
    pub fn inner(&self) -> &K {
        &self.kernel
    }

    /// Number of samples (nodes) on `[0, extent]`.
    pub fn samples(&self) -> usize {
        self.cells.len() + 1
    }

    #[inline(always)]
    fn cell(&self, q: f64) -> (&[f64; 8], f64) {
        let x = q * self.inv_dq;
        // `as usize` saturates (negative and NaN give 0); the clamp covers q·(1/Δ) rounding
        // up to the last node just below the support.
        // Clamping to `len − 1` (rather than a stored index) lets the compiler drop the
        // bounds check.
        let cells = &*self.cells;
        let i = (x as usize).min(cells.len() - 1);
        (&cells[i], x - i as f64)
    }

    /// Measure the worst-case error against the wrapped kernel at `probes` equally spaced
    /// points of q ∈ [0, 0.99·extent] (offset from the nodes by an irrational fraction so
    /// that interior points of cells are probed).
    pub fn error_vs_exact(&self, probes: usize) -> TabulationError {
        let qmax = 0.99 * self.extent;
        let mut peak_w = 0.0f64;
        let mut peak_dw = 0.0f64;
        let (mut ew, mut edw, mut pw, mut pdw) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let n = probes.max(2);
        for k in 0..n {
            let q = qmax * ((k as f64 + 0.5 * (5f64.sqrt() - 1.0)) / n as f64).min(1.0);
            let (w, dw) = self.kernel.w_dw(q);
            let (tw, tdw) = self.w_dw(q);
            peak_w = peak_w.max(w.abs());
            peak_dw = peak_dw.max(dw.abs());
            ew = ew.max((tw - w).abs());
            edw = edw.max((tdw - dw).abs());
            if w != 0.0 {
                pw = pw.max(((tw - w) / w).abs());
            }
            if dw != 0.0 {
                pdw = pdw.max(((tdw - dw) / dw).abs());
            }
        }
        TabulationError {
            w_rel_peak: ew / peak_w,
            dw_rel_peak: edw / peak_dw,
            w_rel_pointwise: pw,
            dw_rel_pointwise: pdw,
        }
    }
}

impl<K: Kernel<D>, const D: usize> fmt::Debug for Tabulated<K, D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Tabulated")
            .field("kernel", &self.kernel)
            .field("dim", &D)
            .field("samples", &self.samples())
            .finish()
    }
}

impl<K: Kernel<D>, const D: usize> Kernel<D> for Tabulated<K, D> {
    /// The wrapped kernel's name: a table stands for the kernel it samples.
    fn name(&self) -> &'static str {
        self.kernel.name()
    }
    fn extent(&self) -> f64 {
        self.extent
    }
    fn sigma(&self) -> f64 {
        self.kernel.sigma()
    }
    #[inline]
    fn w(&self, q: f64) -> f64 {
        let (c, t) = self.cell(q);
        let v = horner(c[0], c[1], c[2], c[3], t);
        // Written so that NaN reaches the result (both comparisons are false for NaN).
        if q >= self.extent || v < 0.0 { 0.0 } else { v }
    }
    #[inline]
    fn dw_dq(&self, q: f64) -> f64 {
        let (c, t) = self.cell(q);
        let d = horner(c[4], c[5], c[6], c[7], t);
        if q >= self.extent || d > 0.0 { 0.0 } else { d }
    }
    #[inline]
    fn w_dw(&self, q: f64) -> (f64, f64) {
        let (c, t) = self.cell(q);
        let v = horner(c[0], c[1], c[2], c[3], t);
        let d = horner(c[4], c[5], c[6], c[7], t);
        let out = q >= self.extent;
        (
            if out || v < 0.0 { 0.0 } else { v },
            if out || d > 0.0 { 0.0 } else { d },
        )
    }
    /// Derivative of the interpolant of w' (piecewise quadratic, continuous at nodes).
    fn d2w_dq2(&self, q: f64) -> f64 {
        let (c, t) = self.cell(q);
        let s = (c[5] + t * (2.0 * c[6] + 3.0 * t * c[7])) * self.inv_dq;
        if q >= self.extent { 0.0 } else { s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CubicSpline, QuinticSpline, WendlandC2, WendlandC4, WendlandC6};

    /// Hermite interpolation reproduces cubics exactly: a table of M4 (piecewise cubic, knots
    /// on nodes) equals the analytic kernel to round-off (1e-14 of the peak).
    #[test]
    fn cubic_spline_table_is_exact() {
        let t: Tabulated<CubicSpline, 3> = Tabulated::with_samples(CubicSpline, 41).unwrap();
        let e = t.error_vs_exact(10_000);
        assert!(e.w_rel_peak < 1e-14, "{e:?}");
        assert!(e.dw_rel_peak < 1e-14, "{e:?}");
    }

    /// Error scales as Δq⁴: doubling the samples cuts it by ~16 (accept 12–20, the asymptotic
    /// ratio with some pre-asymptotic slack).
    #[test]
    fn error_converges_at_fourth_order() {
        let e1 = Tabulated::<WendlandC4, 3>::with_samples(WendlandC4, 101)
            .unwrap()
            .error_vs_exact(20_000);
        let e2 = Tabulated::<WendlandC4, 3>::with_samples(WendlandC4, 201)
            .unwrap()
            .error_vs_exact(20_000);
        let rw = e1.w_rel_peak / e2.w_rel_peak;
        let rd = e1.dw_rel_peak / e2.dw_rel_peak;
        assert!((12.0..20.0).contains(&rw), "w ratio {rw}");
        assert!((12.0..20.0).contains(&rd), "dw ratio {rd}");
    }

    /// The documented worst-case errors of the default table (docs/kernels.md): peak-relative
    /// ≤ 2e-11 for w and w' (measured ≤ 9e-12), pointwise ≤ 3e-4 up to 0.99·extent (measured
    /// ≤ 1.8e-4, Wendland C6), all kernels, D = 1, 2, 3. Bounds are the measured worst case
    /// with a ~2x margin, so a change to the table layout that loses accuracy fails.
    #[test]
    fn default_table_error_bounds() {
        fn check<K: Kernel<D>, const D: usize>(k: K) {
            let t: Tabulated<K, D> = Tabulated::new(k);
            let e = t.error_vs_exact(100_000);
            println!(
                "{} D={D}: w/peak {:.2e}  w'/peak {:.2e}  w pointwise {:.2e}  w' pointwise {:.2e}",
                t.name(),
                e.w_rel_peak,
                e.dw_rel_peak,
                e.w_rel_pointwise,
                e.dw_rel_pointwise
            );
            assert!(e.w_rel_peak <= 2e-11, "{} D={D} {e:?}", t.name());
            assert!(e.dw_rel_peak <= 2e-11, "{} D={D} {e:?}", t.name());
            assert!(e.w_rel_pointwise <= 3e-4, "{} D={D} {e:?}", t.name());
            assert!(e.dw_rel_pointwise <= 3e-4, "{} D={D} {e:?}", t.name());
        }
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

    #[test]
    fn support_cut_and_nan() {
        let t: Tabulated<WendlandC4, 3> = Tabulated::new(WendlandC4);
        for q in [1.0, 1.0 + 1e-12, 2.0, 1e300, f64::INFINITY] {
            assert_eq!(t.w_dw(q), (0.0, 0.0));
            assert_eq!(t.w(q), 0.0);
            assert_eq!(t.dw_dq(q), 0.0);
            assert_eq!(t.d2w_dq2(q), 0.0);
        }
        // Just below the support: tiny, non-negative, non-positive slope.
        let q = 1.0 - 1e-15;
        assert!(t.w(q) >= 0.0 && t.w(q) < 1e-20);
        assert!(t.dw_dq(q) <= 0.0);
        assert!(t.w(f64::NAN).is_nan());
        assert!(t.dw_dq(f64::NAN).is_nan());
    }

    #[test]
    fn rejects_bad_sample_counts() {
        for n in [0, 1, 2, MIN_SAMPLES - 1, MAX_SAMPLES + 1] {
            let e = Tabulated::<WendlandC2, 1>::with_samples(WendlandC2, n).unwrap_err();
            assert!(e.to_string().contains("samples"), "{e}");
        }
        let t = Tabulated::<WendlandC6, 2>::with_samples(WendlandC6, MIN_SAMPLES).unwrap();
        assert_eq!(t.samples(), MIN_SAMPLES);
        assert!(format!("{t:?}").contains("WendlandC6"));
        let t = Tabulated::<QuinticSpline, 2>::new(QuinticSpline);
        assert_eq!(t.samples(), DEFAULT_SAMPLES);
        assert_eq!(t.inner(), &QuinticSpline);
    }
}
