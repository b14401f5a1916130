//! Shared helpers for the integration tests: an independent O(N²) reference and a proptest
//! strategy for random clouds.

#![allow(dead_code)]

use proptest::prelude::*;
use sph_core::Vector;
use sph_neighbors::{Domain, NeighborList};

/// r_i − r_j with the minimum image by rounding d/L to the nearest integer along periodic
/// axes (written independently of the crate's compare-and-shift).
#[allow(dead_code)] // not every test binary that includes this module uses it
pub fn reference_min_image<const D: usize>(
    domain: &Domain<D>,
    ri: &Vector<D>,
    rj: &Vector<D>,
) -> Vector<D> {
    let mut d = ri - rj;
    for a in 0..D {
        if domain.periodic[a] {
            let l = domain.hi[a] - domain.lo[a];
            d[a] -= l * (d[a] / l).round();
        }
    }
    d
}

/// Brute-force reference, written independently of the crate: minimum image by rounding
/// d/L to the nearest integer (not the crate's compare-and-shift), squared distance by
/// nalgebra, rows ascending.
pub fn brute_force<const D: usize>(
    pos: &[Vector<D>],
    radii: &[f64],
    domain: &Domain<D>,
) -> Vec<Vec<u32>> {
    let n = pos.len();
    let mut rows = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..n {
            if i == j {
                continue;
            }
            let d = reference_min_image(domain, &pos[i], &pos[j]);
            let r = radii[i].max(radii[j]);
            if d.norm_squared() < r * r {
                rows[i].push(j as u32);
            }
        }
    }
    rows
}

/// Rows of a table, each sorted ascending.
pub fn sorted_rows(list: &NeighborList) -> Vec<Vec<u32>> {
    (0..list.len())
        .map(|i| {
            let mut r = list.row(i).to_vec();
            r.sort_unstable();
            r
        })
        .collect()
}

/// A random test case: positions, radii and domain.
#[derive(Debug, Clone)]
pub struct Case<const D: usize> {
    pub pos: Vec<Vector<D>>,
    pub radii: Vec<f64>,
    pub domain: Domain<D>,
}

/// Random clouds of 2..`max_n` particles in a box of side L ∈ [0.5, 10) at lo ∈ [−5, 5):
/// uniform or clustered around four centres (σ = 2 % of L), a common radius or radii spread
/// log-uniformly over a factor 100, the largest radius a fraction 0.05..0.99 of L/2 (so both
/// many cells and the n < 3 fallback occur), periodic along a random subset of axes, and
/// sometimes an exact duplicate of particle 0.
pub fn case<const D: usize>(max_n: usize) -> impl Strategy<Value = Case<D>> {
    let n = 2..max_n;
    n.prop_flat_map(move |n| {
        (
            prop::collection::vec(prop::collection::vec(0.0f64..1.0, D), n),
            prop::collection::vec(0.0f64..1.0, n),
            prop::collection::vec(0usize..4, n),
            prop::collection::vec(prop::collection::vec(0.0f64..1.0, D), 4),
            (0.5f64..10.0, -5.0f64..5.0, 0.05f64..0.99),
            (any::<bool>(), any::<bool>(), any::<bool>()),
            prop::collection::vec(any::<bool>(), D),
        )
    })
    .prop_map(
        |(u, e, k, centres, (l, lo, frac), (varying, clustered, dup), per)| {
            let periodic: [bool; D] = std::array::from_fn(|a| per[a]);
            let lo_v = Vector::<D>::repeat(lo);
            let hi_v = Vector::<D>::repeat(lo + l);
            let domain = Domain::new(lo_v, hi_v, periodic);
            let mut pos: Vec<Vector<D>> = u
                .iter()
                .zip(&k)
                .map(|(u, &k)| {
                    Vector::<D>::from_fn(|a, _| {
                        let f = if clustered {
                            centres[k][a] + 0.02 * (u[a] - 0.5)
                        } else {
                            u[a]
                        };
                        let x = lo + l * f;
                        if periodic[a] {
                            // Wrap clustered points that left the box; guard the top face.
                            let w = lo + (x - lo).rem_euclid(l);
                            if w >= lo + l { lo } else { w }
                        } else {
                            x
                        }
                    })
                })
                .collect();
            if dup && pos.len() > 2 {
                pos[1] = pos[0];
            }
            let r_max = frac * 0.5 * l;
            let radii = e
                .iter()
                .map(|&e| {
                    if varying {
                        r_max * 10f64.powf(-2.0 * e)
                    } else {
                        r_max * 0.3
                    }
                })
                .collect();
            Case { pos, radii, domain }
        },
    )
}
