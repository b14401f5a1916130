//! The Sedov–Taylor point-blast solution in planar, cylindrical and spherical geometry
//! (validation.md §2.1: Sedov 1959 closed form in the velocity variable V, evaluated the
//! Kamm & Timmes way — a bracketed root solve for V(λ) and adaptive quadrature for α).

use crate::error::{AnalysisError, check};
use crate::quadrature::integrate;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Symmetry of a self-similar solution: ν = 1, 2, 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Geometry {
    /// Planar (ν = 1), symmetric about x = 0; Sedov energies count both sides.
    Planar,
    /// Cylindrical (ν = 2).
    Cylindrical,
    /// Spherical (ν = 3).
    Spherical,
}

impl Geometry {
    /// ν = 1, 2, 3.
    pub fn nu(self) -> u32 {
        match self {
            Geometry::Planar => 1,
            Geometry::Cylindrical => 2,
            Geometry::Spherical => 3,
        }
    }

    /// The geometry of a simulation in `d` dimensions (1, 2 or 3).
    pub fn from_dimension(d: usize) -> Result<Self, AnalysisError> {
        match d {
            1 => Ok(Geometry::Planar),
            2 => Ok(Geometry::Cylindrical),
            3 => Ok(Geometry::Spherical),
            _ => Err(AnalysisError::InvalidParameter {
                name: "dimension",
                value: d as f64,
                allowed: "{1, 2, 3}",
            }),
        }
    }

    /// Measure A_ν of the unit sphere: 2 (both sides of the plane), 2π, 4π.
    pub fn sphere_measure(self) -> f64 {
        match self {
            Geometry::Planar => 2.0,
            Geometry::Cylindrical => 2.0 * PI,
            Geometry::Spherical => 4.0 * PI,
        }
    }
}

/// Density, radial velocity and pressure at one point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SedovState {
    /// Density (or ρ/ρ₂ for a normalised profile).
    pub rho: f64,
    /// Radial velocity (or v/v₂).
    pub v: f64,
    /// Pressure (or P/P₂).
    pub p: f64,
}

/// Exponents and V-limits of the standard Sedov branch for one (ν, γ).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Branch {
    nu: f64,
    gamma: f64,
    a1: f64,
    a2: f64,
    a3: f64,
    a4: f64,
    a5: f64,
    /// V at the centre (λ → 0), where x₂ = 0.
    v0: f64,
    /// V at the shock (λ = 1).
    v2: f64,
    /// dx₂/dV, so that x₂ = k2·(V − V0) exactly.
    k2: f64,
    /// Prefactor and slope of x₃ = c3 (1 − s3 V).
    c3: f64,
    s3: f64,
}

impl Branch {
    fn new(geometry: Geometry, gamma: f64) -> Self {
        let nu = f64::from(geometry.nu());
        let g = gamma;
        let a2 = (1.0 - g) / (2.0 * (g - 1.0) + nu);
        let a3 = nu / (2.0 * (g - 1.0) + nu);
        let a5 = 2.0 / (g - 2.0);
        let a1 = (nu + 2.0) * g / (2.0 + nu * (g - 1.0))
            * (2.0 * nu * (2.0 - g) / (g * (nu + 2.0).powi(2)) - a2);
        let a4 = a1 * (nu + 2.0) / (2.0 - g);
        let s3 = 0.5 * (2.0 + nu * (g - 1.0));
        let c3 = (nu + 2.0) * (g + 1.0) / ((nu + 2.0) * (g + 1.0) - 2.0 * (2.0 + nu * (g - 1.0)));
        Self {
            nu,
            gamma,
            a1,
            a2,
            a3,
            a4,
            a5,
            v0: 2.0 / ((nu + 2.0) * g),
            v2: 4.0 / ((nu + 2.0) * (g + 1.0)),
            k2: (g + 1.0) / (g - 1.0) * 0.5 * (nu + 2.0) * g,
            c3,
            s3,
        }
    }

