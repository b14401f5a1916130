//! # fsisph
//!
//! Smoothed particle hydrodynamics for dissimilar materials. This facade crate re-exports
//! the workspace's component crates under short names and a [`prelude`] with the types most
//! programs need.
//!
//! A complete (tiny) simulation: a periodic 1-D gas at rest stays at rest and conserves its
//! energy.
//!
//! ```
//! use fsisph::prelude::*;
//! use std::sync::Arc;
//!
//! let mut materials = Materials::new();
//! materials.add("air", Material::fluid(Arc::new(fsisph::eos::library::air()))).unwrap();
//! let mut p = Particles::<1>::new();
//! for k in 0..32 {
//!     p.push(ParticleInit {
//!         pos: Vector::<1>::new((k as f64 + 0.5) / 32.0), vel: Vector::<1>::zeros(),
//!         mass: 1.2 / 32.0, rho: 1.2, u: 2.1e5, h: 4.0 / 32.0, material: MaterialId(0),
//!     });
//! }
//! let domain = Domain::periodic(Vector::<1>::new(0.0), Vector::<1>::new(1.0));
//! let sph = ClassicSph::new(KernelKind::WendlandC4, MonaghanGingold::default(), SphConfig::default());
//! let mut sim = Simulation::new(p, materials, domain, sph, CellList::default(),
//!     IntegratorConfig::default()).unwrap();
//! let e0 = sim.total_energy();
//! for _ in 0..10 {
//!     sim.step(f64::INFINITY).unwrap();
//! }
//! assert!(((sim.total_energy() - e0) / e0).abs() < 1e-14);
//! ```

pub use fsisph_hydro as hydro;
pub use sph_analysis as analysis;
pub use sph_core as core;
pub use sph_eos as eos;
pub use sph_integrators as integrators;
pub use sph_kernels as kernels;
pub use sph_neighbors as neighbors;
pub use sph_problems as problems;
pub use sph_strength as strength;

/// The names most programs need.
pub mod prelude {
    pub use fsisph_hydro::{
        AnyViscosity, ClassicSph, DensityUpdate, Formulation, LimitedMonaghanGingold, Material,
        Materials, MonaghanGingold, SphConfig,
    };
    pub use sph_core::{
        Dim, Dimension, MaterialId, MaterialTable, ParticleInit, Particles, SymTensor, Tensor,
        Vector,
    };
    pub use sph_eos::EquationOfState;
    pub use sph_integrators::{IntegratorConfig, IntegratorKind, Simulation};
    pub use sph_kernels::{Kernel, KernelKind};
    pub use sph_neighbors::{CellList, Domain, KdTree, NeighborSearch};
    pub use sph_strength::StrengthModel;
}
