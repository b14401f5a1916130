//! # fsisph-hydro
//!
//! The [`Formulation`] trait every hydrodynamics formulation implements, the shared
//! pair-loop engine ([`PairGeometry`]), artificial viscosity ([`MonaghanGingold`],
//! [`LimitedMonaghanGingold`]), the ideal-h smoothing update ([`IdealH`]) and classic SPH
//! ([`ClassicSph`]).
//!
//! Sign conventions (spec §0): r_ij = r_i − r_j, v_ij = v_i − v_j, and both kernel gradients
//! ∇W_i (with h_i) and ∇W_j (with h_j) are gradients with respect to r_i, pointing from i
//! towards j.
//!
//! Also pressure–energy SPH ([`Psph`], gamma-law materials only) and FSISPH ([`Fsisph`], paper
//! §III) with its options in [`FsisphConfig`] and the presets `fsisph-paper` /
//! `fsisph-hllc` ([`FsisphConfig::preset`]); the interface model is behind the
//! [`InterfaceState`] and [`InterfaceCondition`] traits (docs/fsisph.md, docs/psph.md).
//!
//! ```
//! use fsisph_hydro::{AnyViscosity, Formulation, Fsisph, FsisphConfig, MonaghanGingold};
//! use sph_kernels::WendlandC4;
//! let cfg = FsisphConfig::preset("fsisph-hllc").unwrap();
//! let q = AnyViscosity::MonaghanGingold(MonaghanGingold::default());
//! let f = Fsisph::<2, _, _>::new(WendlandC4, q, cfg).unwrap();
//! assert_eq!(f.name(), "fsisph");
//! assert!(FsisphConfig::preset("fsisph-unknown").is_err());
//! ```
//!
//! ```
//! use fsisph_hydro::{ClassicSph, Formulation, LimitedMonaghanGingold, MonaghanGingold, SphConfig};
//! use sph_kernels::WendlandC4;
//! let q = LimitedMonaghanGingold::new(MonaghanGingold::default(), 4.0);
//! let sph = ClassicSph::<3, _, _>::new(WendlandC4, q, SphConfig::default());
//! assert_eq!(sph.name(), "sph");
//! ```

mod engine;
mod error;
mod formulation;
pub mod fsisph;
mod lagged;
mod material;
mod psph;
mod smoothing;
mod sph;
mod viscosity;

pub use engine::{Pair, PairGeometry, par_fill, pow_d};
pub use error::HydroError;
pub use formulation::{
    Derivatives, DtVote, Formulation, GhostMap, HydroSystem, Thermo, UndoScope, owen_weight,
};
pub use fsisph::interface::{
    AcousticHllc, ConditionKind, InterfaceCondition, InterfaceMethod, InterfacePair,
    InterfaceState, InterfaceVelocity, ModulusWeighted, NoSlip, SideStress, Slip,
};
pub use fsisph::{
    DensityDiffusion, EnergyPartition, Fsisph, FsisphConfig, INTERFACE_CODE, InterfaceConditions,
    InterfaceStress, PairCondition, STRENGTH_CODE, ViscosityReduction,
};
pub use material::{DensityUpdate, Material, Materials, check_finite, evaluate_eos};
pub use psph::{Psph, PsphConfig};
pub use smoothing::{IdealH, SmoothingConfig};
pub use sph::{
    ClassicSph, DensitySum, SphConfig, StepLimits, VISCOUS_DIFFUSION_NUMBER, dt_vote_all,
    particle_dt_vote,
};
pub use viscosity::{
    AnyViscosity, ArtificialViscosity, LimitedMonaghanGingold, MonaghanGingold, ViscosityPair,
    ViscousTerms, balsara, balsara_factors, curl_magnitude, viscous_stiffness,
};