    /// (x₁, x₂, x₃, x₄) at V = V0 + w; x₂ is formed from w directly so that it keeps full
    /// relative precision as λ → 0 (where V − V0 underflows relative to V0).
    fn xs(&self, w: f64) -> (f64, f64, f64, f64) {
        let (nu, g) = (self.nu, self.gamma);
        let v = self.v0 + w;
        let x1 = 0.25 * (nu + 2.0) * (g + 1.0) * v;
        let x2 = self.k2 * w;
        let x3 = self.c3 * (1.0 - self.s3 * v);
        let x4 = (g + 1.0) / (g - 1.0) * (1.0 - 0.5 * (nu + 2.0) * v);
        (x1, x2, x3, x4)
    }

    /// ln λ(V0 + e^s) and its derivative with respect to s.
    fn ln_lambda(&self, s: f64) -> (f64, f64) {
        let w = s.exp();
        let (x1, x2, x3, _) = self.xs(w);
        let e1 = -2.0 / (2.0 + self.nu);
        let val = e1 * x1.ln() - self.a2 * x2.ln() - self.a1 * x3.ln();
        let dx1 = 0.25 * (self.nu + 2.0) * (self.gamma + 1.0);
        let dx3 = -self.c3 * self.s3;
        // w·dx₂/dV / x₂ = 1 exactly.
        let der = w * (e1 * dx1 / x1 - self.a1 * dx3 / x3) - self.a2;
        (val, der)
    }

    /// w = V − V0 at λ ∈ [0, 1]: safeguarded Newton on ln λ(ln w) = ln λ, which is
    /// monotone on the standard branch. Returns 0 when w underflows (λ below ~1e-30).
    fn w_of_lambda(&self, lambda: f64) -> Result<f64, AnalysisError> {
        let w_max = self.v2 - self.v0;
        if lambda >= 1.0 {
            return Ok(w_max);
        }
        if lambda <= 0.0 {
            return Ok(0.0);
        }
        let target = lambda.ln();
        let (mut lo, mut hi) = ((1e-300f64).ln(), w_max.ln());
        if self.ln_lambda(lo).0 >= target {
            return Ok(0.0);
        }
        // Start from the small-λ power law λ ∝ w^(−a2), a good guess near the centre.
        let mut s = (hi + target / (-self.a2)).clamp(lo, hi);
        for _ in 0..200 {
            let (val, der) = self.ln_lambda(s);
            let g = val - target;
            if g == 0.0 {
                return Ok(s.exp());
            }
            if g < 0.0 {
                lo = s;
            } else {
                hi = s;
            }
            let newton = s - g / der;
            let next = if newton.is_finite() && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if (next - s).abs() <= 1e-15 * (1.0 + s.abs()) || hi - lo <= 1e-15 * (1.0 + s.abs()) {
                return Ok(next.exp());
            }
            s = next;
        }
        Err(AnalysisError::NoConvergence {
            what: "Sedov V(lambda) root solve",
            iterations: 200,
        })
    }

    /// Normalised (v/v₂, ρ/ρ₂, P/P₂) at λ = r/R_s ∈ [0, 1].
    fn profile(&self, lambda: f64) -> Result<SedovState, AnalysisError> {
        let w = self.w_of_lambda(lambda)?;
        let (x1, x2, x3, x4) = self.xs(w);
        let lam = lambda.clamp(0.0, 1.0);
        let nu = self.nu;
        Ok(SedovState {
            v: x1 * lam,
            rho: x2.powf(self.a3) * x4.powf(self.a5) * x3.powf(self.a4),
            p: x1.powf(2.0 * nu / (2.0 + nu))
                * x4.powf(self.a5 + 1.0)
                * x3.powf(self.a4 - 2.0 * self.a1),
        })
    }
}

/// Largest γ accepted: the closed form's exponent a₅ = 2/(γ−2) is singular at γ = 2, and
/// only the standard branch (1 < γ < 2, which covers every gas in the validation suite) is
/// implemented.
const GAMMA_RANGE: &str = "(1, 2) (standard Sedov branch)";

