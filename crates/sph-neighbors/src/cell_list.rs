//! Hand-written cell list: counting sort into cells of side ≥ R_max, contiguous cell ranges,
//! 3^D stencil, periodic wrap by index arithmetic.

use crate::domain::norm2;
use crate::list::{FillStrategy, NeighborList, assemble};
use crate::{Domain, NeighborError, NeighborSearch};
use rayon::prelude::*;
use sph_core::{Dim, Dimension, Vector};

/// Relative margin added to the cell side so that round-off in `floor((x − origin)/w)` can
/// never place two particles closer than R_max in non-adjacent cells.
const CELL_MARGIN: f64 = 1e-9;

/// Cells per particle allowed before the cells are made larger than R_max (sparse clouds with
/// tiny radii would otherwise allocate far more cells than particles). Larger cells stay
/// correct, only slower.
const MAX_CELLS_PER_PARTICLE: usize = 4;

/// The default neighbour search: a uniform grid of cells of side ≥ max R.
///
/// Because every cell side is at least the largest support radius, any pair with
/// |r_ij| < max(R_i, R_j) lies in the same or an adjacent cell, so scanning the 3^D stencil
/// around each particle's cell and testing the symmetric criterion finds every pair. With a
/// nearly uniform h this is the fastest search; when h varies strongly the cells are sized by
/// the largest R and dense regions become slow (use [`crate::KdTree`] there).
///
/// * **Periodic axes.** The box is tiled exactly by n = ⌊L / R_max⌋ cells. A stencil cell past
///   a face wraps by index arithmetic and carries the image shift ±L, so
///   r_ij = (x_i − x_j) ± L, bitwise the value [`Domain::displacement`] gives. When fewer than
///   3 cells fit (n < 3, possible since R < L/2 only bounds n ≥ 2) the axis gets one cell and
///   every candidate is tested with the minimum image; still exact, just more candidates.
/// * **Open axes.** The grid spans the particles' bounding box; `lo`/`hi` are ignored.
/// * **Row order.** Stencil cells in lexicographic order of their offsets (−1, 0, +1 per axis,
///   axis 0 slowest), and within a cell by ascending particle index (the counting sort is
///   stable). This is a function of the input only, so rows are bitwise identical for any
///   thread count; call [`NeighborList::sort_rows`] for ascending order.
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::{CellList, Domain, NeighborSearch};
///
/// let pos: Vec<Vector<2>> = (0..10).map(|i| Vector::<2>::new(i as f64, 0.0)).collect();
/// let radii = vec![1.5; 10];
/// let list = CellList::default().build(&pos, &radii, &Domain::open()).unwrap();
/// let mut row = list.row(4).to_vec();
/// row.sort();
/// assert_eq!(row, vec![3, 5]);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CellList {
    /// How rows are written into the table (see [`FillStrategy`]).
    pub fill: FillStrategy,
}

/// How one axis of the grid is treated.
#[derive(Debug, Clone, Copy, PartialEq)]
enum AxisMode {
    /// Open: neighbouring cells outside the grid do not exist.
    Open,
    /// Periodic with n ≥ 3 cells: wrap by index, shift by the box length.
    Wrap(f64),
    /// Periodic with a single cell: test every candidate with the minimum image.
    MinImage,
}

