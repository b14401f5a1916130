//! Solid EOS helpers and the Murnaghan and Mie–Grüneisen EOS (spec §8).

use crate::error::{EosError, check, check_state};
use crate::fluid::energy_independent_inverse;
use crate::traits::EquationOfState;

/// Default compression bounds η = ρ/ρ0 ∈ [η_min, η_max] for solid EOS.
///
/// Spheral's solid EOS require the caller to give them; these are the values of its 3-D
/// planet-collision test script (`etaMin = 0.05`, `etaMax = 50`), wide enough never to bind in
/// ordinary impacts while keeping every formula finite.
pub const DEFAULT_ETA_MIN: f64 = 0.05;
/// See [`DEFAULT_ETA_MIN`].
pub const DEFAULT_ETA_MAX: f64 = 50.0;

/// Reference density and the clamp range of η = ρ/ρ0 shared by the solid EOS (spec §8:
/// "η = ρ/ρ0 is clamped before use").
///
/// Outside the range the pressure is that of the clamped state, so ∂P/∂ρ = 0 there (as in the
/// reference code); the solid EOS report the sound speed *of the clamped state* there, so
/// that particles that leave the range keep a finite, non-zero time-step signal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolidBounds {
    rho0: f64,
    eta_min: f64,
    eta_max: f64,
}

impl SolidBounds {
    /// Validate ρ0 > 0 and 0 < η_min ≤ 1 ≤ η_max, naming `eos` in the error.
    pub fn new(eos: &str, rho0: f64, eta_min: f64, eta_max: f64) -> Result<Self, EosError> {
        check(eos, "rho0", rho0, rho0 > 0.0, "rho0 > 0 kg/m^3")?;
        check(
            eos,
            "eta_min",
            eta_min,
            eta_min > 0.0 && eta_min <= 1.0,
            "0 < eta_min <= 1",
        )?;
        check(
            eos,
            "eta_max",
            eta_max,
            eta_max >= 1.0,
            "finite eta_max >= 1",
        )?;
        Ok(Self {
            rho0,
            eta_min,
            eta_max,
        })
    }

    /// Reference density ρ0.
    pub fn rho0(&self) -> f64 {
        self.rho0
    }

    /// Lower bound of η.
    pub fn eta_min(&self) -> f64 {
        self.eta_min
    }

    /// Upper bound of η.
    pub fn eta_max(&self) -> f64 {
        self.eta_max
    }

    /// Clamped η, and whether ρ was inside the range (so that ∂P/∂ρ is not zeroed).
    #[inline]
    pub fn eta(&self, rho: f64) -> (f64, bool) {
        let eta = rho / self.rho0;
        let clamped = eta.clamp(self.eta_min, self.eta_max);
        (clamped, clamped == eta)
    }
}

/// Murnaghan EOS, spec §8: P = (K/n)(η^n − 1), η = ρ/ρ0 clamped to [η_min, η_max].
///
/// ∂P/∂ρ = (K/ρ0) η^{n−1} inside the range and 0 outside; c² = ∂P/∂ρ (energy independent);
/// outside the range c² is that of the clamped state. `specific_energy` follows the
/// energy-independent contract of [`Polytropic`](crate::Polytropic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Murnaghan {
    bounds: SolidBounds,
    n: f64,
    k: f64,
}

impl Murnaghan {
    /// Registry name.
    pub const NAME: &'static str = "murnaghan";

    /// Build with reference density `rho0`, bulk modulus `k` (> 0, Pa), exponent `n` (> 0)
    /// and η bounds.
    pub fn new(rho0: f64, k: f64, n: f64, eta_min: f64, eta_max: f64) -> Result<Self, EosError> {
        let bounds = SolidBounds::new(Self::NAME, rho0, eta_min, eta_max)?;
        check(Self::NAME, "k", k, k > 0.0, "k > 0 Pa")?;
        check(Self::NAME, "n", n, n > 0.0, "n > 0")?;
        Ok(Self { bounds, n, k })
    }

    /// The η clamp.
    pub fn bounds(&self) -> SolidBounds {
        self.bounds
    }

    fn c2_at(&self, eta: f64) -> f64 {
        self.k / self.bounds.rho0 * eta.powf(self.n - 1.0)
    }
}

