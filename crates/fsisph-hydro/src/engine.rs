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
    /// w'(q_j).
    pub dwdq_j: f64,
    /// q_i = r/h_i.
    pub q_i: f64,
    /// q_j = r/h_j.
    pub q_j: f64,
    /// ∇_i W(|r_ij|, h_i).
    pub grad_i: Vector<D>,
    /// ∇_i W(|r_ij|, h_j).
    pub grad_j: Vector<D>,
}

impl<const D: usize> Pair<D> {
    /// The same pair seen from j (`i` is the particle this pair was seen from): exactly the
    /// bits j's own visit computes, since r_ji = −r_ij bitwise and each side's kernel values
    /// depend on (r, 1/r, 1/h) only.
    #[inline(always)]
    pub fn seen_from_j(&self, i: usize) -> Self {
        Self {
            j: i,
            r_ij: -self.r_ij,
            r: self.r,
            inv_r: self.inv_r,
            w_i: self.w_j,
            w_j: self.w_i,
            dwdq_i: self.dwdq_j,
            dwdq_j: self.dwdq_i,
            q_i: self.q_j,
            q_j: self.q_i,
            grad_i: -self.grad_j,
            grad_j: -self.grad_i,
        }
    }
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
        self.pairs::<false>(i, 0, 0, |p, _| f(p));
    }

    /// [`Self::for_each_pair`] for a symmetric pass over the chunk `lo..hi`: the pairs of
    /// [`Self::for_each_near_sym`] (one visit for a pair inside the chunk, `both = true`),
    /// with the kernel values of both sides.
    #[inline]
    pub fn for_each_pair_sym(&self, i: usize, lo: usize, hi: usize, f: impl FnMut(&Pair<D>, bool)) {
        self.pairs::<true>(i, lo, hi, f);
    }

    /// The loop of [`Self::for_each_pair`] (`SYM` false: no chunk, every pair one-sided, the
    /// chunk test compiled out) and of [`Self::for_each_pair_sym`] (`SYM` true).
    #[inline(always)]
    fn pairs<const SYM: bool>(
        &self,
        i: usize,
        lo: usize,
        hi: usize,
        mut f: impl FnMut(&Pair<D>, bool),
    ) {
        let inv_hi = self.inv_h_of(i);
        self.near::<SYM>(i, lo, hi, |j, r_ij, r2, both| {
            let r = r2.sqrt();
            let inv_r = 1.0 / r;
            // Each side's kernel values are a function of (r, 1/r, 1/h_k) only, computed with
            // one expression for h_i and h_j, so that seen from j, `grad_j` is bitwise
            // −`grad_i` seen from i (and `w_j` bitwise `w_i`): pair terms are then exactly
            // antisymmetric.
            let inv_hj = self.inv_h_of(j);
            let (w_i, dwdq_i, gi) = kernel_side::<D, K>(self.kernel, r, inv_r, inv_hi);
            let (w_j, dwdq_j, gj) = kernel_side::<D, K>(self.kernel, r, inv_r, inv_hj);
            f(
                &Pair {
                    j,
                    r_ij: *r_ij,
                    r,
                    inv_r,
                    w_i,
                    w_j,
                    dwdq_i,
                    dwdq_j,
                    q_i: r * inv_hi,
                    q_j: r * inv_hj,
                    grad_i: r_ij * gi,
                    grad_j: r_ij * gj,
                },
                both,
            );
        });
    }

    /// Visit the neighbours j of i within the pair support with (j, r_ij, |r_ij|²), in row
    /// order, without the kernel evaluations of [`Self::for_each_pair`]: the same support test
    /// (`0 < |r_ij| < extent · max(h_i, h_j)`), so both visit exactly the same pairs in the same
    /// order (what the pair caches of the compatible-energy passes rely on).
    #[inline(always)]
    pub fn for_each_near(&self, i: usize, mut f: impl FnMut(usize, &Vector<D>, f64)) {
        self.near::<false>(i, 0, 0, |j, r_ij, r2, _| f(j, r_ij, r2));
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
        f: impl FnMut(usize, &Vector<D>, f64, bool),
    ) {
        debug_assert!(lo <= i && i < hi);
        self.near::<true>(i, lo, hi, f);
    }

    /// The loop of [`Self::for_each_near`] (`SYM` false) and [`Self::for_each_near_sym`].
    #[inline(always)]
    fn near<const SYM: bool>(
        &self,
        i: usize,
        lo: usize,
        hi: usize,
        mut f: impl FnMut(usize, &Vector<D>, f64, bool),
    ) {
        let xi = self.pos[i];
        let hi_h = self.h[i];
        let extent = self.kernel.extent();
        for &j in self.neighbors.row(i) {
            let j = j as usize;
            let inside = SYM && j >= lo && j < hi;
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

/// Per-particle sums over the pairs within support, `side(acc_i, i, pair seen from i)` for each,
/// in a symmetric pass without a cache (chunks of `chunk` real particles, 0 for
/// [`sym_chunk`]): a pair inside a chunk is visited once and also gives j
/// `side(acc_j, j, pair seen from j)` ([`Pair::seen_from_j`]). What the summations (density,
/// grad-h, P̄, the correction matrices) share.
pub(crate) fn pair_sums<const D: usize, K: Kernel<D>, A: Clone + Send + Sync>(
    geo: &PairGeometry<'_, D, K>,
    chunk: usize,
    shape: (usize, usize),
    zero: A,
    side: impl Fn(&mut A, usize, &Pair<D>) + Sync,
) -> Vec<A> {
    // The loop of `PairCache::evaluate_sym_chunked` without a cache (the same chunks, visits and
    // order of every sum, so the same bits), kept apart so that no test of a cache is left
    // in the summations' pair loop.
    let chunk = chunk_or_auto(chunk, shape.1);
    let mut accs = vec![zero.clone(); shape.1];
    accs.par_chunks_mut(chunk).enumerate().for_each(|(b, acc)| {
        let lo = b * chunk;
        let hi = lo + acc.len();
        let mut own = zero.clone();
        for i in lo..hi {
            // i's accumulator is taken out of the chunk's array for its row (see
            // `with_own_row`): the same additions in the same order.
            with_own_row(acc, i - lo, &mut own, |own, acc| {
                geo.for_each_pair_sym(i, lo, hi, |p, both| {
                    side(own, i, p);
                    if both {
                        // j > i inside the chunk.
                        side(&mut acc[p.j - lo], p.j, &p.seen_from_j(i));
                    }
                });
            });
        }
    });
    accs
}

/// Run `row(own, acc)` with particle `k`'s accumulator moved out of `acc` into `own` (a spare
/// swapped in and back), so that a row's own sums are a local the compiler can keep in
/// registers, not a slot of the array that j's sums are written to on every pair (a store
/// and a reload per pair, and a store-to-load dependency from one pair to the next). The row
/// writes only to entries above `k` (j > i inside the chunk), so `own` starts from exactly
/// what the earlier rows added to k and receives k's own terms in the same order: the same
/// bits as adding into the array (measured: docs/performance.md, 2026-12-21).
#[inline(always)]
fn with_own_row<A>(acc: &mut [A], k: usize, own: &mut A, row: impl FnOnce(&mut A, &mut [A])) {
    std::mem::swap(own, &mut acc[k]);
    row(own, acc);
    std::mem::swap(own, &mut acc[k]);
}

/// Fewest real particles per chunk of a symmetric pair pass ([`PairGeometry::for_each_near_sym`]),
/// the chunk of every system below 64 Ki particles ([`sym_chunk`]).
pub(crate) const SYM_CHUNK: usize = 1024;

/// Largest chunk [`sym_chunk`] picks.
const SYM_CHUNK_MAX: usize = 4096;

/// Fewest chunks [`sym_chunk`] cuts a system into once its chunks are larger than
/// [`SYM_CHUNK`].
const SYM_CHUNKS_MIN: usize = 32;

/// Real particles per chunk of a symmetric pair pass over `n_real` real particles. Pairs
/// inside a chunk are computed once and pairs across its boundary once from each side, so
/// larger chunks compute fewer pair terms (and the pair caches hold fewer pairs twice); more
/// chunks keep more threads busy. The largest power of two from 1024 to 4096 that still cuts
/// the system into at least 32 chunks: 1024 below 65 536 real particles, 2048 below 131 072,
/// 4096 from there (32 chunks share out evenly over up to 16 threads, 2 each). A function
/// of the particle count only, never of the thread count, so results do not depend on the
/// threads (a system whose particle count crosses a threshold sums its pairs in another
/// order from then on, as a function of its state, so a restart still repeats it).
///
/// In the builder's tiled Morton order a chunk of 1024 is one 32² tile in 2-D and two 8³
/// tiles in 3-D, 4096 a 2 × 2 block of tiles (64²) and a 16³ cube. Measured
/// (docs/performance.md, 2026-12-21): 4096 against 1024 computes 2.6 % fewer instructions
/// per 2-D classic-SPH particle-step and 4–5 % fewer in 3-D for all three formulations, and
/// the arrays per particle at 52³ (mostly the pair caches, which hold fewer pairs twice) are
/// 2.2 / 4.2 / 4.9 % smaller for SPH / PSPH / FSISPH.
pub(crate) fn sym_chunk(n_real: usize) -> usize {
    let mut chunk = SYM_CHUNK;
    while chunk < SYM_CHUNK_MAX && n_real >= 2 * chunk * SYM_CHUNKS_MIN {
        chunk *= 2;
    }
    chunk
}

/// `chunk`, or [`sym_chunk`] of `n_real` where it is 0 (the default; tests set other sizes,
/// 1 turning a symmetric pass into a gather).
pub(crate) fn chunk_or_auto(chunk: usize, n_real: usize) -> usize {
    if chunk == 0 { sym_chunk(n_real) } else { chunk }
}

/// Real particles per piece of PSPH's and FSISPH's force-loop accumulators
/// ([`PairCache::evaluate_sym_chunked`]) with chunks of `chunk`: two chunks per thread, at
/// least eight chunks, so every thread has work in each piece (a piece ends with all
/// threads waiting for its slowest chunk: one chunk per thread was 15–50 % slower for PSPH at
/// 2 threads) while only a few chunks' accumulators per thread exist at a time (2 threads,
/// 256²: 8 × 2048 particles, ~5 MB of FSISPH's ~300 B accumulators in 2-D, against 0.3 GB
/// at 10⁶ if all existed at once). The pairs are symmetric within a chunk only, so the piece size (and with it
/// the thread count) changes no result.
pub(crate) fn eval_piece(chunk: usize) -> usize {
    chunk * (2 * rayon::current_num_threads()).max(8)
}

/// Bound the spare capacity of a pair-cache block once it is filled: at most 1/16 of its
/// length. A block grows by doubling while it is filled the first time, which left up to
/// half of it unused for the whole run (measured: FSISPH's blocks held 2 048 B per particle
/// for 1 269 B of values at 128²); the pairs within support change little from step to step,
/// so the trimmed block is rarely outgrown, and when it is, this trims it again.
pub(crate) fn trim_slack<T>(block: &mut Vec<T>) {
    let keep = block.len() + block.len() / 16;
    if block.capacity() > keep + 64 {
        block.shrink_to(keep);
    }
}

/// Which pairs the values of a [`PairCache`] block belong to, in visiting order: the
/// neighbour j of every visit and, per row, where its visits end. With it the compatible pass
/// reads its pairs straight from the cache instead of walking the neighbour rows again and
/// recomputing every candidate's distance to find the pairs within support (that walk was
/// about half of the cached pass; docs/performance.md, 2026-12-19, eleventh session). Whether
/// a visit also gives j's side follows from j alone: it does exactly when j lies in the
/// visiting chunk (then j > i, see [`PairGeometry::for_each_near_sym`]). 4 bytes per pair.
#[derive(Debug, Clone, Default, PartialEq)]
struct PairIndex {
    js: Vec<u32>,
    row_end: Vec<u32>,
}

/// An order-sensitive fingerprint of positions and smoothing lengths (every bit of every
/// coordinate, with its index): a cache is only read back for the state it was filled from.
/// A sum of per-particle hashes, so the parallel reduction gives the same key for any
/// number of threads.
fn state_key<const D: usize>(pos: &[Vector<D>], h: &[f64]) -> u64 {
    #[inline(always)]
    fn mix(mut x: u64) -> u64 {
        // splitmix64's finaliser: every input bit reaches every output bit.
        x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        x ^ (x >> 31)
    }
    let n = pos.len().min(h.len());
    (0..n)
        .into_par_iter()
        .with_min_len(4096)
        .map(|k| {
            let mut x = mix(k as u64 ^ h[k].to_bits());
            for c in pos[k].iter() {
                x = mix(x ^ c.to_bits());
            }
            x
        })
        .reduce(|| 0u64, u64::wrapping_add)
        ^ mix(n as u64)
}

/// Per-pair values an evaluation keeps for the compatible-energy pass that follows it (the
/// pair caches of PSPH and FSISPH, on by default): per chunk of the symmetric passes, the pairs
/// within support in visiting order ([`PairGeometry::for_each_pair_sym`]: a pair inside the
/// chunk once), `stride` numbers each. Valid for the state the
/// evaluation saw (the formulation contract: the compatible pass runs at the evaluation's
/// positions); dropped on restore; a block whose pair count no longer matches is recomputed,
/// with the very functions that filled it, so the result has the same bits either way.
#[derive(Debug, Default)]
pub(crate) struct PairCache {
    /// (all particles, real particles, particles per chunk) at the evaluation; `None` when
    /// empty.
    shape: Option<(usize, usize, usize)>,
    blocks: Vec<Vec<f64>>,
    /// Per block, which pair each value set belongs to ([`PairIndex`]).
    index: Vec<PairIndex>,
    /// [`state_key`] of the positions and smoothing lengths the evaluation saw.
    key: u64,
    /// Real particles per chunk of the symmetric passes; 0 means [`sym_chunk`] of the real
    /// particles (tests set other sizes, 1 turning a symmetric pass into a gather).
    pub(crate) chunk: usize,
    /// Blocks of compatible passes that had to recompute (no valid cache), since creation.
    recomputed: std::sync::atomic::AtomicUsize,
}

impl Clone for PairCache {
    fn clone(&self) -> Self {
        Self {
            shape: self.shape,
            blocks: self.blocks.clone(),
            index: self.index.clone(),
            key: self.key,
            chunk: self.chunk,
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
            + self
                .index
                .iter()
                .map(|x| 4 * (x.js.capacity() + x.row_end.capacity()))
                .sum::<usize>()
            + self.index.capacity() * std::mem::size_of::<PairIndex>()
    }

    /// Real particles per chunk of the symmetric passes over `n_real` real particles.
    fn sym_chunk(&self, n_real: usize) -> usize {
        chunk_or_auto(self.chunk, n_real)
    }

    /// [`PairCache::evaluate_sym_chunked`] in one piece: the accumulators of all real
    /// particles at once (what the tests compare pieces and caches with).
    #[cfg(test)]
    pub fn evaluate_sym<const D: usize, K: Kernel<D>, A: Clone + Send + Sync>(
        &mut self,
        geo: &PairGeometry<'_, D, K>,
        enabled: bool,
        shape: (usize, usize),
        zero: A,
        visit: impl Fn(usize, &Pair<D>, &mut A, Option<&mut A>, Option<&mut Vec<f64>>) + Sync,
    ) -> Vec<A> {
        let mut all = Vec::new();
        let one = Some(shape.1);
        self.evaluate_sym_chunked(geo, enabled, shape, one, zero, visit, |_, v| all = v);
        all
    }

    /// A *symmetric* evaluation over chunks of [`sym_chunk`] real particles
    /// ([`PairGeometry::for_each_pair_sym`]): `visit(i, pair, acc_i, acc_j, cache)` for every
    /// pair within support, with `acc_j = Some(..)` when j is in i's chunk (the pair is then
    /// visited only from its lower index, and the visit adds j's side too, from
    /// [`Pair::seen_from_j`]). With `enabled` each visit gets its chunk's buffer to append the
    /// pair's values to, in visiting order, for [`PairCache::compatible_sym`]. The
    /// accumulators of the real particles, started from `zero`, come in consecutive pieces of
    /// about `piece` real particles (rounded up to whole chunks; `None` for [`eval_piece`]):
    /// each piece's accumulators are handed to `sink(first_index, accs)` before the next piece
    /// is evaluated, so only one piece's accumulators exist at a time (a formulation's can be
    /// far larger than its outputs). Chunks write only their own particles and visit rows in index order, and
    /// pairs are symmetric within a chunk only, so nothing depends on the thread count or on
    /// `piece`.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate_sym_chunked<const D: usize, K: Kernel<D>, A: Clone + Send + Sync>(
        &mut self,
        geo: &PairGeometry<'_, D, K>,
        enabled: bool,
        (n, n_real): (usize, usize),
        piece: Option<usize>,
        zero: A,
        visit: impl Fn(usize, &Pair<D>, &mut A, Option<&mut A>, Option<&mut Vec<f64>>) + Sync,
        mut sink: impl FnMut(usize, Vec<A>),
    ) {
        let chunk = self.sym_chunk(n_real);
        let piece = piece.unwrap_or_else(|| eval_piece(chunk));
        let piece = piece.div_ceil(chunk).max(1) * chunk;
        // The pair index stores j as u32: with more particles (ghosts included) there is no
        // index, and the compatible pass walks the rows instead.
        let indexed = u32::try_from(n).is_ok();
        let run = |b: usize, acc: &mut [A], mut cache: Option<(&mut Vec<f64>, &mut PairIndex)>| {
            if let Some((c, x)) = cache.as_mut() {
                c.clear();
                x.js.clear();
                x.row_end.clear();
            }
            let lo = b * chunk;
            let hi = lo + acc.len();
            for i in lo..hi {
                geo.for_each_pair_sym(i, lo, hi, |p, both| {
                    let values = match cache.as_mut() {
                        Some((c, x)) => {
                            if indexed {
                                x.js.push(p.j as u32);
                            }
                            Some(&mut **c)
                        }
                        None => None,
                    };
                    if both {
                        // j > i inside the chunk: two disjoint accumulators.
                        let (a, b) = acc.split_at_mut(p.j - lo);
                        visit(i, p, &mut a[i - lo], Some(&mut b[0]), values);
                    } else {
                        visit(i, p, &mut acc[i - lo], None, values);
                    }
                });
                if let Some((_, x)) = cache.as_mut()
                    && indexed
                {
                    x.row_end.push(x.js.len() as u32);
                }
            }
            if let Some((c, x)) = cache {
                trim_slack(c);
                trim_slack(&mut x.js);
            }
        };
        if enabled {
            let blocks = n_real.div_ceil(chunk);
            self.blocks.resize_with(blocks, Vec::new);
            self.index.resize_with(blocks, PairIndex::default);
        } else {
            self.blocks = Vec::new();
            self.index = Vec::new();
            self.shape = None;
        }
        let mut lo = 0;
        while lo < n_real {
            let hi = (lo + piece).min(n_real);
            let mut accs = vec![zero.clone(); hi - lo];
            let b0 = lo / chunk;
            if enabled {
                let b1 = hi.div_ceil(chunk);
                accs.par_chunks_mut(chunk)
                    .zip(self.blocks[b0..b1].par_iter_mut())
                    .zip(self.index[b0..b1].par_iter_mut())
                    .enumerate()
                    .for_each(|(k, ((acc, c), x))| run(b0 + k, acc, Some((c, x))));
            } else {
                accs.par_chunks_mut(chunk)
                    .enumerate()
                    .for_each(|(k, acc)| run(b0 + k, acc, None));
            }
            sink(lo, accs);
            lo = hi;
        }
        if enabled {
            self.shape = Some((n, n_real, chunk));
            self.key = state_key(geo.pos, geo.h);
        }
    }

    /// The compatible pass after [`PairCache::evaluate_sym_chunked`]: `out[i] = Σ_j term(i, j, values,
    /// false)` over i's pairs within support, where a pair inside a chunk is visited once and
    /// also gives `out[j] += term(j, i, values, true)` (`values` are always the ones of the
    /// visit from i, so `term` turns them to j's view when its last argument is true). Reads
    /// the cached values where valid, else recomputes them pair by pair with `pieces(i, p,
    /// buf)` (the same values the evaluation cached), so the result has the same bits either
    /// way. `shape` = (all particles, real particles) now.
    pub fn compatible_sym<const D: usize, K: Kernel<D>>(
        &self,
        geo: &PairGeometry<'_, D, K>,
        (n, n_real): (usize, usize),
        stride: usize,
        out: &mut [f64],
        pieces: impl Fn(usize, &Pair<D>, &mut Vec<f64>) + Sync,
        term: impl Fn(usize, usize, &[f64], bool) -> f64 + Sync,
    ) {
        let chunk = self.sym_chunk(n_real);
        // The cache is read only for the positions and smoothing lengths it was filled from
        // (the formulation contract; the key makes a broken contract a recomputation, not a
        // wrong answer).
        let valid = self.shape == Some((n, n_real, chunk))
            && self.blocks.len() == n_real.div_ceil(chunk)
            && self.key == state_key(geo.pos, geo.h);
        let slow = |lo: usize, chunk: &mut [f64]| {
            self.recomputed
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            chunk.fill(0.0);
            let hi = lo + chunk.len();
            let mut buf = Vec::with_capacity(stride);
            for i in lo..hi {
                geo.for_each_pair_sym(i, lo, hi, |p, both| {
                    buf.clear();
                    pieces(i, p, &mut buf);
                    chunk[i - lo] += term(i, p.j, &buf, false);
                    if both {
                        chunk[p.j - lo] += term(p.j, i, &buf, true);
                    }
                });
            }
        };
        let chunk_len = chunk;
        out[..n_real]
            .par_chunks_mut(chunk)
            .enumerate()
            .for_each(|(b, chunk)| {
                let lo = b * chunk_len;
                if !valid {
                    slow(lo, chunk);
                    return;
                }
                let pairs = &self.blocks[b];
                let hi = lo + chunk.len();
                chunk.fill(0.0);
                if let Some(x) = self
                    .index
                    .get(b)
                    .filter(|x| x.row_end.len() == hi - lo && x.js.len() * stride == pairs.len())
                {
                    // The pairs of the evaluation, in its order: the same sums as the walk
                    // below, without the distances.
                    let mut k = 0;
                    for (i, &end) in (lo..hi).zip(&x.row_end) {
                        let end = end as usize;
                        // i's running sum in a local for its row: a pair inside the chunk
                        // has j > i, so the row writes only to later entries, and the local
                        // starts from what the earlier rows gave i (the same bits as adding
                        // into the array, without a store and reload per pair).
                        let mut du_i = chunk[i - lo];
                        while k < end {
                            let j = x.js[k] as usize;
                            let e = &pairs[k * stride..(k + 1) * stride];
                            du_i += term(i, j, e, false);
                            if (lo..hi).contains(&j) {
                                chunk[j - lo] += term(j, i, e, true);
                            }
                            k += 1;
                        }
                        chunk[i - lo] = du_i;
                    }
                    return;
                }
                let mut at = 0;
                let mut ok = true;
                for i in lo..hi {
                    geo.for_each_near_sym(i, lo, hi, |j, _, _, both| {
                        match pairs.get(at..at + stride) {
                            Some(e) => {
                                chunk[i - lo] += term(i, j, e, false);
                                if both {
                                    chunk[j - lo] += term(j, i, e, true);
                                }
                            }
                            None => ok = false,
                        }
                        at += stride;
                    });
                }
                if !ok || at != pairs.len() {
                    // The pairs within support changed since the evaluation (a broken
                    // contract): recompute rather than use mismatched values.
                    slow(lo, chunk);
                }
            });
    }
}

/// The scene the symmetric-pass tests of every formulation share.
#[cfg(test)]
pub(crate) mod test_scene {
    use crate::formulation::{Derivatives, Formulation, GhostMap, HydroSystem, Thermo};
    use crate::material::{Material, Materials};
    use crate::viscosity::{AnyViscosity, LimitedMonaghanGingold, MonaghanGingold};
    use sph_core::{MaterialId, ParticleInit, Particles, Tensor, Vector};
    use sph_eos::GammaLawGas;
    use sph_kernels::{Kernel, KernelKind};
    use sph_neighbors::{CellList, Domain, NeighborList, NeighborSearch};
    use std::sync::Arc;

    /// A 2-D scene with every path of the pair loops on: a jittered lattice periodic in x
    /// above a reflecting wall at y = 0 (mirror ghosts), h varying by 2.5× across the box and a
    /// few particles with 2.5× that, two materials (y > 0.5 is denser), a shearing and
    /// converging velocity field (the viscosity, its limiter and the Balsara switch act).
    pub(crate) fn scene() -> (Particles<2>, usize, GhostMap, Materials, Domain<2>) {
        let mut materials = Materials::new();
        let gas = || Material::fluid(Arc::new(GammaLawGas::new(5.0 / 3.0).unwrap()));
        materials.add("light", gas()).unwrap();
        materials.add("dense", gas()).unwrap();
        let n = 40;
        let dx = 1.0 / n as f64;
        let mut p = Particles::<2>::new();
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for k in 0..n * n {
            let (a, b) = (k % n, k / n);
            let x = (a as f64 + 0.5 + 0.3 * rnd()) * dx;
            let y = (b as f64 + 0.5 + 0.3 * rnd()) * dx;
            let dense = y > 0.5;
            let rho = if dense { 2.0 } else { 1.0 } * (1.0 + 0.1 * rnd());
            let h = 1.3 * dx * (1.0 + 1.5 * x) * if k % 97 == 0 { 2.5 } else { 1.0 };
            p.push(ParticleInit {
                pos: Vector::<2>::new(x, y),
                vel: Vector::<2>::new(0.5 * (y - 0.5) + 0.2 * rnd(), -0.3 * x + 0.2 * rnd()),
                mass: rho * dx * dx,
                rho,
                u: 1.5 * (1.0 + 0.2 * rnd()) / rho,
                h,
                material: MaterialId(dense as u16),
            });
        }
        let n_real = p.len();
        // Mirror ghosts below the wall y = 0 of every particle within two of its h.
        let mut ghosts = GhostMap::default();
        for i in 0..n_real {
            let (x, y) = (p.pos()[i], p.vel()[i]);
            if x.y < 2.0 * p.h()[i] {
                p.push(ParticleInit {
                    pos: Vector::<2>::new(x.x, -x.y),
                    vel: Vector::<2>::new(y.x, -y.y),
                    mass: p.mass()[i],
                    rho: p.rho()[i],
                    u: p.u()[i],
                    h: p.h()[i],
                    material: p.material()[i],
                });
                ghosts.owner.push(i as u32);
                ghosts.flip.push(0b10);
            }
        }
        let domain = Domain::new(
            Vector::<2>::new(0.0, -1.0),
            Vector::<2>::new(1.0, 2.0),
            [true, false],
        );
        (p, n_real, ghosts, materials, domain)
    }

    /// Largest |a − b| over a field, relative to the field's largest |a|.
    pub(crate) fn rel_diff(
        a: impl Iterator<Item = f64> + Clone,
        b: impl Iterator<Item = f64>,
    ) -> f64 {
        let scale = a.clone().fold(0.0_f64, |m, x| m.max(x.abs())).max(1e-300);
        a.zip(b).fold(0.0_f64, |m, (x, y)| m.max((x - y).abs())) / scale
    }

    /// The scene with its sorted neighbour table (support = the kernel's extent × h).
    pub(crate) struct Built {
        pub p: Particles<2>,
        pub n_real: usize,
        pub ghosts: GhostMap,
        pub materials: Materials,
        pub domain: Domain<2>,
        pub nl: NeighborList,
    }

    impl Built {
        pub fn new() -> Self {
            let (p, n_real, ghosts, materials, domain) = scene();
            let extent = Kernel::<2>::extent(&KernelKind::WendlandC4);
            let radii: Vec<f64> = p.h().iter().map(|h| extent * h).collect();
            let mut nl = CellList::default().build(p.pos(), &radii, &domain).unwrap();
            nl.sort_rows();
            Self {
                p,
                n_real,
                ghosts,
                materials,
                domain,
                nl,
            }
        }

        pub fn sys(&self) -> HydroSystem<'_, 2> {
            HydroSystem {
                particles: &self.p,
                n_real: self.n_real,
                ghosts: &self.ghosts,
                neighbors: &self.nl,
                domain: &self.domain,
                materials: &self.materials,
            }
        }
    }

    /// The limited Monaghan–Gingold viscosity with Balsara (the paper's coefficients).
    pub(crate) fn viscosity() -> AnyViscosity {
        AnyViscosity::Limited(LimitedMonaghanGingold::new(MonaghanGingold::default(), 2.0))
    }

    /// (chunk size, pair cache) of the symmetric runs each test compares with the gather
    /// (chunk size 1); 0 is the default chunk ([`super::sym_chunk`]).
    pub(crate) const CASES: [(usize, bool); 4] = [(7, false), (100, true), (0, false), (0, true)];

    /// Everything the pair passes produce: the second evaluation's outputs (the first one
    /// supplies the lagged velocity gradient of the limiter and the Balsara switch) and the
    /// compatible du/dt after it.
    pub(crate) fn passes<F: Formulation<2>>(b: &Built, f: &mut F) -> Passes {
        let sys = b.sys();
        let (p, n_real) = (&b.p, b.n_real);
        let mut rho = p.rho().to_vec();
        f.pre_step(&sys, &mut rho).unwrap();
        let mut thermo = Thermo::default();
        f.update_aux(&sys, &mut thermo).unwrap();
        let mut out = Derivatives::zeros(n_real);
        f.evaluate(&sys, &thermo, &mut out).unwrap();
        f.evaluate(&sys, &thermo, &mut out).unwrap();
        let v_half: Vec<Vector<2>> = (0..p.len())
            .map(|k| p.vel()[k] + out.dvdt[k.min(n_real - 1)] * 1e-3)
            .collect();
        // du/dt of every particle, the ghosts' copied from their owners (what the
        // integrator hands over).
        let mut dudt0 = out.dudt.clone();
        dudt0.resize(p.len(), 0.0);
        b.ghosts.copy_scalar(n_real, &mut dudt0);
        let mut du = vec![0.0; n_real];
        f.compatible_dudt(&sys, &thermo, &v_half, &dudt0, &mut du);
        // save_state_into writes exactly what save_state returns, into a buffer that held
        // something else (the integrator reuses one from step to step).
        let mut saved = vec![f64::NAN; 7];
        f.save_state_into(&mut saved);
        let want = f.save_state();
        assert!(want.len() > 7, "a state worth saving");
        assert!(
            saved.len() == want.len()
                && saved
                    .iter()
                    .zip(&want)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
            "save_state_into differs from save_state"
        );
        let grad_v = f.velocity_gradient().to_vec();
        assert_eq!(
            grad_v.len(),
            n_real,
            "the formulation keeps ∇v of every real particle"
        );
        Passes {
            out,
            du,
            rho,
            grad_v,
        }
    }

    /// What [`passes`] returns: the derivatives, the compatible du/dt, the summed density and
    /// the formulation's velocity gradient.
    pub(crate) struct Passes {
        pub out: Derivatives<2>,
        pub du: Vec<f64>,
        pub rho: Vec<f64>,
        pub grad_v: Vec<Tensor<2>>,
    }

    /// `run(chunk, cache)` (the pair passes of one formulation) for each of [`CASES`] against
    /// `run(1, false)`, the gather, with [`assert_matches`].
    /// The contract of [`crate::UndoScope::NextEvaluation`] for the formulations `make`
    /// builds: a step that keeps no copy (`saved` stays empty) and is undone after its
    /// evaluation on another state (velocities ×−1.5 for ∇v, densities perturbed for the
    /// pressure-, volume- and normal-dependent fields) leaves the next evaluation, its
    /// compatible pass and the saved state afterwards exactly (bitwise) as a formulation that
    /// never tried it, after each count of earlier evaluations in `warmups` (0: nothing to
    /// promote); a second evaluation in one step is refused with [`HydroError::Undo`].
    ///
    /// [`HydroError::Undo`]: crate::HydroError::Undo
    pub(crate) fn check_next_evaluation_undo<F: Formulation<2>>(
        label: &str,
        make: impl Fn() -> F,
        warmups: &[usize],
    ) {
        let b = Built::new();
        let sys = b.sys();
        let mut moved = Built::new();
        moved.p.vel_mut().iter_mut().for_each(|v| *v *= -1.5);
        for (k, r) in moved.p.rho_mut().iter_mut().enumerate() {
            *r *= 1.0 + 0.2 * (k as f64).sin();
        }
        let sys_moved = moved.sys();
        let n_real = b.n_real;
        let evaluate = |f: &mut F, sys: &HydroSystem<'_, 2>, out: &mut Derivatives<2>| {
            let mut thermo = Thermo::default();
            f.update_aux(sys, &mut thermo).unwrap();
            f.evaluate(sys, &thermo, out).unwrap();
            thermo
        };
        for &warm in warmups {
            let (mut plain, mut undone) = (make(), make());
            for f in [&mut plain, &mut undone] {
                for _ in 0..warm {
                    evaluate(f, &sys, &mut Derivatives::zeros(n_real));
                }
            }
            let mut saved = vec![1.0; 5];
            undone.begin_step(&mut saved, crate::UndoScope::NextEvaluation);
            assert!(saved.is_empty(), "{label}: an RK2 step keeps no copy");
            evaluate(&mut undone, &sys_moved, &mut Derivatives::zeros(n_real));
            undone.undo_step(&saved).unwrap();
            let mut results = Vec::new();
            for f in [&mut plain, &mut undone] {
                let mut out = Derivatives::zeros(n_real);
                let thermo = evaluate(f, &sys, &mut out);
                let v_half: Vec<Vector<2>> = (0..b.p.len())
                    .map(|k| b.p.vel()[k] + out.dvdt[k.min(n_real - 1)] * 1e-3)
                    .collect();
                let mut dudt0 = out.dudt.clone();
                dudt0.resize(b.p.len(), 0.0);
                b.ghosts.copy_scalar(n_real, &mut dudt0);
                let mut du = vec![0.0; n_real];
                f.compatible_dudt(&sys, &thermo, &v_half, &dudt0, &mut du);
                let mut bits: Vec<u64> = out
                    .dvdt
                    .iter()
                    .flat_map(|v| v.iter().map(|x| x.to_bits()))
                    .collect();
                bits.extend(out.dudt.iter().chain(&du).map(|x| x.to_bits()));
                bits.extend(f.save_state().iter().map(|x| x.to_bits()));
                results.push(bits);
            }
            assert!(
                results[0] == results[1],
                "{label}, {warm} earlier evaluations: the undone step left a trace"
            );
        }
        let mut f = make();
        evaluate(&mut f, &sys, &mut Derivatives::zeros(n_real));
        let mut saved = Vec::new();
        f.begin_step(&mut saved, crate::UndoScope::NextEvaluation);
        evaluate(&mut f, &sys, &mut Derivatives::zeros(n_real));
        evaluate(&mut f, &sys, &mut Derivatives::zeros(n_real));
        assert!(
            matches!(f.undo_step(&saved), Err(crate::HydroError::Undo { .. })),
            "{label}: two evaluations in one step must be refused"
        );
    }

    pub(crate) fn check_against_gather(label: &str, run: impl Fn(usize, bool) -> Passes) {
        let gather = run(1, false);
        for (chunk, cache) in CASES {
            let l = format!("{label}, chunk {chunk}, cache {cache}");
            assert_matches(&l, &gather, &run(chunk, cache));
        }
    }

    /// The symmetric passes give what the gather gives, up to the order of each particle's
    /// sum: every output within 1e-12 of its field's largest value (the sums have ~60 terms
    /// of round-off 1e-16 each, and in a near-lattice the forces cancel to ~1e-3 of their
    /// terms; a pair missed, counted twice or given the wrong sign on j's side is off by
    /// ~1e-2). The maximum viscous pressure depends on the first evaluation's velocity
    /// gradient, whose sums round differently, so it too is compared to round-off; |v_ij|
    /// reads no sum and must be equal. Also checks that the scene exercises the viscosity
    /// and the compatible split.
    pub(crate) fn assert_matches(label: &str, gather: &Passes, sym: &Passes) {
        let (g, du_g, s, du_s) = (&gather.out, &gather.du, &sym.out, &sym.du);
        let v = |x: &[Vector<2>]| x.iter().flat_map(|y| y.iter().copied()).collect::<Vec<_>>();
        let t = |x: &[Tensor<2>]| x.iter().flat_map(|y| y.iter().copied()).collect::<Vec<_>>();
        let checks = [
            ("dv/dt", v(&g.dvdt), v(&s.dvdt)),
            ("du/dt", g.dudt.clone(), s.dudt.clone()),
            ("drho/dt", g.drhodt.clone(), s.drhodt.clone()),
            ("dx/dt", v(&g.dxdt), v(&s.dxdt)),
            ("div v", g.div_v.clone(), s.div_v.clone()),
            ("grad v", t(&gather.grad_v), t(&sym.grad_v)),
            ("h ideal", g.h_ideal.clone(), s.h_ideal.clone()),
            ("max Q", g.max_q.clone(), s.max_q.clone()),
            ("compatible du/dt", du_g.clone(), du_s.clone()),
            ("summed density", gather.rho.clone(), sym.rho.clone()),
        ];
        for (what, a, b) in checks {
            let d = rel_diff(a.iter().copied(), b.iter().copied());
            assert!(d < 1e-12, "{label}: {what} differs by {d:e}");
        }
        assert_eq!(g.max_vij, s.max_vij, "{label}");
        assert!(g.max_q.iter().any(|&q| q > 0.0), "{label}: no viscosity");
        assert!(
            du_g.iter().any(|&d| d != 0.0),
            "{label}: no compatible work"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::test_scene::Built;
    use sph_kernels::KernelKind;

    /// A symmetric evaluation in pieces hands over the same accumulators, and leaves the same
    /// cache, as one over all particles, for any piece size (including ones that are not
    /// whole chunks and one larger than the particle count); and every chunk size gives each
    /// particle the same pair sums as the gather (chunk 1) up to the order of the sum.
    /// The compatible pass reads the pairs from the cache's index when the positions and
    /// smoothing lengths are those of the evaluation (no block recomputed, the same bits as the
    /// recomputation), and recomputes every block once a single coordinate has moved by one
    /// ulp (the key), giving the recomputation's bits at the new positions.
    #[test]
    fn compatible_pass_reads_the_index_and_recomputes_after_any_change() {
        let mut b = Built::new();
        let (n, n_real) = (b.p.len(), b.n_real);
        let kernel = KernelKind::WendlandC4;
        // Per pair: (w_i − w_j, |r_ij|); the term uses both sides and the partner's index,
        // so a pair read for the wrong j or the wrong side changes the sums.
        let pieces = |_: usize, p: &Pair<2>, buf: &mut Vec<f64>| buf.extend([p.w_i - p.w_j, p.r]);
        let term = |me: usize, ot: usize, e: &[f64], from_j: bool| {
            let dw = if from_j { -e[0] } else { e[0] };
            dw * e[1] * (1.0 + (ot % 7) as f64) / (1.0 + me as f64)
        };
        let visit =
            |i: usize, p: &Pair<2>, _: &mut (), _: Option<&mut ()>, c: Option<&mut Vec<f64>>| {
                if let Some(c) = c {
                    pieces(i, p, c);
                }
            };
        for chunk in [7, 0] {
            let mut cache = PairCache {
                chunk,
                ..PairCache::default()
            };
            let recompute = |cache: &PairCache, sys: &crate::HydroSystem<'_, 2>| {
                let geo = PairGeometry::of(sys, &kernel);
                let mut out = vec![0.0; n_real];
                // An empty cache of the same chunk size: every block recomputed.
                PairCache {
                    chunk: cache.chunk,
                    ..PairCache::default()
                }
                .compatible_sym(&geo, (n, n_real), 2, &mut out, pieces, term);
                out
            };
            {
                let sys = b.sys();
                let geo = PairGeometry::of(&sys, &kernel);
                cache.evaluate_sym(&geo, true, (n, n_real), (), visit);
                let mut out = vec![0.0; n_real];
                cache.compatible_sym(&geo, (n, n_real), 2, &mut out, pieces, term);
                assert_eq!(cache.recomputed_blocks(), 0, "chunk {chunk}");
                assert!(cache.index.iter().all(|x| !x.js.is_empty()));
                let want = recompute(&cache, &sys);
                assert!(want.iter().any(|&x| x != 0.0));
                assert!(
                    out.iter()
                        .zip(&want)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "chunk {chunk}: indexed pass differs from the recomputation"
                );
            }
            // One coordinate of one particle, one ulp: the key changes.
            let k = n_real / 2;
            let x0 = b.p.pos()[k][0];
            b.p.fields_mut().pos[k][0] = f64::from_bits(x0.to_bits() + 1);
            {
                let sys = b.sys();
                let geo = PairGeometry::of(&sys, &kernel);
                let mut out = vec![0.0; n_real];
                cache.compatible_sym(&geo, (n, n_real), 2, &mut out, pieces, term);
                assert_eq!(
                    cache.recomputed_blocks(),
                    n_real.div_ceil(cache.sym_chunk(n_real)),
                    "chunk {chunk}"
                );
                let want = recompute(&cache, &sys);
                assert!(
                    out.iter()
                        .zip(&want)
                        .all(|(a, b)| a.to_bits() == b.to_bits())
                );
            }
            b.p.fields_mut().pos[k][0] = x0;
        }
    }

    /// The chunk is a function of the real-particle count alone (1024 below 65 536, then
    /// doubling while at least 32 chunks remain, at most 4096); an explicit chunk is kept; a
    /// force-loop piece is whole chunks, at least eight and two per thread.
    #[test]
    fn chunks_are_a_function_of_the_particle_count() {
        for (n, want) in [
            (0, 1024),
            (1, 1024),
            (65_535, 1024),
            (65_536, 2048),
            (131_071, 2048),
            (131_072, 4096),
            (1_000_000, 4096),
            (1 << 30, 4096),
        ] {
            assert_eq!(sym_chunk(n), want, "{n} particles");
            assert_eq!(chunk_or_auto(0, n), want);
            assert_eq!(chunk_or_auto(7, n), 7);
        }
        for threads in [1, 2, 5, 16] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for chunk in [1024, 2048, 4096] {
                let piece = pool.install(|| eval_piece(chunk));
                assert_eq!(piece % chunk, 0, "{threads} threads, chunk {chunk}");
                assert!(piece / chunk >= 8 && piece / chunk >= 2 * threads);
            }
        }
    }

    #[test]
    fn symmetric_evaluation_in_pieces_and_chunks() {
        let b = Built::new();
        let sys = b.sys();
        let kernel = KernelKind::WendlandC4;
        let geo = PairGeometry::of(&sys, &kernel);
        let (n, n_real) = (b.p.len(), b.n_real);
        // (pairs seen, Σ w_i, Σ r_ij) per particle; each pair caches (j, w_i).
        type A = (usize, f64, Vector<2>);
        let visit =
            |i: usize, pr: &Pair<2>, a: &mut A, b: Option<&mut A>, c: Option<&mut Vec<f64>>| {
                if let Some(c) = c {
                    c.extend([pr.j as f64, pr.w_i]);
                }
                *a = (a.0 + 1, a.1 + pr.w_i, a.2 + pr.r_ij);
                if let Some(b) = b {
                    let q = pr.seen_from_j(i);
                    *b = (b.0 + 1, b.1 + q.w_i, b.2 + q.r_ij);
                }
            };
        let zero: A = (0, 0.0, Vector::<2>::zeros());
        let mut gather = PairCache {
            chunk: 1,
            ..PairCache::default()
        };
        let want = gather.evaluate_sym(&geo, false, (n, n_real), zero, visit);
        for chunk in [7, 0] {
            let mut whole = PairCache {
                chunk,
                ..PairCache::default()
            };
            let all = whole.evaluate_sym(&geo, true, (n, n_real), zero, visit);
            for (k, (a, b)) in want.iter().zip(&all).enumerate() {
                assert_eq!(a.0, b.0, "particle {k}: pair count");
                assert!((a.1 - b.1).abs() <= 1e-12 * a.1.abs(), "particle {k}");
                assert!(
                    (a.2 - b.2).norm() <= 1e-12 * (1.0 + a.2.norm()),
                    "particle {k}"
                );
            }
            for piece in [1, 100, 1024, 5000] {
                let mut c = PairCache {
                    chunk,
                    ..PairCache::default()
                };
                let mut got = Vec::new();
                c.evaluate_sym_chunked(
                    &geo,
                    true,
                    (n, n_real),
                    Some(piece),
                    zero,
                    visit,
                    |lo, v| {
                        assert_eq!(lo, got.len(), "pieces arrive in order");
                        got.extend(v);
                    },
                );
                assert!(got == all, "chunk {chunk}, piece {piece}");
                assert_eq!(c.shape, whole.shape);
                assert_eq!(c.blocks, whole.blocks, "chunk {chunk}, piece {piece}");
            }
        }
    }
}
