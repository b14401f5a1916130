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
use sph_neighbors::{MinImage, NeighborList};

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
    /// 1/|r_ij| (one division per pair, shared by every term that needs r̂).
    pub inv_r: f64,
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
    /// Periodicity: the domain's minimum image, precomputed (`Domain::min_image`).
    pub domain: MinImage<D>,
    /// Kernel.
    pub kernel: &'a K,
    /// 1/h per particle when the formulation keeps it (saves a division per pair); `None`
    /// computes 1/h_j in the pair loop, with the same expression, so the bits are the same.
    pub inv_h: Option<&'a [f64]>,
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
            domain: sys.domain.min_image(),
            kernel,
            inv_h: None,
        }
    }

    /// The same geometry with the per-particle 1/h of `inv_h` (computed as `1.0 / h`, e.g. by
    /// [`fill_inv_h`]) instead of a division per pair.
    pub fn with_inv_h(mut self, inv_h: &'a [f64]) -> Self {
        debug_assert_eq!(inv_h.len(), self.h.len());
        self.inv_h = Some(inv_h);
        self
    }

    #[inline(always)]
    fn inv_h_of(&self, k: usize) -> f64 {
        match self.inv_h {
            Some(v) => v[k],
            None => 1.0 / self.h[k],
        }
    }

    /// Visit every neighbour j of i within the pair's support (|r_ij| < max(R_i, R_j)), in the
    /// row's deterministic order. Pairs outside both supports (possible with a skin list) are
    /// skipped.
    #[inline]
    pub fn for_each_pair(&self, i: usize, mut f: impl FnMut(&Pair<D>)) {
        let xi = self.pos[i];
        let hi = self.h[i];
        let inv_hi = self.inv_h_of(i);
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
            let inv_r = 1.0 / r;
            // Each side's kernel values are a function of (r, 1/r, 1/h_k) only, computed with
            // one expression for h_i and h_j, so that seen from j, `grad_j` is bitwise
            // −`grad_i` seen from i (and `w_j` bitwise `w_i`): pair terms are then exactly
            // antisymmetric.
            let (w_i, dwdq_i, gi) = kernel_side::<D, K>(self.kernel, r, inv_r, inv_hi);
            let (w_j, _, gj) = kernel_side::<D, K>(self.kernel, r, inv_r, self.inv_h_of(j));
            f(&Pair {
                j,
                r_ij,
                r,
                inv_r,
                w_i,
                w_j,
                dwdq_i,
                q_i: r * inv_hi,
                grad_i: r_ij * gi,
                grad_j: r_ij * gj,
            });
        }
    }

    /// Visit the neighbours j of i within the pair support with (j, r_ij, |r_ij|²), in row
    /// order, without the kernel evaluations of [`Self::for_each_pair`]: the same support test
    /// (`0 < |r_ij| < extent · max(h_i, h_j)`), so both visit exactly the same pairs in the same
    /// order (what the pair caches of the compatible-energy passes rely on).
    #[inline(always)]
    pub fn for_each_near(&self, i: usize, mut f: impl FnMut(usize, &Vector<D>, f64)) {
        let xi = self.pos[i];
        let hi = self.h[i];
        let extent = self.kernel.extent();
        for &j in self.neighbors.row(i) {
            let j = j as usize;
            let r_ij = self.domain.displacement(&xi, &self.pos[j]);
            let r2 = r_ij.norm_squared();
            let reach = extent * hi.max(self.h[j]);
            if r2 >= reach * reach || r2 == 0.0 {
                continue;
            }
            f(j, &r_ij, r2);
        }
    }

    /// Row i's pairs for a *symmetric* pass over the chunk of real particles `lo..hi`
    /// (`lo <= i < hi`): `f(j, r_ij, |r_ij|², both)` for every neighbour within the pair
    /// support, as [`Self::for_each_near`], except that a pair with both particles in the
    /// chunk is visited once, from its lower index, with `both = true` (the caller adds j's
    /// side as well), and skipped from the higher one. A pair with j outside the chunk (in
    /// another chunk, or a ghost, `j >= n_real >= hi`) is visited with `both = false` from
    /// each real particle's own chunk.
    ///
    /// The table is symmetric (j in row i ⇔ i in row j) and the support test is symmetric in
    /// i and j, so every pair inside a chunk is computed exactly once. A pass over fixed
    /// chunks that each write only their own particles, visiting rows in index order, sums
    /// every particle's contributions in an order fixed by the table alone: the result does
    /// not depend on the number of threads. Seen from j, r_ji = −r_ij bitwise (the minimum
    /// image is antisymmetric), so j's side computed from i's visit has exactly the bits j's
    /// own visit would give; only the order of each particle's sum differs from a gather.
    #[inline(always)]
    pub fn for_each_near_sym(
        &self,
        i: usize,
        lo: usize,
        hi: usize,
        mut f: impl FnMut(usize, &Vector<D>, f64, bool),
    ) {
        debug_assert!(lo <= i && i < hi);
        let xi = self.pos[i];
        let hi_h = self.h[i];
        let extent = self.kernel.extent();
        for &j in self.neighbors.row(i) {
            let j = j as usize;
            let inside = j >= lo && j < hi;
            if inside && j < i {
                continue;
            }
            let r_ij = self.domain.displacement(&xi, &self.pos[j]);
            let r2 = r_ij.norm_squared();
            let reach = extent * hi_h.max(self.h[j]);
            if r2 >= reach * reach || r2 == 0.0 {
                continue;
            }
            f(j, &r_ij, r2, inside);
        }
    }

    /// W(0, h_i): the self contribution of a summation.
    #[inline]
    pub fn self_weight(&self, i: usize) -> f64 {
        self.kernel.w(0.0) / pow_d::<D>(self.h[i])
    }
}

