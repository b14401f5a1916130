//! Tillotson EOS (Tillotson 1962; spec §8, validation §9.2) with analytic derivatives.

use crate::error::{EosError, check, check_state};
use crate::solid::SolidBounds;
use crate::traits::{EquationOfState, assert_lengths, solve_specific_energy};

/// Tillotson parameters in SI units (ρ0 kg/m³; A, B Pa; ε0, ε_iv, ε_cv J/kg).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TillotsonParams {
    /// Reference density ρ0.
    pub rho0: f64,
    /// Thermal coefficient a (dimensionless).
    pub a: f64,
    /// Thermal coefficient b (dimensionless).
    pub b: f64,
    /// Linear compression coefficient A (Pa), the bulk modulus at ρ0.
    #[serde(rename = "A")]
    pub big_a: f64,
    /// Quadratic compression coefficient B (Pa).
    #[serde(rename = "B")]
    pub big_b: f64,
    /// Expansion decay α of the hot expanded branch.
    pub alpha: f64,
    /// Expansion decay β of the hot expanded branch.
    pub beta: f64,
    /// Reference energy ε0 (J/kg).
    pub eps0: f64,
    /// Incipient-vaporisation energy ε_iv (J/kg).
    pub eps_iv: f64,
    /// Complete-vaporisation energy ε_cv (J/kg).
    pub eps_cv: f64,
}

/// Which branch of the Tillotson EOS a state falls in (spec §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TillotsonRegime {
    /// μ ≥ 0: P₁ = (a + b/ω)ρε + Aμ + Bμ².
    Compressed,
    /// μ < 0, ε ≤ ε_iv: P₂ = (a + b/ω)ρε + Aμ.
    ColdExpanded,
    /// μ < 0, ε_iv < ε < ε_cv: linear blend P₂ + (P₄ − P₂)(ε − ε_iv)/(ε_cv − ε_iv).
    Blended,
    /// μ < 0, ε ≥ ε_cv: P₄ = aρε + [bρε/ω + Aμ e^{−βχ}] e^{−αχ²}.
    HotExpanded,
}

/// Tillotson EOS, spec §8, in the form of the reference code.
///
/// With η = ρ/ρ0 clamped to [η_min, η_max], μ = η − 1, ρ = ρ0η, ε = max(u, 0),
/// ω = 1 + ε/(ε0η²) and χ = 1/η − 1 the four regimes of [`TillotsonRegime`] apply. The cold
/// expanded branch has no Bμ² term (spec §8; SWIFT keeps it — validation §9.2 — and also
/// ramps the cold branch to zero below η_zero, which is not done here).
///
/// Derivatives are analytic (derived here, not taken from the reference code, whose ∂P₄/∂ρ
/// in the blended regime has an operator typo); with ∂ω/∂ρ = −2(ω − 1)/ρ:
/// * ∂[(a + b/ω)ρε]/∂ρ = (a + b/ω)ε + 2bε(ω − 1)/ω², ∂[(a + b/ω)ρε]/∂ε = ρ(a + b/ω²);
/// * ∂(Aμ e^{−βχ})/∂ρ = (A/ρ0) e^{−βχ}(1 + βμ/η²), ∂e^{−αχ²}/∂ρ = e^{−αχ²} 2αχ/(ρ0η²);
/// * blended: ∂P₃ = ∂P₂ + (∂P₄ − ∂P₂) t, plus (P₄ − P₂)/(ε_cv − ε_iv) in ∂P₃/∂ε.
///
/// c² = max(∂P/∂ρ + (P/ρ²)∂P/∂ε, c²_floor) with c²_floor = 10⁻⁴ c²(ρ0, 0) = 10⁻⁴ A/ρ0
/// (spec §8: 1 % of the reference sound speed). Outside the η range ∂P/∂ρ = 0 and c² is that
/// of the clamped state. ∂P/∂u = 0 for u < 0 because ε = max(u, 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tillotson {
    p: TillotsonParams,
    bounds: SolidBounds,
    c2_floor: f64,
}

/// (P, ∂P/∂ρ, ∂P/∂ε) of one branch.
type Pd = (f64, f64, f64);

impl Tillotson {
    /// Registry name.
    pub const NAME: &'static str = "tillotson";

