//! Hand-written cell list: counting sort into cells of side ≥ R_max / k, contiguous cell
//! ranges, (2k + 1)^D stencil, periodic wrap by index arithmetic, ascending rows.

use crate::domain::norm2;
use crate::list::{FillStrategy, NeighborList, assemble};
use crate::{Domain, NeighborError, NeighborSearch};
use rayon::prelude::*;
use sph_core::{Dim, Dimension, Vector};

mod half;

/// Relative margin added to the cell side so that round-off in `floor((x − origin)/w)` can
/// never place two particles closer than R_max in non-adjacent cells.
const CELL_MARGIN: f64 = 1e-9;

/// Cells per particle allowed before the cells are made larger than R_max (sparse clouds with
/// tiny radii would otherwise allocate far more cells than particles). Larger cells stay
/// correct, only slower.
const MAX_CELLS_PER_PARTICLE: usize = 4;

/// The default neighbour search: a uniform grid of cells of side ≥ max R / k.
///
/// Because every cell side is at least the largest support radius over k (k = 1 in 2-D and
/// 3-D, 2 in 1-D), any pair with |r_ij| < max(R_i, R_j) lies at most k cells apart along
/// every axis, so scanning the (2k + 1)^D stencil around each particle's cell and testing the
/// symmetric criterion finds every pair. With a
/// nearly uniform h this is the fastest search; when h varies strongly the cells are sized by
/// the largest R and dense regions become slow (use [`crate::KdTree`] there).
///
/// * **Periodic axes.** The box is tiled exactly by n = ⌊L k / R_max⌋ cells. A stencil cell
///   past a face wraps by index arithmetic and carries the image shift ±L, so
///   r_ij = (x_i − x_j) ± L, bitwise the value [`Domain::displacement`] gives. If n < 2k + 1
///   the reach k is lowered; when fewer than 3 cells fit even at k = 1 (possible since
///   R < L/2 only bounds n ≥ 2) the axis gets one cell and every candidate is tested with the
///   minimum image; still exact, just more candidates.
/// * **Open axes.** The grid spans the particles' bounding box; `lo`/`hi` are ignored.
/// * **Row order.** Ascending: each row is sorted right after its scan, while it is in L1,
///   so [`NeighborList::sort_rows`] is a no-op on the result. Rows are a function of the
///   input only, bitwise identical for any thread count.
/// * **Cell-ordered input.** When the particles are already in the order of
///   [`CellList::cell_order`] (and the fill is [`FillStrategy::Buffered`]), each pair is
///   tested once, from its lower index, and the rows come out ascending without sorting:
///   1.4–1.6× faster at 1e6 particles (docs/performance.md). The table is the same.
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::{CellList, Domain, NeighborSearch};
///
/// let pos: Vec<Vector<2>> = (0..10).map(|i| Vector::<2>::new(i as f64, 0.0)).collect();
/// let radii = vec![1.5; 10];
/// let list = CellList::default().build(&pos, &radii, &Domain::open()).unwrap();
/// assert_eq!(list.row(4), &[3, 5]); // ascending as built
/// assert!(list.rows_sorted());
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CellList {
    /// How rows are written into the table (see [`FillStrategy`]).
    pub fill: FillStrategy,
}

