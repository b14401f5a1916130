//! k-d tree search on kiddo 6 (`ImmutableKdTree<f64, D>`): gather queries with radius R_i,
//! made symmetric by a union with the transpose.

use crate::domain::norm2;
use crate::list::{FillStrategy, NeighborList, assemble};
use crate::{Domain, NeighborError, NeighborSearch};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use sph_core::{Dim, Dimension, Vector};

/// kiddo decides "within" with its own arithmetic (and, with periodic boxes, on shifted query
/// points). Query a hair wider and let the canonical test (minimum image, squared distance
/// summed in axis order) decide, so the tree and the cell list agree bitwise on every pair.
const QUERY_INFLATION: f64 = 1.0 + 1e-9;

/// k-d tree neighbour search on kiddo 6, for strongly varying h and as an oracle.
///
/// Symmetric completeness with variable h (|r_ij| < max(R_i, R_j)) comes from two steps: a
/// *gather* query around every particle with its own radius R_i gives the pairs with
/// |r_ij| < R_i; the transpose of that relation adds the pairs where only R_j reaches
/// (j ∈ gather(i) ⇒ i ∈ row(j)); the union of the two is exactly the symmetric criterion. The
/// cost follows each particle's own R, so it does not degrade when h varies by decades.
///
/// * **Periodic on every axis:** kiddo's `periodic_boundary_condition` on coordinates shifted
///   to `[0, L)`. **Periodic on some axes:** the gather query is repeated at the images
///   x_i ± L_a along the periodic axes whose face lies within R_i (the image shifts
///   enumerated lexicographically), because kiddo's periodic mode applies to all axes.
/// * **Row order:** ascending neighbour index.
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::{Domain, KdTree, NeighborSearch};
///
/// let pos: Vec<Vector<1>> = (0..10).map(|i| Vector::<1>::new(i as f64 + 0.5)).collect();
/// // Periodic box [0, 10): particle 0 and particle 9 are 1 apart through the face.
/// let domain = Domain::periodic(Vector::<1>::new(0.0), Vector::<1>::new(10.0));
/// let list = KdTree::default().build(&pos, &vec![1.5; 10], &domain).unwrap();
/// assert_eq!(list.row(0), &[1, 9]);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct KdTree {
    /// How rows are written into the table (see [`FillStrategy`]).
    pub fill: FillStrategy,
}

