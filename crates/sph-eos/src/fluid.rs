//! Fluid EOS: gamma-law gas, stiffened gas, polytropic and isothermal (spec §8).

use crate::error::{EosError, check, check_state};
use crate::traits::{EquationOfState, assert_lengths};

/// Ideal gamma-law gas, spec §8: P = (γ − 1) ρ u, c² = γ(γ − 1) u, K = γP.
///
/// For u < 0 (unphysical) the pressure is negative and c² is floored at 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GammaLawGas {
    gamma: f64,
}

impl GammaLawGas {
    /// Registry name.
    pub const NAME: &'static str = "gamma-law";

    /// Build with adiabatic index `gamma`; requires finite γ > 1.
    pub fn new(gamma: f64) -> Result<Self, EosError> {
        check(Self::NAME, "gamma", gamma, gamma > 1.0, "gamma > 1")?;
        Ok(Self { gamma })
    }

    /// Adiabatic index γ.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
}

impl EquationOfState for GammaLawGas {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn pressure(&self, rho: f64, u: f64) -> f64 {
        (self.gamma - 1.0) * rho * u
    }
    fn dp_drho(&self, _rho: f64, u: f64) -> f64 {
        (self.gamma - 1.0) * u
    }
    fn dp_du(&self, rho: f64, _u: f64) -> f64 {
        (self.gamma - 1.0) * rho
    }
    fn sound_speed_squared(&self, _rho: f64, u: f64) -> f64 {
        // c² = γ(γ − 1)u (spec §8), the closed form of the default.
        (self.gamma * (self.gamma - 1.0) * u).max(0.0)
    }
    fn gamma_effective(&self, _rho: f64, _u: f64) -> f64 {
        self.gamma
    }
    fn ideal_gamma(&self) -> Option<f64> {
        Some(self.gamma)
    }
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        check_state(Self::NAME, rho, p)?;
        Ok(p / ((self.gamma - 1.0) * rho))
    }
    fn evaluate(&self, rho: &[f64], u: &[f64], p: &mut [f64], c: &mut [f64]) {
        assert_lengths(rho, u, p, c);
        let g1 = self.gamma - 1.0;
        let gg1 = self.gamma * g1;
        for (((&r, &e), pi), ci) in rho.iter().zip(u).zip(p.iter_mut()).zip(c.iter_mut()) {
            *pi = g1 * r * e;
            *ci = (gg1 * e).max(0.0).sqrt();
        }
    }
}

/// Stiffened gas, paper eq. 28 and spec §8: P = (γ − 1) ρ u − γ P0.
///
/// Sound speed c² = γ (P + P0)/ρ = γ(γ − 1)(u − P0/ρ), floored at 0. **Sign note:** the
/// paper's eq. 29 prints c² = γ(γ − 1)(u + P0/ρ); the minus sign follows from
/// c² = ∂P/∂ρ|_u + (P/ρ²)∂P/∂u = (γ − 1)u + (γ − 1)P/ρ with the eq. 28 pressure, and is what
/// the reference code implements. K = γ(P + P0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StiffenedGas {
    gamma: f64,
    p0: f64,
}

impl StiffenedGas {
    /// Registry name.
    pub const NAME: &'static str = "stiffened-gas";

    /// Build with adiabatic index `gamma` (> 1) and stiffening pressure `p0` (≥ 0, Pa).
    pub fn new(gamma: f64, p0: f64) -> Result<Self, EosError> {
        check(Self::NAME, "gamma", gamma, gamma > 1.0, "gamma > 1")?;
        check(Self::NAME, "p0", p0, p0 >= 0.0, "p0 >= 0 Pa")?;
        Ok(Self { gamma, p0 })
    }

    /// Adiabatic index γ.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// Stiffening pressure P0 in Pa.
    pub fn p0(&self) -> f64 {
        self.p0
    }
}