impl CellList {
    /// The cell list's own particle order for this input, as a gather permutation (new
    /// particle `k` is old particle `perm[k]`, usable with [`crate::permute`] or
    /// `sph_core::Particles::reorder`): particles by cell, cells in row-major order (last axis
    /// fastest), ascending index within a cell.
    ///
    /// A build on particles in this order ("cell-ordered memory") tests each pair once
    /// instead of twice and writes ascending rows without sorting them; any other order gets
    /// the full stencil scan. The table is the same either way. The order depends on the
    /// grid, i.e. on the radii and (along open axes) on the bounding box, so particles that
    /// have moved across cells or changed h need a fresh `cell_order` to keep the fast path.
    ///
    /// ```
    /// use sph_core::Vector;
    /// use sph_neighbors::{CellList, Domain, NeighborSearch, permute};
    ///
    /// let pos: Vec<Vector<2>> = (0..40)
    ///     .map(|i| Vector::<2>::new((i * 7 % 40) as f64 * 0.25, (i % 3) as f64 * 0.25))
    ///     .collect();
    /// let radii = vec![0.6; 40];
    /// let domain = Domain::open();
    /// let cells = CellList::default();
    /// let perm = cells.cell_order(&pos, &radii, &domain).unwrap();
    /// let (p2, r2) = (permute(&pos, &perm), permute(&radii, &perm));
    /// // Cell-ordered particles keep their order: the permutation of the result is the identity.
    /// let again = cells.cell_order(&p2, &r2, &domain).unwrap();
    /// assert!(again.iter().enumerate().all(|(k, &p)| k == p));
    /// // Same pairs as the unordered input, relabelled.
    /// let a = cells.build(&pos, &radii, &domain).unwrap();
    /// let b = cells.build(&p2, &r2, &domain).unwrap();
    /// assert_eq!(a.total_pairs(), b.total_pairs());
    /// ```
    pub fn cell_order<const D: usize>(
        &self,
        pos: &[Vector<D>],
        radii: &[f64],
        domain: &Domain<D>,
    ) -> Result<Vec<usize>, NeighborError>
    where
        Dim<D>: Dimension<D>,
    {
        domain.validate(pos, Some((radii, 0.0)))?;
        let r_max = radii.iter().copied().fold(0.0, f64::max);
        let grid = Grid::new(pos, r_max, domain);
        let (_, idx) = slot_order(pos, &grid);
        Ok(idx.into_iter().map(|i| i as usize).collect())
    }
}

/// How one axis of the grid is treated.
#[derive(Debug, Clone, Copy, PartialEq)]
enum AxisMode {
    /// Open: neighbouring cells outside the grid do not exist.
    Open,
    /// Periodic with n ≥ 2k + 1 cells (k the reach): wrap by index, shift by the box length.
    Wrap(f64),
    /// Periodic with a single cell: test every candidate with the minimum image.
    MinImage,
}

/// Stencil reach k wanted along each axis: cells of side ≥ R_max / k, so a (2k + 1)^D block of
/// cells covers every pair. Finer cells cut the candidate volume ((2k + 1) w)^D: in 3-D from
/// 27 R³ (k = 1) to 15.6 R³ (k = 2) or 12.7 R³ before culling (k = 3), against the 4.19 R³ of
/// the ball. But the runs of consecutive cells get shorter (in 3-D at ~60 neighbours, 25 runs
/// of ~9 candidates instead of 9 runs of ~43) and the per-run cost outweighs the saved
/// distance tests: measured at 1e6 (docs/performance.md), k = 2 costs 1.4–1.5 CPU-s against
/// 1.0 for k = 1 in 3-D, and k = 1, 2 are even in 2-D (k = 3 is slower). In 1-D the stencil
/// is a single run whatever k, so there the finer cells are a plain gain.
const fn wanted_reach(d: usize) -> usize {
    match d {
        1 => 2,
        _ => 1,
    }
}

/// The grid geometry, fixed before particles are binned.
#[derive(Debug, Clone, Copy)]
struct Grid<const D: usize> {
    n: [usize; D],
    stride: [usize; D],
    origin: [f64; D],
    inv_w: [f64; D],
    /// Cell side along each axis.
    w: [f64; D],
    /// Stencil half-width in cells along each axis (0 on a single-cell periodic axis).
    reach: [usize; D],
    mode: [AxisMode; D],
    /// Largest support radius: stencil cells farther than this from the home cell are culled.
    r_max: f64,
}

