//! Artificial viscosity (spec §2), coefficients in the reference code's convention.
//!
//! With h the kernel support radius for Wendland kernels (sph-kernels convention), the paper's
//! α = 0.25, β = 0.5 are `c_l = 0.25`, `c_q = 0.5` here, exactly as in the paper and the
//! reference code; the textbook values for h_textbook = support/2 are α = 2 c_l, β = 4 c_q
//! (spec §2.3).

use serde::{Deserialize, Serialize};
use sph_core::{Dim, Dimension, Tensor, Vector};

/// Inputs for one pair, seen from i. Per-particle values for SPH and PSPH.
#[derive(Debug, Clone, Copy)]
pub struct ViscosityPair<'a, const D: usize> {
    /// r_i − r_j.
    pub r_ij: Vector<D>,
    /// v_i − v_j.
    pub v_ij: Vector<D>,
    /// Smoothing lengths.
    pub h_i: f64,
    /// Smoothing length of j.
    pub h_j: f64,
    /// Densities.
    pub rho_i: f64,
    /// Density of j.
    pub rho_j: f64,
    /// Sound speeds.
    pub c_i: f64,
    /// Sound speed of j.
    pub c_j: f64,
    /// Balsara factors B_i, B_j (1 when the switch is off).
    pub balsara_i: f64,
    /// Balsara factor of j.
    pub balsara_j: f64,
    /// Velocity gradients (the lagged copy, spec §2.2), for the limiter.
    pub grad_v_i: &'a Tensor<D>,
    /// Velocity gradient of j.
    pub grad_v_j: &'a Tensor<D>,
}

/// Viscous terms of a pair: Π_i = e_i/ρ_i and Π_j = e_j/ρ_j (units of P/ρ², spec §2.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViscousTerms {
    /// Π_i.
    pub pi_i: f64,
    /// Π_j.
    pub pi_j: f64,
}

/// An artificial viscosity. Implementations must be symmetric: evaluating the pair from j
/// (all i/j inputs swapped, r_ij and v_ij negated) gives `pi_i` and `pi_j` swapped, bitwise.
///
/// ```
/// use fsisph_hydro::{ArtificialViscosity, MonaghanGingold, ViscosityPair};
/// use sph_core::{Tensor, Vector};
/// let q = MonaghanGingold { c_l: 0.25, c_q: 0.5, balsara: false, epsilon2: 1e-2 };
/// let zero = Tensor::<1>::zeros();
/// let approaching = ViscosityPair {
///     r_ij: Vector::<1>::new(0.1), v_ij: Vector::<1>::new(-1.0), h_i: 0.4, h_j: 0.4,
///     rho_i: 1.0, rho_j: 1.0, c_i: 1.0, c_j: 1.0, balsara_i: 1.0, balsara_j: 1.0,
///     grad_v_i: &zero, grad_v_j: &zero,
/// };
/// assert!(q.pair(&approaching).pi_i > 0.0);
/// let receding = ViscosityPair { v_ij: Vector::<1>::new(1.0), ..approaching };
/// assert_eq!(q.pair(&receding).pi_i, 0.0);
/// ```
pub trait ArtificialViscosity<const D: usize>: Send + Sync + Clone + std::fmt::Debug {
    /// Name for logs and reports.
    fn name(&self) -> &'static str;
    /// The viscous terms of a pair.
    fn pair(&self, p: &ViscosityPair<'_, D>) -> ViscousTerms;
    /// True if the Balsara switch is on (the hydro then computes B from ∇v).
    fn uses_balsara(&self) -> bool;
    /// ε² in the Balsara denominator and in μ (spec §2.1; reference default 1e-2).
    fn epsilon2(&self) -> f64;
    /// Upper bound of the coefficient of the term linear in μ (C_l for Monaghan–Gingold),
    /// for the viscous-diffusion time-step limit ([`viscous_stiffness`]). The default, 0,
    /// opts out of that limit; a viscosity with a linear term should return its coefficient.
    fn linear_coefficient(&self) -> f64 {
        0.0
    }
}

/// Monaghan–Gingold viscosity (spec §2.1), optionally with the Balsara shear switch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonaghanGingold {
    /// Linear coefficient C_l (paper α = 0.25).
    pub c_l: f64,
    /// Quadratic coefficient C_q (paper β = 0.5).
    pub c_q: f64,
    /// Balsara switch on/off.
    pub balsara: bool,
    /// ε² (reference default 1e-2).
    pub epsilon2: f64,
}

