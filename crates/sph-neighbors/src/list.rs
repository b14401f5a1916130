use rayon::prelude::*;

/// A neighbour table in compressed-row form: row `i` is
/// `neighbors[offsets[i]..offsets[i + 1]]`.
///
/// Storage is `offsets` (N + 1 `usize`, the O(N) part) and `neighbors` (one `u32` = 4 bytes per
/// stored neighbour). The table is symmetric (j in row i ⇔ i in row j), excludes self, and each
/// row's order is deterministic: it depends on positions, radii and domain only, never on the
/// number of threads. Which order is documented by each [`crate::NeighborSearch`]
/// implementation; [`NeighborList::sort_rows`] brings any table to ascending order.
#[derive(Debug, Clone)]
pub struct NeighborList {
    pub(crate) offsets: Vec<usize>,
    pub(crate) neighbors: Vec<u32>,
    /// Every row is known to be ascending (set by the searches that emit sorted rows), so
    /// [`NeighborList::sort_rows`] has nothing to do. Only this crate writes the rows, so the
    /// flag cannot go stale.
    pub(crate) sorted: bool,
}

/// Equality of the stored rows; whether the rows are known to be sorted is a cache, not part
/// of the value.
impl PartialEq for NeighborList {
    fn eq(&self, other: &Self) -> bool {
        self.offsets == other.offsets && self.neighbors == other.neighbors
    }
}

impl Eq for NeighborList {}

impl Default for NeighborList {
    fn default() -> Self {
        Self {
            offsets: vec![0],
            neighbors: Vec::new(),
            sorted: true,
        }
    }
}

impl NeighborList {
    /// An empty table (zero particles).
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of rows (particles).
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// True if the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of particle `i`. Panics if `i >= len()`, like slice indexing.
    #[inline]
    pub fn row(&self, i: usize) -> &[u32] {
        &self.neighbors[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Row offsets, `len() + 1` entries starting at 0.
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// All neighbour indices, row after row.
    pub fn neighbors(&self) -> &[u32] {
        &self.neighbors
    }

    /// Number of stored (directed) entries, i.e. the sum of all row lengths. Every unordered
    /// pair {i, j} is stored twice (in row i and in row j), so this is twice the number of
    /// unordered pairs.
    pub fn total_pairs(&self) -> usize {
        self.neighbors.len()
    }

    /// Length of the longest row.
    pub fn max_row_len(&self) -> usize {
        self.offsets
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0)
    }

    /// Mean row length (0 for an empty table).
    pub fn mean_row_len(&self) -> f64 {
        if self.is_empty() {
            0.0
        } else {
            self.total_pairs() as f64 / self.len() as f64
        }
    }

    /// Bytes held by the table: 4 per stored neighbour plus 8 (N + 1) for the offsets
    /// (lengths, not capacities).
    pub fn table_bytes(&self) -> usize {
        self.neighbors.len() * std::mem::size_of::<u32>()
            + self.offsets.len() * std::mem::size_of::<usize>()
    }

    /// True if every row is ascending. The cell list and the k-d tree both build ascending
    /// rows, so this is a check, not a sort.
    pub fn rows_sorted(&self) -> bool {
        self.sorted
            || self
                .offsets
                .par_windows(2)
                .all(|w| self.neighbors[w[0]..w[1]].windows(2).all(|p| p[0] < p[1]))
    }

    /// Sort every row by ascending neighbour index (in parallel; the result does not depend on
    /// the thread count because each row is sorted independently). A no-op (O(1)) for tables
    /// whose search already emitted ascending rows, which both searches of this crate do.
    pub fn sort_rows(&mut self) {
        if self.sorted {
            return;
        }
        let mut rows: Vec<&mut [u32]> = Vec::with_capacity(self.len());
        let mut rest: &mut [u32] = &mut self.neighbors;
        for w in self.offsets.windows(2) {
            let (row, tail) = rest.split_at_mut(w[1] - w[0]);
            rows.push(row);
            rest = tail;
        }
        rows.into_par_iter().for_each(|r| r.sort_unstable());
        self.sorted = true;
    }
}

/// How a search writes its rows into the compressed table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FillStrategy {
    /// One pass: each fixed-size chunk of particles appends its rows to its own buffer, and
    /// the buffers are appended to the table in waves of a few chunks per thread, then reused.
    /// Distance tests are done once; the rows are written twice and memory peaks at the table
    /// plus one wave's buffers (about an eighth of the table, at most 16 chunks per thread).
    #[default]
    Buffered,
    /// Two passes: count every row, prefix-sum the counts, then search again and write each row
    /// straight into the table. Twice the distance tests, no intermediate buffers, and an
    /// existing table's allocation is reused.
    TwoPass,
}