impl EquationOfState for Murnaghan {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn pressure(&self, rho: f64, _u: f64) -> f64 {
        let (eta, _) = self.bounds.eta(rho);
        self.k / self.n * (eta.powf(self.n) - 1.0)
    }
    fn dp_drho(&self, rho: f64, _u: f64) -> f64 {
        let (eta, inside) = self.bounds.eta(rho);
        if inside { self.c2_at(eta) } else { 0.0 }
    }
    fn dp_du(&self, _rho: f64, _u: f64) -> f64 {
        0.0
    }
    fn sound_speed_squared(&self, rho: f64, _u: f64) -> f64 {
        self.c2_at(self.bounds.eta(rho).0)
    }
    fn gamma_effective(&self, rho: f64, u: f64) -> f64 {
        let ratio = 1.0 + self.pressure(rho, u) / (rho * u);
        if rho * u > 0.0 && ratio.is_finite() {
            ratio
        } else {
            // No thermal pressure: the Grüneisen form 1 + (1/ρ)∂P/∂u is 1.
            1.0
        }
    }
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        energy_independent_inverse(self, rho, p)
    }
    fn reference_density(&self) -> Option<f64> {
        Some(self.bounds.rho0)
    }
}

/// Parameters of the Steinberg-form Mie–Grüneisen EOS, SI units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GruneisenParams {
    /// Reference density ρ0 (kg/m³).
    pub rho0: f64,
    /// Bulk sound speed C0 (m/s), the intercept of the Us–up Hugoniot.
    pub c0: f64,
    /// Linear Hugoniot slope S1.
    pub s1: f64,
    /// Quadratic Hugoniot coefficient S2.
    pub s2: f64,
    /// Cubic Hugoniot coefficient S3.
    pub s3: f64,
    /// Grüneisen gamma γ0.
    pub gamma0: f64,
    /// First-order volume correction b to γ0.
    pub b: f64,
}

/// Mie–Grüneisen EOS in Steinberg's form, spec §8 (μ = η − 1, K0 = ρ0 C0²):
///
/// * compression (μ > 0 and u ≥ 0):
///   P = K0 μ [1 + (1 − γ0/2)μ − (b/2)μ²] / D(μ)² + (γ0 + bμ) ρ0 u,
///   D(μ) = 1 − (S1 − 1)μ − S2 μ²/(μ + 1) − S3 μ³/(μ + 1)²;
/// * expansion (μ ≤ 0 or u < 0): P = K0 μ + γ0 ρ0 u.
///
/// c² = |∂P/∂ρ|_u + (P/ρ²)∂P/∂u| (absolute value, as the reference code), K = ρc².
///
/// η_max is capped below the first zero μ_s of D (where the pressure is singular) at
/// 0.99 (1 + μ_s). For S2 = S3 = 0 that is the reference code's 0.99 S1/(S1 − 1); the
/// reference code then takes max(…, 2), which can put η_max beyond the singularity for
/// S1 ≥ 2, so that part is deliberately not reproduced. The pressure jumps at u = 0 under
/// compression (the two branches differ there), so `specific_energy` reports an error for
/// pressures inside the jump.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MieGruneisen {
    p: GruneisenParams,
    bounds: SolidBounds,
    k0: f64,
}

impl MieGruneisen {
    /// Registry name.
    pub const NAME: &'static str = "gruneisen";

