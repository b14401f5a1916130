//! # fsisph
//!
//! Smoothed particle hydrodynamics for dissimilar materials. This facade crate re-exports
//! the workspace's component crates and a [`prelude`].
//!
//! ```
//! use fsisph::prelude::*;
//! let p = Particles::<3>::new();
//! assert!(p.is_empty());
//! ```

pub use sph_core as core;
pub use sph_eos as eos;
pub use sph_kernels as kernels;
pub use sph_neighbors as neighbors;
pub use sph_strength as strength;

/// The names most programs need.
pub mod prelude {
    pub use sph_core::{
        Dim, Dimension, MaterialId, MaterialTable, ParticleInit, Particles, SymTensor, Tensor,
        Vector,
    };
}