impl Default for MonaghanGingold {
    /// The paper's coefficients: C_l = 0.25, C_q = 0.5 with the Balsara switch (spec §2.3).
    fn default() -> Self {
        Self {
            c_l: 0.25,
            c_q: 0.5,
            balsara: true,
            epsilon2: 1e-2,
        }
    }
}

#[inline(always)]
fn e_term(c_l: f64, c_q: f64, c: f64, mu: f64) -> f64 {
    let m = mu.min(0.0);
    -c_l * c * m + c_q * m * m
}

impl MonaghanGingold {
    #[inline(always)]
    fn terms<const D: usize>(&self, p: &ViscosityPair<'_, D>, v_ij: &Vector<D>) -> ViscousTerms {
        let vr = v_ij.dot(&p.r_ij);
        if vr >= 0.0 {
            return ViscousTerms::default();
        }
        let r2 = p.r_ij.norm_squared();
        // f_B = ½(B_i + B_j): symmetric in i and j (spec §2.1).
        let fb = 0.5 * (p.balsara_i + p.balsara_j);
        let (cl, cq) = (fb * self.c_l, fb * self.c_q);
        // μ_k = h_k v·r/(r² + ε²h_k²) (spec §2.1: v_ij·η/(|η|² + ε²) with η = r/h_k) and
        // Π_k = e_k/ρ_k, with one division for both μ and one for both 1/ρ: the products
        // d_i d_j and ρ_i ρ_j are commutative, so seen from j the same bits come out with
        // i and j swapped.
        let d_i = r2 + self.epsilon2 * p.h_i * p.h_i;
        let d_j = r2 + self.epsilon2 * p.h_j * p.h_j;
        let inv_d = 1.0 / (d_i * d_j);
        let mu_i = p.h_i * vr * (d_j * inv_d);
        let mu_j = p.h_j * vr * (d_i * inv_d);
        let inv_rho = 1.0 / (p.rho_i * p.rho_j);
        ViscousTerms {
            pi_i: e_term(cl, cq, p.c_i, mu_i) * (p.rho_j * inv_rho),
            pi_j: e_term(cl, cq, p.c_j, mu_j) * (p.rho_i * inv_rho),
        }
    }
}

impl<const D: usize> ArtificialViscosity<D> for MonaghanGingold {
    fn name(&self) -> &'static str {
        "monaghan-gingold"
    }
    #[inline(always)]
    fn pair(&self, p: &ViscosityPair<'_, D>) -> ViscousTerms {
        self.terms(p, &p.v_ij)
    }
    fn uses_balsara(&self) -> bool {
        self.balsara
    }
    fn epsilon2(&self) -> f64 {
        self.epsilon2
    }
    fn linear_coefficient(&self) -> f64 {
        self.c_l
    }
}

/// Limited Monaghan–Gingold (spec §2.2): the velocities are reconstructed linearly to the pair
/// mid-point with a van Leer limiter, so the viscosity vanishes in smooth (linear) flow.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitedMonaghanGingold {
    /// The underlying viscosity.
    pub base: MonaghanGingold,
    /// Particles per smoothing length of the scene, for the proximity fold (spec §2.2).
    pub n_per_h: f64,
    /// etaCritFrac (default 1.0).
    pub eta_crit_frac: f64,
    /// etaFoldFrac (default 0.2).
    pub eta_fold_frac: f64,
}

impl LimitedMonaghanGingold {
    /// The reference defaults (etaCritFrac 1, etaFoldFrac 0.2) around `base`.
    pub fn new(base: MonaghanGingold, n_per_h: f64) -> Self {
        Self {
            base,
            n_per_h,
            eta_crit_frac: 1.0,
            eta_fold_frac: 0.2,
        }
    }
}