    /// Build from parameters and η bounds (η_max is capped as described on the type).
    pub fn new(p: GruneisenParams, eta_min: f64, eta_max: f64) -> Result<Self, EosError> {
        let n = Self::NAME;
        SolidBounds::new(n, p.rho0, eta_min, eta_max)?;
        check(n, "c0", p.c0, p.c0 > 0.0, "c0 > 0 m/s")?;
        check(n, "s1", p.s1, true, "finite s1")?;
        check(n, "s2", p.s2, true, "finite s2")?;
        check(n, "s3", p.s3, true, "finite s3")?;
        check(n, "gamma0", p.gamma0, p.gamma0 > 0.0, "gamma0 > 0")?;
        check(n, "b", p.b, true, "finite b")?;
        let eta_cap = match first_zero_of_d(&p) {
            Some(mu_s) => eta_max.min(0.99 * (1.0 + mu_s)),
            None => eta_max,
        };
        // The thermal coefficient γ0 + bμ must stay positive on the compression range, or
        // P would not increase with u and the inverse would not exist.
        let mu_max = eta_cap - 1.0;
        if p.gamma0 + p.b * mu_max <= 0.0 {
            return Err(EosError::InvalidParameter {
                eos: n.into(),
                key: "b".into(),
                value: p.b,
                allowed: format!(
                    "gamma0 + b*(eta_max - 1) > 0, i.e. b > {}",
                    -p.gamma0 / mu_max
                ),
            });
        }
        let bounds = SolidBounds::new(n, p.rho0, eta_min, eta_cap)?;
        Ok(Self {
            p,
            bounds,
            k0: p.rho0 * p.c0 * p.c0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> GruneisenParams {
        self.p
    }

    /// The η clamp, with the capped η_max.
    pub fn bounds(&self) -> SolidBounds {
        self.bounds
    }

    /// (P, ∂P/∂ρ, ∂P/∂u) at the clamped η, ignoring whether ρ was inside the clamp.
    #[inline]
    fn state(&self, eta: f64, u: f64) -> (f64, f64, f64) {
        let q = &self.p;
        let mu = eta - 1.0;
        if mu > 0.0 && u >= 0.0 {
            let (d, dd) = d_and_derivative(q, mu);
            let nn = 1.0 + (1.0 - 0.5 * q.gamma0) * mu - 0.5 * q.b * mu * mu;
            let dn = (1.0 - 0.5 * q.gamma0) - q.b * mu;
            let d2 = d * d;
            let f = mu * nn / d2;
            // f' = N/D² + μN'/D² − 2μN D'/D³
            let df = (nn + mu * dn) / d2 - 2.0 * mu * nn * dd / (d2 * d);
            let g = q.gamma0 + q.b * mu;
            let p = self.k0 * f + g * q.rho0 * u;
            // dμ/dρ = 1/ρ0; d(bμ ρ0 u)/dρ = b u.
            (p, self.k0 * df / q.rho0 + q.b * u, g * q.rho0)
        } else {
            let p = self.k0 * mu + q.gamma0 * q.rho0 * u;
            (p, self.k0 / q.rho0, q.gamma0 * q.rho0)
        }
    }

    #[inline]
    fn c2_at(&self, eta: f64, u: f64) -> f64 {
        let (p, dpdrho, dpdu) = self.state(eta, u);
        let rho = eta * self.p.rho0;
        (dpdrho + p / (rho * rho) * dpdu).abs()
    }
}

/// D(μ) and dD/dμ of the Steinberg denominator.
#[inline]
fn d_and_derivative(q: &GruneisenParams, mu: f64) -> (f64, f64) {
    let m1 = mu + 1.0;
    let d = 1.0 - (q.s1 - 1.0) * mu - q.s2 * mu * mu / m1 - q.s3 * mu * mu * mu / (m1 * m1);
    // d/dμ [μ²/(μ+1)] = μ(μ+2)/(μ+1)²; d/dμ [μ³/(μ+1)²] = μ²(μ+3)/(μ+1)³.
    let dd = -(q.s1 - 1.0)
        - q.s2 * mu * (mu + 2.0) / (m1 * m1)
        - q.s3 * mu * mu * (mu + 3.0) / (m1 * m1 * m1);
    (d, dd)
}

/// First μ > 0 with D(μ) = 0, searched on a geometric grid up to μ = 1e3 and refined by
/// bisection; `None` if D stays positive there.
fn first_zero_of_d(q: &GruneisenParams) -> Option<f64> {
    let mut prev = 0.0;
    let mut mu = 1e-6;
    while mu <= 1e3 {
        if d_and_derivative(q, mu).0 <= 0.0 {
            let (mut lo, mut hi) = (prev, mu);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if d_and_derivative(q, mid).0 > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(lo);
        }
        prev = mu;
        mu *= 1.01;
    }
    None
}

impl EquationOfState for MieGruneisen {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn pressure(&self, rho: f64, u: f64) -> f64 {
        self.state(self.bounds.eta(rho).0, u).0
    }
    fn dp_drho(&self, rho: f64, u: f64) -> f64 {
        let (eta, inside) = self.bounds.eta(rho);
        if inside { self.state(eta, u).1 } else { 0.0 }
    }
    fn dp_du(&self, rho: f64, u: f64) -> f64 {
        self.state(self.bounds.eta(rho).0, u).2
    }
    fn sound_speed_squared(&self, rho: f64, u: f64) -> f64 {
        self.c2_at(self.bounds.eta(rho).0, u)
    }
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        check_state(Self::NAME, rho, p)?;
        let (eta, _) = self.bounds.eta(rho);
        let q = &self.p;
        let mu = eta - 1.0;
        if mu > 0.0 {
            // Try the compression branch (valid for u ≥ 0) ...
            let p_cold = self.state(eta, 0.0).0;
            let u = (p - p_cold) / ((q.gamma0 + q.b * mu) * q.rho0);
            if u >= 0.0 {
                return Ok(u);
            }
            // ... then the expansion branch (valid for u < 0).
            let u = (p - self.k0 * mu) / (q.gamma0 * q.rho0);
            if u < 0.0 {
                return Ok(u);
            }
            Err(EosError::NoSolution {
                eos: Self::NAME.into(),
                rho,
                p,
                reason: format!(
                    "it lies in the jump between the u < 0 and u >= 0 branches, ({}, {}) Pa",
                    self.k0 * mu,
                    p_cold
                ),
            })
        } else {
            Ok((p - self.k0 * mu) / (q.gamma0 * q.rho0))
        }
    }
    fn reference_density(&self) -> Option<f64> {
        Some(self.p.rho0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::library;

    #[test]
    fn eta_max_is_capped_below_the_hugoniot_singularity() {
        // Steel: S1 = 1.49, S2 = S3 = 0 ⇒ μ_s = 1/(S1 − 1), cap = 0.99 S1/(S1 − 1) ≈ 3.0104.
        let steel = library::gruneisen_steel();
        let cap = 0.99 * 1.49 / 0.49;
        assert!(
            (steel.bounds().eta_max() - cap).abs() < 1e-9,
            "{:?}",
            steel.bounds()
        );
        // A small requested η_max is kept.
        let p = library::GRUNEISEN_STEEL;
        let g = MieGruneisen::new(p, 0.5, 1.5).unwrap();
        assert_eq!(g.bounds().eta_max(), 1.5);
    }

    #[test]
    fn gruneisen_reference_state_has_bulk_sound_speed() {
        // At ρ = ρ0, u = 0: P = 0 and c² = K0/ρ0 = C0² exactly (expansion branch).
        let al = library::gruneisen_aluminum();
        assert_eq!(al.pressure(2700.0, 0.0), 0.0);
        assert!((al.sound_speed(2700.0, 0.0) - 5386.0).abs() < 1e-9);
    }

    #[test]
    fn gruneisen_specific_energy_reports_the_branch_jump() {
        let al = library::gruneisen_aluminum();
        let rho = 1.2 * 2700.0;
        let lo = al.pressure(rho, -1e-9);
        let hi = al.pressure(rho, 0.0);
        assert!(hi > lo);
        let e = al.specific_energy(rho, 0.5 * (lo + hi)).unwrap_err();
        assert!(e.to_string().contains("jump"), "{e}");
    }

    #[test]
    fn murnaghan_is_clamped_with_zero_slope_outside() {
        let m = Murnaghan::new(1000.0, 2.2e9, 7.0, 0.8, 1.2).unwrap();
        assert_eq!(m.pressure(700.0, 0.0), m.pressure(800.0, 0.0));
        assert_eq!(m.dp_drho(700.0, 0.0), 0.0);
        // Sound speed of the clamped state, not zero.
        let c2_bound = 2.2e9 / 1000.0 * 0.8_f64.powf(6.0);
        assert!((m.sound_speed_squared(700.0, 0.0) - c2_bound).abs() < 1e-9 * c2_bound);
        assert!(Murnaghan::new(1000.0, 2.2e9, 7.0, 1.1, 1.2).is_err());
    }
}
