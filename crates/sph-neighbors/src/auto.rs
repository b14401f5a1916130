//! The search a simulation uses by default: the cell list, or the k-d tree when the support
//! radii spread so widely that the cell list (cells sized by the largest radius) would scan
//! far more candidates than there are pairs.

use crate::{CellList, Domain, KdTree, NeighborError, NeighborList, NeighborSearch};
use sph_core::{Dim, Dimension, Vector};

/// Cell list or k-d tree, chosen per build from the cost each would have.
///
/// Both searches return the same table (the exact symmetric pair set, rows ascending;
/// property-tested against brute force and against each other), so the choice changes the
/// cost only, never a result: a simulation gives the same bits whichever is used.
///
/// **Cost model.** A cell list sizes its cells by the largest radius R_max and tests every
/// particle of the (2k + 1)^D stencil around each particle's cell; a k-d tree's cost follows
/// the pairs themselves. Before each build the grid is binned (no distance tests) and, over a
/// fixed sample of particles, the stencil candidates C and the expected pairs P (own cell's
/// number density × own ball volume) are summed. The tree is used when C > F_D · P.
/// F_D is the break-even t_tree-pair / t_cell-candidate, measured with `neighbor_timing` at
/// 1e5 particles, 1 thread (docs/performance.md): 8.6 (2-D uniform, C/P 2.7) to 25.7 (2-D
/// clustered, C/P 16.7, where the cell list is still 1.5× faster), 19.5 (3-D uniform, C/P 6.2)
/// to 42 (3-D clustered, C/P 71, where the tree is 1.7× faster). F_D = 8, 20, 30 for
/// D = 1, 2, 3 (1-D not measured; `tree_factor` overrides). A few particles with a large R
/// (stripped gas whose h grew to its cap: C/P 265 on the blob with classic SPH) or dense
/// clusters inside cells sized for the sparse gas push C/P far above.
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
/// let open = Domain::open();
/// assert!(!auto.uses_tree(&pos, &radii, &open));
/// radii[7] = 12.0; // one particle with 8× the radius: the cells would be 8× wider
/// assert!(auto.uses_tree(&pos, &radii, &open));
/// let a = auto.build(&pos, &radii, &open).unwrap();
/// let c = CellList::default().build(&pos, &radii, &open).unwrap();
/// assert_eq!(a, c);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AutoSearch {
    /// The cell list used for nearly uniform radii.
    pub cell: CellList,
    /// The tree used for widely spread radii or strongly clustered clouds.
    pub tree: KdTree,
    /// F: use the tree when the estimated candidates exceed F × the estimated pairs; `None`
    /// for the measured defaults (8, 20, 30 in 1, 2, 3-D).
    pub tree_factor: Option<f64>,
}

/// Particles sampled by the cost estimate (every ⌈N/SAMPLE⌉-th, a fixed stride, so the
/// decision is a function of the input only). Measured cost of the whole estimate (binning
/// every particle plus the sampled stencils): 2–7 ms at 1e5 and 62 ms at 1e6 in 3-D on a
/// loaded machine, a few per cent of a build (docs/performance.md).
const SAMPLE: usize = 4096;

impl AutoSearch {
    /// The estimated (candidates, pairs) of a cell-list build on this input, over a fixed
    /// sample of particles; `None` for invalid input.
    pub fn estimate<const D: usize>(
        &self,
        pos: &[Vector<D>],
        radii: &[f64],
        domain: &Domain<D>,
    ) -> Option<(f64, f64)>
    where
        Dim<D>: Dimension<D>,
    {
        crate::cell_list::work_estimate(pos, radii, domain, pos.len().div_ceil(SAMPLE))
    }

    /// Whether a build on this input would use the k-d tree. Invalid input selects the cell
    /// list, whose validation then reports it.
    pub fn uses_tree<const D: usize>(
        &self,
        pos: &[Vector<D>],
        radii: &[f64],
        domain: &Domain<D>,
    ) -> bool
    where
        Dim<D>: Dimension<D>,
    {
        // Nearly equal radii keep C/P within 1.25^D of the uniform-cloud ratio (≤ 12 in 3-D,
        // 4.3 in 2-D, 1.5 in 1-D), below every default F: skip the estimate (one min/max
        // pass instead).
        let (lo, hi) = radii.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &r| {
            (lo.min(r), hi.max(r))
        });
        if self.tree_factor.is_none() && lo > 0.0 && hi <= 1.25 * lo {
            return false;
        }
        let f = self.tree_factor.unwrap_or(match D {
            1 => 8.0,
            2 => 20.0,
            _ => 30.0,
        });
        match self.estimate(pos, radii, domain) {
            Some((cand, pairs)) => cand > f * pairs,
            None => false,
        }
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
        if self.uses_tree(pos, radii, domain) {
            self.tree.build_into(pos, radii, domain, out)
        } else {
            self.cell.build_into(pos, radii, domain, out)
        }
    }

    fn name(&self) -> &'static str {
        "auto"
    }
}