    /// Build from parameters and η bounds. Requires ρ0, a, A, ε0 > 0; b, B, α, β ≥ 0;
    /// 0 ≤ ε_iv < ε_cv; 0 < η_min ≤ 1 ≤ η_max.
    pub fn new(p: TillotsonParams, eta_min: f64, eta_max: f64) -> Result<Self, EosError> {
        let n = Self::NAME;
        let bounds = SolidBounds::new(n, p.rho0, eta_min, eta_max)?;
        check(n, "a", p.a, p.a > 0.0, "a > 0")?;
        check(n, "b", p.b, p.b >= 0.0, "b >= 0")?;
        check(n, "A", p.big_a, p.big_a > 0.0, "A > 0 Pa")?;
        check(n, "B", p.big_b, p.big_b >= 0.0, "B >= 0 Pa")?;
        check(n, "alpha", p.alpha, p.alpha >= 0.0, "alpha >= 0")?;
        check(n, "beta", p.beta, p.beta >= 0.0, "beta >= 0")?;
        check(n, "eps0", p.eps0, p.eps0 > 0.0, "eps0 > 0 J/kg")?;
        check(n, "eps_iv", p.eps_iv, p.eps_iv >= 0.0, "eps_iv >= 0 J/kg")?;
        check(
            n,
            "eps_cv",
            p.eps_cv,
            p.eps_cv > p.eps_iv,
            &format!("eps_cv > eps_iv = {} J/kg", p.eps_iv),
        )?;
        Ok(Self {
            p,
            bounds,
            // c²(ρ0, 0) = ∂P₁/∂ρ at μ = 0, ε = 0 = A/ρ0; floor at (1 % of c)².
            c2_floor: 1e-4 * p.big_a / p.rho0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> TillotsonParams {
        self.p
    }

    /// The η clamp.
    pub fn bounds(&self) -> SolidBounds {
        self.bounds
    }

    /// The sound-speed floor c²_floor = 10⁻⁴ A/ρ0 (m²/s²).
    pub fn c2_floor(&self) -> f64 {
        self.c2_floor
    }

    /// The regime a state (ρ, u) falls in, after clamping η.
    pub fn regime(&self, rho: f64, u: f64) -> TillotsonRegime {
        let (eta, _) = self.bounds.eta(rho);
        let eps = u.max(0.0);
        if eta >= 1.0 {
            TillotsonRegime::Compressed
        } else if eps <= self.p.eps_iv {
            TillotsonRegime::ColdExpanded
        } else if eps >= self.p.eps_cv {
            TillotsonRegime::HotExpanded
        } else {
            TillotsonRegime::Blended
        }
    }

    /// Cold/compressed thermal term (a + b/ω)ρε and its derivatives.
    #[inline]
    fn thermal(&self, rho: f64, eps: f64, omega: f64) -> Pd {
        let q = &self.p;
        let inv_w = 1.0 / omega;
        let p = (q.a + q.b * inv_w) * rho * eps;
        let dr = (q.a + q.b * inv_w) * eps + 2.0 * q.b * eps * (omega - 1.0) * inv_w * inv_w;
        let de = rho * (q.a + q.b * inv_w * inv_w);
        (p, dr, de)
    }

    /// P₂ (cold expanded; P₁ without Bμ²).
    #[inline]
    fn p2(&self, rho: f64, mu: f64, eps: f64, omega: f64) -> Pd {
        let (p, dr, de) = self.thermal(rho, eps, omega);
        let a = self.p.big_a;
        (p + a * mu, dr + a / self.p.rho0, de)
    }

    /// P₄ (hot expanded).
    #[inline]
    fn p4(&self, rho: f64, eta: f64, mu: f64, eps: f64, omega: f64) -> Pd {
        let q = &self.p;
        let chi = 1.0 / eta - 1.0;
        let inv_w = 1.0 / omega;
        let eb = (-q.beta * chi).exp();
        let ea = (-q.alpha * chi * chi).exp();
        // h = bρε/ω and F = Aμ e^{−βχ}.
        let h = q.b * rho * eps * inv_w;
        let dh_dr = q.b * eps * inv_w + 2.0 * q.b * eps * (omega - 1.0) * inv_w * inv_w;
        let dh_de = rho * q.b * inv_w * inv_w;
        let f = q.big_a * mu * eb;
        let df_dr = q.big_a / q.rho0 * eb * (1.0 + q.beta * mu / (eta * eta));
        let dea_dr = ea * 2.0 * q.alpha * chi / (q.rho0 * eta * eta);
        let p = q.a * rho * eps + (h + f) * ea;
        let dr = q.a * eps + (dh_dr + df_dr) * ea + (h + f) * dea_dr;
        let de = q.a * rho + dh_de * ea;
        (p, dr, de)
    }

    /// (P, ∂P/∂ρ, ∂P/∂ε) at clamped η and ε = max(u, 0), ignoring the clamp flag.
    #[inline]
    fn state(&self, eta: f64, u: f64) -> Pd {
        let q = &self.p;
        let rho = q.rho0 * eta;
        let mu = eta - 1.0;
        let eps = u.max(0.0);
        let omega = 1.0 + eps / (q.eps0 * eta * eta);
        if mu >= 0.0 {
            // P₁, compressed.
            let (p, dr, de) = self.thermal(rho, eps, omega);
            let bm = q.big_b * mu;
            (
                p + q.big_a * mu + bm * mu,
                dr + (q.big_a + 2.0 * bm) / q.rho0,
                de,
            )
        } else if eps <= q.eps_iv {
            self.p2(rho, mu, eps, omega)
        } else if eps >= q.eps_cv {
            self.p4(rho, eta, mu, eps, omega)
        } else {
            let (p2, dr2, de2) = self.p2(rho, mu, eps, omega);
            let (p4, dr4, de4) = self.p4(rho, eta, mu, eps, omega);
            let span = q.eps_cv - q.eps_iv;
            let t = (eps - q.eps_iv) / span;
            (
                p2 + (p4 - p2) * t,
                dr2 + (dr4 - dr2) * t,
                de2 + (de4 - de2) * t + (p4 - p2) / span,
            )
        }
    }

    #[inline]
    fn p_and_c2(&self, rho: f64, u: f64) -> (f64, f64) {
        let (eta, _) = self.bounds.eta(rho);
        let (p, dr, de) = self.state(eta, u);
        let de = if u >= 0.0 { de } else { 0.0 };
        let rc = self.p.rho0 * eta;
        (p, (dr + p / (rc * rc) * de).max(self.c2_floor))
    }
}

impl EquationOfState for Tillotson {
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
        // ε = max(u, 0): no dependence on u below zero.
        if u < 0.0 {
            0.0
        } else {
            self.state(self.bounds.eta(rho).0, u).2
        }
    }
    fn sound_speed_squared(&self, rho: f64, u: f64) -> f64 {
        self.p_and_c2(rho, u).1
    }
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        // P is continuous in ε (the blend joins P₂ and P₄ at ε_iv and ε_cv), so bisection on
        // u ≥ 0 applies; the result is unique wherever P is increasing in u.
        check_state(Self::NAME, rho, p)?;
        solve_specific_energy(self, rho, p)
    }
    fn reference_density(&self) -> Option<f64> {
        Some(self.p.rho0)
    }
    fn evaluate(&self, rho: &[f64], u: &[f64], p: &mut [f64], c: &mut [f64]) {
        assert_lengths(rho, u, p, c);
        for (((&r, &e), pi), ci) in rho.iter().zip(u).zip(p.iter_mut()).zip(c.iter_mut()) {
            let (pr, c2) = self.p_and_c2(r, e);
            *pi = pr;
            *ci = c2.sqrt();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::library;

    #[test]
    fn regimes_are_classified_per_spec() {
        let g = library::tillotson("granite").unwrap();
        let q = g.params();
        assert_eq!(g.regime(q.rho0, 0.0), TillotsonRegime::Compressed);
        assert_eq!(
            g.regime(0.9 * q.rho0, q.eps_iv),
            TillotsonRegime::ColdExpanded
        );
        assert_eq!(
            g.regime(0.9 * q.rho0, 0.5 * (q.eps_iv + q.eps_cv)),
            TillotsonRegime::Blended
        );
        assert_eq!(
            g.regime(0.9 * q.rho0, q.eps_cv),
            TillotsonRegime::HotExpanded
        );
    }

    #[test]
    fn reference_state_has_zero_pressure_and_bulk_sound_speed() {
        // At ρ = ρ0, u = 0 every term vanishes and c² = A/ρ0 (granite: 1.8e10/2680).
        let g = library::tillotson("granite").unwrap();
        assert_eq!(g.pressure(2680.0, 0.0), 0.0);
        let c2 = 1.8e10 / 2680.0;
        assert!((g.sound_speed_squared(2680.0, 0.0) - c2).abs() < 1e-12 * c2);
        assert!((g.c2_floor() - 1e-4 * c2).abs() < 1e-12 * c2);
    }

    #[test]
    fn sound_speed_floor_applies_in_tension() {
        // Deep tension, cold (η = 0.3, u = 0): P = Aμ, so the thermodynamic
        // c² = A/ρ0 + (Aμ/ρ)(a + b) = (A/ρ0)(1 − 0.7 · 0.85/0.3) < 0 and the floor must apply.
        let w = library::tillotson("water").unwrap();
        let rho = 0.3 * 998.0;
        let raw = w.dp_drho(rho, 0.0) + w.pressure(rho, 0.0) / (rho * rho) * w.dp_du(rho, 0.0);
        let expected_raw = 2.18e9 / 998.0 * (1.0 - 0.7 * 0.85 / 0.3);
        assert!(
            (raw - expected_raw).abs() < 1e-9 * expected_raw.abs(),
            "{raw} {expected_raw}"
        );
        assert_eq!(w.sound_speed_squared(rho, 0.0), w.c2_floor());
    }

    #[test]
    fn invalid_parameters_name_the_key() {
        let mut q = library::TILLOTSON_GRANITE;
        q.eps_cv = q.eps_iv;
        let e = Tillotson::new(q, 0.1, 10.0).unwrap_err();
        assert!(e.to_string().contains("`eps_cv`"), "{e}");
        let e = Tillotson::new(library::TILLOTSON_GRANITE, 1.5, 10.0).unwrap_err();
        assert!(e.to_string().contains("`eta_min`"), "{e}");
    }
}
