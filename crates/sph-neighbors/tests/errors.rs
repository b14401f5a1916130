//! Bad input is a clear, typed error naming the particle, axis and allowed range; never a
//! panic or a silently wrong table. Checked for both searches, the Morton order and the
//! Verlet wrapper.

use sph_core::Vector;
use sph_neighbors::{
    CellList, Domain, KdTree, NeighborError, NeighborSearch, VerletList, morton_order,
};

fn searches() -> [Box<dyn NeighborSearch<2>>; 2] {
    [Box::new(CellList::default()), Box::new(KdTree::default())]
}

fn unit_box() -> Domain<2> {
    Domain::periodic(Vector::<2>::zeros(), Vector::<2>::repeat(1.0))
}

fn pts() -> Vec<Vector<2>> {
    vec![
        Vector::<2>::new(0.1, 0.2),
        Vector::<2>::new(0.5, 0.5),
        Vector::<2>::new(0.9, 0.7),
    ]
}

#[test]
fn nan_and_inf_positions_name_index_and_axis() {
    for s in searches() {
        let mut p = pts();
        p[2].y = f64::NAN;
        let e = s.build(&p, &[0.1; 3], &Domain::open()).unwrap_err();
        assert!(
            matches!(e, NeighborError::NonFinitePosition { index: 2, axis: 1, value } if value.is_nan()),
            "{e}"
        );
        p[2].y = 0.3;
        p[1].x = f64::INFINITY;
        let e = s.build(&p, &[0.1; 3], &Domain::open()).unwrap_err();
        assert_eq!(
            e,
            NeighborError::NonFinitePosition {
                index: 1,
                axis: 0,
                value: f64::INFINITY
            }
        );
        assert!(e.to_string().contains("particle 1") && e.to_string().contains("axis 0"));
    }
}

#[test]
fn bad_radii_are_rejected() {
    for s in searches() {
        for bad in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let e = s
                .build(&pts(), &[0.1, bad, 0.1], &Domain::open())
                .unwrap_err();
            assert!(
                matches!(e, NeighborError::InvalidRadius { index: 1, .. }),
                "{e}"
            );
            assert!(e.to_string().contains("> 0"));
        }
        let e = s.build(&pts(), &[0.1; 2], &Domain::open()).unwrap_err();
        assert_eq!(
            e,
            NeighborError::LengthMismatch {
                positions: 3,
                radii: 2
            }
        );
    }
}

#[test]
fn outside_periodic_box_names_value_and_range() {
    for s in searches() {
        // The top face is excluded: [lo, hi).
        for bad in [1.0, -1e-12, 3.5] {
            let mut p = pts();
            p[0].x = bad;
            let e = s.build(&p, &[0.1; 3], &unit_box()).unwrap_err();
            assert_eq!(
                e,
                NeighborError::OutsidePeriodicBox {
                    index: 0,
                    axis: 0,
                    value: bad,
                    lo: 0.0,
                    hi: 1.0
                }
            );
            assert!(e.to_string().contains("[0, 1)"), "{e}");
        }
        // Along an open axis anything finite is fine.
        let mut p = pts();
        p[0].y = 7.0;
        let d = Domain::new(
            Vector::<2>::zeros(),
            Vector::<2>::repeat(1.0),
            [true, false],
        );
        assert!(s.build(&p, &[0.1; 3], &d).is_ok());
    }
}

#[test]
fn radius_must_be_below_half_the_box() {
    for s in searches() {
        let e = s.build(&pts(), &[0.1, 0.5, 0.1], &unit_box()).unwrap_err();
        assert_eq!(
            e,
            NeighborError::RadiusTooLarge {
                index: 1,
                axis: 0,
                radius: 0.5,
                half: 0.5
            }
        );
        assert!(s.build(&pts(), &[0.1, 0.4999, 0.1], &unit_box()).is_ok());
    }
}

#[test]
fn degenerate_periodic_box_is_rejected() {
    let d = Domain::new(
        Vector::<2>::zeros(),
        Vector::<2>::new(1.0, 0.0),
        [false, true],
    );
    for s in searches() {
        let e = s.build(&pts(), &[0.1; 3], &d).unwrap_err();
        assert_eq!(
            e,
            NeighborError::InvalidDomain {
                axis: 1,
                lo: 0.0,
                hi: 0.0
            }
        );
    }
}

#[test]
fn morton_and_verlet_validate_too() {
    let mut p = pts();
    p[1].x = f64::NAN;
    assert!(matches!(
        morton_order(&p, &Domain::open()),
        Err(NeighborError::NonFinitePosition {
            index: 1,
            axis: 0,
            ..
        })
    ));
    assert!(matches!(
        VerletList::<2, _>::new(CellList::default(), -1.0),
        Err(NeighborError::InvalidSkin(_))
    ));
    assert!(matches!(
        VerletList::<2, _>::new(CellList::default(), f64::NAN),
        Err(NeighborError::InvalidSkin(_))
    ));
    // The skin counts towards the half-box limit.
    let mut v = VerletList::new(CellList::default(), 0.2).unwrap();
    let e = v
        .update(&pts(), &[0.1, 0.35, 0.1], &unit_box())
        .unwrap_err();
    assert!(
        matches!(e, NeighborError::RadiusTooLarge { index: 1, .. }),
        "{e}"
    );
    let e = v.update(&p, &[0.1; 3], &unit_box()).unwrap_err();
    assert!(
        matches!(e, NeighborError::NonFinitePosition { index: 1, .. }),
        "{e}"
    );
}

#[test]
fn empty_and_single_particle() {
    for s in searches() {
        let l = s.build(&[], &[], &unit_box()).unwrap();
        assert!(l.is_empty());
        assert_eq!(l.total_pairs(), 0);
        let l = s
            .build(&[Vector::<2>::new(0.5, 0.5)], &[0.3], &unit_box())
            .unwrap();
        assert_eq!(l.len(), 1);
        assert!(l.row(0).is_empty());
    }
}
