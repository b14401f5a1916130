//! Morton (Z-order) reordering of particle arrays.

use crate::{Domain, NeighborError};
use rayon::prelude::*;
use sph_core::{Dim, Dimension, Vector};

/// Spread the low 21 bits of `x` so that bit k lands at bit 3k.
#[inline]
fn spread3(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Spread the low 32 bits of `x` so that bit k lands at bit 2k.
#[inline]
fn spread2(x: u64) -> u64 {
    let mut x = x & 0xffff_ffff;
    x = (x | (x << 16)) & 0x0000_ffff_0000_ffff;
    x = (x | (x << 8)) & 0x00ff_00ff_00ff_00ff;
    x = (x | (x << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
    x = (x | (x << 2)) & 0x3333_3333_3333_3333;
    x = (x | (x << 1)) & 0x5555_5555_5555_5555;
    x
}

/// Bits of resolution per axis: 21 in 3-D and 31 in 2-D (both fit a u64 key), 52 in 1-D (the
/// f64 mantissa; more would not separate distinct coordinates).
fn bits_per_axis(d: usize) -> u32 {
    match d {
        1 => 52,
        2 => 31,
        _ => 21,
    }
}

/// Per axis, the lower end and the extent the keys quantise on: the box along periodic axes,
/// the particles' bounding box along open ones (lower end 0 and extent 0 where there are none,
/// or where the extent is not finite).
fn spans<const D: usize>(pos: &[Vector<D>], domain: &Domain<D>) -> ([f64; D], [f64; D]) {
    let mut lo = [0.0; D];
    let mut ext = [0.0; D];
    for a in 0..D {
        let (mn, mx) = if domain.periodic[a] {
            (domain.lo[a], domain.hi[a])
        } else {
            pos.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(mn, mx), p| {
                    (mn.min(p[a]), mx.max(p[a]))
                })
        };
        lo[a] = if mn.is_finite() { mn } else { 0.0 };
        let e = mx - mn;
        ext[a] = if e.is_finite() && e > 0.0 { e } else { 0.0 };
    }
    (lo, ext)
}

/// Morton key of every particle: each coordinate is quantised on the box (periodic axes) or on
/// the particles' bounding box (open axes) and the bits are interleaved, axis 0 lowest.
pub fn morton_keys<const D: usize>(
    pos: &[Vector<D>],
    domain: &Domain<D>,
) -> Result<Vec<u64>, NeighborError>
where
    Dim<D>: Dimension<D>,
{
    domain.validate(pos, None)?;
    let bits = bits_per_axis(D);
    let cells = ((1u64 << bits) - 1) as f64;
    let (lo, ext) = spans(pos, domain);
    let scale = ext.map(|e| if e > 0.0 { cells / e } else { 0.0 });
    Ok(pos
        .par_iter()
        .map(|p| {
            let mut q = [0u64; D];
            for a in 0..D {
                // `as u64` saturates, and the min clamps the top face, so every key is in range.
                q[a] = (((p[a] - lo[a]) * scale[a]).max(0.0) as u64).min(cells as u64);
            }
            match D {
                1 => q[0],
                2 => spread2(q[0]) | (spread2(q[1]) << 1),
                _ => spread3(q[0]) | (spread3(q[1]) << 1) | (spread3(q[2]) << 2),
            }
        })
        .collect())
}

/// A Morton (Z-order) permutation of the particles: a *gather* permutation, i.e. new particle
/// `k` is old particle `perm[k]`, directly usable with `sph_core::Particles::reorder` or
/// [`permute`].
///
/// Sorting by Morton key puts particles that are close in space close in memory, so a pair
/// loop over a neighbour table walks memory nearly in order. The sort is stable (equal keys keep
/// ascending index), so the permutation is deterministic and independent of the thread count.
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::{Domain, morton_order, permute};
///
/// let pos = vec![
///     Vector::<2>::new(1.0, 1.0),
///     Vector::<2>::new(0.0, 0.0),
///     Vector::<2>::new(1.0, 0.0),
///     Vector::<2>::new(0.0, 1.0),
/// ];
/// let perm = morton_order(&pos, &Domain::open()).unwrap();
/// // Z order: (0,0), (1,0), (0,1), (1,1).
/// assert_eq!(perm, vec![1, 2, 3, 0]);
/// let sorted = permute(&pos, &perm);
/// assert_eq!(sorted[0], Vector::<2>::new(0.0, 0.0));
/// ```
pub fn morton_order<const D: usize>(
    pos: &[Vector<D>],
    domain: &Domain<D>,
) -> Result<Vec<usize>, NeighborError>
where
    Dim<D>: Dimension<D>,
{
    let keys = morton_keys(pos, domain)?;
    let mut perm: Vec<usize> = (0..pos.len()).collect();
    perm.par_sort_by_key(|&i| keys[i]);
    Ok(perm)
}

/// A *tiled* Morton permutation: the particles are binned on a grid of cells of the mean
/// spacing ((volume / N)^(1/D) over the box, or the particles' bounding box along open axes),
/// the grid is cut into tiles of `2^tile_bits` cells per axis, the tiles are taken in Morton
/// order and the cells inside a tile in row order (axis 0 fastest). A gather permutation
/// like [`morton_order`], stable, independent of the thread count.
///
/// Why not plain Z order: on a lattice, row order keeps each neighbour row in a few long runs
/// of consecutive indices, which the hardware prefetcher streams; Z order splits it into many
/// short runs (measured: a gather pair loop 15 % slower in 2-D). Tiles give both: a block of
/// consecutive particles is spatially compact (what chunked symmetric pair passes need), and
/// inside it neighbours sit in row runs.
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::{Domain, tiled_morton_order};
///
/// // A 4 × 4 lattice, tiles of 2 × 2 cells: the first four particles are the lower-left tile,
/// // in row order.
/// let pos: Vec<Vector<2>> = (0..16)
///     .map(|k| Vector::<2>::new((k % 4) as f64 + 0.5, (k / 4) as f64 + 0.5))
///     .collect();
/// let domain = Domain::periodic(Vector::<2>::zeros(), Vector::<2>::new(4.0, 4.0));
/// let perm = tiled_morton_order(&pos, &domain, 1).unwrap();
/// assert_eq!(&perm[..4], &[0, 1, 4, 5]);
/// assert_eq!(&perm[4..8], &[2, 3, 6, 7]);
/// ```
pub fn tiled_morton_order<const D: usize>(
    pos: &[Vector<D>],
    domain: &Domain<D>,
    tile_bits: u32,
) -> Result<Vec<usize>, NeighborError>
where
    Dim<D>: Dimension<D>,
{
    domain.validate(pos, None)?;
    let n = pos.len().max(1) as f64;
    let (lo, ext) = spans(pos, domain);
    // Mean spacing over the axes with extent (a flat axis has one cell).
    let live: Vec<f64> = ext.iter().copied().filter(|&e| e > 0.0).collect();
    let volume: f64 = live.iter().product();
    let cell = if live.is_empty() {
        1.0
    } else {
        (volume / n).powf(1.0 / live.len() as f64)
    };
    // Cells per axis, capped so that the tile index keeps within the key's Morton bits.
    let tb = tile_bits.min(bits_per_axis(D) - 1);
    let max_cells = (1u64 << bits_per_axis(D)) - 1;
    let per_tile = 1u64 << tb;
    let mut cells = [1u64; D];
    for a in 0..D {
        if ext[a] > 0.0 {
            cells[a] = ((ext[a] / cell).ceil() as u64).clamp(1, max_cells);
        }
    }
    let keys: Vec<(u64, u64)> = pos
        .par_iter()
        .map(|p| {
            let mut tile = [0u64; D];
            let mut inner = 0u64;
            for a in (0..D).rev() {
                let c = if ext[a] > 0.0 {
                    (((p[a] - lo[a]) / ext[a] * cells[a] as f64).max(0.0) as u64).min(cells[a] - 1)
                } else {
                    0
                };
                tile[a] = c >> tb;
                inner = inner * per_tile + (c & (per_tile - 1));
            }
            let t = match D {
                1 => tile[0],
                2 => spread2(tile[0]) | (spread2(tile[1]) << 1),
                _ => spread3(tile[0]) | (spread3(tile[1]) << 1) | (spread3(tile[2]) << 2),
            };
            (t, inner)
        })
        .collect();
    let mut perm: Vec<usize> = (0..pos.len()).collect();
    perm.par_sort_by_key(|&i| keys[i]);
    Ok(perm)
}

/// Apply a gather permutation to a slice: `out[k] = v[perm[k]]`. Panics if an entry of `perm`
/// is out of range (use `Particles::reorder` for a checked, in-place version).
pub fn permute<T: Clone + Send + Sync>(v: &[T], perm: &[usize]) -> Vec<T> {
    perm.par_iter().map(|&p| v[p].clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The magic-number spreads against a bit-by-bit reference.
    #[test]
    fn spreads_match_bit_loop() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..1000 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let (v3, v2) = (x >> 43, x >> 32);
            let (mut r3, mut r2) = (0u64, 0u64);
            for b in 0..21 {
                r3 |= ((v3 >> b) & 1) << (3 * b);
            }
            for b in 0..32 {
                r2 |= ((v2 >> b) & 1) << (2 * b);
            }
            assert_eq!(spread3(v3), r3);
            assert_eq!(spread2(v2), r2);
        }
    }
}
