//! Property tests: both searches against an O(N²) brute force and against each other, in
//! 1, 2 and 3-D, uniform and 100×-varying radii, periodic along all / some / no axes,
//! uniform and clustered clouds. Neighbour sets must be identical (no tolerance: the
//! criterion is a strict inequality on the same floating-point distances, and the random
//! clouds make exact ties at |r| = R vanishingly unlikely).

mod common;

use common::{Case, brute_force, case, reference_min_image, sorted_rows};
use proptest::prelude::*;
use sph_core::{Dim, Dimension};
use sph_neighbors::{
    AutoSearch, CellList, FillStrategy, KdTree, NeighborList, NeighborSearch, permute,
};

fn check_against_brute<const D: usize, S: NeighborSearch<D>>(
    s: &S,
    c: &Case<D>,
) -> Result<NeighborList, TestCaseError>
where
    Dim<D>: Dimension<D>,
{
    let list = s.build(&c.pos, &c.radii, &c.domain).unwrap();
    prop_assert_eq!(list.len(), c.pos.len());
    prop_assert_eq!(
        sorted_rows(&list),
        brute_force(&c.pos, &c.radii, &c.domain),
        "{}",
        s.name()
    );
    Ok(list)
}

fn both<const D: usize>(c: &Case<D>) -> Result<(), TestCaseError>
where
    Dim<D>: Dimension<D>,
{
    let cells = check_against_brute(&CellList::default(), c)?;
    // The cell list emits ascending rows: the raw rows (not re-sorted) must equal the
    // brute force's ascending rows, and `sort_rows` must leave the table as it is.
    let raw: Vec<Vec<u32>> = (0..cells.len()).map(|i| cells.row(i).to_vec()).collect();
    prop_assert_eq!(&raw, &brute_force(&c.pos, &c.radii, &c.domain));
    prop_assert!(cells.rows_sorted());
    let mut resorted = cells.clone();
    resorted.sort_rows();
    prop_assert_eq!(&resorted, &cells);
    let two_pass = check_against_brute(
        &CellList {
            fill: FillStrategy::TwoPass,
        },
        c,
    )?;
    prop_assert_eq!(
        &cells,
        &two_pass,
        "fill strategies must give bitwise the same table"
    );
    let mut tree = check_against_brute(&KdTree::default(), c)?;
    // The tree's rows are documented as ascending: sorting must not change them.
    let before = tree.clone();
    tree.sort_rows();
    prop_assert_eq!(&before, &tree);
    // The auto search returns the very same table whichever search it picks (the cases mix
    // uniform radii and radii spread 100×, so both branches run).
    let auto = check_against_brute(&AutoSearch::default(), c)?;
    prop_assert_eq!(&auto, &cells);
    cell_ordered(c)
}

/// The same case in the cell list's own order: the build takes the half-stencil path (each
/// pair tested once, rows ascending without a sort), which must give the brute-force rows
/// exactly, unsorted, and the same table as the full scan (the two-pass fill always scans the
/// full stencil).
fn cell_ordered<const D: usize>(c: &Case<D>) -> Result<(), TestCaseError>
where
    Dim<D>: Dimension<D>,
{
    let cells = CellList::default();
    let perm = cells.cell_order(&c.pos, &c.radii, &c.domain).unwrap();
    let oc = Case {
        pos: permute(&c.pos, &perm),
        radii: permute(&c.radii, &perm),
        domain: c.domain,
    };
    // In cell order already: the order of the permuted cloud is the identity.
    let again = cells.cell_order(&oc.pos, &oc.radii, &oc.domain).unwrap();
    prop_assert!(again.iter().enumerate().all(|(k, &p)| k == p));
    let half = cells.build(&oc.pos, &oc.radii, &oc.domain).unwrap();
    let raw: Vec<Vec<u32>> = (0..half.len()).map(|i| half.row(i).to_vec()).collect();
    prop_assert_eq!(&raw, &brute_force(&oc.pos, &oc.radii, &oc.domain));
    prop_assert!(half.rows_sorted());
    let full = CellList {
        fill: FillStrategy::TwoPass,
    }
    .build(&oc.pos, &oc.radii, &oc.domain)
    .unwrap();
    prop_assert_eq!(&half, &full, "half-stencil and full scan differ");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn matches_brute_force_1d(c in case::<1>(120)) {
        both(&c)?;
    }

    #[test]
    fn matches_brute_force_2d(c in case::<2>(250)) {
        both(&c)?;
    }

    #[test]
    fn matches_brute_force_3d(c in case::<3>(300)) {
        both(&c)?;
    }
}

/// `Domain::min_image` (the compare-and-shift the pair loops use) gives, bit for bit, the
/// minimum image of the independent rounding reference for every ordered pair of a cloud:
/// inside the box |d| < L, so d/L rounds to −1, 0 or 1 and d − L·round(d/L) is exactly
/// d − L, d or d + L; exact ties |d| = L/2, where the two rules may differ, have probability
/// zero for random positions. `Domain::displacement` delegates to it, so it is checked too.
fn min_image_matches<const D: usize>(c: &Case<D>) -> Result<(), TestCaseError>
where
    Dim<D>: Dimension<D>,
{
    let m = c.domain.min_image();
    for a in &c.pos {
        for b in &c.pos {
            let x = m.displacement(a, b);
            let y = reference_min_image(&c.domain, a, b);
            let z = c.domain.displacement(a, b);
            for k in 0..D {
                prop_assert_eq!(
                    x[k].to_bits(),
                    y[k].to_bits(),
                    "axis {}: {} vs {}",
                    k,
                    x[k],
                    y[k]
                );
                prop_assert_eq!(x[k].to_bits(), z[k].to_bits());
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn min_image_is_the_domain_displacement(
        c1 in case::<1>(40), c2 in case::<2>(60), c3 in case::<3>(60)
    ) {
        min_image_matches(&c1)?;
        min_image_matches(&c2)?;
        min_image_matches(&c3)?;
    }
}
