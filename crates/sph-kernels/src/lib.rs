//! # sph-kernels
//!
//! Smoothing kernels for fsisph: the [`Kernel`] trait, the analytic kernels
//! [`WendlandC2`], [`WendlandC4`] (the paper's kernel and the project default), [`WendlandC6`],
//! [`CubicSpline`] (M4) and [`QuinticSpline`] (M6), a [`Tabulated`] kernel that wraps any
//! kernel (for kernels that are costly to evaluate: for the polynomial kernels shipped here
//! the analytic form is 2–3× faster, see `docs/kernels.md`, "Performance"), a [`KernelKind`]
//! enum so a scene file can name a kernel (it also implements [`Kernel`] by run-time
//! dispatch to the analytic kernels), and the ideal-lattice W-sum used by the smoothing-length update ([`lattice_w_sum`],
//! [`lattice_n_per_h`], spec §5.3).
//!
//! ## Smoothing-length convention
//!
//! **We use the reference code's (Spheral's) convention** (spec §5.1, §5.2): a kernel is
//! `W(r, h) = w(r/h) / h^D`, with `w` the normalised dimensionless kernel of `q = r/h`, and
//! its support radius is `R = extent · h`:
//!
//! | kernel | extent | σ₁ | σ₂ | σ₃ | typical nPerh = h/Δx |
//! |---|---|---|---|---|---|
//! | Wendland C2 | 1 | 5/4 | 7/π | 21/(2π) | 2.75 – 3 |
//! | Wendland C4 (default) | 1 | 3/2 | 9/π | 495/(32π) | 4 (4.01 in Spheral's KH script) |
//! | Wendland C6 | 1 | 55/32 | 78/(7π) | 1365/(64π) | ≈ 4.5 – 5 (no Spheral script) |
//! | cubic B-spline (M4) | 2 | 2/3 | 10/(7π) | 1/π | 2.01 (Spheral's default) |
//! | quintic B-spline (M6) | 3 | 1/120 | 7/(478π) | 1/(120π) | ≈ 1.5 (support 3h) |
//!
//! So for the Wendland kernels h *is* the support radius, exactly as in Spheral and as
//! Dehnen & Aly's H. The paper's numbers (nPerh ≈ 4 with Wendland C4, artificial viscosity
//! α = 0.25, β = 0.5, both stated in Spheral's h) mean the same thing here: **the conversion
//! to Spheral is the identity** for every kernel in this crate (Spheral's `BSplineKernel` has
//! extent 2 and its `NBSpline(5)` extent 3, as here). Conversions to other conventions:
//!
//! * Monaghan/Price "h" with the Wendland kernels written on q ∈ [0, 2]:
//!   `h_ours = 2 h_monaghan`; textbook viscosity coefficients then map as
//!   α_textbook = 2 α_ours, β_textbook = 4 β_ours (spec §2.3).
//! * Dehnen & Aly's H (the support radius): `H = extent · h_ours` (= h_ours for Wendland).
//! * The cubic spline's textbook h (Monaghan & Lattanzio 1985, support 2h): identical.
//!
//! σ_D is available as [`Kernel::sigma`]; the table above is also in `docs/kernels.md`.
//!
//! ## Gradient convention
//!
//! [`Kernel::gradient`] is ∇ᵢW(|r_ij|, h) for r_ij = r_i − r_j, the gradient **with respect
//! to r_i** (spec §0). Because w' ≤ 0 it points from i towards j. It is formed as
//! `r_ij · f(|r_ij|)`, so `gradient(−r) == −gradient(r)` bit for bit, which is what makes pair
//! forces conserve momentum to round-off.
//!
//! ## Example
//!
//! ```
//! use sph_core::Vector;
//! use sph_kernels::{Kernel, KernelKind, Tabulated, WendlandC4};
//!
//! let k = WendlandC4;
//! // The analytic kernels implement Kernel<1>, <2> and <3>; name the dimension where the
//! // compiler cannot infer it (a Vector<D> argument or a generic context fixes it).
//! // h is the support radius for Wendland kernels (Spheral's convention).
//! assert_eq!(Kernel::<3>::support_radius(&k, 0.5), 0.5);
//! // Exactly zero at and beyond the support.
//! assert_eq!(Kernel::<3>::value(&k, 0.5, 0.5), 0.0);
//! // The central value in 3-D is σ₃ / h³ = 495/(32π) / h³.
//! let w0 = Kernel::<3>::value(&k, 0.0, 0.5);
//! assert!((w0 - 495.0 / (32.0 * std::f64::consts::PI) / 0.125).abs() < 1e-12);
//!
//! // Gradient with respect to r_i, pointing from i towards j; bitwise antisymmetric.
//! let r_ij = Vector::<3>::new(0.1, -0.2, 0.05);
//! let g = k.gradient(&r_ij, 0.5);
//! assert!(g.dot(&r_ij) < 0.0);
//! assert_eq!(k.gradient(&(-r_ij), 0.5), -g);
//!
//! // A tabulated copy agrees with the analytic kernel to ~1e-12 of its peak.
//! let t: Tabulated<WendlandC4, 3> = Tabulated::new(k);
//! assert!((t.value(0.2, 0.5) - Kernel::<3>::value(&k, 0.2, 0.5)).abs() < 1e-10 * w0);
//!
//! // Scene files name kernels in kebab-case; Wendland C4 is the default.
//! let kind: KernelKind = "quintic-spline".parse().unwrap();
//! assert_eq!(kind.extent(), 3.0);
//! assert_eq!(KernelKind::default(), KernelKind::WendlandC4);
//! ```

