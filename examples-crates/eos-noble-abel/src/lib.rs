//! # eos-noble-abel
//!
//! An example of a third-party equation of state: the Noble–Abel (covolume) gas, implemented
//! outside `sph-eos` and registered with its [`EosRegistry`] so that scene files can write
//! `eos = { type = "noble-abel", gamma = 1.4, b = 1e-3 }`.
//!
//! ## Formulas (derived here)
//!
//! The covolume b (m³/kg) is the volume excluded per unit mass, so the ideal-gas law holds in
//! the free volume 1/ρ − b: P = (γ − 1) u / (1/ρ − b) = (γ − 1) ρ u / (1 − bρ). Then
//!
//! * ∂P/∂ρ|_u = (γ − 1) u / (1 − bρ)² (quotient rule: [(1 − bρ) + bρ]/(1 − bρ)²);
//! * ∂P/∂u|_ρ = (γ − 1) ρ / (1 − bρ);
//! * c² = ∂P/∂ρ + (P/ρ²) ∂P/∂u = (γ − 1)u/(1 − bρ)² + (γ − 1)² u/(1 − bρ)²
//!   = γ(γ − 1) u/(1 − bρ)² = γ P / (ρ (1 − bρ));
//! * u(ρ, P) = P (1 − bρ) / ((γ − 1) ρ).
//!
//! b = 0 is the gamma-law gas. The model is meaningless at bρ ≥ 1 (no free volume); densities
//! are clamped at ρ_max = [`PACKING_LIMIT`]/b, where P is 100× the ideal-gas value, so the
//! outputs stay finite (∂P/∂ρ is 0 beyond, as for the clamped solid EOS of `sph-eos`).
//!
//! ```
//! use sph_eos::{EosRegistry, EquationOfState};
//!
//! let mut reg = EosRegistry::with_builtins();
//! eos_noble_abel::register(&mut reg).unwrap();
//! let spec: toml::Table = toml::from_str("type = \"noble-abel\"\ngamma = 1.4\nb = 1e-3").unwrap();
//! let eos = reg.build(&spec).unwrap();
//! // 100 kg/m³ occupies 10 % covolume: P is 1/0.9 of the ideal-gas value.
//! let p = eos.pressure(100.0, 2.5e5);
//! assert!((p - 0.4 * 100.0 * 2.5e5 / 0.9).abs() < 1e-6 * p);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use serde::Deserialize;
use sph_eos::{EosError, EosRegistry, EquationOfState, assert_lengths, from_table};

/// Largest allowed covolume fraction bρ; densities above `PACKING_LIMIT / b` are clamped.
pub const PACKING_LIMIT: f64 = 0.99;

/// Noble–Abel gas: P = (γ − 1) ρ u / (1 − bρ), c² = γP/(ρ(1 − bρ)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NobleAbel {
    gamma: f64,
    b: f64,
    rho_max: f64,
}

/// Parameters as written in a scene file; unknown keys are errors.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NobleAbelParams {
    /// Adiabatic index γ (> 1).
    pub gamma: f64,
    /// Covolume b (m³/kg, ≥ 0).
    pub b: f64,
}

impl NobleAbel {
    /// Registry name.
    pub const NAME: &'static str = "noble-abel";

    /// Build with γ > 1 and covolume b ≥ 0 (m³/kg).
    pub fn new(gamma: f64, b: f64) -> Result<Self, EosError> {
        let bad = |key: &str, value: f64, allowed: &str| EosError::InvalidParameter {
            eos: Self::NAME.into(),
            key: key.into(),
            value,
            allowed: allowed.into(),
        };
        if !(gamma.is_finite() && gamma > 1.0) {
            return Err(bad("gamma", gamma, "gamma > 1"));
        }
        if !(b.is_finite() && b >= 0.0) {
            return Err(bad("b", b, "b >= 0 m^3/kg"));
        }
        let rho_max = if b > 0.0 {
            PACKING_LIMIT / b
        } else {
            f64::INFINITY
        };
        Ok(Self { gamma, b, rho_max })
    }

    /// Build from a parameter table (the registry constructor).
    pub fn from_table(t: &toml::Table) -> Result<Self, EosError> {
        let p: NobleAbelParams = from_table(Self::NAME, t)?;
        Self::new(p.gamma, p.b)
    }

    /// Covolume b.
    pub fn covolume(&self) -> f64 {
        self.b
    }

    /// Clamped density and whether it was inside (ρ ≤ ρ_max).
    #[inline]
    fn clamp(&self, rho: f64) -> (f64, bool) {
        if rho > self.rho_max {
            (self.rho_max, false)
        } else {
            (rho, true)
        }
    }
}

impl EquationOfState for NobleAbel {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn pressure(&self, rho: f64, u: f64) -> f64 {
        let (r, _) = self.clamp(rho);
        (self.gamma - 1.0) * r * u / (1.0 - self.b * r)
    }
    fn dp_drho(&self, rho: f64, u: f64) -> f64 {
        let (r, inside) = self.clamp(rho);
        if !inside {
            return 0.0;
        }
        let free = 1.0 - self.b * r;
        (self.gamma - 1.0) * u / (free * free)
    }
    fn dp_du(&self, rho: f64, _u: f64) -> f64 {
        let (r, _) = self.clamp(rho);
        (self.gamma - 1.0) * r / (1.0 - self.b * r)
    }
    fn sound_speed_squared(&self, rho: f64, u: f64) -> f64 {
        // c² = γ(γ − 1)u/(1 − bρ)², at the clamped density beyond ρ_max.
        let (r, _) = self.clamp(rho);
        let free = 1.0 - self.b * r;
        (self.gamma * (self.gamma - 1.0) * u / (free * free)).max(0.0)
    }
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        if !(rho.is_finite() && rho > 0.0 && rho <= self.rho_max) {
            return Err(EosError::InvalidState {
                eos: Self::NAME.into(),
                key: "rho".into(),
                value: rho,
                allowed: format!("0 < rho <= {} kg/m^3 (= {PACKING_LIMIT}/b)", self.rho_max),
            });
        }
        if !p.is_finite() {
            return Err(EosError::InvalidState {
                eos: Self::NAME.into(),
                key: "p".into(),
                value: p,
                allowed: "finite pressure".into(),
            });
        }
        Ok(p * (1.0 - self.b * rho) / ((self.gamma - 1.0) * rho))
    }
    fn evaluate(&self, rho: &[f64], u: &[f64], p: &mut [f64], c: &mut [f64]) {
        assert_lengths(rho, u, p, c);
        let g1 = self.gamma - 1.0;
        for (((&r, &e), pi), ci) in rho.iter().zip(u).zip(p.iter_mut()).zip(c.iter_mut()) {
            let r = r.min(self.rho_max);
            let free = 1.0 - self.b * r;
            *pi = g1 * r * e / free;
            *ci = (self.gamma * g1 * e / (free * free)).max(0.0).sqrt();
        }
    }
}

/// Register `noble-abel` in `registry` (errors if the name is taken).
pub fn register(registry: &mut EosRegistry) -> Result<(), EosError> {
    registry.register(NobleAbel::NAME, |t| {
        Ok(Box::new(NobleAbel::from_table(t)?) as Box<dyn EquationOfState>)
    })
}
