//! The [`EquationOfState`] trait and the generic energy inversion.

use crate::error::{EosError, check_state};

/// A thermodynamic equation of state P(ρ, u) in SI units (ρ in kg/m³, u in J/kg, P in Pa).
///
/// The trait is object safe and `Send + Sync`: materials hold an
/// `Arc<dyn EquationOfState>` and call [`evaluate`](Self::evaluate) once per material on
/// contiguous slices, so dynamic dispatch costs one call per material, not per particle.
///
/// Implementors provide [`pressure`](Self::pressure) and its two analytic partial
/// derivatives; the sound speed, bulk modulus, effective gamma, energy inversion and batched
/// evaluation have defaults derived from those, which implementations may specialise.
///
/// Thermodynamic consistency (spec §8, rust-ecosystem §9): for an adiabatic change
/// du = (P/ρ²) dρ, so the squared isentropic sound speed is
/// c² = ∂P/∂ρ|_u + (P/ρ²) ∂P/∂u|_ρ, and the isentropic bulk modulus is K = ρc².
///
/// ```
/// use sph_eos::{EosError, EquationOfState};
///
/// /// P = (γ − 1) ρ u written from scratch, relying on the trait's defaults.
/// #[derive(Debug)]
/// struct MyGas { gamma: f64 }
///
/// impl EquationOfState for MyGas {
///     fn name(&self) -> &str { "my-gas" }
///     fn pressure(&self, rho: f64, u: f64) -> f64 { (self.gamma - 1.0) * rho * u }
///     fn dp_drho(&self, _rho: f64, u: f64) -> f64 { (self.gamma - 1.0) * u }
///     fn dp_du(&self, rho: f64, _u: f64) -> f64 { (self.gamma - 1.0) * rho }
/// }
///
/// let gas = MyGas { gamma: 1.5 };
/// let eos: &dyn EquationOfState = &gas;
/// // Default c² from the derivatives equals γ(γ−1)u for an ideal gas.
/// let c2 = eos.sound_speed_squared(1.2, 2.5e5);
/// assert!((c2 - 1.5 * 0.5 * 2.5e5).abs() < 1e-9 * c2);
/// // Default inversion (bisection) recovers u from P.
/// let u = eos.specific_energy(1.2, 1.2e5).unwrap();
/// assert!((u - 1.2e5 / (0.5 * 1.2)).abs() < 1e-9 * u);
/// // Batched evaluation.
/// let (rho, u) = ([1.0, 2.0], [1.0, 1.0]);
/// let (mut p, mut c) = ([0.0; 2], [0.0; 2]);
/// eos.evaluate(&rho, &u, &mut p, &mut c);
/// assert_eq!(p, [0.5, 1.0]);
/// assert!(matches!(eos.try_evaluate(&rho, &u[..1], &mut p, &mut c),
///                  Err(EosError::LengthMismatch { .. })));
/// ```
pub trait EquationOfState: Send + Sync + std::fmt::Debug {
    /// Registry name, e.g. `"stiffened-gas"`.
    fn name(&self) -> &str;

    /// Pressure P(ρ, u) in Pa.
    fn pressure(&self, rho: f64, u: f64) -> f64;

    /// Analytic ∂P/∂ρ at constant specific energy u.
    fn dp_drho(&self, rho: f64, u: f64) -> f64;

    /// Analytic ∂P/∂u at constant density ρ.
    fn dp_du(&self, rho: f64, u: f64) -> f64;

    /// Squared isentropic sound speed c² = ∂P/∂ρ|_u + (P/ρ²) ∂P/∂u|_ρ, floored at 0.
    fn sound_speed_squared(&self, rho: f64, u: f64) -> f64 {
        let p = self.pressure(rho, u);
        (self.dp_drho(rho, u) + p / (rho * rho) * self.dp_du(rho, u)).max(0.0)
    }

    /// Isentropic sound speed c in m/s.
    fn sound_speed(&self, rho: f64, u: f64) -> f64 {
        self.sound_speed_squared(rho, u).sqrt()
    }

    /// Isentropic bulk modulus K = ρc² in Pa (FSISPH's interface weights use it).
    fn bulk_modulus(&self, rho: f64, u: f64) -> f64 {
        rho * self.sound_speed_squared(rho, u)
    }

    /// Effective Γ such that P = (Γ − 1) ρ u, i.e. Γ = 1 + P/(ρu).
    ///
    /// Where ρu ≤ 0 or the ratio is not finite (no thermal energy) the ratio is undefined;
    /// the Grüneisen form 1 + (1/ρ) ∂P/∂u|_ρ is returned instead, which equals γ for a
    /// gamma-law gas and is always finite for a finite state.
    fn gamma_effective(&self, rho: f64, u: f64) -> f64 {
        let ratio = 1.0 + self.pressure(rho, u) / (rho * u);
        if rho * u > 0.0 && ratio.is_finite() {
            ratio
        } else {
            1.0 + self.dp_du(rho, u) / rho
        }
    }

