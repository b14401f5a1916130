//! The Noh implosion (validation.md §3.1): cold gas streaming radially inward at speed v₀
//! onto the origin, where a shock forms and moves outward at `(γ−1)v₀/2`.

use crate::error::{AnalysisError, check};
use crate::sedov::Geometry;
use serde::{Deserialize, Serialize};

/// The state at one point of the Noh solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NohState {
    /// Density.
    pub rho: f64,
    /// Radial velocity (negative: inward).
    pub v: f64,
    /// Specific internal energy.
    pub u: f64,
    /// Pressure.
    pub p: f64,
}

/// The Noh problem for one geometry and γ, with ambient density `rho0` and infall speed `v0`.
/// The infalling gas is cold (p₀ = 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NohSolution {
    /// Geometry (ν).
    pub geometry: Geometry,
    /// Ratio of specific heats (> 1).
    pub gamma: f64,
    /// Initial density (> 0).
    pub rho0: f64,
    /// Infall speed (> 0).
    pub v0: f64,
}

impl NohSolution {
    /// Validated parameters: `gamma > 1`, `rho0 > 0`, `v0 > 0`.
    pub fn new(geometry: Geometry, gamma: f64, rho0: f64, v0: f64) -> Result<Self, AnalysisError> {
        check("gamma", gamma, "(1, inf)", |g| g > 1.0)?;
        check("rho0", rho0, "(0, inf)", |r| r > 0.0)?;
        check("v0", v0, "(0, inf)", |v| v > 0.0)?;
        Ok(Self {
            geometry,
            gamma,
            rho0,
            v0,
        })
    }

    /// Shock radius `r_s = (γ−1)v₀t/2` at `t ≥ 0`.
    pub fn shock_radius(&self, t: f64) -> Result<f64, AnalysisError> {
        check("t", t, "[0, inf)", |t| t >= 0.0)?;
        Ok(0.5 * (self.gamma - 1.0) * self.v0 * t)
    }

    /// The state at radius `r ≥ 0` (|x| in planar geometry) and time `t ≥ 0`.
    ///
    /// Post-shock (r ≤ r_s, t > 0): v = 0, u = v₀²/2, ρ = ρ₀((γ+1)/(γ−1))^ν, P = (γ−1)ρu.
    /// Pre-shock: v = −v₀, u = 0, P = 0, and the converging flow compresses the gas to
    /// ρ = ρ₀(1 + v₀t/r)^(ν−1) (validation.md §3.1). At r = 0, t = 0 the state is ρ₀.
    pub fn state(&self, r: f64, t: f64) -> Result<NohState, AnalysisError> {
        check("r", r, "[0, inf)", |r| r >= 0.0)?;
        let rs = self.shock_radius(t)?;
        let nu = self.geometry.nu() as i32;
        let g = self.gamma;
        if t > 0.0 && r <= rs {
            let rho = self.rho0 * ((g + 1.0) / (g - 1.0)).powi(nu);
            let u = 0.5 * self.v0 * self.v0;
            return Ok(NohState {
                rho,
                v: 0.0,
                u,
                p: (g - 1.0) * rho * u,
            });
        }
        // Here r > 0 whenever t > 0, so v₀t/r is finite.
        let compression = if t == 0.0 {
            1.0
        } else {
            (1.0 + self.v0 * t / r).powi(nu - 1)
        };
        Ok(NohState {
            rho: self.rho0 * compression,
            v: -self.v0,
            u: 0.0,
            p: 0.0,
        })
    }
}
