//! # sph-neighbors
//!
//! Neighbour search for fsisph: the component whose speed bounds every formulation.
//!
//! Given positions `&[Vector<D>]`, per-particle **support radii** R_i (R_i = extent · h_i; the
//! kernel crate decides the extent) and a [`Domain`], a [`NeighborSearch`] builds a
//! [`NeighborList`]: compressed rows (offsets + `u32` indices, 4 bytes per stored neighbour
//! plus O(N)), where
//!
//! **j is in row i ⇔ j ≠ i and |r_ij| < max(R_i, R_j)**,
//!
//! r_ij being the minimum-image displacement [`Domain::displacement`] along periodic axes. The
//! table is therefore symmetric and complete for SPH gather–scatter loops with variable h.
//! Works in 1, 2 and 3-D, periodic along any subset of axes.
//!
//! * [`CellList`] (the default): counting sort into cells of side ≥ max R, contiguous cell
//!   ranges, 3^D stencil, periodic wrap by index arithmetic, ascending rows. Fastest for nearly
//!   uniform h.
//! * [`KdTree`]: kiddo 6 `ImmutableKdTree` gather queries plus a transpose; for strongly
//!   varying h, and as an oracle for the cell list.
//! * [`morton_order`]: Z-order permutation of the particle arrays (a gather permutation for
//!   `sph_core::Particles::reorder`), so that pair loops walk memory in order;
//!   [`tiled_morton_order`]: Z order of tiles of cells, row order inside a tile (what
//!   simulations use: compact blocks of consecutive particles, long index runs per row).
//! * [`VerletList`]: skin mode, rebuilding only when 2·max|Δx| + max ΔR exceeds the skin.
//! * Bad input (NaN/inf positions, R ≤ 0, particles outside a periodic box, R ≥ L/2 on a
//!   periodic axis) returns a [`NeighborError`] naming the particle, axis and allowed range.
//!
//! **Determinism.** Rows come out ascending from both searches (so
//! [`NeighborList::sort_rows`] is a no-op), a function of the input alone: tables are bitwise
//! identical for any number of rayon threads.
//!
//! ```
//! use sph_core::Vector;
//! use sph_neighbors::{CellList, Domain, KdTree, NeighborSearch, morton_order, permute};
//!
//! // A 2-D lattice in a box periodic along x, open along y.
//! let mut pos = Vec::new();
//! for i in 0..10 {
//!     for j in 0..10 {
//!         pos.push(Vector::<2>::new(i as f64 + 0.5, j as f64 + 0.5));
//!     }
//! }
//! let domain = Domain::new(Vector::<2>::zeros(), Vector::<2>::new(10.0, 10.0), [true, false]);
//! // Cell-ordered memory first, as a simulation would do at a rebuild.
//! let perm = morton_order(&pos, &domain).unwrap();
//! let pos = permute(&pos, &perm);
//! let mut radii = vec![1.1; pos.len()];
//! radii[0] = 2.1; // one particle with a larger support
//!
//! let mut cells = CellList::default().build(&pos, &radii, &domain).unwrap();
//! let mut tree = KdTree::default().build(&pos, &radii, &domain).unwrap();
//! cells.sort_rows(); // a no-op: both searches emit ascending rows
//! assert_eq!(cells, tree); // both searches find the same pairs, in the same order
//!
//! // Symmetric: particle 0 reaches further, and every particle it reaches lists it back.
//! for &j in cells.row(0) {
//!     assert!(cells.row(j as usize).contains(&0));
//! }
//! // Pair loops get r_ij by the minimum image, taken from the domain once per loop.
//! let i = 0;
//! let min_image = domain.min_image();
//! for &j in cells.row(i) {
//!     let r = min_image.displacement(&pos[i], &pos[j as usize]);
//!     assert!(r.norm() < radii[i].max(radii[j as usize]));
//! }
//! # tree.sort_rows();
//! ```

// Loops over the axis index `a` read several per-axis arrays at once (position, shift,
// grid size, periodic flag); iterator zips over all of them would obscure the geometry.
#![allow(clippy::needless_range_loop)]

mod auto;
mod cell_list;
pub mod cloud;
mod domain;
mod error;
mod kdtree;
mod list;
mod morton;
mod verlet;

pub use auto::AutoSearch;
pub use cell_list::CellList;
pub use domain::{Domain, MinImage};
pub use error::NeighborError;
pub use kdtree::KdTree;
pub use list::{FillStrategy, NeighborList};
pub use morton::{morton_keys, morton_order, permute, tiled_morton_order};
pub use verlet::VerletList;

use sph_core::{Dim, Dimension, Vector};

/// A neighbour search: builds the symmetric table j ∈ row(i) ⇔ j ≠ i and
/// |r_ij| < max(R_i, R_j), with r_ij the minimum image along periodic axes.
///
/// Contract (property-tested against brute force for both implementations):
/// * complete and exact for any radii, including radii varying by 100× across the domain;
/// * symmetric, no self-pairs, no duplicates;
/// * each row in a deterministic order documented by the implementation, bitwise
///   independent of the number of threads;
/// * invalid input is an `Err`, never a panic or a silently wrong table.
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::{CellList, Domain, KdTree, NeighborError, NeighborSearch};
///
/// fn count_pairs<S: NeighborSearch<3>>(s: &S, pos: &[Vector<3>], r: &[f64]) -> usize {
///     s.build(pos, r, &Domain::open()).unwrap().total_pairs() / 2
/// }
/// let pos = vec![Vector::<3>::zeros(), Vector::<3>::new(1.0, 0.0, 0.0), Vector::<3>::new(3.0, 0.0, 0.0)];
/// // Particle 2 has a large support: it reaches both others, which then list it too.
/// let r = [0.5, 0.5, 3.5];
/// assert_eq!(count_pairs(&CellList::default(), &pos, &r), 2);
/// assert_eq!(count_pairs(&KdTree::default(), &pos, &r), 2);
/// let bad = [0.5, -1.0, 3.5];
/// assert!(matches!(
///     CellList::default().build(&pos, &bad, &Domain::open()),
///     Err(NeighborError::InvalidRadius { index: 1, .. })
/// ));
/// ```
pub trait NeighborSearch<const D: usize>: Send + Sync
where
    Dim<D>: Dimension<D>,
{
    /// Build the table into `out`, reusing its allocations where the implementation can.
    fn build_into(
        &self,
        pos: &[Vector<D>],
        radii: &[f64],
        domain: &Domain<D>,
        out: &mut NeighborList,
    ) -> Result<(), NeighborError>;

    /// Build a new table.
    fn build(
        &self,
        pos: &[Vector<D>],
        radii: &[f64],
        domain: &Domain<D>,
    ) -> Result<NeighborList, NeighborError> {
        let mut out = NeighborList::new();
        self.build_into(pos, radii, domain, &mut out)?;
        Ok(out)
    }

    /// A short human-readable name (for logs and benchmarks).
    fn name(&self) -> &'static str;
}