    /// The constant γ of a gamma-law gas, `None` for every other EOS.
    ///
    /// PSPH needs P = (γ − 1) ρ u with a constant γ and rejects EOS that return `None`.
    fn ideal_gamma(&self) -> Option<f64> {
        None
    }

    /// Specific energy u such that P(ρ, u) = p (inverse at fixed ρ), for initial conditions.
    ///
    /// The default solves by bracketing and bisection on u ≥ 0 (see
    /// [`solve_specific_energy`]); it is correct for any EOS whose pressure is continuous and
    /// non-decreasing in u. Energy-independent EOS override it (see their docs).
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        solve_specific_energy(self, rho, p)
    }

    /// Reference (zero-pressure, solid) density ρ0, if the EOS has one.
    fn reference_density(&self) -> Option<f64> {
        None
    }

    /// Batched hot path: fill `p[i] = P(rho[i], u[i])` and `c[i] = c(rho[i], u[i])`.
    ///
    /// The default loops over the scalar methods; implementations specialise it.
    ///
    /// # Panics
    /// If the four slices do not have the same length (a programming error in the caller);
    /// use [`try_evaluate`](Self::try_evaluate) to get an error instead.
    fn evaluate(&self, rho: &[f64], u: &[f64], p: &mut [f64], c: &mut [f64]) {
        assert_lengths(rho, u, p, c);
        for (((&r, &e), pi), ci) in rho.iter().zip(u).zip(p.iter_mut()).zip(c.iter_mut()) {
            *pi = self.pressure(r, e);
            *ci = self.sound_speed(r, e);
        }
    }

    /// [`evaluate`](Self::evaluate) after checking the slice lengths.
    fn try_evaluate(
        &self,
        rho: &[f64],
        u: &[f64],
        p: &mut [f64],
        c: &mut [f64],
    ) -> Result<(), EosError> {
        lengths_match(rho, u, p, c)?;
        self.evaluate(rho, u, p, c);
        Ok(())
    }
}

fn lengths_match(rho: &[f64], u: &[f64], p: &[f64], c: &[f64]) -> Result<(), EosError> {
    let n = rho.len();
    if u.len() == n && p.len() == n && c.len() == n {
        Ok(())
    } else {
        Err(EosError::LengthMismatch {
            rho: n,
            u: u.len(),
            p: p.len(),
            c: c.len(),
        })
    }
}

/// Panic with the [`EosError::LengthMismatch`] message if the slice lengths differ.
///
/// For implementors of [`EquationOfState::evaluate`] that specialise the batched path.
pub fn assert_lengths(rho: &[f64], u: &[f64], p: &[f64], c: &[f64]) {
    if let Err(e) = lengths_match(rho, u, p, c) {
        panic!("{e}");
    }
}

/// Solve P(ρ, u) = p for u ≥ 0 by bracketing and bisection.
///
/// Assumes P is continuous in u. The bracket starts at [0, 1] J/kg and doubles its upper end
/// until P(ρ, u_hi) ≥ p (at most 2¹⁰⁰⁰ J/kg); bisection then runs until the bracket is one ulp
/// wide. Returns `Ok(0.0)` if P(ρ, 0) = p exactly. Errors if p < P(ρ, 0) (a colder state
/// would need u < 0) or if no bracket is found.
pub fn solve_specific_energy<E: EquationOfState + ?Sized>(
    eos: &E,
    rho: f64,
    p: f64,
) -> Result<f64, EosError> {
    check_state(eos.name(), rho, p)?;
    let p0 = eos.pressure(rho, 0.0);
    if p0 == p {
        return Ok(0.0);
    }
    if p0 > p {
        return Err(EosError::NoSolution {
            eos: eos.name().to_string(),
            rho,
            p,
            reason: format!("it is below the cold pressure P(rho, u = 0) = {p0} Pa"),
        });
    }
    let mut lo = 0.0_f64;
    let mut hi = 1.0_f64;
    let mut tries = 0;
    while eos.pressure(rho, hi) < p {
        lo = hi;
        hi *= 2.0;
        tries += 1;
        if tries > 1000 || !hi.is_finite() {
            return Err(EosError::NoSolution {
                eos: eos.name().to_string(),
                rho,
                p,
                reason: "P(rho, u) stays below it for all finite u".into(),
            });
        }
    }
    // Bisection: robust for any continuous P(u); 1100 halvings cover 2^1000 down to one ulp.
    for _ in 0..1100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if eos.pressure(rho, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // Return whichever end reproduces p more closely.
    let (elo, ehi) = (
        (eos.pressure(rho, lo) - p).abs(),
        (eos.pressure(rho, hi) - p).abs(),
    );
    Ok(if elo < ehi { lo } else { hi })
}