/// W, w'(q) and the gradient factor g (∇W = g r_ij) of one side of a pair,
/// g = w'(q)/(h^{D+1} r): a function of (r, 1/r, 1/h) only, so both particles of a pair compute
/// bitwise the same values for each side.
#[inline(always)]
pub(crate) fn kernel_side<const D: usize, K: Kernel<D>>(
    kernel: &K,
    r: f64,
    inv_r: f64,
    inv_h: f64,
) -> (f64, f64, f64) {
    let (w, dw) = kernel.w_dw(r * inv_h);
    let norm = pow_d::<D>(inv_h);
    (w * norm, dw, dw * (norm * inv_h) * inv_r)
}

/// `out[i] = 1/h_i` (resized to `h`), the per-particle array of [`PairGeometry::with_inv_h`].
pub fn fill_inv_h(h: &[f64], out: &mut Vec<f64>) {
    out.resize(h.len(), 0.0);
    par_fill(out, |i| 1.0 / h[i]);
}

/// Fill `out[i] = f(i)` for every i in parallel. Each entry depends only on its own index, so
/// the result is identical for any number of threads.
pub fn par_fill<T: Send, F: Fn(usize) -> T + Sync + Send>(out: &mut [T], f: F) {
    out.par_iter_mut().enumerate().for_each(|(i, o)| *o = f(i));
}

/// Real particles per chunk of a symmetric pair pass ([`PairGeometry::for_each_near_sym`]).
/// Fixed (never derived from the thread count), so results do not depend on it. Pairs inside
/// a chunk are computed once and pairs across its boundary once from each side; in 2-D a
/// Morton-ordered chunk of 1024 particles at ~50 neighbours has about a fifth of its pairs
/// across the boundary, so a pass computes ~60 % of the pair terms a gather does, and 10⁴
/// particles still make 10 tasks.
pub(crate) const SYM_CHUNK: usize = 1024;

/// Real particles per block of a [`PairCache`] (a fixed split, so nothing depends on the
/// thread count).
pub(crate) const CACHE_BLOCK: usize = 128;

