//! # sph-integrators
//!
//! Advances a particle system in time: [`Simulation`] owns the particles, the formulation,
//! the neighbour search and the physics packages a scene composes ([`ConstantGravity`],
//! [`ReflectingWall`]), and steps them with the predictor–corrector midpoint RK2 of the
//! reference code or leapfrog KDK ([`IntegratorKind`]), both with the compatible energy update.
//!
//! ```
//! use fsisph_hydro::{ClassicSph, Material, Materials, MonaghanGingold, SphConfig};
//! use sph_core::{MaterialId, ParticleInit, Particles, Vector};
//! use sph_eos::GammaLawGas;
//! use sph_integrators::{IntegratorConfig, Simulation};
//! use sph_kernels::WendlandC4;
//! use sph_neighbors::{CellList, Domain};
//! use std::sync::Arc;
//!
//! // A uniform periodic 1-D gas at rest stays at rest.
//! let mut materials = Materials::new();
//! materials.add("gas", Material::fluid(Arc::new(GammaLawGas::new(1.4).unwrap()))).unwrap();
//! let mut p = Particles::<1>::new();
//! for k in 0..64 {
//!     p.push(ParticleInit {
//!         pos: Vector::<1>::new((k as f64 + 0.5) / 64.0), vel: Vector::<1>::zeros(),
//!         mass: 1.0 / 64.0, rho: 1.0, u: 2.5, h: 4.0 / 64.0, material: MaterialId(0),
//!     });
//! }
//! let domain = Domain::periodic(Vector::<1>::new(0.0), Vector::<1>::new(1.0));
//! let sph = ClassicSph::new(WendlandC4, MonaghanGingold::default(), SphConfig::default());
//! let mut sim = Simulation::new(p, materials, domain, sph, CellList::default(),
//!     IntegratorConfig::default()).unwrap();
//! let e0 = sim.total_energy();
//! while sim.time() < 0.1 {
//!     sim.step(0.1).unwrap();
//! }
//! assert!(sim.particles().vel().iter().all(|v| v.norm() < 1e-12));
//! assert!(((sim.total_energy() - e0) / e0).abs() < 1e-13);
//! ```

// `!(x > 0.0)` is deliberate throughout: it rejects NaN as well as non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod packages;
mod simulation;

pub use packages::{BodyForce, ConstantGravity, Inflow, Outflow, ReflectingWall, WallSide};
pub use simulation::{
    BODY_FORCES, IntegratorConfig, IntegratorError, IntegratorKind, IntegratorState, PhaseTimes,
    STRENGTH, Simulation, StepInfo,
};