impl<const D: usize> Grid<D> {
    fn new(pos: &[Vector<D>], r_max: f64, domain: &Domain<D>) -> Self {
        let mut lo = [0.0; D];
        let mut ext = [0.0; D];
        for a in 0..D {
            if domain.periodic[a] {
                lo[a] = domain.lo[a];
                ext[a] = domain.length(a);
            } else {
                let (mn, mx) = pos
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(mn, mx), p| {
                        (mn.min(p[a]), mx.max(p[a]))
                    });
                lo[a] = if mn.is_finite() { mn } else { 0.0 };
                ext[a] = if mx.is_finite() { mx - mn } else { 0.0 };
            }
        }
        let max_cells = MAX_CELLS_PER_PARTICLE * pos.len() + 64;
        // Cells of side ≥ R_max (1 + margin) / k along an axis with reach k: any pair closer
        // than R_max is then at most k cells apart along every axis.
        let r_cell = r_max * (1.0 + CELL_MARGIN);
        let mut scale = 1.0;
        loop {
            let mut grid = Self {
                n: [1; D],
                stride: [1; D],
                origin: lo,
                inv_w: [0.0; D],
                w: [0.0; D],
                reach: [0; D],
                mode: [AxisMode::Open; D],
                r_max,
            };
            let mut total = 1usize;
            for a in 0..D {
                let count = |w_min: f64| {
                    let cells = (ext[a] / w_min).floor();
                    if cells.is_finite() && cells >= 1.0 {
                        cells.min(1e15) as usize
                    } else {
                        1
                    }
                };
                let mut k = wanted_reach(D);
                let mut w_min = r_cell * scale / k as f64;
                let mut n = count(w_min);
                if domain.periodic[a] {
                    // A wrapped stencil of 2k + 1 cells must not meet itself: fewer reach
                    // first, then a single cell with the minimum image.
                    while k > 1 && n < 2 * k + 1 {
                        k -= 1;
                        w_min = r_cell * scale / k as f64;
                        n = count(w_min);
                    }
                    if n < 3 {
                        n = 1;
                        k = 0;
                        grid.mode[a] = AxisMode::MinImage;
                    } else {
                        grid.mode[a] = AxisMode::Wrap(ext[a]);
                    }
                } else if n == 1 {
                    // One open cell holds everything; no neighbour cells exist.
                    k = 0;
                }
                let w = if n == 1 {
                    ext[a].max(w_min)
                } else {
                    ext[a] / n as f64
                };
                grid.n[a] = n;
                grid.w[a] = w;
                grid.inv_w[a] = 1.0 / w;
                grid.reach[a] = k;
                total = total.saturating_mul(n);
            }
            if total <= max_cells {
                // Axis D−1 fastest in the linear cell index, axis 0 slowest.
                let mut s = 1;
                for a in (0..D).rev() {
                    grid.stride[a] = s;
                    s *= grid.n[a];
                }
                return grid;
            }
            scale *= (total as f64 / max_cells as f64).powf(1.0 / D as f64) * 1.01;
        }
    }

    fn ncells(&self) -> usize {
        self.n.iter().product()
    }

    #[inline]
    fn coords(&self, p: &Vector<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for a in 0..D {
            let t = ((p[a] - self.origin[a]) * self.inv_w[a]).floor();
            // Clamp: round-off at the top face (and x == max on open axes) maps to the last cell.
            c[a] = if t <= 0.0 {
                0
            } else {
                (t as usize).min(self.n[a] - 1)
            };
        }
        c
    }

    #[inline]
    fn linear(&self, c: &[usize; D]) -> usize {
        let mut k = 0;
        for a in 0..D {
            k += c[a] * self.stride[a];
        }
        k
    }

    /// True if a stencil cell at these offsets may hold a neighbour: the smallest distance
    /// between two points of cells |o_a| apart is Σ ((|o_a| − 1)⁺ w_a)². The gap is shrunk by
    /// the cell margin so that round-off in the binning can never cull a true neighbour.
    #[inline]
    fn reachable(&self, off: &[i64; D]) -> bool {
        let mut g2 = 0.0;
        for a in 0..D {
            let gap = (off[a].unsigned_abs().saturating_sub(1)) as f64 * self.w[a];
            g2 += gap * gap;
        }
        g2 * (1.0 - 4.0 * CELL_MARGIN) < self.r_max * self.r_max
    }

    /// True if the full stencil of cell `c` lies inside the grid without wrapping, so the
    /// precomputed [`Template`] applies.
    #[inline]
    fn interior(&self, c: &[usize; D]) -> bool {
        (0..D).all(|a| {
            self.mode[a] != AxisMode::MinImage
                && c[a] >= self.reach[a]
                && c[a] + self.reach[a] < self.n[a]
        })
    }
}

