//! Tables are bitwise identical for 1 and 2 threads, and the two searches agree on clouds
//! large enough to span many parallel chunks (N > 2048 per chunk) and many cells.

mod common;

use common::sorted_rows;
use sph_core::{Dim, Dimension, Vector};
use sph_neighbors::cloud::{clustered, uniform};
use sph_neighbors::{
    CellList, Domain, FillStrategy, KdTree, NeighborList, NeighborSearch, permute,
};

fn with_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

fn check<const D: usize>(pos: &[Vector<D>], radii: &[f64], domain: &Domain<D>)
where
    Dim<D>: Dimension<D>,
{
    let searches: [(&str, Box<dyn NeighborSearch<D>>); 4] = [
        ("cell/buffered", Box::new(CellList::default())),
        (
            "cell/two-pass",
            Box::new(CellList {
                fill: FillStrategy::TwoPass,
            }),
        ),
        ("tree/buffered", Box::new(KdTree::default())),
        (
            "tree/two-pass",
            Box::new(KdTree {
                fill: FillStrategy::TwoPass,
            }),
        ),
    ];
    let mut tables: Vec<NeighborList> = Vec::new();
    for (name, s) in &searches {
        let one = with_threads(1, || s.build(pos, radii, domain).unwrap());
        let two = with_threads(2, || s.build(pos, radii, domain).unwrap());
        assert_eq!(one, two, "{name}: 1 and 2 threads differ");
        tables.push(two);
    }
    assert_eq!(tables[0], tables[1]);
    assert_eq!(tables[2], tables[3]);
    assert_eq!(
        sorted_rows(&tables[0]),
        sorted_rows(&tables[2]),
        "cell list and tree disagree"
    );
    // Sanity: the clouds are sized for tens of neighbours, so a table of empty rows (which two
    // broken searches could agree on) is ruled out.
    assert!(
        tables[0].mean_row_len() > 5.0,
        "mean row {}",
        tables[0].mean_row_len()
    );
}

#[test]
fn threads_and_implementations_agree_3d_periodic_uniform() {
    let (pos, radii) = uniform::<3>(6000, 30.0, 1);
    let domain = Domain::periodic(Vector::<3>::zeros(), Vector::<3>::repeat(1.0));
    check(&pos, &radii, &domain);
}

#[test]
fn threads_and_implementations_agree_2d_clustered_partly_periodic() {
    let (pos, radii) = clustered::<2>(6000, 25.0, 2);
    let domain = Domain::new(
        Vector::<2>::zeros(),
        Vector::<2>::repeat(1.0),
        [false, true],
    );
    check(&pos, &radii, &domain);
}

#[test]
fn threads_and_implementations_agree_1d_open() {
    let (pos, radii) = clustered::<1>(5000, 10.0, 3);
    check(&pos, &radii, &Domain::open());
}

#[test]
fn clustered_cloud_keeps_row_lengths_near_target() {
    // The clustered generator sets R from the analytic density, so the mean gather count
    // (|r| < R_i only) should be near the target; the symmetric rows are longer. A factor-2
    // band is loose on purpose: the redraw of points outside the box and the finite sample
    // bias the estimate, but a wrong density formula would miss by a factor of 10.
    let (pos, radii) = clustered::<3>(20000, 40.0, 4);
    let list = CellList::default()
        .build(&pos, &radii, &Domain::open())
        .unwrap();
    let gather: usize = (0..pos.len())
        .map(|i| {
            list.row(i)
                .iter()
                .filter(|&&j| (pos[i] - pos[j as usize]).norm() < radii[i])
                .count()
        })
        .sum();
    let mean = gather as f64 / pos.len() as f64;
    assert!((20.0..80.0).contains(&mean), "mean gather count {mean}");
    let (rmin, rmax) = radii
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    assert!(rmax / rmin > 3.0, "radii should vary: {rmin}..{rmax}");
}

#[test]
fn buffered_waves_do_not_change_the_table() {
    // 40 000 particles = 20 chunks: 1 thread fills waves of 2 chunks, 3 threads waves of 6,
    // 8 threads one wave of 16 plus one of 4. The tables must be bitwise the same, and the
    // same as the two-pass fill (no waves).
    let (pos, radii) = uniform::<2>(40_000, 20.0, 5);
    let domain = Domain::periodic(Vector::<2>::zeros(), Vector::<2>::repeat(1.0));
    let buffered = CellList::default();
    let one = with_threads(1, || buffered.build(&pos, &radii, &domain).unwrap());
    for t in [3, 8] {
        let other = with_threads(t, || buffered.build(&pos, &radii, &domain).unwrap());
        assert_eq!(one, other, "{t} threads");
    }
    let two_pass = CellList {
        fill: FillStrategy::TwoPass,
    }
    .build(&pos, &radii, &domain)
    .unwrap();
    assert_eq!(one, two_pass);
    // A reused table (longer rows before) gives the same table again.
    let mut reused = with_threads(2, || {
        let (p, r) = uniform::<2>(40_000, 40.0, 6);
        buffered.build(&p, &r, &domain).unwrap()
    });
    with_threads(2, || {
        buffered
            .build_into(&pos, &radii, &domain, &mut reused)
            .unwrap()
    });
    assert_eq!(one, reused);
}

#[test]
fn cell_ordered_half_stencil_is_thread_independent() {
    // Cell-ordered clouds take the half-stencil path: 60 000 particles = 30 chunks, so 1, 3
    // and 8 threads process different waves (and the lower entries cross wave boundaries).
    // Periodic 3-D (wrapped runs out of slot order) and an open clustered 2-D cloud.
    let cells = CellList::default();
    let full = CellList {
        fill: FillStrategy::TwoPass,
    };
    let (pos, radii) = uniform::<3>(60_000, 40.0, 11);
    let domain = Domain::periodic(Vector::<3>::zeros(), Vector::<3>::repeat(1.0));
    let perm = cells.cell_order(&pos, &radii, &domain).unwrap();
    let (pos, radii) = (permute(&pos, &perm), permute(&radii, &perm));
    let one = with_threads(1, || cells.build(&pos, &radii, &domain).unwrap());
    for t in [3, 8] {
        let other = with_threads(t, || cells.build(&pos, &radii, &domain).unwrap());
        assert_eq!(one, other, "3-D, {t} threads");
    }
    assert_eq!(one, full.build(&pos, &radii, &domain).unwrap());
    assert!(one.mean_row_len() > 30.0, "mean row {}", one.mean_row_len());

    let (pos, radii) = clustered::<2>(60_000, 40.0, 12);
    let domain = Domain::open();
    let perm = cells.cell_order(&pos, &radii, &domain).unwrap();
    let (pos, radii) = (permute(&pos, &perm), permute(&radii, &perm));
    let one = with_threads(1, || cells.build(&pos, &radii, &domain).unwrap());
    let eight = with_threads(8, || cells.build(&pos, &radii, &domain).unwrap());
    assert_eq!(one, eight, "2-D clustered, 8 threads");
    assert_eq!(one, full.build(&pos, &radii, &domain).unwrap());
    // A reused table from a longer build gives the same table again.
    let mut reused = with_threads(2, || {
        let (p, r) = uniform::<2>(60_000, 60.0, 13);
        cells.build(&p, &r, &Domain::open()).unwrap()
    });
    with_threads(2, || {
        cells
            .build_into(&pos, &radii, &domain, &mut reused)
            .unwrap()
    });
    assert_eq!(reused, one);
}
