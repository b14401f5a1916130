//! The half-stencil build, used when the caller's particles are already in the cell list's own
//! slot order ([`super::CellList::cell_order`]): every unordered pair is tested once, from its
//! lower index, and the rows come out ascending without a sort.
//!
//! With slot order equal to index order, the candidates of slot s that lie above s are a
//! suffix of its stencil runs, so clipping each run at s + 1 halves the distance tests. The
//! upper row U(s) = {t > s : pair} is written at once; the lower row L(t) = {s < t : t ∈ U(s)}
//! is its transpose, collected per destination chunk from the source chunks in ascending
//! order, so L(t) is ascending too, and row t = L(t) ++ U(t) is ascending because
//! L(t) < t < U(t). The table equals the full scan's bitwise (the rows are the same sets,
//! both ascending); the tests check it.

use super::{Binned, RowScanner, Template};
use crate::Domain;
use crate::list::{CHUNK, NeighborList, TableAppender, wave_size};
use rayon::prelude::*;
use sph_core::Vector;

/// Entries `[t, s]` for rows t of one destination chunk, found by slot s < t.
type Lower = Vec<[u32; 2]>;

/// What one source chunk produces: its upper rows and, per destination chunk, the transposed
/// entries for the lower rows.
#[derive(Default)]
struct Upper {
    lens: Vec<u32>,
    data: Vec<u32>,
    /// (destination chunk, entries), one bucket per destination chunk.
    buckets: Vec<(usize, Lower)>,
}

/// One destination chunk's row lengths and its lower rows (the upper ones stay in the
/// chunk's [`Upper`]), written into the table by [`write_rows`].
#[derive(Default)]
struct Rows {
    lens: Vec<u32>,
    /// Start of each lower row in `lower` (chunk-local CSR), then a fill cursor.
    lstart: Vec<u32>,
    cursor: Vec<u32>,
    lower: Vec<u32>,
}

/// Build the table of cell-ordered particles (`b.idx` is the identity) into `out`.
///
/// Work is split into the same fixed chunks of [`CHUNK`] slots as the full scan and processed
/// in waves of chunks; after a wave's upper rows, every destination chunk of the wave is
/// complete (its lower entries come from chunks at or below it), so its rows are finished
/// and appended in chunk order. Rows therefore do not depend on the thread count, and the
/// transient memory is one wave's buffers plus the entries waiting for later chunks.
pub(super) fn build<const D: usize>(
    b: &Binned<D>,
    pos: &[Vector<D>],
    tpl: Option<&Template>,
    domain: &Domain<D>,
    out: &mut NeighborList,
) {
    let n = pos.len();
    let nchunks = n.div_ceil(CHUNK);
    let range = |c: usize| c * CHUNK..((c + 1) * CHUNK).min(n);
    let wave = wave_size(nchunks);
    let mut src: Vec<Upper> = (0..wave).map(|_| Upper::default()).collect();
    let mut dst: Vec<Rows> = (0..wave).map(|_| Rows::default()).collect();
    let mut pending: Vec<Vec<Lower>> = (0..nchunks).map(|_| Vec::new()).collect();
    let mut table = TableAppender::new(out, n);
    for w0 in (0..nchunks).step_by(wave) {
        let w1 = (w0 + wave).min(nchunks);
        src[..w1 - w0]
            .par_iter_mut()
            .enumerate()
            .for_each(|(q, u)| {
                let r = range(w0 + q);
                let len = r.len();
                let mut sc = RowScanner::new(b, tpl, domain);
                let Upper {
                    lens,
                    data,
                    buckets,
                } = u;
                lens.clear();
                data.clear();
                buckets.clear();
                for (kk, s) in r.enumerate() {
                    let before = data.len();
                    // U(s): candidates above s only (each run clipped at s + 1, which also
                    // drops s). Wrapped runs (images across a periodic face) come out of slot
                    // order: sort those rows.
                    if !sc.scan_row(&pos[s], b.r2[s], s + 1, data) && !data[before..].is_sorted() {
                        data[before..].sort_unstable();
                    }
                    lens.push((data.len() - before) as u32);
                    // Transpose into the destination chunks' buckets (a row's entries mostly
                    // share one or two chunks: remember the last bucket).
                    let mut last = (usize::MAX, 0);
                    for &t in &data[before..] {
                        let d = t as usize / CHUNK;
                        if d != last.0 {
                            let p = match buckets.iter().position(|(bd, _)| *bd == d) {
                                Some(p) => p,
                                None => {
                                    buckets.push((d, Vec::new()));
                                    buckets.len() - 1
                                }
                            };
                            last = (d, p);
                        }
                        buckets[last.1].1.push([t, s as u32]);
                    }
                    if kk == 31 {
                        // Capacity only (as the buffered fill): size from the first rows.
                        data.reserve((data.len() * len / 32) * 9 / 8);
                    }
                }
            });
        // Hand the entries to their destination chunks in ascending source order.
        for u in &mut src[..w1 - w0] {
            for (d, v) in u.buckets.drain(..) {
                pending[d].push(v);
            }
        }
        // Every chunk of this wave now has all its lower entries.
        dst[..w1 - w0]
            .par_iter_mut()
            .zip(pending[w0..w1].par_iter_mut())
            .zip(src[..w1 - w0].par_iter())
            .enumerate()
            .for_each(|(q, ((rows, p), u))| {
                let base = (w0 + q) * CHUNK;
                let m = range(w0 + q).len();
                let Rows {
                    lens,
                    lstart,
                    cursor,
                    lower,
                } = rows;
                lstart.clear();
                lstart.resize(m + 1, 0);
                for v in p.iter() {
                    for &[t, _] in v {
                        lstart[t as usize - base + 1] += 1;
                    }
                }
                for r in 0..m {
                    lstart[r + 1] += lstart[r];
                }
                // Every entry is overwritten below: no zero-fill needed beyond the length.
                lower.resize(lstart[m] as usize, 0);
                cursor.clear();
                cursor.extend_from_slice(&lstart[..m]);
                for v in p.drain(..) {
                    for [t, s] in v {
                        let r = t as usize - base;
                        lower[cursor[r] as usize] = s;
                        cursor[r] += 1;
                    }
                }
                lens.clear();
                lens.extend((0..m).map(|r| lstart[r + 1] - lstart[r] + u.lens[r]));
            });
        // Row t = L(t) ++ U(t), written straight into the table's storage.
        let lens: Vec<&[u32]> = dst[..w1 - w0].iter().map(|r| r.lens.as_slice()).collect();
        let slices = table.wave(out, &lens);
        slices
            .into_par_iter()
            .zip(dst[..w1 - w0].par_iter())
            .zip(src[..w1 - w0].par_iter())
            .for_each(|((d, rows), u)| write_rows(d, rows, u));
    }
    table.finish(out);
    out.sorted = true;
}

/// Write one chunk's rows L(t) ++ U(t) into `d` (exactly their length).
fn write_rows(d: &mut [u32], rows: &Rows, u: &Upper) {
    let (mut at_u, mut at) = (0, 0);
    for (r, w) in rows.lstart.windows(2).enumerate() {
        let l = &rows.lower[w[0] as usize..w[1] as usize];
        let ul = u.lens[r] as usize;
        d[at..at + l.len()].copy_from_slice(l);
        at += l.len();
        d[at..at + ul].copy_from_slice(&u.data[at_u..at_u + ul]);
        at += ul;
        at_u += ul;
    }
    debug_assert_eq!(at, d.len());
}