/// A run of consecutive cells of a particle's stencil (same image shift), so that their
/// particles form one contiguous slot range.
#[derive(Clone, Copy)]
struct StencilCell<const D: usize> {
    /// First cell of the run.
    cell: usize,
    /// One past the last cell of the run.
    cell_end: usize,
    /// Added to x_i − x_j along each axis (0 or ±L): r_ij = (x_i − x_j) + shift.
    shift: [f64; D],
    /// Some axis has a single periodic cell: use the minimum image for every candidate.
    min_image: bool,
}

/// The stencil of an interior cell as runs relative to the home cell: run r covers cells
/// `home + first[r] .. home + first[r] + len[r]` (linear index, no wrap, no shift). Built once
/// per grid by [`stencil`] on a virtual interior cell, so interior and boundary cells list
/// their candidates in the same order.
struct Template {
    first: Vec<isize>,
    len: Vec<usize>,
}

impl Template {
    fn new<const D: usize>(grid: &Grid<D>) -> Option<Self> {
        if (0..D).any(|a| grid.mode[a] == AxisMode::MinImage || grid.n[a] < 2 * grid.reach[a] + 1) {
            return None;
        }
        let c: [usize; D] = std::array::from_fn(|a| grid.reach[a]);
        let home = grid.linear(&c) as isize;
        let mut st = Vec::new();
        stencil(grid, &c, &mut st);
        Some(Self {
            first: st.iter().map(|s| s.cell as isize - home).collect(),
            len: st.iter().map(|s| s.cell_end - s.cell).collect(),
        })
    }
}

/// Enumerate the stencil of cell `c` in lexicographic offset order (axis 0 slowest), offsets
/// −k..=k per axis, culled by [`Grid::reachable`].
fn stencil<const D: usize>(grid: &Grid<D>, c: &[usize; D], out: &mut Vec<StencilCell<D>>) {
    out.clear();
    let mut off: [i64; D] = std::array::from_fn(|a| -(grid.reach[a] as i64));
    'outer: loop {
        let mut cell = 0usize;
        let mut shift = [0.0; D];
        let mut min_image = false;
        let mut valid = grid.reachable(&off);
        for a in 0..D {
            let n = grid.n[a] as i64;
            let t = c[a] as i64 + off[a];
            let t = match grid.mode[a] {
                AxisMode::Open => {
                    if t < 0 || t >= n {
                        valid = false;
                    }
                    t
                }
                AxisMode::Wrap(l) => {
                    // Going below cell 0 reaches the images of the top cells, at x_j − L,
                    // so r_ij = (x_i − x_j) + L; above the top the shift is −L.
                    if t < 0 {
                        shift[a] = l;
                        t + n
                    } else if t >= n {
                        shift[a] = -l;
                        t - n
                    } else {
                        t
                    }
                }
                AxisMode::MinImage => {
                    min_image = true;
                    t
                }
            };
            if valid {
                cell += t as usize * grid.stride[a];
            }
        }
        if valid {
            // The last axis runs fastest, so without a wrap the cells along it are
            // consecutive in the linear index: merge them into one slot range.
            match out.last_mut() {
                Some(prev)
                    if prev.cell_end == cell
                        && prev.shift == shift
                        && prev.min_image == min_image =>
                {
                    prev.cell_end = cell + 1;
                }
                _ => out.push(StencilCell {
                    cell,
                    cell_end: cell + 1,
                    shift,
                    min_image,
                }),
            }
        }
        // Advance the odometer, last axis fastest.
        let mut a = D;
        loop {
            if a == 0 {
                break 'outer;
            }
            a -= 1;
            let k = grid.reach[a] as i64;
            if off[a] < k {
                off[a] += 1;
                break;
            }
            off[a] = -k;
        }
    }
}

