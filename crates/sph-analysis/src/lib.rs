//! # sph-analysis
//!
//! Exact solutions and diagnostics used to check the fsisph SPH codes. The crate is
//! deliberately independent of the SPH code it checks: it depends only on `sph-core` for
//! the particle and vector types.
//!
//! * **Riemann problems** ([`riemann`]): exact solver for two stiffened gases
//!   `P = (γ−1)ρe − γP∞` (gamma-law for `P∞ = 0`), each side with its own γ and P∞ (Toro
//!   2009 ch. 4, in shifted pressures). Star state, wave pattern, sampling at ξ = (x−x0)/t,
//!   vacuum generation reported as [`AnalysisError::Vacuum`]; plus the normal-shock
//!   relations ([`normal_shock`]).
//! * **Sedov–Taylor** ([`sedov`]): planar, cylindrical and spherical point blasts; α by
//!   adaptive Gauss–Kronrod quadrature, shock radius, post-shock state and profiles by a
//!   root solve for V(λ) (Kamm & Timmes).
//! * **Noh** ([`noh`]): the implosion solution in 1, 2 and 3 dimensions.
//! * **Norms** ([`norms`]): L1/L2/L∞ as means, as integrals Σ Δx|e| and exactly as
//!   Spheral's `gridpnorm`, over a window; radial binning; shock-position helpers.
//! * **Conservation** ([`conservation`]): mass, momentum, energy and angular momentum of a
//!   [`sph_core::Particles`] set with thread-count-independent compensated sums, and the
//!   relative drift against an initial report.
//!
//! Every function validates its input and returns a typed [`AnalysisError`] naming the bad
//! parameter and its allowed range; none panics on bad input or returns a silent NaN.
//!
//! ```
//! use sph_analysis::{
//!     ConservationReport, GasState, Geometry, NohSolution, SedovSolution, Upstream,
//!     first_crossing, integral_norms, solve,
//! };
//! use sph_core::{MaterialId, ParticleInit, Particles, Vector};
//!
//! // Sod's shock tube (γ = 1.4): star state and the state at x = 0.3, t = 0.2.
//! let left = GasState::ideal(1.0, 0.0, 1.0, 1.4)?;
//! let right = GasState::ideal(0.125, 0.0, 0.1, 1.4)?;
//! let sod = solve(&left, &right)?;
//! assert!((sod.p_star - 0.303130).abs() < 1e-6);
//! let s = sod.sample_at(0.3, 0.5, 0.2)?;
//! assert!((s.rho - 0.877453).abs() < 1e-6);
//!
//! // Vacuum generation is an error, not a NaN.
//! let l = GasState::ideal(1.0, -5.0, 0.4, 1.4)?;
//! let r = GasState::ideal(1.0, 5.0, 0.4, 1.4)?;
//! assert!(solve(&l, &r).is_err());
//!
//! // Sedov, 2-D, γ = 5/3, E = 1: shock radius at t = 0.05.
//! let sedov = SedovSolution::new(Geometry::Cylindrical, 5.0 / 3.0, 1.0, 1.0)?;
//! assert!((sedov.shock_radius(0.05)? - 0.257995).abs() < 1e-6);
//!
//! // Noh, planar: compare a sampled profile with the exact one and locate the shock.
//! let noh = NohSolution::new(Geometry::Planar, 5.0 / 3.0, 1.0, 1.0)?;
//! let x: Vec<f64> = (0..100).map(|i| (i as f64 + 0.5) / 100.0).collect();
//! let exact: Vec<f64> = x.iter().map(|&r| noh.state(r, 0.6).unwrap().rho).collect();
//! let n = integral_norms(&x, &exact, &exact, 0.05, 0.35)?;
//! assert_eq!(n.l1, 0.0);
//! let shock = first_crossing(&x, &exact, 2.5, Upstream::HighX)?;
//! assert!((shock - 0.2).abs() <= 0.01);
//!
//! // Conservation report of a two-particle set; an unchanged state has zero drift.
//! let mut p = Particles::<2>::new();
//! for (x, v) in [(1.0, 1.0), (-1.0, -1.0)] {
//!     p.push(ParticleInit {
//!         pos: Vector::<2>::new(x, 0.0),
//!         vel: Vector::<2>::new(0.0, v),
//!         mass: 2.0, rho: 1.0, u: 0.5, h: 1.0, material: MaterialId(0),
//!     });
//! }
//! let r0 = ConservationReport::from_particles(&p);
//! assert_eq!(r0.total_energy, 2.0 + 2.0);
//! assert_eq!(r0.drift(&r0).energy, 0.0);
//! # Ok::<(), sph_analysis::AnalysisError>(())
//! ```

#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod conservation;
pub mod diagnostics;
mod error;
pub mod noh;
pub mod norms;
mod quadrature;
pub mod riemann;
pub mod sedov;

pub use conservation::{AngularMomentum, ConservationDrift, ConservationReport, ordered_sum};
pub use diagnostics::{
    centroid_and_extent, cloud_mass_fraction, enclosed_count, exponential_growth_rate,
    front_pressure, interface_mode_amplitude, kh_mode_amplitude, order_free_sum, rt_fronts,
    vertical_kinetic_energy,
};
pub use error::AnalysisError;
pub use noh::{NohSolution, NohState};
pub use norms::{
    Norms, RadialBin, Upstream, cell_widths, first_crossing, integral_norms, mean_norms, peak,
    radial_bins, radial_component, radii, spheral_gridpnorm,
};
pub use riemann::{
    GasState, NormalShock, RiemannSolution, Sample, StiffenedGas, Wave, normal_shock,
    pressure_function, shifted_pressure_function, solve,
};
pub use sedov::{Geometry, SedovSolution, SedovState, sedov_alpha, sedov_normalized_profile};
