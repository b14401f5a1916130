//! Timing of full neighbour-table builds, printed as a table (for docs/performance.md).
//!
//! `cargo run --release -p sph-neighbors --example neighbor_timing -- D N DIST SEARCH [REPS] [FILL] [ORDER]`
//! with D ∈ {2, 3}, DIST ∈ {uniform, clustered}, SEARCH ∈ {cell, tree, auto}, FILL ∈ {buffered,
//! twopass}, ORDER ∈ {morton, cell} (default morton). Thread count from RAYON_NUM_THREADS.
//! Uniform clouds live in a periodic unit box, clustered ones in an open box; both are sorted
//! first, by Morton key or into the cell list's own order (`CellList::cell_order`, which
//! gives the cell list its half-stencil path; the time to compute either order is printed as
//! "order"). Prints
//! the best and median build time over REPS builds, the best CPU time of a build (all threads,
//! 10 ms ticks: steadier than wall time on a shared machine), the best rebuild into a reused
//! table, the cost of `sort_rows` on the table as built and once more, stored pairs, pairs per
//! second, ns per stored pair, table bytes, and the process's peak RSS (VmHWM) after the builds.

use sph_core::{Dim, Dimension, Vector};
use sph_neighbors::cloud::{clustered, uniform};
use sph_neighbors::{
    AutoSearch, CellList, Domain, FillStrategy, KdTree, NeighborList, NeighborSearch, morton_order,
    permute,
};
use std::time::Instant;

fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// CPU seconds (user + system, all threads) used by this process so far, from /proc (10 ms
/// ticks). On a shared machine the CPU time of a build is a steadier figure than its wall time.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the parenthesised command name; utime and stime are fields 14, 15.
            let rest = s.rsplit_once(')')?.1;
            let f: Vec<&str> = rest.split_whitespace().collect();
            Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

fn run<const D: usize>(
    n: usize,
    dist: &str,
    search: &str,
    reps: usize,
    fill: FillStrategy,
    order: &str,
) where
    Dim<D>: Dimension<D>,
{
    let nn = if D == 2 { 50.0 } else { 60.0 };
    let (pos, radii, domain) = if dist == "clustered" {
        let (p, r) = clustered::<D>(n, nn, 42);
        (p, r, Domain::open())
    } else {
        let (p, r) = uniform::<D>(n, nn, 42);
        (
            p,
            r,
            Domain::periodic(Vector::<D>::zeros(), Vector::<D>::repeat(1.0)),
        )
    };
    let t = Instant::now();
    let perm = if order == "cell" {
        CellList { fill }
            .cell_order(&pos, &radii, &domain)
            .expect("valid cloud")
    } else {
        morton_order(&pos, &domain).expect("valid cloud")
    };
    let t_order = t.elapsed().as_secs_f64();
    let pos = permute(&pos, &perm);
    let radii = permute(&radii, &perm);
    let s: Box<dyn NeighborSearch<D>> = match search {
        "tree" => Box::new(KdTree { fill }),
        "auto" => {
            let a = AutoSearch {
                cell: CellList { fill },
                tree: KdTree { fill },
                ..AutoSearch::default()
            };
            let _ = a.estimate(&pos, &radii, &domain);
            let t = Instant::now();
            let (c, p) = a.estimate(&pos, &radii, &domain).expect("valid cloud");
            let pick = if a.uses_tree(&pos, &radii, &domain) {
                "tree"
            } else {
                "cell list"
            };
            eprintln!(
                "auto: candidates/pairs {:.2} (estimate {:.4} s) -> {pick}",
                c / p,
                t.elapsed().as_secs_f64()
            );
            Box::new(a)
        }
        _ => Box::new(CellList { fill }),
    };
    let mut times = Vec::new();
    let mut cpu = Vec::new();
    let mut list = NeighborList::new();
    for _ in 0..reps {
        // A fresh table each time: the figure includes allocating and faulting in the table.
        // The previous one is freed first so that peak RSS reflects a single table.
        drop(std::mem::take(&mut list));
        let c = cpu_seconds();
        let t = Instant::now();
        list = s.build(&pos, &radii, &domain).expect("valid cloud");
        times.push(t.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c);
    }
    let mut reuse = Vec::new();
    for _ in 0..reps.min(3) {
        let t = Instant::now();
        s.build_into(&pos, &radii, &domain, &mut list)
            .expect("valid cloud");
        reuse.push(t.elapsed().as_secs_f64());
    }
    // The simulation sorts rows after every build: time that on the table as built, then the
    // (cheap) call on an already sorted table.
    // Peak RSS of the builds, before the copy below adds a second table.
    let rss = peak_rss_mib();
    let mut sorted = list.clone();
    let t = Instant::now();
    sorted.sort_rows();
    let t_sort = t.elapsed().as_secs_f64();
    let t = Instant::now();
    sorted.sort_rows();
    let t_sort_again = t.elapsed().as_secs_f64();
    drop(sorted);
    times.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    reuse.sort_by(f64::total_cmp);
    let best = times[0];
    let pairs = list.total_pairs();
    println!(
        "D={D} N={n} {dist} order={order} {} fill={fill:?} threads={} | best {:.4} s median {:.4} s reuse-best {:.4} s | cpu-best {:.2} s | \
         sort_rows {:.4} s (again {:.4} s) | \
         order {:.4} s | mean row {:.1} max row {} | {:.3e} pairs/s {:.2} ns/pair | table {:.1} MiB ({:.2} B/pair) | peak RSS {:.0} MiB",
        s.name(),
        rayon::current_num_threads(),
        best,
        times[times.len() / 2],
        reuse[0],
        cpu[0],
        t_sort,
        t_sort_again,
        t_order,
        list.mean_row_len(),
        list.max_row_len(),
        pairs as f64 / best,
        best * 1e9 / pairs as f64,
        list.table_bytes() as f64 / (1 << 20) as f64,
        list.table_bytes() as f64 / pairs as f64,
        rss,
    );
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let d: usize = a.get(1).map_or(3, |s| s.parse().expect("D"));
    let n: usize = a
        .get(2)
        .map_or(100_000, |s| s.parse::<f64>().expect("N") as usize);
    let dist = a.get(3).map_or("uniform", |s| s.as_str());
    let search = a.get(4).map_or("cell", |s| s.as_str());
    let reps: usize = a.get(5).map_or(5, |s| s.parse().expect("REPS"));
    let fill = match a.get(6).map(|s| s.as_str()) {
        Some("twopass") => FillStrategy::TwoPass,
        _ => FillStrategy::Buffered,
    };
    let order = a.get(7).map_or("morton", |s| s.as_str());
    match d {
        1 => run::<1>(n, dist, search, reps, fill, order),
        2 => run::<2>(n, dist, search, reps, fill, order),
        _ => run::<3>(n, dist, search, reps, fill, order),
    }
}