/// Particles binned by cell: cell `c` holds sorted slots `start[c]..start[c + 1]`; the arrays
/// below are copies in that slot order so the stencil scan reads contiguous memory whatever the
/// order of the caller's arrays.
struct Binned<const D: usize> {
    grid: Grid<D>,
    start: Vec<usize>,
    /// Positions in slot order, one array per axis (structure of arrays, for the scan).
    x: [Vec<f64>; D],
    r2: Vec<f64>,
    idx: Vec<u32>,
}

fn bin<const D: usize>(pos: &[Vector<D>], radii: &[f64], domain: &Domain<D>) -> Binned<D> {
    let r_max = radii.iter().copied().fold(0.0, f64::max);
    let grid = Grid::new(pos, r_max, domain);
    let (start, idx) = slot_order(pos, &grid);
    let x: [Vec<f64>; D] =
        std::array::from_fn(|a| idx.par_iter().map(|&i| pos[i as usize][a]).collect());
    let r2 = idx
        .par_iter()
        .map(|&i| radii[i as usize] * radii[i as usize])
        .collect();
    Binned {
        grid,
        start,
        x,
        r2,
        idx,
    }
}

/// Counting sort of the particles into the grid's cells (stable: ascending index within a
/// cell): cell `c` holds slots `start[c]..start[c + 1]`, slot `s` is particle `idx[s]`.
fn slot_order<const D: usize>(pos: &[Vector<D>], grid: &Grid<D>) -> (Vec<usize>, Vec<u32>) {
    let cell_of: Vec<usize> = pos
        .par_iter()
        .map(|p| grid.linear(&grid.coords(p)))
        .collect();
    let mut start = vec![0usize; grid.ncells() + 1];
    for &c in &cell_of {
        start[c + 1] += 1;
    }
    for c in 0..grid.ncells() {
        start[c + 1] += start[c];
    }
    let mut next = start[..grid.ncells()].to_vec();
    let mut idx = vec![0u32; pos.len()];
    for (i, &c) in cell_of.iter().enumerate() {
        idx[next[c]] = i as u32;
        next[c] += 1;
    }
    (start, idx)
}

/// The candidates of one stencil run: contiguous slots of the binned arrays.
struct Run<'a, const D: usize> {
    xs: [&'a [f64]; D],
    r2: &'a [f64],
    idx: &'a [u32],
}

/// Candidates per block of the two-stage scan below (a power of two, see the compaction).
const BLOCK: usize = 64;

/// Room for one row's hits, as many as it has candidates: kept per chunk and only grown, so
/// a row costs neither a growth check per run nor zero-filling its candidate count (~7× the
/// hits in 3-D); the hits are then copied once into the chunk buffer.
struct RowSpace(Vec<u32>);

impl RowSpace {
    fn room(&mut self, total: usize) -> &mut [u32] {
        if self.0.len() < total {
            self.0.resize(total, 0);
        }
        &mut self.0[..total]
    }
}

/// Per-chunk scratch of the scan, kept across rows so that no call initialises it.
struct Scratch {
    /// Hit flags of one block, 0 or 1.
    hit: [u64; BLOCK],
    /// Compacted hits of one block.
    tmp: [u32; BLOCK],
}

impl Scratch {
    fn new() -> Self {
        Self {
            hit: [0; BLOCK],
            tmp: [0; BLOCK],
        }
    }
}

