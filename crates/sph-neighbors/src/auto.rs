//! The search a simulation uses by default: the cell list, or the k-d tree when the support
//! radii spread so widely that the cell list (cells sized by the largest radius) would scan
//! far more candidates than there are pairs.

use crate::{CellList, Domain, KdTree, NeighborError, NeighborList, NeighborSearch};
use sph_core::{Dim, Dimension, Vector};

/// Cell list or k-d tree, chosen per build from the spread of the radii.
///
/// Both searches return the same table (the exact symmetric pair set, rows ascending;
/// property-tested against brute force and against each other), so the choice changes the
/// cost only, never a result: a simulation gives the same bits whichever is used.
///
/// **Cost model.** A cell list sizes its cells by the largest radius R_max, so every particle
/// tests about (3 R_max)^D / V(R_i) candidates per neighbour; with a few particles at a
/// large R (e.g. stripped gas whose h grew to its cap) the whole table pays for them. The
/// k-d tree's cost follows each particle's own radius, at about 3–4× the cell list's cost per
/// pair on uniform clouds (docs/performance.md: 1e6 particles, 2-D 2.57 s vs 0.61 s, 3-D
/// 4.99 s vs 1.51 s). The tree is used when (R_max / R_median)^D ≥ `tree_above`
/// (default 16, i.e. a radius spread of 4× in 2-D, 2.5× in 3-D).
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::{AutoSearch, CellList, Domain, NeighborSearch};
///
/// let pos: Vec<Vector<2>> = (0..400)
///     .map(|k| Vector::<2>::new((k % 20) as f64, (k / 20) as f64))
///     .collect();
/// let mut radii = vec![1.5; 400];
/// let auto = AutoSearch::default();
/// assert!(!auto.uses_tree::<2>(&radii));
/// radii[7] = 12.0; // one particle with 8× the radius: the tree is cheaper
/// assert!(auto.uses_tree::<2>(&radii));
/// let a = auto.build(&pos, &radii, &Domain::open()).unwrap();
/// let c = CellList::default().build(&pos, &radii, &Domain::open()).unwrap();
/// assert_eq!(a, c);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoSearch {
    /// The cell list used for nearly uniform radii.
    pub cell: CellList,
    /// The tree used for widely spread radii.
    pub tree: KdTree,
    /// Use the tree when (R_max / R_median)^D is at least this.
    pub tree_above: f64,
}

impl Default for AutoSearch {
    fn default() -> Self {
        Self {
            cell: CellList::default(),
            tree: KdTree::default(),
            tree_above: 16.0,
        }
    }
}

impl AutoSearch {
    /// Whether a build with these radii would use the k-d tree. Non-finite or non-positive
    /// radii select the cell list, whose validation then reports them.
    pub fn uses_tree<const D: usize>(&self, radii: &[f64]) -> bool {
        if radii.len() < 2 || radii.iter().any(|r| !r.is_finite() || *r <= 0.0) {
            return false;
        }
        let r_max = radii.iter().copied().fold(0.0, f64::max);
        let mut copy = radii.to_vec();
        let mid = copy.len() / 2;
        let (_, median, _) = copy.select_nth_unstable_by(mid, f64::total_cmp);
        (r_max / *median).powi(D as i32) >= self.tree_above
    }
}

impl<const D: usize> NeighborSearch<D> for AutoSearch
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
        if self.uses_tree::<D>(radii) {
            self.tree.build_into(pos, radii, domain, out)
        } else {
            self.cell.build_into(pos, radii, domain, out)
        }
    }

    fn name(&self) -> &'static str {
        "auto"
    }
}