impl EquationOfState for StiffenedGas {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn pressure(&self, rho: f64, u: f64) -> f64 {
        // Paper eq. 28.
        (self.gamma - 1.0) * rho * u - self.gamma * self.p0
    }
    fn dp_drho(&self, _rho: f64, u: f64) -> f64 {
        (self.gamma - 1.0) * u
    }
    fn dp_du(&self, rho: f64, _u: f64) -> f64 {
        (self.gamma - 1.0) * rho
    }
    fn sound_speed_squared(&self, rho: f64, u: f64) -> f64 {
        // c² = γ(P + P0)/ρ — NOT the paper's eq. 29, which has the sign of P0 flipped.
        (self.gamma * (self.pressure(rho, u) + self.p0) / rho).max(0.0)
    }
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        check_state(Self::NAME, rho, p)?;
        Ok((p + self.gamma * self.p0) / ((self.gamma - 1.0) * rho))
    }
    fn evaluate(&self, rho: &[f64], u: &[f64], p: &mut [f64], c: &mut [f64]) {
        assert_lengths(rho, u, p, c);
        let g1 = self.gamma - 1.0;
        let gp0 = self.gamma * self.p0;
        for (((&r, &e), pi), ci) in rho.iter().zip(u).zip(p.iter_mut()).zip(c.iter_mut()) {
            let pr = g1 * r * e - gp0;
            *pi = pr;
            *ci = (self.gamma * (pr + self.p0) / r).max(0.0).sqrt();
        }
    }
}

/// Relative tolerance (of the bulk modulus ρc²) within which an energy-independent EOS
/// accepts a requested pressure in `specific_energy`. P(ρ) is evaluated with a handful of
/// flops, so a caller passing back P(ρ) itself is within a few ulps; 1e-9 also accepts
/// pressures computed independently by a scene loader in a different order of operations.
pub const ENERGY_INDEPENDENT_RTOL: f64 = 1e-9;

/// The `specific_energy` contract of energy-independent EOS: u is arbitrary, so return 0
/// when `p` matches P(ρ) within [`ENERGY_INDEPENDENT_RTOL`]·ρc², else an error that says
/// which pressure this density implies.
pub(crate) fn energy_independent_inverse<E: EquationOfState + ?Sized>(
    eos: &E,
    rho: f64,
    p: f64,
) -> Result<f64, EosError> {
    check_state(eos.name(), rho, p)?;
    let p_rho = eos.pressure(rho, 0.0);
    let tol = ENERGY_INDEPENDENT_RTOL * eos.bulk_modulus(rho, 0.0).max(p_rho.abs());
    if (p_rho - p).abs() <= tol {
        Ok(0.0)
    } else {
        Err(EosError::NoSolution {
            eos: eos.name().to_string(),
            rho,
            p,
            reason: format!(
                "this EOS does not depend on u and gives P = {p_rho} Pa at this density"
            ),
        })
    }
}

/// Polytropic EOS, spec §8: P = K ρ^γ with γ = (n + 1)/n; c² = γ K ρ^{γ−1}.
///
/// Energy independent: ∂P/∂u = 0, and [`specific_energy`](EquationOfState::specific_energy)
/// returns 0 (any u is valid) if the requested pressure equals P(ρ) within
/// [`ENERGY_INDEPENDENT_RTOL`]·ρc², otherwise an error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polytropic {
    k: f64,
    n: f64,
    gamma: f64,
}

impl Polytropic {
    /// Registry name.
    pub const NAME: &'static str = "polytropic";

    /// Build with constant `k` (> 0, SI: Pa·(m³/kg)^γ) and polytropic index `n` (> 0).
    pub fn new(k: f64, n: f64) -> Result<Self, EosError> {
        check(Self::NAME, "k", k, k > 0.0, "k > 0")?;
        check(Self::NAME, "n", n, n > 0.0, "n > 0")?;
        Ok(Self {
            k,
            n,
            gamma: (n + 1.0) / n,
        })
    }

    /// Polytropic constant K.
    pub fn k(&self) -> f64 {
        self.k
    }

    /// Polytropic index n.
    pub fn n(&self) -> f64 {
        self.n
    }