/// Write the hits among `run` to `out[cur..]` (in slot order) and return the new cursor;
/// r_ij = (x_i − x_j) + shift. `out[cur..]` must have room for every candidate of the run.
///
/// Two stages per block of candidates: first the hit flags (a straight-line loop over
/// structure-of-arrays data that the compiler can vectorise), then a branch-free compaction
/// (write every candidate, advance only on a hit: the hit pattern is unpredictable, a branch
/// would mispredict on about one candidate in four). Writing into a row sized once for all
/// candidates avoids a growth check and a copy per run, which dominate for short runs.
#[inline]
fn scan<const D: usize, const SHIFT: bool>(
    pi: &[f64; D],
    shift: &[f64; D],
    ri2: f64,
    run: &Run<'_, D>,
    scratch: &mut Scratch,
    out: &mut [u32],
    mut cur: usize,
) -> usize {
    let Scratch { hit, tmp } = scratch;
    let n = run.idx.len();
    let mut start = 0;
    while start < n {
        let len = (n - start).min(BLOCK);
        let xs: [&[f64]; D] = std::array::from_fn(|a| &run.xs[a][start..start + len]);
        let r2 = &run.r2[start..start + len];
        for (k, (h, &rj2)) in hit[..len].iter_mut().zip(r2).enumerate() {
            let mut d2 = 0.0;
            for a in 0..D {
                // Same operations as `Domain::displacement`: (x_i − x_j), then ± L.
                let d = if SHIFT {
                    (pi[a] - xs[a][k]) + shift[a]
                } else {
                    pi[a] - xs[a][k]
                };
                d2 += d * d;
            }
            // |r_ij| < max(R_i, R_j), as max(R_i², R_j²) without the max.
            // Stored as a full-width integer: a 0/1 per lane without packing to bytes.
            *h = ((d2 < ri2) | (d2 < rj2)) as u64;
        }
        // Compact into a block-sized buffer: `cnt & (BLOCK − 1)` == cnt (cnt < len ≤ BLOCK)
        // lets the compiler drop the bounds check from the serial loop.
        let mut cnt = 0;
        for (&h, &j) in hit[..len].iter().zip(&run.idx[start..start + len]) {
            tmp[cnt & (BLOCK - 1)] = j;
            cnt += h as usize;
        }
        out[cur..cur + cnt].copy_from_slice(&tmp[..cnt]);
        cur += cnt;
        start += len;
    }
    cur
}

/// As [`scan`], with the minimum image for every candidate (an axis has one cell).
fn scan_min_image<const D: usize>(
    domain: &Domain<D>,
    pi: &Vector<D>,
    ri2: f64,
    run: &Run<'_, D>,
    out: &mut [u32],
    mut cur: usize,
) -> usize {
    let min_image = domain.min_image();
    for (k, (&rj2, &j)) in run.r2.iter().zip(run.idx).enumerate() {
        let pj = Vector::<D>::from_fn(|a, _| run.xs[a][k]);
        let d2 = norm2(&min_image.displacement(pi, &pj));
        if d2 < ri2 || d2 < rj2 {
            out[cur] = j;
            cur += 1;
        }
    }
    cur
}

/// The stencil scan of one particle, with per-chunk caches: the boundary-cell stencil
/// (consecutive particles in the same cell, the common case with cell-ordered memory, share
/// it; it is a function of the cell, so the cache cannot change a row), the block scratch and
/// the row space. Used by the full scan and by the half-stencil build.
struct RowScanner<'a, const D: usize> {
    b: &'a Binned<D>,
    tpl: Option<&'a Template>,
    domain: &'a Domain<D>,
    st: Vec<StencilCell<D>>,
    cached: Option<[usize; D]>,
    scratch: Scratch,
    candidates: RowSpace,
}

impl<'a, const D: usize> RowScanner<'a, D> {
    fn new(b: &'a Binned<D>, tpl: Option<&'a Template>, domain: &'a Domain<D>) -> Self {
        Self {
            b,
            tpl,
            domain,
            st: Vec::with_capacity(27),
            cached: None,
            scratch: Scratch::new(),
            candidates: RowSpace(Vec::new()),
        }
    }

