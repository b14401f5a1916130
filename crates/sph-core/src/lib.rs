//! # sph-core
//!
//! The types every other fsisph crate is built on:
//!
//! * [`Dim<D>`] and the [`Dimension`] trait: the per-dimension constants and the few
//!   operations whose form depends on the number of dimensions (unit-ball volume, tensor
//!   inverse, eigenvalues, and the *plane-strain* handling of the implied out-of-plane
//!   deviatoric stress in 1-D and 2-D).
//! * [`Vector<D>`], [`Tensor<D>`] and [`SymTensor<D>`]: fixed-size nalgebra types with a
//!   const-generic dimension `D` in {1, 2, 3}.
//! * [`Particles<D>`]: structure-of-arrays particle storage. Optional fields (deviatoric
//!   stress, plastic strain) are allocated only when a scene asks for them.
//! * [`MaterialTable`]: named materials indexed by [`MaterialId`].
//!
//! Units are SI throughout the project unless a scene says otherwise; nothing in this crate
//! depends on the unit system.
//!
//! ```
//! use sph_core::{Dim, Dimension, MaterialId, ParticleInit, Particles, Vector};
//!
//! let mut p = Particles::<2>::new();
//! for i in 0..4 {
//!     p.push(ParticleInit {
//!         pos: Vector::<2>::new(i as f64, 0.0),
//!         vel: Vector::<2>::zeros(),
//!         mass: 1.0,
//!         rho: 1.0,
//!         u: 2.5,
//!         h: 1.5,
//!         material: MaterialId(0),
//!     });
//! }
//! // Reverse the order: new index k holds what old index perm[k] held.
//! p.reorder(&[3, 2, 1, 0]).unwrap();
//! assert_eq!(p.pos()[0].x, 3.0);
//! assert_eq!(p.id()[0], 3);
//! // Deviatoric stress is not allocated until asked for.
//! assert!(p.stress().is_none());
//! p.enable_strength();
//! assert_eq!(p.stress().unwrap().len(), 4);
//! assert!((Dim::<2>::UNIT_BALL - std::f64::consts::PI).abs() < 1e-15);
//! ```

mod dim;
mod error;
mod material;
mod particles;
mod tensor;

pub use dim::{Dim, Dimension};
pub use error::CoreError;
pub use material::{MaterialId, MaterialTable};
pub use particles::{ParticleFieldsMut, ParticleInit, Particles};
pub use tensor::{SymTensor, Tensor, Vector};

/// Deterministic sum of a slice: fixed-size chunks summed in order, then the chunk sums in
/// order. The chunk size does not depend on the number of threads, so a parallel version
/// that sums the same chunks gives the same bits (docs: rust-ecosystem §10).
pub const SUM_CHUNK: usize = 4096;

/// Sum `values` in the fixed chunk order described at [`SUM_CHUNK`].
pub fn deterministic_sum(values: &[f64]) -> f64 {
    values
        .chunks(SUM_CHUNK)
        .map(|c| c.iter().sum::<f64>())
        .fold(0.0, |acc, s| acc + s)
}