impl<const D: usize> ArtificialViscosity<D> for LimitedMonaghanGingold {
    fn name(&self) -> &'static str {
        "limited-monaghan-gingold"
    }
    #[inline(always)]
    fn pair(&self, p: &ViscosityPair<'_, D>) -> ViscousTerms {
        // Half separation x_ij = ½ r_ij; quadratic forms are invariant under r -> −r, so the
        // limiter is the same seen from either particle.
        let x = p.r_ij * 0.5;
        let lx_i = p.grad_v_i * x;
        let lx_j = p.grad_v_j * x;
        let gi = lx_i.dot(&x);
        let gj = lx_j.dot(&x);
        // φ = VL(min(r_i, r_j)) with r_i = g_i/g_j, r_j = g_j/g_i vanishes unless g_i and g_j
        // have the same sign: skip the limiter entirely in that common case.
        let gg = gi * gj;
        if gg <= 0.0 || gg.is_nan() {
            return self.base.terms(p, &p.v_ij);
        }
        // Same sign: min(r_i, r_j) = x = min(|g|)/max(|g|) ∈ (0, 1] and VL(x) = 4x/(1 + x)²
        // = 4 g_i g_j/(g_i + g_j)², written with one division and without overflow as
        // 4 (g_i/s)(g_j/s), s = g_i + g_j; symmetric in i and j bitwise.
        let inv_s = 1.0 / (gi + gj);
        let mut phi = 4.0 * ((gi * inv_s) * (gj * inv_s));
        // Proximity fold for very close pairs, q_min = r/max(h_i, h_j) < q_crit, tested on
        // squares so that the common case costs no square root or division.
        let q_crit = self.eta_crit_frac / self.n_per_h;
        let h_big = p.h_i.max(p.h_j);
        let r2 = p.r_ij.norm_squared();
        if r2 < q_crit * q_crit * h_big * h_big {
            let q_min = r2.sqrt() / h_big;
            let q_fold = self.eta_fold_frac / self.n_per_h;
            let z = (q_min - q_crit) / q_fold;
            phi *= (-z * z).exp();
        }
        // v_i' = v_i − φ L_i x, v_j' = v_j + φ L_j x.
        let v = p.v_ij - (lx_i + lx_j) * phi;
        self.base.terms(p, &v)
    }
    fn uses_balsara(&self) -> bool {
        self.base.balsara
    }
    fn epsilon2(&self) -> f64 {
        self.base.epsilon2
    }
    /// The limiter only removes the reconstructed part of v_ij, so the stiffness with
    /// respect to a velocity perturbation is at most the base viscosity's.
    fn linear_coefficient(&self) -> f64 {
        self.base.c_l
    }
}

/// Either viscosity, chosen at run time (a scene names one). The match is loop-invariant, so
/// the branch costs nothing measurable and avoids compiling every formulation twice.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum AnyViscosity {
    /// Plain Monaghan–Gingold.
    MonaghanGingold(MonaghanGingold),
    /// The limited (velocity-reconstructed) variant, the reference default.
    Limited(LimitedMonaghanGingold),
}

impl<const D: usize> ArtificialViscosity<D> for AnyViscosity {
    fn name(&self) -> &'static str {
        match self {
            AnyViscosity::MonaghanGingold(q) => ArtificialViscosity::<D>::name(q),
            AnyViscosity::Limited(q) => ArtificialViscosity::<D>::name(q),
        }
    }
    #[inline(always)]
    fn pair(&self, p: &ViscosityPair<'_, D>) -> ViscousTerms {
        match self {
            AnyViscosity::MonaghanGingold(q) => q.pair(p),
            AnyViscosity::Limited(q) => q.pair(p),
        }
    }
    fn uses_balsara(&self) -> bool {
        match self {
            AnyViscosity::MonaghanGingold(q) => q.balsara,
            AnyViscosity::Limited(q) => q.base.balsara,
        }
    }
    fn epsilon2(&self) -> f64 {
        match self {
            AnyViscosity::MonaghanGingold(q) => q.epsilon2,
            AnyViscosity::Limited(q) => q.base.epsilon2,
        }
    }
    fn linear_coefficient(&self) -> f64 {
        match self {
            AnyViscosity::MonaghanGingold(q) => q.c_l,
            AnyViscosity::Limited(q) => q.base.c_l,
        }
    }
}