    /// Append to `out` the particle index of every candidate in slots ≥ `lo_min` of the
    /// stencil of a particle at `pi` with R² = `ri2` that is a pair (|r| < max(R_i, R_j)),
    /// the particle itself included if its slot is in range. Returns true when the runs were
    /// scanned in ascending slot order (an interior cell: no wrapped run).
    fn scan_row(&mut self, pi: &Vector<D>, ri2: f64, lo_min: usize, out: &mut Vec<u32>) -> bool {
        let b = self.b;
        let c = b.grid.coords(pi);
        let pa: [f64; D] = std::array::from_fn(|a| pi[a]);
        let clip = |lo: usize, hi: usize| (lo.max(lo_min), hi);
        let run = |lo: usize, hi: usize| Run {
            xs: std::array::from_fn(|a| &b.x[a][lo..hi]),
            r2: &b.r2[lo..hi],
            idx: &b.idx[lo..hi],
        };
        match self.tpl {
            // Interior cell: runs at fixed offsets from the home cell, no shifts, in ascending
            // slot order.
            Some(t) if b.grid.interior(&c) => {
                let home = b.grid.linear(&c) as isize;
                let runs = t.first.iter().zip(&t.len).filter_map(|(&f, &l)| {
                    let c0 = (home + f) as usize;
                    let (lo, hi) = clip(b.start[c0], b.start[c0 + l]);
                    (lo < hi).then_some((lo, hi))
                });
                let total: usize = runs.clone().map(|(lo, hi)| hi - lo).sum();
                let row = self.candidates.room(total);
                let mut cur = 0;
                for (lo, hi) in runs {
                    let r = run(lo, hi);
                    cur = scan::<D, false>(&pa, &[0.0; D], ri2, &r, &mut self.scratch, row, cur);
                }
                out.extend_from_slice(&row[..cur]);
                true
            }
            _ => {
                if self.cached != Some(c) {
                    stencil(&b.grid, &c, &mut self.st);
                    self.cached = Some(c);
                }
                let total: usize = self
                    .st
                    .iter()
                    .map(|sc| {
                        let (lo, hi) = clip(b.start[sc.cell], b.start[sc.cell_end]);
                        hi.saturating_sub(lo)
                    })
                    .sum();
                let row = self.candidates.room(total);
                let mut cur = 0;
                for sc in &self.st {
                    let (lo, hi) = clip(b.start[sc.cell], b.start[sc.cell_end]);
                    if lo >= hi {
                        continue;
                    }
                    let r = run(lo, hi);
                    cur = if sc.min_image {
                        scan_min_image(self.domain, pi, ri2, &r, row, cur)
                    } else {
                        scan::<D, true>(&pa, &sc.shift, ri2, &r, &mut self.scratch, row, cur)
                    };
                }
                out.extend_from_slice(&row[..cur]);
                false
            }
        }
    }
}

