//! # sph-eos
//!
//! Equations of state for fsisph, in SI units (ρ kg/m³, u J/kg, P Pa).
//!
//! * [`EquationOfState`]: the object-safe, `Send + Sync` trait every material holds as
//!   `Arc<dyn EquationOfState>`: pressure, analytic ∂P/∂ρ|_u and ∂P/∂u|_ρ, sound speed,
//!   isentropic bulk modulus K = ρc², effective Γ, the constant γ PSPH needs
//!   ([`ideal_gamma`](EquationOfState::ideal_gamma)), the inverse u(ρ, P) for initial
//!   conditions, and batched [`evaluate`](EquationOfState::evaluate) over slices.
//! * Implementations (physics-spec §8): [`GammaLawGas`], [`StiffenedGas`] (with the corrected
//!   sign of the paper's eq. 29), [`Tillotson`] (four regimes, analytic derivatives),
//!   [`MieGruneisen`] (Steinberg form), [`Murnaghan`], [`Polytropic`], [`Isothermal`].
//! * [`Limited`]: per-material pressure floor/ceiling ([`PressureLimits`]).
//! * [`library`]: cited parameter sets (air, stiffened water, Tillotson granite, basalt,
//!   iron, aluminum, water, ice; Mie–Grüneisen aluminum and steel).
//! * [`EosRegistry`] and [`EosSpec`]: scene files name an EOS by `type`; third-party crates
//!   register their own constructors (see the `eos-noble-abel` example crate).
//!
//! Invalid parameters are rejected at construction with an [`EosError`] naming the EOS, the
//! key and the allowed range. Formulas, citations and the limits contract: `docs/eos.md`.
//!
//! ```
//! use std::sync::Arc;
//! use sph_eos::{EosRegistry, EquationOfState, library};
//!
//! // Water as in the paper's shock–water-column problem: P = (γ−1)ρu − γP0 (eq. 28).
//! let water = library::water_stiffened();
//! let u = water.specific_energy(1000.0, 1.0e5).unwrap();
//! assert!((water.pressure(1000.0, u) - 1.0e5).abs() < 1e-6);
//! // c² = γ(P + P0)/ρ (eq. 29 with its sign corrected).
//! let c = water.sound_speed(1000.0, u);
//! assert!((c - (6.2 * (1.0e5 + 3.43e8) / 1000.0_f64).sqrt()).abs() < 1e-9);
//!
//! // The same EOS from a scene-file table, with a pressure floor.
//! let reg = EosRegistry::with_builtins();
//! let table: toml::Table =
//!     toml::from_str("type = \"stiffened-gas\"\ngamma = 6.2\np0 = 3.43e8\np_min = 0.0").unwrap();
//! let eos: Arc<dyn EquationOfState> = Arc::from(reg.build(&table).unwrap());
//!
//! // Hot path: one call per material over contiguous slices.
//! let rho = vec![1000.0; 4];
//! let e = vec![0.0, u, 2.0 * u, 3.0 * u];
//! let (mut p, mut cs) = (vec![0.0; 4], vec![0.0; 4]);
//! eos.evaluate(&rho, &e, &mut p, &mut cs);
//! assert_eq!(p[0], 0.0); // floored: the raw pressure is −γP0
//! assert!(p[3] > p[2] && p[2] > p[1]);
//!
//! // PSPH needs a constant γ and gets it only from a gamma-law gas.
//! assert_eq!(library::air().ideal_gamma(), Some(1.4));
//! assert_eq!(eos.ideal_gamma(), None);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod consistency;
mod error;
mod fluid;
pub mod library;
mod limits;
mod registry;
mod solid;
mod tillotson;
mod traits;

pub use error::EosError;
pub use fluid::{ENERGY_INDEPENDENT_RTOL, GammaLawGas, Isothermal, Polytropic, StiffenedGas};
pub use limits::{LimitMode, Limited, PressureLimits};
pub use registry::{BUILTIN_KEYS, EosConstructor, EosRegistry, EosSpec, RESERVED_KEYS, from_table};
pub use solid::{
    DEFAULT_ETA_MAX, DEFAULT_ETA_MIN, GruneisenParams, MieGruneisen, Murnaghan, SolidBounds,
};
pub use tillotson::{Tillotson, TillotsonParams, TillotsonRegime};
pub use traits::{EquationOfState, assert_lengths, solve_specific_energy};
