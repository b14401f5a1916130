//! Verlet (skin) mode: the kept table is a superset of the exact pairs whenever the update
//! reports it valid, and rebuilds happen exactly when the documented criterion
//! 2·max|Δx| + max ΔR > skin says so.

mod common;

use common::{brute_force, case};
use proptest::prelude::*;
use sph_core::Vector;
use sph_neighbors::{CellList, Domain, KdTree, NeighborList, VerletList};

fn contains_all(list: &NeighborList, exact: &[Vec<u32>]) -> bool {
    exact.iter().enumerate().all(|(i, row)| {
        let have = list.row(i);
        row.iter().all(|j| have.contains(j))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Move every particle by up to `move_frac`·skin/2 in a random direction and grow radii by up
    /// to `grow_frac`·skin; whatever the update decides, its table must contain every exact pair
    /// of the new state, and it must not rebuild while 2Δx + ΔR stays clearly below the skin.
    #[test]
    fn skin_list_is_a_superset(
        c in case::<2>(150),
        dirs in prop::collection::vec((0.0f64..1.0, 0.0f64..std::f64::consts::TAU), 150),
        grow in prop::collection::vec(0.0f64..1.0, 150),
        skin_frac in 0.05f64..0.5,
        move_frac in 0.0f64..1.0,
        grow_frac in 0.0f64..1.0,
        use_tree in any::<bool>(),
    ) {
        let n = c.pos.len();
        // Keep R + skin below L/2 on periodic axes: shrink radii to leave room for the skin.
        let half = 0.5 * (c.domain.hi[0] - c.domain.lo[0]);
        let r_max = c.radii.iter().copied().fold(0.0, f64::max);
        let skin = skin_frac * half;
        let scale = if c.domain.any_periodic() { ((half - 1.5 * skin) / r_max).min(1.0) } else { 1.0 };
        prop_assume!(scale > 0.0);
        let radii0: Vec<f64> = c.radii.iter().map(|r| r * scale).collect();

        let mut v = if use_tree {
            Err(VerletList::new(KdTree::default(), skin).unwrap())
        } else {
            Ok(VerletList::new(CellList::default(), skin).unwrap())
        };
        macro_rules! with_v { ($v:ident => $e:expr) => { match &mut v { Ok($v) => $e, Err($v) => $e } } }
        prop_assert!(with_v!(w => w.update(&c.pos, &radii0, &c.domain).unwrap()));

        let budget_x = 0.5 * skin * move_frac; // |Δx| per particle
        let budget_r = skin * grow_frac * (1.0 - move_frac) * 0.999; // so 2Δx + ΔR < skin when both < 1
        let pos1: Vec<Vector<2>> = (0..n).map(|i| {
            let (f, th) = dirs[i];
            let moved = c.pos[i] + Vector::<2>::new(th.cos(), th.sin()) * (budget_x * f);
            c.domain.wrap(&moved)
        }).collect();
        let radii1: Vec<f64> = (0..n).map(|i| radii0[i] + budget_r * grow[i]).collect();
        let drift = with_v!(w => w.drift(&pos1, &radii1, &c.domain).unwrap().unwrap());
        let rebuilt = with_v!(w => w.update(&pos1, &radii1, &c.domain).unwrap());
        prop_assert_eq!(rebuilt, drift > skin * (1.0 - 1e-9));
        if move_frac < 0.99 {
            prop_assert!(!rebuilt, "drift {} skin {}", drift, skin);
        }
        let exact = brute_force(&pos1, &radii1, &c.domain);
        let list = with_v!(w => w.list().clone());
        prop_assert!(contains_all(&list, &exact));
    }
}

#[test]
fn rebuilds_exactly_past_half_the_skin() {
    let mut pos: Vec<Vector<3>> = (0..27)
        .map(|k| Vector::<3>::new((k % 3) as f64, ((k / 3) % 3) as f64, (k / 9) as f64))
        .collect();
    let radii = vec![1.01; 27];
    let domain = Domain::open();
    let mut v = VerletList::new(CellList::default(), 0.2).unwrap();
    assert!(v.update(&pos, &radii, &domain).unwrap());
    let cells = v.list().clone();
    // Moving one particle by 0.099 < skin/2 keeps the list.
    pos[13].x += 0.099;
    assert!(!v.update(&pos, &radii, &domain).unwrap());
    // Growing a radius by 0.001 keeps it too (2·0.099 + 0.001 = 0.199 ≤ 0.2).
    let mut r2 = radii.clone();
    r2[5] += 0.001;
    assert!(!v.update(&pos, &r2, &domain).unwrap());
    // ... but 0.003 does not (0.201 > 0.2).
    r2[5] += 0.002;
    assert!(v.update(&pos, &r2, &domain).unwrap());
    assert_eq!(v.builds(), 2);
    // Both builds searched with R + skin ≈ 1.21: the 54 lattice edges (length 1, or
    // 1 ± 0.099 for the moved particle) are in, face diagonals (≥ √2 − 0.1) are out.
    assert_eq!(cells.total_pairs(), 2 * 54);
    assert_eq!(v.list().total_pairs(), 2 * 54);
    // A change of particle count forces a rebuild; so does invalidate().
    assert!(v.update(&pos[..26], &r2[..26], &domain).unwrap());
    v.invalidate();
    assert!(v.update(&pos[..26], &r2[..26], &domain).unwrap());
    assert_eq!(v.builds(), 4);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// `update_scaled(pos, h, κ)` is `update(pos, κ·h)` without the array: the same rebuild
    /// decisions and bitwise the same table through a sequence of moves and h changes (some
    /// within the skin, some past it), and an error for the same bad input.
    #[test]
    fn scaled_radii_equal_an_array_of_them(
        c in case::<2>(150),
        steps in prop::collection::vec((0.0f64..1.0, 0.0f64..std::f64::consts::TAU, 0.9f64..1.1), 4),
        kappa in 1.0f64..3.0,
        skin_frac in 0.05f64..0.4,
    ) {
        let half = 0.5 * (c.domain.hi[0] - c.domain.lo[0]);
        let skin = skin_frac * half;
        let r_max = c.radii.iter().copied().fold(0.0, f64::max);
        // h such that κ h + skin stays below L/2 (with room for the 10 % h growth below).
        let fit = if c.domain.any_periodic() { ((half - 1.2 * skin) / (1.1 * 1.1 * r_max)).min(1.0) } else { 1.0 };
        prop_assume!(fit > 0.0);
        let mut h: Vec<f64> = c.radii.iter().map(|r| r * fit / kappa).collect();
        let mut pos = c.pos.clone();
        let mut a = VerletList::new(CellList::default(), skin).unwrap();
        let mut b = VerletList::new(CellList::default(), skin).unwrap();
        for (k, &(f, th, g)) in steps.iter().enumerate() {
            let radii: Vec<f64> = h.iter().map(|h| kappa * h).collect();
            let ra = a.update(&pos, &radii, &c.domain).unwrap();
            let rb = b.update_scaled(&pos, &h, kappa, &c.domain).unwrap();
            prop_assert_eq!(ra, rb, "rebuild decision at update {}", k);
            prop_assert_eq!(a.list(), b.list());
            prop_assert_eq!(a.builds(), b.builds());
            for (i, p) in pos.iter_mut().enumerate() {
                let d = 0.4 * skin * f * ((i % 3) as f64);
                *p = c.domain.wrap(&(*p + Vector::<2>::new(th.cos(), th.sin()) * d));
            }
            if k % 2 == 1 {
                h.iter_mut().for_each(|h| *h *= g);
            }
        }
        let mut bad = h.clone();
        bad[0] = -1.0;
        let radii: Vec<f64> = bad.iter().map(|h| kappa * h).collect();
        let ea = a.update(&pos, &radii, &c.domain).unwrap_err().to_string();
        let eb = b.update_scaled(&pos, &bad, kappa, &c.domain).unwrap_err().to_string();
        prop_assert_eq!(ea, eb);
    }
}