/// Stiffness of a viscosity's linear term, K′ C_l, so that a particle of sound speed c and
/// smoothing length h relaxes a velocity perturbation at a rate of at most K′ C_l c / h; the
/// time step is limited to a multiple of h / (K′ C_l c) ([`crate::particle_dt_vote`]).
///
/// Why. The linear term Π = −C_l c μ/ρ with μ = h v_ij·r_ij/(r² + ε²h²) is a diffusion of
/// momentum; an explicit step longer than its relaxation time amplifies the shortest
/// (particle-scale) velocity modes. The sound-speed limit alone does not prevent that: it
/// scales with the particle spacing, the viscous one with h/C_l and the kernel's shape
/// (planar Noh, 1-D, docs/validation.md: without the limit, Wendland C4 at n_per_h 2.5 with
/// C_l = 2 rang at CFL 0.25 but not at 0.2).
///
/// What. The rate at which the linear term pulls v_i towards its neighbours is, per unit
/// c/h, Σ_j V_j h |r_ij·∇W_ij|/(r² + ε²h²) for every pair viscous; on a uniform lattice
/// this is the integral K_D = S_D ∫ q^D |w′(q)|/(q² + ε²) dq (S_D = 2, 2π, 4π), and a
/// perturbation along one direction feels the share 1/D of it (the force acts along
/// r̂_ij, ⟨cos² θ⟩ = 1/D), so K′ = K_D / D. Computed by the midpoint rule on 4096 cells of
/// q ∈ [0, extent] (the integrand is smooth; the rule's error is far below the ~2× margin of
/// the limit). Values with ε² = 0.01: Wendland C4 9.0, 7.3, 5.4 in 1, 2, 3-D; Wendland C2
/// 6.7, 5.8, 4.2; Wendland C6 11.2, 8.8, 6.6; cubic spline 2.25, 1.35, 0.98; quintic spline
/// 1.59, 0.93, 0.66 (B-splines have h = half or a third of the support, so their μ, and with
/// it their stiffness per C_l, is smaller).
///
/// ```
/// use fsisph_hydro::{AnyViscosity, MonaghanGingold, viscous_stiffness};
/// use sph_kernels::WendlandC4;
/// let q = AnyViscosity::MonaghanGingold(MonaghanGingold {
///     c_l: 1.0, c_q: 2.0, balsara: false, epsilon2: 1e-2,
/// });
/// let k = viscous_stiffness::<2, _, _>(&WendlandC4, &q);
/// assert!((k - 7.3).abs() < 0.05);
/// // The limit binds where K′ C_l / n_per_h exceeds VISCOUS_DIFFUSION_NUMBER (3):
/// // not at this project's usual n_per_h = 4 with C_l = 1.
/// assert!(k / 4.0 < fsisph_hydro::VISCOUS_DIFFUSION_NUMBER);
/// ```
pub fn viscous_stiffness<const D: usize, K: sph_kernels::Kernel<D>, Q: ArtificialViscosity<D>>(
    kernel: &K,
    viscosity: &Q,
) -> f64 {
    let c_l = viscosity.linear_coefficient();
    if c_l <= 0.0 {
        return 0.0;
    }
    let eps2 = viscosity.epsilon2();
    let s_d = match D {
        1 => 2.0,
        2 => 2.0 * std::f64::consts::PI,
        _ => 4.0 * std::f64::consts::PI,
    };
    const CELLS: usize = 4096;
    let dq = kernel.extent() / CELLS as f64;
    let integral: f64 = (0..CELLS)
        .map(|k| {
            let q = (k as f64 + 0.5) * dq;
            q.powi(D as i32) * kernel.dw_dq(q).abs() / (q * q + eps2)
        })
        .sum::<f64>()
        * dq;
    c_l * s_d * integral / D as f64
}