/// Particles per parallel work item. Fixed (not derived from the thread count) so that the
/// work split, and therefore everything downstream, is the same for any number of threads.
pub(crate) const CHUNK: usize = 2048;

/// Chunks per wave of a buffered fill: at most an eighth of the chunks (the transient stays
/// under ~1/8 of the table), at least 2 per thread (balance), at most 4 per thread. The cap
/// bounds the transient at large N (8 chunks of 2 048 rows at 2 threads, ~4 MB in 2-D): at
/// 10⁶ particles a cap of 16 per thread held 34 MiB (2-D) / 60 MiB (3-D) more at the peak for
/// the same build time within the noise (docs/performance.md, 2026-12-21). The wave size only
/// schedules the work: rows and their order are those of the chunks, whatever the thread count.
pub(crate) fn wave_size(nchunks: usize) -> usize {
    let threads = rayon::current_num_threads();
    (nchunks / 8)
        .clamp(2 * threads, 4 * threads)
        .min(nchunks)
        .max(1)
}

/// Writes finished chunks (row lengths and their entries, in chunk order) into a table whose
/// offsets are sized for `n` rows. The entries go straight into the table's storage, in
/// parallel, one slice per chunk; a reused table is overwritten in place (no zero-fill of
/// what it already holds), a fresh one grows by a parallel fill. [`Self::finish`] cuts the
/// storage to the rows written.
pub(crate) struct TableAppender {
    n: usize,
    acc: usize,
    k: usize,
    sized: bool,
}

impl TableAppender {
    /// Start writing `out` (its storage is kept, to be overwritten) for `n` rows.
    pub(crate) fn new(out: &mut NeighborList, n: usize) -> Self {
        out.offsets.clear();
        out.offsets.resize(n + 1, 0);
        Self {
            n,
            acc: 0,
            k: 1,
            sized: false,
        }
    }

    /// Record one wave's row lengths (one slice per chunk, in chunk order) in the offsets and
    /// return the wave's storage, one slice per chunk, each exactly as long as its rows. The
    /// first wave sizes the table from its mean row (+5 %) so that it grows at most rarely.
    pub(crate) fn wave<'o>(
        &mut self,
        out: &'o mut NeighborList,
        lens: &[&[u32]],
    ) -> Vec<&'o mut [u32]> {
        let start = self.acc;
        let mut sizes = Vec::with_capacity(lens.len());
        for l in lens {
            let before = self.acc;
            for &x in *l {
                self.acc += x as usize;
                out.offsets[self.k] = self.acc;
                self.k += 1;
            }
            sizes.push(self.acc - before);
        }
        if !self.sized {
            self.sized = true;
            let rows: usize = lens.iter().map(|l| l.len()).sum();
            let want =
                ((self.acc - start) as f64 / rows.max(1) as f64 * self.n as f64 * 1.05) as usize;
            out.neighbors
                .reserve(want.saturating_sub(out.neighbors.len()));
        }
        if out.neighbors.len() < self.acc {
            // Every entry is overwritten by the caller; the fill only makes the storage
            // addressable, and is parallel so that first-touch page faults are shared too.
            let extra = self.acc - out.neighbors.len();
            out.neighbors.par_extend(rayon::iter::repeat_n(0u32, extra));
        }
        let mut rest: &mut [u32] = &mut out.neighbors[start..self.acc];
        sizes
            .into_iter()
            .map(|len| {
                let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
                rest = tail;
                head
            })
            .collect()
    }

    /// Append one wave of finished chunks `(lens, data)`, copied in parallel.
    pub(crate) fn append(&mut self, out: &mut NeighborList, wave: &[(&[u32], &[u32])]) {
        let lens: Vec<&[u32]> = wave.iter().map(|(l, _)| *l).collect();
        let dst = self.wave(out, &lens);
        dst.into_par_iter()
            .zip(wave.par_iter())
            .for_each(|(d, (_, data))| d.copy_from_slice(data));
    }

    /// Cut the storage to the entries written.
    pub(crate) fn finish(self, out: &mut NeighborList) {
        out.neighbors.truncate(self.acc);
    }
}

