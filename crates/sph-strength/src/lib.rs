//! # sph-strength
//!
//! Material strength for fsisph solids: the deviatoric stress S is evolved by the Jaumann
//! rate of paper eq. 7 (with its missing 1/3 and the correct rotation terms) and limited by
//! the von Mises yield criterion through a radial return (spec §1.6, §6). Full equations:
//! `docs/strength.md`.
//!
//! * [`StrengthModel`]: shear modulus μ and yield strength Y as functions of the state
//!   ([`StrengthState`]), per particle or batched over slices ([`StrengthInputs`]).
//!   Implementations: [`NullStrength`] (fluids; `is_solid() == false`, so the hydro never
//!   allocates stress) and [`ElasticPlastic`] (constant μ0, Y0, optional low-density cutoff).
//! * [`StrengthSpec`]: the serde form a scene file names (`{ type = "none" }`,
//!   `{ type = "elastic-plastic", shear_modulus = .., yield_strength = .. }`,
//!   `{ type = "library", material = "granite" }`), validated by [`StrengthSpec::build`].
//!   [`LIBRARY`] holds cited constants for granite, basalt and aluminum.
//! * Free functions generic over the dimension D ∈ {1, 2, 3}: [`jaumann_rate`],
//!   [`von_mises`], [`radial_return`], and [`advance_stress`] (S ← S + dt Ṡ, 3-D trace
//!   removal, radial return), which is what the integrator calls per particle;
//!   [`advance_stress_all`] does the same over slices.
//!
//! Conventions (spec §0): (∇v)_ab = ∂v_a/∂x_b, D = ½(L + Lᵀ), Ω = ½(L − Lᵀ). In 1-D and 2-D
//! the material is 3-D under uniaxial / plane strain: the implied out-of-plane deviatoric
//! components are −tr S / 2 (1-D, each) and −tr S (2-D), see
//! [`sph_core::Dimension::implied_transverse`].
//!
//! ```
//! use sph_core::{SymTensor, Tensor};
//! use sph_strength::{StrengthModel, StrengthSpec, StrengthState, advance_stress,
//!                    jaumann_rate, von_mises};
//!
//! // A scene file names the model; build() validates it.
//! let spec: StrengthSpec = toml::from_str(
//!     "type = \"elastic-plastic\"\nshear_modulus = 26.5e9\nyield_strength = 1.0e9",
//! ).unwrap();
//! let model = spec.build().unwrap();
//! let state = StrengthState::new(2700.0, 0.0, 0.0);
//! let (mu, y) = (model.shear_modulus(&state), model.yield_strength(&state));
//!
//! // 2-D plane-strain pure shear at rate γ̇ = 1e3 1/s: Ṡ_xy = 2 μ D_xy.
//! let grad_v = Tensor::<2>::new(0.0, 1e3, 1e3, 0.0);
//! let mut s = SymTensor::<2>::zeros();
//! let dt = 1e-6;
//! let mut plastic = 0.0;
//! for _ in 0..20_000 {
//!     let rate = jaumann_rate(&grad_v, &s, mu);
//!     let r = advance_stress(&s, &rate, dt, mu, y);
//!     s = r.stress;
//!     plastic += r.plastic_strain_increment;
//! }
//! // The shear stress saturates at the von Mises shear yield stress Y/√3.
//! assert!((s.get(0, 1) - y / 3f64.sqrt()).abs() < 1e-6 * y);
//! assert!(von_mises(&s) <= y * (1.0 + 1e-12));
//! assert!(plastic > 0.0);
//!
//! // Fluids carry no strength at all.
//! let water: StrengthSpec = toml::from_str("type = \"none\"").unwrap();
//! assert!(!water.build().unwrap().is_solid());
//! ```

mod error;
mod model;
mod stress;

pub use error::StrengthError;
pub use model::{
    DensityCutoff, ElasticPlastic, LIBRARY, LibraryMaterial, NullStrength, StrengthInputs,
    StrengthModel, StrengthSpec, StrengthState, library,
};
pub use stress::{
    ReturnResult, advance_stress, advance_stress_all, jaumann_rate, radial_return, von_mises,
};