/// Balsara factor B = |∇·v| / (|∇·v| + |∇×v| + ε² c/h) from a velocity gradient (spec §2.1).
pub fn balsara<const D: usize>(grad_v: &Tensor<D>, c: f64, h: f64, epsilon2: f64) -> f64
where
    Dim<D>: Dimension<D>,
{
    let div = grad_v.trace().abs();
    let curl = curl_magnitude(grad_v);
    let denom = div + curl + epsilon2 * c.max(1e-10) / h;
    div / denom
}

/// Balsara factors of every particle (1 when the viscosity's switch is off), from the
/// viscosity's velocity-gradient copy, the sound speeds and the smoothing lengths; `out` is
/// resized to `h.len()`. The one place every formulation computes them.
pub fn balsara_factors<const D: usize, Q: ArtificialViscosity<D>>(
    viscosity: &Q,
    grad_v: &[Tensor<D>],
    c: &[f64],
    h: &[f64],
    out: &mut Vec<f64>,
) where
    Dim<D>: Dimension<D>,
{
    out.resize(h.len(), 1.0);
    if viscosity.uses_balsara() {
        let eps2 = viscosity.epsilon2();
        crate::engine::par_fill(out, |i| balsara(&grad_v[i], c[i], h[i], eps2));
    } else {
        out.iter_mut().for_each(|b| *b = 1.0);
    }
}