impl<const D: usize> NeighborSearch<D> for KdTree
where
    Dim<D>: Dimension<D>,
{
    fn build_into(
        &self,
        pos: &[Vector<D>],
        radii: &[f64],
        domain: &Domain<D>,
        out: &mut NeighborList,
    ) -> Result<(), NeighborError> {
        domain.validate(pos, Some((radii, 0.0)))?;
        let n = pos.len();
        if n == 0 {
            *out = NeighborList::new();
            return Ok(());
        }
        let all_periodic = domain.periodic.iter().all(|&p| p);
        let origin: [f64; D] =
            std::array::from_fn(|a| if all_periodic { domain.lo[a] } else { 0.0 });
        let pts: Vec<[f64; D]> = pos
            .iter()
            .map(|p| std::array::from_fn(|a| p[a] - origin[a]))
            .collect();
        let tree: ImmutableKdTree<f64, D> = ImmutableKdTree::new_from_slice(&pts)
            .expect("kiddo construction cannot fail on finite, validated coordinates");
        let box_size: [f64; D] = std::array::from_fn(|a| domain.length(a));
        let min_image = domain.min_image();

        // Gather: row i = { j ≠ i : |r_ij| < R_i }, ascending.
        let gather_row = |i: usize, buf: &mut Vec<u32>| {
            let start = buf.len();
            let pi = pos[i];
            let ri2 = radii[i] * radii[i];
            let q2 = ri2 * QUERY_INFLATION;
            let mut accept = |j: u32| {
                if j as usize != i && norm2(&min_image.displacement(&pi, &pos[j as usize])) < ri2 {
                    buf.push(j);
                }
            };
            if all_periodic {
                let res = tree
                    .query(&pts[i])
                    .periodic_boundary_condition(&box_size)
                    .within::<SquaredEuclidean<f64>>(q2)
                    .unsorted()
                    .execute();
                for it in res {
                    accept(it.item);
                }
            } else {
                for q in images(domain, &pts[i], radii[i]) {
                    tree.query(&q)
                        .within::<SquaredEuclidean<f64>>(q2)
                        .unsorted()
                        .visit(|it| accept(it.item));
                }
            }
            let row = &mut buf[start..];
            row.sort_unstable();
            // Duplicates only arise from two images of the same particle, impossible for
            // R_i < L/2 but cheap to rule out against round-off.
            let mut w = start;
            for r in start..buf.len() {
                if r == start || buf[r] != buf[w - 1] {
                    buf[w] = buf[r];
                    w += 1;
                }
            }
            buf.truncate(w);
        };
        let mut gather = NeighborList::new();
        assemble(n, self.fill, &mut gather, || gather_row);

        // Transpose: row j of T lists every i with j ∈ gather(i); filling i in ascending order
        // keeps T's rows ascending.
        let mut t_off = vec![0usize; n + 1];
        for &j in gather.neighbors() {
            t_off[j as usize + 1] += 1;
        }
        for j in 0..n {
            t_off[j + 1] += t_off[j];
        }
        let mut next = t_off[..n].to_vec();
        let mut t_nb = vec![0u32; gather.total_pairs()];
        for i in 0..n {
            for &j in gather.row(i) {
                t_nb[next[j as usize]] = i as u32;
                next[j as usize] += 1;
            }
        }
        let transpose = NeighborList {
            offsets: t_off,
            neighbors: t_nb,
            sorted: true,
        };

        // Union of two ascending rows, without duplicates.
        let union_row = |i: usize, buf: &mut Vec<u32>| {
            let (a, b) = (gather.row(i), transpose.row(i));
            let (mut x, mut y) = (0, 0);
            while x < a.len() && y < b.len() {
                match a[x].cmp(&b[y]) {
                    std::cmp::Ordering::Less => {
                        buf.push(a[x]);
                        x += 1;
                    }
                    std::cmp::Ordering::Greater => {
                        buf.push(b[y]);
                        y += 1;
                    }
                    std::cmp::Ordering::Equal => {
                        buf.push(a[x]);
                        x += 1;
                        y += 1;
                    }
                }
            }
            buf.extend_from_slice(&a[x..]);
            buf.extend_from_slice(&b[y..]);
        };
        assemble(n, self.fill, out, || union_row);
        // The union of two ascending rows is ascending.
        out.sorted = true;
        Ok(())
    }

    fn name(&self) -> &'static str {
        "k-d tree (kiddo)"
    }
}

/// The query point and its periodic images (box partly periodic): shifts −L, 0, +L along
/// each periodic axis, lexicographic, keeping an image only if the ball of radius `r` around
/// it reaches into the box through the corresponding face.
fn images<const D: usize>(domain: &Domain<D>, p: &[f64; D], r: f64) -> Vec<[f64; D]> {
    let mut out = vec![*p];
    for a in 0..D {
        if !domain.periodic[a] {
            continue;
        }
        let l = domain.length(a);
        // Image at x + L reaches back into the box if x − lo < r (near the low face), the one
        // at x − L if hi − x < r.
        let up = p[a] - domain.lo[a] < r;
        let down = domain.hi[a] - p[a] < r;
        let m = out.len();
        for k in 0..m {
            if down {
                let mut q = out[k];
                q[a] -= l;
                out.push(q);
            }
            if up {
                let mut q = out[k];
                q[a] += l;
                out.push(q);
            }
        }
    }
    out
}