/// The grid geometry, fixed before particles are binned.
#[derive(Debug, Clone, Copy)]
struct Grid<const D: usize> {
    n: [usize; D],
    stride: [usize; D],
    origin: [f64; D],
    inv_w: [f64; D],
    mode: [AxisMode; D],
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
        let mut w_min = r_max * (1.0 + CELL_MARGIN);
        loop {
            let mut grid = Self {
                n: [1; D],
                stride: [1; D],
                origin: lo,
                inv_w: [0.0; D],
                mode: [AxisMode::Open; D],
            };
            let mut total = 1usize;
            for a in 0..D {
                let cells = (ext[a] / w_min).floor();
                let mut n = if cells.is_finite() && cells >= 1.0 {
                    cells.min(1e15) as usize
                } else {
                    1
                };
                if domain.periodic[a] {
                    if n < 3 {
                        n = 1;
                        grid.mode[a] = AxisMode::MinImage;
                    } else {
                        grid.mode[a] = AxisMode::Wrap(ext[a]);
                    }
                }
                let w = if n == 1 {
                    ext[a].max(w_min)
                } else {
                    ext[a] / n as f64
                };
                grid.n[a] = n;
                grid.inv_w[a] = 1.0 / w;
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
            w_min *= (total as f64 / max_cells as f64).powf(1.0 / D as f64) * 1.01;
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

/// Enumerate the stencil of cell `c` in lexicographic offset order (axis 0 slowest).
fn stencil<const D: usize>(grid: &Grid<D>, c: &[usize; D], out: &mut Vec<StencilCell<D>>) {
    out.clear();
    let mut off = [-1i64; D];
    for a in 0..D {
        if grid.mode[a] == AxisMode::MinImage {
            off[a] = 0;
        }
    }
    'outer: loop {
        let mut cell = 0usize;
        let mut shift = [0.0; D];
        let mut min_image = false;
        let mut valid = true;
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
            // The last axis runs fastest, so without a wrap the three cells along it are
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
            let top = if grid.mode[a] == AxisMode::MinImage {
                0
            } else {
                1
            };
            if off[a] < top {
                off[a] += 1;
                break;
            }
            off[a] = if grid.mode[a] == AxisMode::MinImage {
                0
            } else {
                -1
            };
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
    let cell_of: Vec<usize> = pos
        .par_iter()
        .map(|p| grid.linear(&grid.coords(p)))
        .collect();
    // Counting sort (stable: ascending index within a cell).
    let mut start = vec![0usize; grid.ncells() + 1];
    for &c in &cell_of {
        start[c + 1] += 1;
    }
    for c in 0..grid.ncells() {
        start[c + 1] += start[c];
    }
    let mut next = start[..grid.ncells()].to_vec();
    let n = pos.len();
    let mut idx = vec![0u32; n];
    for (i, &c) in cell_of.iter().enumerate() {
        idx[next[c]] = i as u32;
        next[c] += 1;
    }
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

/// The candidates of one stencil run: contiguous slots of the binned arrays.
struct Run<'a, const D: usize> {
    xs: [&'a [f64]; D],
    r2: &'a [f64],
    idx: &'a [u32],
}

/// Candidates per block of the two-stage scan below.
const BLOCK: usize = 64;

/// Append the hits among `run` to `buf` (in slot order), r_ij = (x_i − x_j) + shift.
///
/// Two stages per block of candidates: first the hit flags (a straight-line loop over
/// structure-of-arrays data that the compiler can vectorise), then a branch-free compaction
/// (write every candidate, advance only on a hit: the hit pattern is unpredictable, a branch
/// would mispredict on about one candidate in seven).
#[inline]
fn scan_shifted<const D: usize>(
    pi: &[f64; D],
    shift: &[f64; D],
    ri2: f64,
    me: u32,
    run: &Run<'_, D>,
    buf: &mut Vec<u32>,
) {
    let n = run.idx.len();
    let mut hit = [false; BLOCK];
    let mut tmp = [0u32; BLOCK];
    let mut start = 0;
    while start < n {
        let len = (n - start).min(BLOCK);
        let xs: [&[f64]; D] = std::array::from_fn(|a| &run.xs[a][start..start + len]);
        let r2 = &run.r2[start..start + len];
        for (k, (h, &rj2)) in hit[..len].iter_mut().zip(r2).enumerate() {
            let mut d2 = 0.0;
            for a in 0..D {
                let d = (pi[a] - xs[a][k]) + shift[a];
                d2 += d * d;
            }
            // |r_ij| < max(R_i, R_j), as max(R_i², R_j²) without the max.
            *h = (d2 < ri2) | (d2 < rj2);
        }
        let mut cnt = 0;
        for (&h, &j) in hit[..len].iter().zip(&run.idx[start..start + len]) {
            tmp[cnt] = j;
            cnt += (h & (j != me)) as usize;
        }
        buf.extend_from_slice(&tmp[..cnt]);
        start += len;
    }
}

/// As [`scan_shifted`], with the minimum image for every candidate (an axis has one cell).
fn scan_min_image<const D: usize>(
    domain: &Domain<D>,
    pi: &Vector<D>,
    ri2: f64,
    me: u32,
    run: &Run<'_, D>,
    buf: &mut Vec<u32>,
) {
    for (k, (&rj2, &j)) in run.r2.iter().zip(run.idx).enumerate() {
        let pj = Vector::<D>::from_fn(|a, _| run.xs[a][k]);
        let d2 = norm2(&domain.displacement(pi, &pj));
        if (d2 < ri2 || d2 < rj2) && j != me {
            buf.push(j);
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
        let make_row = || {
            // Per-chunk cache: consecutive particles in the same cell (the common case with
            // cell-ordered memory) share the stencil. The stencil is a function of the cell, so
            // the cache cannot change a row.
            let mut st: Vec<StencilCell<D>> = Vec::with_capacity(27);
            let mut cached: Option<[usize; D]> = None;
            move |i: usize, buf: &mut Vec<u32>| {
                let pi = pos[i];
                let c = b.grid.coords(&pi);
                if cached != Some(c) {
                    stencil(&b.grid, &c, &mut st);
                    cached = Some(c);
                }
                let ri2 = radii[i] * radii[i];
                let me = i as u32;
                let pa: [f64; D] = std::array::from_fn(|a| pi[a]);
                for s in &st {
                    let (lo, hi) = (b.start[s.cell], b.start[s.cell_end]);
                    let xs: [&[f64]; D] = std::array::from_fn(|a| &b.x[a][lo..hi]);
                    let run = Run {
                        xs,
                        r2: &b.r2[lo..hi],
                        idx: &b.idx[lo..hi],
                    };
                    if s.min_image {
                        scan_min_image(domain, &pi, ri2, me, &run, buf);
                    } else {
                        scan_shifted(&pa, &s.shift, ri2, me, &run, buf);
                    }
                }
            }
        };
        assemble(pos.len(), self.fill, out, make_row);
        Ok(())
    }

    fn name(&self) -> &'static str {
        "cell list"
    }
}