/// |∇×v| from (∇v)_ab = ∂v_a/∂x_b: 0 in 1-D, |∂v_y/∂x − ∂v_x/∂y| in 2-D, the vector norm in 3-D.
pub fn curl_magnitude<const D: usize>(g: &Tensor<D>) -> f64 {
    match D {
        2 => (g[(1, 0)] - g[(0, 1)]).abs(),
        3 => {
            let cx = g[(2, 1)] - g[(1, 2)];
            let cy = g[(0, 2)] - g[(2, 0)];
            let cz = g[(1, 0)] - g[(0, 1)];
            (cx * cx + cy * cy + cz * cz).sqrt()
        }
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pair_from_j<'a, const D: usize>(p: &ViscosityPair<'a, D>) -> ViscosityPair<'a, D> {
        ViscosityPair {
            r_ij: -p.r_ij,
            v_ij: -p.v_ij,
            h_i: p.h_j,
            h_j: p.h_i,
            rho_i: p.rho_j,
            rho_j: p.rho_i,
            c_i: p.c_j,
            c_j: p.c_i,
            balsara_i: p.balsara_j,
            balsara_j: p.balsara_i,
            grad_v_i: p.grad_v_j,
            grad_v_j: p.grad_v_i,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        #[test]
        fn viscosity_is_symmetric_bitwise(
            r in prop::array::uniform2(-1.0f64..1.0), v in prop::array::uniform2(-3.0f64..3.0),
            h in prop::array::uniform2(0.1f64..2.0), rho in prop::array::uniform2(0.1f64..10.0),
            c in prop::array::uniform2(0.1f64..10.0), g in prop::array::uniform4(-2.0f64..2.0),
            g2 in prop::array::uniform4(-2.0f64..2.0), b in prop::array::uniform2(0.0f64..1.0),
        ) {
            let gi = Tensor::<2>::new(g[0], g[1], g[2], g[3]);
            let gj = Tensor::<2>::new(g2[0], g2[1], g2[2], g2[3]);
            let p = ViscosityPair {
                r_ij: Vector::<2>::new(r[0], r[1]), v_ij: Vector::<2>::new(v[0], v[1]),
                h_i: h[0], h_j: h[1], rho_i: rho[0], rho_j: rho[1], c_i: c[0], c_j: c[1],
                balsara_i: b[0], balsara_j: b[1], grad_v_i: &gi, grad_v_j: &gj,
            };
            let q = MonaghanGingold::default();
            let lim = LimitedMonaghanGingold::new(q, 4.0);
            for (a, bb) in [
                (ArtificialViscosity::<2>::pair(&q, &p), ArtificialViscosity::<2>::pair(&q, &pair_from_j(&p))),
                (ArtificialViscosity::<2>::pair(&lim, &p), ArtificialViscosity::<2>::pair(&lim, &pair_from_j(&p))),
            ] {
                prop_assert_eq!(a.pi_i.to_bits(), bb.pi_j.to_bits());
                prop_assert_eq!(a.pi_j.to_bits(), bb.pi_i.to_bits());
                prop_assert!(a.pi_i >= 0.0 && a.pi_j >= 0.0);
            }
        }
    }

    /// The textbook limited Monaghan–Gingold viscosity (spec §2.1–2.2), written out directly:
    /// r_i = g_i/g_j and r_j = g_j/g_i, φ = VL(min(r_i, r_j)) with VL(x) = 4x/(1 + x)², the
    /// proximity fold, v' = v_ij − φ(L_i + L_j)x, μ_k = h_k v'·r/(r² + ε²h_k²), e_k =
    /// f_B(−C_l c_k μ_k + C_q μ_k²) for μ_k < 0 and Π_k = e_k/ρ_k.
    fn textbook_limited(lim: &LimitedMonaghanGingold, p: &ViscosityPair<'_, 2>) -> ViscousTerms {
        let x = p.r_ij * 0.5;
        let (gi, gj) = ((p.grad_v_i * x).dot(&x), (p.grad_v_j * x).dot(&x));
        let vl = |y: f64| {
            if y > 0.0 {
                4.0 * y / ((1.0 + y) * (1.0 + y))
            } else {
                0.0
            }
        };
        let mut phi = if gi * gj > 0.0 {
            vl((gi / gj).min(gj / gi))
        } else {
            0.0
        };
        let r = p.r_ij.norm();
        let q_min = r / p.h_i.max(p.h_j);
        let q_crit = lim.eta_crit_frac / lim.n_per_h;
        if q_min < q_crit {
            let z = (q_min - q_crit) / (lim.eta_fold_frac / lim.n_per_h);
            phi *= (-z * z).exp();
        }
        let v = p.v_ij - (p.grad_v_i * x + p.grad_v_j * x) * phi;
        let vr = v.dot(&p.r_ij);
        let b = &lim.base;
        let fb = 0.5 * (p.balsara_i + p.balsara_j);
        let e = |h: f64, c: f64| {
            let mu = (h * vr / (r * r + b.epsilon2 * h * h)).min(0.0);
            fb * (-b.c_l * c * mu + b.c_q * mu * mu)
        };
        ViscousTerms {
            pi_i: e(p.h_i, p.c_i) / p.rho_i,
            pi_j: e(p.h_j, p.c_j) / p.rho_j,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        /// The implementation (one division for φ, one for both μ, one for both 1/ρ) agrees
        /// with the textbook form to round-off: 1e-12 of the size of the terms before any
        /// cancellation in v'·r (a few dozen operations of rounding, with margin).
        #[test]
        fn limited_viscosity_matches_the_textbook_form(
            r in prop::array::uniform2(-0.5f64..0.5), v in prop::array::uniform2(-3.0f64..3.0),
            h in prop::array::uniform2(0.1f64..2.0), rho in prop::array::uniform2(0.1f64..10.0),
            c in prop::array::uniform2(0.1f64..10.0), g in prop::array::uniform4(-2.0f64..2.0),
            g2 in prop::array::uniform4(-2.0f64..2.0), b in prop::array::uniform2(0.0f64..1.0),
        ) {
            let gi = Tensor::<2>::new(g[0], g[1], g[2], g[3]);
            let gj = Tensor::<2>::new(g2[0], g2[1], g2[2], g2[3]);
            let p = ViscosityPair {
                r_ij: Vector::<2>::new(r[0], r[1]), v_ij: Vector::<2>::new(v[0], v[1]),
                h_i: h[0], h_j: h[1], rho_i: rho[0], rho_j: rho[1], c_i: c[0], c_j: c[1],
                balsara_i: b[0], balsara_j: b[1], grad_v_i: &gi, grad_v_j: &gj,
            };
            let lim = LimitedMonaghanGingold::new(MonaghanGingold::default(), 4.0);
            let got = ArtificialViscosity::<2>::pair(&lim, &p);
            let want = textbook_limited(&lim, &p);
            // The size of the terms before cancellation: |v'·r| ≤ (|v| + |L_i x| + |L_j x|) r.
            let x = p.r_ij * 0.5;
            let r = p.r_ij.norm();
            let vmax = p.v_ij.norm() + (gi * x).norm() + (gj * x).norm();
            let m = &lim.base;
            let size = |h: f64, c: f64, rho: f64| {
                let mu = h * vmax * r / (r * r + m.epsilon2 * h * h);
                (m.c_l * c * mu + m.c_q * mu * mu) / rho
            };
            let scale = size(p.h_i, p.c_i, p.rho_i).max(size(p.h_j, p.c_j, p.rho_j)).max(1e-300);
            prop_assert!((got.pi_i - want.pi_i).abs() <= 1e-12 * scale, "{:?} vs {:?}", got, want);
            prop_assert!((got.pi_j - want.pi_j).abs() <= 1e-12 * scale, "{:?} vs {:?}", got, want);
        }
    }

    #[test]
    fn limiter_switches_off_in_linear_flow() {
        // Uniform compression v = −x: ∇v = −1 everywhere, so the reconstructed velocities
        // at the mid-point agree and the limited viscosity vanishes, while the plain one does not.
        let g = Tensor::<1>::new(-1.0);
        let p = ViscosityPair {
            r_ij: Vector::<1>::new(0.1),
            v_ij: Vector::<1>::new(-0.1),
            h_i: 0.4,
            h_j: 0.4,
            rho_i: 1.0,
            rho_j: 1.0,
            c_i: 1.0,
            c_j: 1.0,
            balsara_i: 1.0,
            balsara_j: 1.0,
            grad_v_i: &g,
            grad_v_j: &g,
        };
        let q = MonaghanGingold {
            balsara: false,
            ..Default::default()
        };
        let lim = LimitedMonaghanGingold::new(q, 4.0);
        assert!(ArtificialViscosity::<1>::pair(&q, &p).pi_i > 0.0);
        assert!(ArtificialViscosity::<1>::pair(&lim, &p).pi_i.abs() < 1e-30);
    }

    #[test]
    fn monaghan_gingold_matches_hand_calculation() {
        // μ = h v·r/(r² + ε² h²) = 0.4·(−0.1)/(0.01 + 0.0016) ; e = −C_l c μ + C_q μ².
        let z = Tensor::<1>::zeros();
        let p = ViscosityPair {
            r_ij: Vector::<1>::new(0.1),
            v_ij: Vector::<1>::new(-1.0),
            h_i: 0.4,
            h_j: 0.4,
            rho_i: 2.0,
            rho_j: 2.0,
            c_i: 3.0,
            c_j: 3.0,
            balsara_i: 1.0,
            balsara_j: 1.0,
            grad_v_i: &z,
            grad_v_j: &z,
        };
        let q = MonaghanGingold {
            c_l: 0.25,
            c_q: 0.5,
            balsara: false,
            epsilon2: 1e-2,
        };
        let mu: f64 = 0.4 * -0.1 / (0.01 + 1e-2 * 0.16);
        let e = -0.25 * 3.0 * mu + 0.5 * mu * mu;
        approx::assert_relative_eq!(
            ArtificialViscosity::<1>::pair(&q, &p).pi_i,
            e / 2.0,
            max_relative = 1e-14
        );
    }

    #[test]
    fn balsara_is_one_in_pure_compression_and_small_in_shear() {
        let compress = Tensor::<2>::new(-1.0, 0.0, 0.0, -1.0);
        let shear = Tensor::<2>::new(0.0, 1.0, -1.0, 0.0);
        assert!(balsara(&compress, 1e-6, 1.0, 1e-2) > 0.999);
        assert!(balsara(&shear, 1e-6, 1.0, 1e-2) < 1e-6);
    }
}
