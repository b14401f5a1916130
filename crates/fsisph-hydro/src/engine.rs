//! The pair-loop engine shared by every formulation (docs/architecture.md, "one engine, many
//! formulations").
//!
//! Pair loops are *gather* loops: particle i visits the neighbours in its own row and writes
//! only to itself. Pair terms are written symmetrically (f_ij = −f_ji bitwise), which gives
//! exact momentum conservation up to the per-particle summation round-off and results that do
//! not depend on the number of threads.

use rayon::prelude::*;
use sph_core::Vector;
use sph_kernels::Kernel;
use sph_neighbors::{Domain, NeighborList};

/// Geometry and kernel values of one pair (i, j), seen from i.
///
/// Both gradients are with respect to r_i (spec §0): `grad_i` uses h_i, `grad_j` uses h_j.
/// Seen from j, `r_ij`, `grad_i` and `grad_j` change sign bitwise and the roles of i and j swap.
#[derive(Debug, Clone, Copy)]
pub struct Pair<const D: usize> {
    /// Neighbour index.
    pub j: usize,
    /// r_i − r_j (minimum image along periodic axes).
    pub r_ij: Vector<D>,
    /// |r_ij|.
    pub r: f64,
    /// W(|r_ij|, h_i).
    pub w_i: f64,
    /// W(|r_ij|, h_j).
    pub w_j: f64,
    /// w'(q_i) (dimensionless, q_i = r/h_i), for the smoothing-length moment.
    pub dwdq_i: f64,
    /// q_i = r/h_i.
    pub q_i: f64,
    /// ∇_i W(|r_ij|, h_i).
    pub grad_i: Vector<D>,
    /// ∇_i W(|r_ij|, h_j).
    pub grad_j: Vector<D>,
}

/// What a pair loop reads: positions, smoothing lengths, the neighbour table, the domain and
/// the kernel.
#[derive(Debug, Clone, Copy)]
pub struct PairGeometry<'a, const D: usize, K> {
    /// Positions (real particles first, then ghosts).
    pub pos: &'a [Vector<D>],
    /// Smoothing lengths.
    pub h: &'a [f64],
    /// Neighbour table over the same particles.
    pub neighbors: &'a NeighborList,
    /// Periodicity.
    pub domain: &'a Domain<D>,
    /// Kernel.
    pub kernel: &'a K,
}

/// `h^D` without `powi` for the common dimensions.
#[inline(always)]
pub fn pow_d<const D: usize>(h: f64) -> f64 {
    match D {
        1 => h,
        2 => h * h,
        3 => h * h * h,
        _ => h.powi(D as i32),
    }
}

impl<'a, const D: usize, K: Kernel<D>> PairGeometry<'a, D, K> {
    /// The geometry of a hydro system with kernel `kernel`.
    pub fn of(sys: &crate::HydroSystem<'a, D>, kernel: &'a K) -> Self {
        Self {
            pos: sys.particles.pos(),
            h: sys.particles.h(),
            neighbors: sys.neighbors,
            domain: sys.domain,
            kernel,
        }
    }

    /// Visit every neighbour j of i within the pair's support (|r_ij| < max(R_i, R_j)), in the
    /// row's deterministic order. Pairs outside both supports (possible with a skin list) are
    /// skipped.
    #[inline]
    pub fn for_each_pair(&self, i: usize, mut f: impl FnMut(&Pair<D>)) {
        let xi = self.pos[i];
        let hi = self.h[i];
        let norm_i = 1.0 / pow_d::<D>(hi);
        let extent = self.kernel.extent();
        for &j in self.neighbors.row(i) {
            let j = j as usize;
            let hj = self.h[j];
            let r_ij = self.domain.displacement(&xi, &self.pos[j]);
            let r2 = r_ij.norm_squared();
            let reach = extent * hi.max(hj);
            if r2 >= reach * reach || r2 == 0.0 {
                continue;
            }
            let r = r2.sqrt();
            // q and the gradient factor are computed with the same expression for h_i and
            // h_j, so that seen from j, `grad_j` is bitwise −`grad_i` seen from i (and
            // `w_j` bitwise `w_i`): pair terms are then exactly antisymmetric.
            let q_i = r / hi;
            let (wi, dwi) = self.kernel.w_dw(q_i);
            let (wj, dwj) = self.kernel.w_dw(r / hj);
            let norm_j = 1.0 / pow_d::<D>(hj);
            // ∇W = w'(q)/h^{D+1} r̂: the scalar factor depends only on |r| and h.
            let gi = dwi * norm_i / (hi * r);
            let gj = dwj * norm_j / (hj * r);
            f(&Pair {
                j,
                r_ij,
                r,
                w_i: wi * norm_i,
                w_j: wj * norm_j,
                dwdq_i: dwi,
                q_i,
                grad_i: r_ij * gi,
                grad_j: r_ij * gj,
            });
        }
    }

    /// W(0, h_i): the self contribution of a summation.
    #[inline]
    pub fn self_weight(&self, i: usize) -> f64 {
        self.kernel.w(0.0) / pow_d::<D>(self.h[i])
    }
}

/// Fill `out[i] = f(i)` for every i in parallel. Each entry depends only on its own index, so
/// the result is identical for any number of threads.
pub fn par_fill<T: Send, F: Fn(usize) -> T + Sync + Send>(out: &mut [T], f: F) {
    out.par_iter_mut().enumerate().for_each(|(i, o)| *o = f(i));
}