/// Fill `out` with rows `0..n`, row `i` being whatever `row_fn(i, buf)` appends to `buf`.
/// `make_row` creates one row function per chunk (so it may keep per-chunk caches); a row
/// must depend on `i` and the input only, never on the cache state, so that rows are bitwise
/// independent of the thread count (each row is produced by one call, chunks are assembled in
/// order).
pub(crate) fn assemble<G, F>(n: usize, strategy: FillStrategy, out: &mut NeighborList, make_row: G)
where
    G: Fn() -> F + Sync,
    F: FnMut(usize, &mut Vec<u32>),
{
    let nchunks = n.div_ceil(CHUNK);
    let range = |c: usize| c * CHUNK..((c + 1) * CHUNK).min(n);
    // The caller sets the flag again if its rows are ascending.
    out.sorted = false;
    match strategy {
        FillStrategy::Buffered => {
            // Waves of chunks: each wave fills a pool of chunk buffers in parallel, then
            // appends them to the table in chunk order and reuses them for the next wave. The
            // transient memory is one wave's buffers (a few MB), not a second table, and a
            // reused table keeps its allocation (no zero-fill: the rows are appended).
            let wave = wave_size(nchunks);
            let mut pool: Vec<(Vec<u32>, Vec<u32>)> = vec![(Vec::new(), Vec::new()); wave];
            let mut table = TableAppender::new(out, n);
            for w0 in (0..nchunks).step_by(wave) {
                let w1 = (w0 + wave).min(nchunks);
                pool[..w1 - w0]
                    .par_iter_mut()
                    .enumerate()
                    .for_each(|(q, (lens, data))| {
                        let r = range(w0 + q);
                        let len = r.len();
                        let mut row_fn = make_row();
                        lens.clear();
                        data.clear();
                        for (k, i) in r.enumerate() {
                            let before = data.len();
                            row_fn(i, data);
                            lens.push((data.len() - before) as u32);
                            if k == 31 {
                                // Size the buffer once from the first rows instead of growing
                                // it by doubling (each growth copies the buffer). Capacity
                                // only: the contents do not depend on it.
                                data.reserve((data.len() * len / 32) * 9 / 8);
                            }
                        }
                    });
                let wave: Vec<(&[u32], &[u32])> = pool[..w1 - w0]
                    .iter()
                    .map(|(l, d)| (l.as_slice(), d.as_slice()))
                    .collect();
                table.append(out, &wave);
            }
            table.finish(out);
        }
        FillStrategy::TwoPass => {
            out.offsets.clear();
            out.offsets.resize(n + 1, 0);
            let chunk_counts: Vec<Vec<u32>> = (0..nchunks)
                .into_par_iter()
                .map(|c| {
                    let mut buf = Vec::new();
                    let mut row_fn = make_row();
                    range(c)
                        .map(|i| {
                            buf.clear();
                            row_fn(i, &mut buf);
                            buf.len() as u32
                        })
                        .collect()
                })
                .collect();
            let counts = chunk_counts.concat();
            let mut acc = 0usize;
            for (i, &c) in counts.iter().enumerate() {
                acc += c as usize;
                out.offsets[i + 1] = acc;
            }
            // Every entry is overwritten below: keep the old contents instead of zeroing them.
            out.neighbors.resize(acc, 0);
            let mut dst: Vec<&mut [u32]> = Vec::with_capacity(nchunks);
            let mut rest: &mut [u32] = &mut out.neighbors;
            for c in 0..nchunks {
                let r = range(c);
                let len = out.offsets[r.end] - out.offsets[r.start];
                let (head, tail) = rest.split_at_mut(len);
                dst.push(head);
                rest = tail;
            }
            dst.into_par_iter().enumerate().for_each(|(c, d)| {
                let mut buf = Vec::new();
                let mut row_fn = make_row();
                let mut at = 0;
                for i in range(c) {
                    buf.clear();
                    row_fn(i, &mut buf);
                    d[at..at + buf.len()].copy_from_slice(&buf);
                    at += buf.len();
                }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table whose rows are not known to be sorted is checked and sorted; a sorted one is
    /// left alone. Both searches of the crate emit sorted rows, so only a hand-made table
    /// reaches the sorting branch.
    #[test]
    fn sort_rows_sorts_unsorted_tables_only() {
        let mut t = NeighborList {
            offsets: vec![0, 3, 3, 5],
            neighbors: vec![2, 0, 1, 1, 0],
            sorted: false,
        };
        assert!(!t.rows_sorted());
        t.sort_rows();
        assert_eq!(t.neighbors(), &[0, 1, 2, 0, 1]);
        assert!(t.rows_sorted());
        // Sorted content without the flag is recognised by the check.
        let u = NeighborList {
            offsets: vec![0, 2, 3],
            neighbors: vec![1, 2, 0],
            sorted: false,
        };
        assert!(u.rows_sorted());
        assert_eq!(
            u,
            NeighborList {
                sorted: true,
                ..u.clone()
            }
        );
    }
}
