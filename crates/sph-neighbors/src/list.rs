use rayon::prelude::*;

/// A neighbour table in compressed-row form: row `i` is
/// `neighbors[offsets[i]..offsets[i + 1]]`.
///
/// Storage is `offsets` (N + 1 `usize`, the O(N) part) and `neighbors` (one `u32` = 4 bytes per
/// stored neighbour). The table is symmetric (j in row i ⇔ i in row j), excludes self, and each
/// row's order is deterministic: it depends on positions, radii and domain only, never on the
/// number of threads. Which order is documented by each [`crate::NeighborSearch`]
/// implementation; [`NeighborList::sort_rows`] brings any table to ascending order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NeighborList {
    pub(crate) offsets: Vec<usize>,
    pub(crate) neighbors: Vec<u32>,
}

impl Default for NeighborList {
    fn default() -> Self {
        Self {
            offsets: vec![0],
            neighbors: Vec::new(),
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

    /// Sort every row by ascending neighbour index (in parallel; the result does not depend on
    /// the thread count because each row is sorted independently).
    pub fn sort_rows(&mut self) {
        let mut rows: Vec<&mut [u32]> = Vec::with_capacity(self.len());
        let mut rest: &mut [u32] = &mut self.neighbors;
        for w in self.offsets.windows(2) {
            let (row, tail) = rest.split_at_mut(w[1] - w[0]);
            rows.push(row);
            rest = tail;
        }
        rows.into_par_iter().for_each(|r| r.sort_unstable());
    }
}

/// How a search writes its rows into the compressed table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FillStrategy {
    /// One pass: each fixed-size chunk of particles appends its rows to its own buffer, then the
    /// buffers are copied into the table. Distance tests are done once; the rows are written
    /// twice and memory peaks at about the table size plus one chunk buffer per thread
    /// beyond the table while the buffers are copied and freed.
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
    out.offsets.clear();
    out.offsets.resize(n + 1, 0);
    match strategy {
        FillStrategy::Buffered => {
            let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..nchunks)
                .into_par_iter()
                .map(|c| {
                    let r = range(c);
                    let mut row_fn = make_row();
                    let mut lens = Vec::with_capacity(r.len());
                    let mut data = Vec::new();
                    for i in r {
                        let before = data.len();
                        row_fn(i, &mut data);
                        lens.push((data.len() - before) as u32);
                    }
                    (lens, data)
                })
                .collect();
            let mut acc = 0usize;
            let mut k = 1;
            for (lens, _) in &chunks {
                for &l in lens {
                    acc += l as usize;
                    out.offsets[k] = acc;
                    k += 1;
                }
            }
            out.neighbors.clear();
            out.neighbors.resize(acc, 0);
            let mut dst: Vec<&mut [u32]> = Vec::with_capacity(nchunks);
            let mut rest: &mut [u32] = &mut out.neighbors;
            for (_, data) in &chunks {
                let (head, tail) = rest.split_at_mut(data.len());
                dst.push(head);
                rest = tail;
            }
            // Each buffer is freed right after its copy, so the peak stays near one table.
            dst.into_par_iter()
                .zip(chunks.into_par_iter())
                .for_each(|(d, (_, data))| d.copy_from_slice(&data));
        }
        FillStrategy::TwoPass => {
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
            out.neighbors.clear();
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