    /// Exponent γ = (n + 1)/n.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
}

impl EquationOfState for Polytropic {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn pressure(&self, rho: f64, _u: f64) -> f64 {
        self.k * rho.powf(self.gamma)
    }
    fn dp_drho(&self, rho: f64, _u: f64) -> f64 {
        self.gamma * self.k * rho.powf(self.gamma - 1.0)
    }
    fn dp_du(&self, _rho: f64, _u: f64) -> f64 {
        0.0
    }
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        energy_independent_inverse(self, rho, p)
    }
}

/// Isothermal EOS, spec §8: P = K ρ with K = c² constant (m²/s²).
///
/// Energy independent; `specific_energy` follows the same contract as [`Polytropic`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Isothermal {
    k: f64,
}

impl Isothermal {
    /// Registry name.
    pub const NAME: &'static str = "isothermal";

    /// Build with K = c² (> 0, m²/s²).
    pub fn new(k: f64) -> Result<Self, EosError> {
        check(Self::NAME, "k", k, k > 0.0, "k > 0 (m^2/s^2)")?;
        Ok(Self { k })
    }

    /// K = c².
    pub fn k(&self) -> f64 {
        self.k
    }
}

impl EquationOfState for Isothermal {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn pressure(&self, rho: f64, _u: f64) -> f64 {
        self.k * rho
    }
    fn dp_drho(&self, _rho: f64, _u: f64) -> f64 {
        self.k
    }
    fn dp_du(&self, _rho: f64, _u: f64) -> f64 {
        0.0
    }
    fn sound_speed_squared(&self, _rho: f64, _u: f64) -> f64 {
        self.k
    }
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        energy_independent_inverse(self, rho, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_parameters_are_rejected_with_key_and_range() {
        let e = GammaLawGas::new(1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "gamma-law: parameter `gamma` = 1 is out of range (allowed: gamma > 1)"
        );
        assert!(GammaLawGas::new(f64::NAN).is_err());
        let e = StiffenedGas::new(6.2, -1.0).unwrap_err();
        assert!(e.to_string().contains("`p0`"), "{e}");
        assert!(Polytropic::new(1.0, 0.0).is_err());
        assert!(Polytropic::new(-1.0, 1.5).is_err());
        assert!(Isothermal::new(0.0).is_err());
    }

    #[test]
    fn stiffened_gas_sound_speed_uses_corrected_eq29_sign() {
        // Water as in the paper: γ = 6.2, P0 = 0.343 GPa; at ambient P = 1e5 Pa and
        // ρ = 1000 kg/m³, c² = γ(P + P0)/ρ = 6.2 · 3.431e8 / 1000 → c ≈ 1458.5 m/s, close to
        // the measured 1480 m/s of water. The paper's printed eq. 29 would give
        // γ(γ−1)(u + P0/ρ) with u = (P + γP0)/((γ−1)ρ), i.e. c ≈ 4924 m/s — far off.
        let w = StiffenedGas::new(6.2, 3.43e8).unwrap();
        let u = w.specific_energy(1000.0, 1e5).unwrap();
        let c = w.sound_speed(1000.0, u);
        let expected = (6.2_f64 * (1e5 + 3.43e8) / 1000.0).sqrt();
        assert!((c - expected).abs() < 1e-9 * expected);
        assert!((c - 1458.5).abs() < 0.1, "c = {c}");
        let paper_eq29 = (6.2_f64 * 5.2 * (u + 3.43e8 / 1000.0)).sqrt();
        assert!((paper_eq29 - 4924.0).abs() < 1.0, "{paper_eq29}");
    }

    #[test]
    fn energy_independent_inverse_contract() {
        let iso = Isothermal::new(4.0).unwrap();
        assert_eq!(iso.specific_energy(2.0, 8.0), Ok(0.0));
        let e = iso.specific_energy(2.0, 9.0).unwrap_err();
        assert!(e.to_string().contains("does not depend on u"), "{e}");
        assert!(iso.specific_energy(-2.0, 8.0).is_err());
    }
}