fn check_gamma(gamma: f64) -> Result<f64, AnalysisError> {
    check("gamma", gamma, GAMMA_RANGE, |g| g > 1.0 && g < 2.0)
}

/// Quadrature tolerances for α (absolute, relative); the G7/K15 error estimate is a
/// conservative bound, so the true error is far smaller.
const ALPHA_TOL: (f64, f64) = (1e-12, 1e-11);

/// The Sedov energy constant α(ν, γ) with `E = α ρ₀ R_s^(ν+2)/t²` (planar: E counts both
/// sides of the plane), by adaptive Gauss–Kronrod quadrature of
/// `α = 8A_ν/((γ−1)(γ+1)(ν+2)²) ∫₀¹ (ρ'v'² + P') λ^(ν−1) dλ` (validation.md §2.1).
pub fn sedov_alpha(geometry: Geometry, gamma: f64) -> Result<f64, AnalysisError> {
    check_gamma(gamma)?;
    let branch = Branch::new(geometry, gamma);
    let nu = f64::from(geometry.nu());
    let mut failure = None;
    let q = integrate(
        |lam| match branch.profile(lam) {
            Ok(s) => (s.rho * s.v * s.v + s.p) * lam.powf(nu - 1.0),
            Err(e) => {
                failure = Some(e);
                0.0
            }
        },
        0.0,
        1.0,
        ALPHA_TOL.0,
        ALPHA_TOL.1,
    )?;
    if let Some(e) = failure {
        return Err(e);
    }
    let g = gamma;
    Ok(8.0 * geometry.sphere_measure() / ((g - 1.0) * (g + 1.0) * (nu + 2.0).powi(2)) * q.value)
}

/// Normalised Sedov profile `(v/v₂, ρ/ρ₂, P/P₂)` at λ = r/R_s ∈ [0, 1], where the
/// subscript 2 is the strong-shock post-shock state.
pub fn sedov_normalized_profile(
    geometry: Geometry,
    gamma: f64,
    lambda: f64,
) -> Result<SedovState, AnalysisError> {
    check_gamma(gamma)?;
    check("lambda", lambda, "[0, 1]", |l| (0.0..=1.0).contains(&l))?;
    Branch::new(geometry, gamma).profile(lambda)
}

/// A Sedov–Taylor blast: energy `energy` released at the origin at t = 0 in a cold uniform
/// gas of density `rho0` (the ambient pressure is taken as zero, as in the similarity
/// solution).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SedovSolution {
    /// Geometry (ν).
    pub geometry: Geometry,
    /// Ratio of specific heats.
    pub gamma: f64,
    /// Ambient density.
    pub rho0: f64,
    /// Blast energy (planar: both sides; cylindrical: per unit length).
    pub energy: f64,
    /// Energy constant α(ν, γ).
    pub alpha: f64,
}

impl SedovSolution {
    /// Set up the solution and compute α; `gamma ∈ (1, 2)`, `rho0 > 0`, `energy > 0`.
    pub fn new(
        geometry: Geometry,
        gamma: f64,
        rho0: f64,
        energy: f64,
    ) -> Result<Self, AnalysisError> {
        check("rho0", rho0, "(0, inf)", |r| r > 0.0)?;
        check("energy", energy, "(0, inf)", |e| e > 0.0)?;
        let alpha = sedov_alpha(geometry, gamma)?;
        Ok(Self {
            geometry,
            gamma,
            rho0,
            energy,
            alpha,
        })
    }

    fn nu(&self) -> f64 {
        f64::from(self.geometry.nu())
    }

    /// Shock radius `R_s = (E t²/(α ρ₀))^(1/(ν+2))` at `t ≥ 0`.
    pub fn shock_radius(&self, t: f64) -> Result<f64, AnalysisError> {
        check("t", t, "[0, inf)", |t| t >= 0.0)?;
        Ok((self.energy * t * t / (self.alpha * self.rho0)).powf(1.0 / (self.nu() + 2.0)))
    }