/// Per-pair values an evaluation keeps for the compatible-energy pass that follows it (the
/// opt-in pair caches of PSPH and FSISPH): per block of [`CACHE_BLOCK`] real particles, the
/// pairs within support in row order, `stride` numbers each. Valid for the state the
/// evaluation saw (the formulation contract: the compatible pass runs at the evaluation's
/// positions); dropped on restore; a block whose pair count no longer matches is recomputed,
/// with the very functions that filled it, so the result has the same bits either way.
#[derive(Debug, Default)]
pub(crate) struct PairCache {
    /// (all particles, real particles) at the evaluation; `None` when empty.
    shape: Option<(usize, usize)>,
    blocks: Vec<Vec<f64>>,
    /// Blocks of compatible passes that had to recompute (no valid cache), since creation.
    recomputed: std::sync::atomic::AtomicUsize,
}

impl Clone for PairCache {
    fn clone(&self) -> Self {
        Self {
            shape: self.shape,
            blocks: self.blocks.clone(),
            recomputed: std::sync::atomic::AtomicUsize::new(self.recomputed_blocks()),
        }
    }
}

impl PairCache {
    /// Blocks of compatible passes so far that recomputed their pairs instead of reading the
    /// cache (a diagnostic: with RK2 and the cache on it stays 0).
    pub fn recomputed_blocks(&self) -> usize {
        self.recomputed.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Forget the cached values (after a restore or a change of particles).
    pub fn clear(&mut self) {
        self.shape = None;
    }

    /// Heap bytes held (capacities).
    pub fn bytes(&self) -> usize {
        self.blocks.iter().map(|b| b.capacity() * 8).sum::<usize>()
            + self.blocks.capacity() * std::mem::size_of::<Vec<f64>>()
    }

    /// `body(i, cache)` for every real particle `0..n_real` in order, collected; with
    /// `enabled` each call gets its block's buffer to append its pairs' values to (and the
    /// cache is then valid for `(n, n_real)`), else `None` and the cache is freed.
    pub fn evaluate<T: Send>(
        &mut self,
        enabled: bool,
        n: usize,
        n_real: usize,
        body: impl Fn(usize, Option<&mut Vec<f64>>) -> T + Sync,
    ) -> Vec<T> {
        let mut all = Vec::new();
        self.evaluate_chunked(enabled, n, n_real, n_real, body, |_, v| all = v);
        all
    }

    /// As [`PairCache::evaluate`], in consecutive chunks of about `chunk` particles (rounded
    /// up to whole cache blocks): each chunk is evaluated in parallel and handed to
    /// `sink(first_index, values)` before the next one starts, so only one chunk's values
    /// exist at a time (a formulation's per-particle accumulators can be far larger than
    /// its outputs). The values, and the cache, are the same whatever the chunk size.
    pub fn evaluate_chunked<T: Send>(
        &mut self,
        enabled: bool,
        n: usize,
        n_real: usize,
        chunk: usize,
        body: impl Fn(usize, Option<&mut Vec<f64>>) -> T + Sync,
        mut sink: impl FnMut(usize, Vec<T>),
    ) {
        let chunk = chunk.div_ceil(CACHE_BLOCK).max(1) * CACHE_BLOCK;
        if enabled {
            self.blocks
                .resize_with(n_real.div_ceil(CACHE_BLOCK), Vec::new);
        } else {
            self.blocks = Vec::new();
            self.shape = None;
        }
        let body = &body;
        let mut lo = 0;
        while lo < n_real {
            let hi = (lo + chunk).min(n_real);
            let values = if enabled {
                let b0 = lo / CACHE_BLOCK;
                self.blocks[b0..hi.div_ceil(CACHE_BLOCK)]
                    .par_iter_mut()
                    .enumerate()
                    .flat_map_iter(|(k, pairs)| {
                        pairs.clear();
                        let b = b0 + k;
                        let range = b * CACHE_BLOCK..((b + 1) * CACHE_BLOCK).min(n_real);
                        range
                            .map(move |i| body(i, Some(&mut *pairs)))
                            .collect::<Vec<_>>()
                    })
                    .collect()
            } else {
                (lo..hi).into_par_iter().map(|i| body(i, None)).collect()
            };
            sink(lo, values);
            lo = hi;
        }
        if enabled {
            self.shape = Some((n, n_real));
        }
    }

    /// The compatible pass: `out[i] = Σ_j term(i, j, values_ij)` over the pairs of each real
    /// particle i within support, in row order, with the cached values where valid and
    /// otherwise `pieces(i, p, buf)` (which appends the same `stride` values the evaluation
    /// cached) recomputed pair by pair. `shape` = (all particles, real particles) now.
    pub fn compatible<const D: usize, K: Kernel<D>>(
        &self,
        geo: &PairGeometry<'_, D, K>,
        (n, n_real): (usize, usize),
        stride: usize,
        out: &mut [f64],
        pieces: impl Fn(usize, &Pair<D>, &mut Vec<f64>) + Sync,
        term: impl Fn(usize, usize, &[f64]) -> f64 + Sync,
    ) {
        let valid =
            self.shape == Some((n, n_real)) && self.blocks.len() == n_real.div_ceil(CACHE_BLOCK);
        let slow = |i0: usize, chunk: &mut [f64]| {
            self.recomputed
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let mut buf = Vec::with_capacity(stride);
            for (k, o) in chunk.iter_mut().enumerate() {
                let i = i0 + k;
                let mut du = 0.0;
                geo.for_each_pair(i, |p| {
                    buf.clear();
                    pieces(i, p, &mut buf);
                    du += term(i, p.j, &buf);
                });
                *o = du;
            }
        };
        out[..n_real]
            .par_chunks_mut(CACHE_BLOCK)
            .enumerate()
            .for_each(|(b, chunk)| {
                let i0 = b * CACHE_BLOCK;
                if !valid {
                    slow(i0, chunk);
                    return;
                }
                let pairs = &self.blocks[b];
                let mut at = 0;
                let mut ok = true;
                for (k, o) in chunk.iter_mut().enumerate() {
                    let i = i0 + k;
                    let mut du = 0.0;
                    geo.for_each_near(i, |j, _, _| {
                        match pairs.get(at..at + stride) {
                            Some(e) => du += term(i, j, e),
                            None => ok = false,
                        }
                        at += stride;
                    });
                    *o = du;
                }
                if !ok || at != pairs.len() {
                    // The pairs within support changed since the evaluation (a broken
                    // contract): recompute rather than use mismatched values.
                    slow(i0, chunk);
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chunked evaluation hands over the same values in the same order, and leaves the
    /// same cache, as one evaluation over all particles, for any chunk size (including ones
    /// that are not whole cache blocks and one larger than the particle count).
    #[test]
    fn chunked_evaluation_equals_the_whole_one() {
        let (n, n_real) = (1000, 777);
        // Particle i caches i % 5 + 1 values, so the blocks have uneven lengths.
        let body = |i: usize, cache: Option<&mut Vec<f64>>| {
            if let Some(c) = cache {
                c.extend((0..i % 5 + 1).map(|k| (i * 10 + k) as f64));
            }
            (i as f64).sqrt()
        };
        for enabled in [false, true] {
            let mut whole = PairCache::default();
            let want = whole.evaluate(enabled, n, n_real, body);
            assert_eq!(want.len(), n_real);
            for chunk in [1, 100, 128, 300, 777, 5000] {
                let mut c = PairCache::default();
                let mut got = Vec::new();
                let mut starts = Vec::new();
                c.evaluate_chunked(enabled, n, n_real, chunk, body, |lo, v| {
                    assert_eq!(lo, got.len(), "chunks arrive in order");
                    starts.push(lo);
                    got.extend(v);
                });
                assert_eq!(got, want, "chunk {chunk}");
                assert!(starts.iter().all(|s| s % CACHE_BLOCK == 0), "{starts:?}");
                assert_eq!(c.shape, whole.shape);
                assert_eq!(c.blocks, whole.blocks, "chunk {chunk}");
            }
        }
    }
}