impl<const D: usize> NeighborSearch<D> for CellList
where
    Dim<D>: Dimension<D>,
{
    fn build_into(
        &self,
        pos: &[Vector<D>],
        radii: &[f64],
        domain: &Domain<D>,
        out: &mut NeighborList,
    ) -> Result<(), NeighborError> {
        domain.validate(pos, Some((radii, 0.0)))?;
        let b = bin(pos, radii, domain);
        let b = &b;
        let tpl = Template::new(&b.grid);
        let tpl = tpl.as_ref();
        // Cell-ordered input (see `cell_order`): rows come out ascending without a sort. In
        // 3-D the half stencil (every pair tested once, the lower rows by transposition) is
        // faster; in 2-D, where the stencil holds fewer candidates per neighbour (9/π ≈ 2.9
        // against 81/(4π) ≈ 6.4 in 3-D), the transposition costs more than the distance tests
        // it saves, and the full scan is faster (measured, docs/performance.md, 2026-12-18).
        // 1-D (5 cells of R/2: 2.5 candidates per neighbour) takes the full scan on the same
        // argument; it was not timed. The two-pass fill keeps the full scan (it exists to avoid buffers).
        let cell_ordered = b.idx.iter().enumerate().all(|(s, &i)| i as usize == s);
        if self.fill == FillStrategy::Buffered && cell_ordered && D == 3 {
            half::build(b, pos, tpl, domain, out);
            return Ok(());
        }
        let make_row = || {
            let mut sc = RowScanner::new(b, tpl, domain);
            move |i: usize, buf: &mut Vec<u32>| {
                let before = buf.len();
                let in_slot_order = sc.scan_row(&pos[i], radii[i] * radii[i], 0, buf);
                // The scan keeps i itself (d = 0 < R_i), which sits in exactly one stencil
                // cell (the stencil cells are distinct): drop it here rather than test j ≠ i
                // for every candidate.
                let me = i as u32;
                let at = buf[before..].iter().position(|&j| j == me);
                if cell_ordered && in_slot_order {
                    // Slot order is index order: the row is ascending as scanned; keep it so.
                    if let Some(p) = at {
                        buf.remove(before + p);
                    }
                    return;
                }
                if let Some(p) = at {
                    buf.swap_remove(before + p);
                }
                // Ascending rows, sorted while the row is in L1: the simulation needs sorted
                // rows after every build, and a separate pass over the whole table costs about
                // twice as much (docs/performance.md). `sort_rows` is then a no-op.
                buf[before..].sort_unstable();
            }
        };
        assemble(pos.len(), self.fill, out, make_row);
        out.sorted = true;
        Ok(())
    }

    fn name(&self) -> &'static str {
        "cell list"
    }
}

/// What a cell-list build would cost against what the table holds, estimated from the grid
/// alone (no distance tests): `(candidates, pairs)`, summed over every `stride`-th particle
/// (a fixed sample, so the result is a function of the input only). Candidates are the
/// particles in each sampled particle's stencil; pairs are its expected gather neighbours,
/// the number density of its own cell times the volume of its ball. `None` when the input is
/// invalid (the search then reports it).
pub(crate) fn work_estimate<const D: usize>(
    pos: &[Vector<D>],
    radii: &[f64],
    domain: &Domain<D>,
    stride: usize,
) -> Option<(f64, f64)>
where
    Dim<D>: Dimension<D>,
{
    if pos.is_empty() || domain.validate(pos, Some((radii, 0.0))).is_err() {
        return None;
    }
    let r_max = radii.iter().copied().fold(0.0, f64::max);
    let grid = Grid::new(pos, r_max, domain);
    let mut start = vec![0usize; grid.ncells() + 1];
    for p in pos {
        start[grid.linear(&grid.coords(p)) + 1] += 1;
    }
    for k in 1..start.len() {
        start[k] += start[k - 1];
    }
    let cell_volume: f64 = grid.w.iter().product();
    let ball = match D {
        1 => 2.0,
        2 => std::f64::consts::PI,
        3 => 4.0 * std::f64::consts::PI / 3.0,
        // Only D ≤ 3 has a `Dimension`; the enclosing cube keeps the estimate an upper bound.
        _ => 2f64.powi(D as i32),
    };
    let mut st = Vec::new();
    let (mut cand, mut pairs) = (0.0, 0.0);
    for i in (0..pos.len()).step_by(stride.max(1)) {
        let c = grid.coords(&pos[i]);
        stencil(&grid, &c, &mut st);
        cand += st
            .iter()
            .map(|s| (start[s.cell_end] - start[s.cell]) as f64)
            .sum::<f64>();
        let home = grid.linear(&c);
        let n_home = (start[home + 1] - start[home]) as f64;
        pairs += n_home / cell_volume * ball * radii[i].powi(D as i32);
    }
    Some((cand, pairs))
}