    /// Shock speed `Ṙ = 2R_s/((ν+2)t)` at `t > 0`.
    pub fn shock_speed(&self, t: f64) -> Result<f64, AnalysisError> {
        check("t", t, "(0, inf)", |t| t > 0.0)?;
        Ok(2.0 * self.shock_radius(t)? / ((self.nu() + 2.0) * t))
    }

    /// Time at which the shock reaches radius `radius > 0`.
    pub fn time_for_radius(&self, radius: f64) -> Result<f64, AnalysisError> {
        check("radius", radius, "(0, inf)", |r| r > 0.0)?;
        Ok((self.alpha * self.rho0 * radius.powf(self.nu() + 2.0) / self.energy).sqrt())
    }

    /// Strong-shock state immediately behind the shock at `t > 0`:
    /// `ρ₂ = ρ₀(γ+1)/(γ−1)`, `v₂ = 2Ṙ/(γ+1)`, `P₂ = 2ρ₀Ṙ²/(γ+1)`.
    pub fn post_shock(&self, t: f64) -> Result<SedovState, AnalysisError> {
        let sdot = self.shock_speed(t)?;
        let g = self.gamma;
        Ok(SedovState {
            rho: self.rho0 * (g + 1.0) / (g - 1.0),
            v: 2.0 * sdot / (g + 1.0),
            p: 2.0 * self.rho0 * sdot * sdot / (g + 1.0),
        })
    }

    /// Density, radial velocity and pressure at radius `r ≥ 0` and time `t > 0`; the cold
    /// ambient state (ρ₀, 0, 0) outside the shock.
    pub fn state(&self, r: f64, t: f64) -> Result<SedovState, AnalysisError> {
        check("r", r, "[0, inf)", |r| r >= 0.0)?;
        let rs = self.shock_radius(t)?;
        let post = self.post_shock(t)?;
        if r > rs {
            return Ok(SedovState {
                rho: self.rho0,
                v: 0.0,
                p: 0.0,
            });
        }
        let n = Branch::new(self.geometry, self.gamma).profile(r / rs)?;
        Ok(SedovState {
            rho: post.rho * n.rho,
            v: post.v * n.v,
            p: post.p * n.p,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Convergence check of the adaptive α: a brute-force composite K15 rule on 400 equal
    /// panels (no adaptivity, no error estimate involved) agrees to 1e-10 relative.
    #[test]
    fn alpha_agrees_with_brute_force_composite_rule() {
        for geo in [Geometry::Planar, Geometry::Cylindrical, Geometry::Spherical] {
            for g in [1.2, 1.4, 5.0 / 3.0] {
                let b = Branch::new(geo, g);
                let nu = f64::from(geo.nu());
                let f = |lam: f64| {
                    let s = b.profile(lam).unwrap();
                    (s.rho * s.v * s.v + s.p) * lam.powf(nu - 1.0)
                };
                let n = 400;
                let mut sum = 0.0;
                for k in 0..n {
                    let (a, c) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
                    sum += integrate(f, a, c, f64::INFINITY, 0.0).unwrap().value;
                }
                let brute =
                    8.0 * geo.sphere_measure() / ((g - 1.0) * (g + 1.0) * (nu + 2.0).powi(2)) * sum;
                let alpha = sedov_alpha(geo, g).unwrap();
                assert!(
                    ((alpha - brute) / brute).abs() < 1e-10,
                    "{geo:?} γ={g}: {alpha} vs {brute}"
                );
            }
        }
    }

    /// The root solve inverts λ(V): λ(V(λ)) = λ to 1e-13 relative over 12 decades.
    #[test]
    fn root_solve_inverts_lambda() {
        for geo in [Geometry::Planar, Geometry::Cylindrical, Geometry::Spherical] {
            let b = Branch::new(geo, 1.4);
            for k in 0..=48 {
                let lam = 10f64.powf(-12.0 + 0.25 * k as f64);
                let w = b.w_of_lambda(lam).unwrap();
                let back = b.ln_lambda(w.ln()).0.exp();
                assert!(
                    ((back - lam) / lam).abs() < 1e-13,
                    "{geo:?} λ={lam}: {back}"
                );
            }
        }
    }
}