mod analytic;
mod dynamic;
mod error;
mod kind;
mod lattice;
mod tabulated;

pub use analytic::{CubicSpline, QuinticSpline, WendlandC2, WendlandC4, WendlandC6};
pub use error::KernelError;
pub use kind::KernelKind;
pub use lattice::{N_PER_H_MAX, lattice_n_per_h, lattice_w_sum, n_per_h_search_range};
pub use tabulated::{DEFAULT_SAMPLES, MAX_SAMPLES, MIN_SAMPLES, Tabulated, TabulationError};

use sph_core::Vector;

/// A radially symmetric SPH smoothing kernel in `D` dimensions.
///
/// An implementation supplies the normalised dimensionless kernel `w(q)`, `q = r/h`, and its
/// derivative; the dimensional forms `W(r, h) = w(r/h)/h^D`, `dW/dr` and `∇ᵢW` are provided.
/// Contract (checked by this crate's property tests for every kernel it ships):
///
/// * `∫ W(|x|, h) d^D x = 1` (the normalisation σ_D is folded into `w`);
/// * `w ≥ 0`, `w` non-increasing, `dw_dq ≤ 0`, and both exactly `0.0` for `q ≥ extent`;
/// * `dw_dq` is the derivative of `w`; `d2w_dq2` that of `dw_dq`;
/// * `q` is non-negative; NaN input gives NaN output (never a silent number).
///
/// ```
/// use sph_core::Vector;
/// use sph_kernels::{CubicSpline, Kernel};
///
/// // The cubic B-spline has support 2h and σ₂ = 10/(7π) (Monaghan & Lattanzio 1985).
/// let k = CubicSpline;
/// assert_eq!(Kernel::<2>::extent(&k), 2.0);
/// let sigma = 10.0 / (7.0 * std::f64::consts::PI);
/// assert!((Kernel::<2>::w(&k, 0.0) - sigma).abs() < 1e-15);
/// assert_eq!(Kernel::<2>::w(&k, 2.0), 0.0);
/// // dW/dr = w'(q)/h^{D+1}; the gradient has that magnitude.
/// let r = Vector::<2>::new(0.3, 0.4); // |r| = 0.5
/// let g = k.gradient(&r, 1.0);
/// assert!((g.norm() - Kernel::<2>::radial_derivative(&k, 0.5, 1.0).abs()).abs() < 1e-15);
/// ```
pub trait Kernel<const D: usize>: Send + Sync + Clone + std::fmt::Debug + 'static {
    /// Kebab-case name, the same as the matching [`KernelKind`] (e.g. `"wendland-c4"`).
    fn name(&self) -> &'static str;

    /// Support radius in units of h: the kernel vanishes for `q = r/h ≥ extent`.
    fn extent(&self) -> f64;

    /// Normalisation constant σ_D: `w(q) = σ_D f(q)` with `f` the kernel's un-normalised shape
    /// as written in the reference (so `w(0) = σ_D f(0)`; `f(0) = 1` for the Wendland kernels).
    fn sigma(&self) -> f64;

    /// Normalised dimensionless kernel, `W(r, h) = w(r/h)/h^D`; exactly 0 for `q ≥ extent`.
    fn w(&self, q: f64) -> f64;

    /// `dw/dq` (≤ 0); exactly 0 for `q ≥ extent`.
    fn dw_dq(&self, q: f64) -> f64;

    /// `d²w/dq²`; exactly 0 for `q ≥ extent`. Used to build [`Tabulated`] kernels.
    ///
    /// The default is a central difference of [`Kernel::dw_dq`] with step `1e-5 · extent`
    /// (relative error ~1e-9 for smooth kernels); every kernel in this crate overrides it
    /// with the exact expression.
    fn d2w_dq2(&self, q: f64) -> f64 {
        let e = self.extent();
        if q >= e {
            return 0.0;
        }
        let d = 1e-5 * e;
        (self.dw_dq(q + d) - self.dw_dq(q - d)) / (2.0 * d)
    }

    /// `(w(q), dw/dq(q))` at once. Implementations may share work.
    fn w_dw(&self, q: f64) -> (f64, f64) {
        (self.w(q), self.dw_dq(q))
    }

    /// `W(r, h) = w(r/h) / h^D`.
    fn value(&self, r: f64, h: f64) -> f64 {
        self.w(r / h) / h.powi(D as i32)
    }

    /// `dW/dr = w'(r/h) / h^{D+1}` (≤ 0).
    fn radial_derivative(&self, r: f64, h: f64) -> f64 {
        self.dw_dq(r / h) / h.powi(D as i32 + 1)
    }

    /// `∇ᵢW(|r_ij|, h)` for `r_ij = r_i − r_j`: `w'(q)/h^{D+1} · r_ij/|r_ij|`, the gradient with
    /// respect to r_i, pointing from i towards j (spec §0). Zero vector at `r_ij = 0`.
    ///
    /// Written as `r_ij · f(|r_ij|)` with a scalar `f`: |−r| is bitwise |r|, so
    /// `gradient(−r) == −gradient(r)` exactly.
    fn gradient(&self, r_ij: &Vector<D>, h: f64) -> Vector<D> {
        let r = r_ij.norm();
        if r == 0.0 {
            return Vector::<D>::zeros();
        }
        let factor = self.dw_dq(r / h) / (h.powi(D as i32 + 1) * r);
        r_ij * factor
    }

    /// Support radius `extent · h`.
    fn support_radius(&self, h: f64) -> f64 {
        self.extent() * h
    }
}
