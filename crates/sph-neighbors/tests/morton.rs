//! Morton order: a bijection, deterministic, and it improves memory locality of the rows.

mod common;

use common::case;
use proptest::prelude::*;
use sph_core::Vector;
use sph_neighbors::cloud::uniform;
use sph_neighbors::{
    CellList, Domain, NeighborList, NeighborSearch, morton_keys, morton_order, permute,
    tiled_morton_order,
};

/// Mean and median of |i − j| over all stored pairs.
fn index_gaps(list: &NeighborList) -> (f64, f64) {
    let mut gaps: Vec<f64> = Vec::with_capacity(list.total_pairs());
    for i in 0..list.len() {
        for &j in list.row(i) {
            gaps.push((i as f64 - j as f64).abs());
        }
    }
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    gaps.sort_by(f64::total_cmp);
    (mean, gaps[gaps.len() / 2])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A bijection of 0..n whose keys are non-decreasing along the permutation, with ties in
    /// ascending index (stable sort).
    #[test]
    fn morton_is_a_stable_bijection(c in case::<3>(300)) {
        let perm = morton_order(&c.pos, &c.domain).unwrap();
        let keys = morton_keys(&c.pos, &c.domain).unwrap();
        let mut seen = vec![false; c.pos.len()];
        for &p in &perm {
            prop_assert!(!seen[p]);
            seen[p] = true;
        }
        prop_assert!(seen.iter().all(|&s| s));
        for w in perm.windows(2) {
            prop_assert!(keys[w[0]] < keys[w[1]] || (keys[w[0]] == keys[w[1]] && w[0] < w[1]));
        }
    }

    /// Reordering particles permutes the neighbour relation and nothing else.
    #[test]
    fn reordering_preserves_pairs(c in case::<2>(200)) {
        let perm = morton_order(&c.pos, &c.domain).unwrap();
        let p2 = permute(&c.pos, &perm);
        let r2 = permute(&c.radii, &perm);
        let a = CellList::default().build(&c.pos, &c.radii, &c.domain).unwrap();
        let b = CellList::default().build(&p2, &r2, &c.domain).unwrap();
        for (k, &old) in perm.iter().enumerate() {
            let mut mapped: Vec<usize> = b.row(k).iter().map(|&j| perm[j as usize]).collect();
            mapped.sort_unstable();
            let mut orig: Vec<usize> = a.row(old).iter().map(|&j| j as usize).collect();
            orig.sort_unstable();
            prop_assert_eq!(mapped, orig);
        }
    }
}

#[test]
fn morton_order_improves_locality() {
    // Random order: the mean |i − j| over stored pairs is about N/3. After Morton sorting,
    // most neighbours sit close in memory; the mean keeps a tail from the Z curve's jumps and
    // from pairs through the periodic faces (measured: mean 6670 → 1100, i.e. 6×), while the
    // median drops far more. Bounds: mean 3×, median 10×, well inside the measured values.
    let n = 20000;
    let (pos, radii) = uniform::<3>(n, 40.0, 7);
    let domain = Domain::periodic(Vector::<3>::zeros(), Vector::<3>::repeat(1.0));
    let before = index_gaps(&CellList::default().build(&pos, &radii, &domain).unwrap());
    let perm = morton_order(&pos, &domain).unwrap();
    let sorted = permute(&pos, &perm);
    let after = index_gaps(&CellList::default().build(&sorted, &radii, &domain).unwrap());
    println!("mean, median |i-j|: before {before:?}, after {after:?}");
    assert!(before.0 > n as f64 / 4.0, "random order gap {before:?}");
    assert!(
        after.0 < before.0 / 3.0,
        "mean: before {before:?}, after {after:?}"
    );
    assert!(
        after.1 < before.1 / 10.0,
        "median: before {before:?}, after {after:?}"
    );
}

#[test]
fn morton_z_order_on_a_4x4_grid() {
    // The classic Z curve visits a 4×4 grid in the order 0,1,4,5,2,3,6,7,... of (x + 4y).
    let pos: Vec<Vector<2>> = (0..16)
        .map(|k| Vector::<2>::new((k % 4) as f64, (k / 4) as f64))
        .collect();
    let perm = morton_order(&pos, &Domain::open()).unwrap();
    assert_eq!(
        perm,
        vec![0, 1, 4, 5, 2, 3, 6, 7, 8, 9, 12, 13, 10, 11, 14, 15]
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The tiled order is a bijection and deterministic (the same permutation twice), in
    /// 1, 2 and 3-D, periodic and open, uniform and clustered clouds.
    #[test]
    fn tiled_morton_is_a_deterministic_bijection(
        c1 in case::<1>(200), c2 in case::<2>(300), c3 in case::<3>(300), bits in 0u32..6,
    ) {
        fn check<const D: usize>(pos: &[Vector<D>], domain: &Domain<D>, bits: u32)
            -> Result<(), TestCaseError>
        where
            sph_core::Dim<D>: sph_core::Dimension<D>,
        {
            let perm = tiled_morton_order(pos, domain, bits).unwrap();
            let mut seen = vec![false; pos.len()];
            for &p in &perm {
                prop_assert!(!seen[p]);
                seen[p] = true;
            }
            prop_assert!(seen.iter().all(|&s| s));
            prop_assert_eq!(perm, tiled_morton_order(pos, domain, bits).unwrap());
            Ok(())
        }
        check(&c1.pos, &c1.domain, bits)?;
        check(&c2.pos, &c2.domain, bits)?;
        check(&c3.pos, &c3.domain, bits)?;
    }
}

/// On a 64 × 64 lattice with tiles of 32 × 32 cells, every 1024 consecutive particles are one
/// 32 × 32 tile (what the symmetric pair passes' chunks rely on), and inside a tile the
/// particles are in row order: 32 consecutive x, then the next row.
#[test]
fn tiled_morton_makes_compact_blocks_in_row_order() {
    let n = 64;
    let pos: Vec<Vector<2>> = (0..n * n)
        .map(|k| Vector::<2>::new((k % n) as f64 + 0.5, (k / n) as f64 + 0.5))
        .collect();
    let domain = Domain::periodic(Vector::<2>::zeros(), Vector::<2>::new(n as f64, n as f64));
    let perm = tiled_morton_order(&pos, &domain, 5).unwrap();
    let sorted = permute(&pos, &perm);
    for (b, block) in sorted.chunks(1024).enumerate() {
        let (x0, y0) = (block[0].x - 0.5, block[0].y - 0.5);
        for (k, p) in block.iter().enumerate() {
            assert_eq!(p.x - 0.5, x0 + (k % 32) as f64, "block {b}, entry {k}");
            assert_eq!(p.y - 0.5, y0 + (k / 32) as f64, "block {b}, entry {k}");
        }
    }
    // The four tiles in Z order: (0,0), (1,0), (0,1), (1,1).
    let corners: Vec<(f64, f64)> = sorted.chunks(1024).map(|b| (b[0].x, b[0].y)).collect();
    assert_eq!(
        corners,
        vec![(0.5, 0.5), (32.5, 0.5), (0.5, 32.5), (32.5, 32.5)]
    );
}
