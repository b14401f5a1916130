//! Pressure limits (spec §8 "PressureFloor"/"ZeroPressure") as a wrapper EOS.

use std::sync::Arc;

use crate::error::{EosError, check_state};
use crate::traits::{EquationOfState, assert_lengths};

/// What happens to a pressure below the lower limit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitMode {
    /// P < min → min (the reference code's `PressureFloor`, its default).
    #[default]
    Floor,
    /// P < min → 0 (the reference code's `ZeroPressure`, e.g. to model a material that
    /// cannot sustain tension).
    Zero,
}

/// Per-material pressure limits: P < `min` → `min` or 0 (see [`LimitMode`]); P > `max` →
/// `max`. The defaults (−∞, +∞, floor) never bind, as the reference code's fluid defaults.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureLimits {
    /// Lower limit (Pa).
    #[serde(default = "neg_inf")]
    pub min: f64,
    /// Upper limit (Pa).
    #[serde(default = "pos_inf")]
    pub max: f64,
    /// Treatment of pressures below `min`.
    #[serde(default)]
    pub mode: LimitMode,
}

fn neg_inf() -> f64 {
    f64::NEG_INFINITY
}

fn pos_inf() -> f64 {
    f64::INFINITY
}

impl Default for PressureLimits {
    fn default() -> Self {
        Self {
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            mode: LimitMode::Floor,
        }
    }
}

impl PressureLimits {
    /// Validate: neither limit NaN, `min` < +∞, `max` > −∞ and `min ≤ max`. `eos` names the
    /// wrapped EOS in the error.
    pub fn validate(&self, eos: &str) -> Result<(), EosError> {
        let bad = |key: &str, value: f64, allowed: String| EosError::InvalidParameter {
            eos: eos.to_string(),
            key: key.to_string(),
            value,
            allowed,
        };
        if self.min.is_nan() || self.min == f64::INFINITY {
            return Err(bad("p_min", self.min, "p_min < +inf (not NaN)".into()));
        }
        if self.max.is_nan() || self.max == f64::NEG_INFINITY {
            return Err(bad("p_max", self.max, "p_max > -inf (not NaN)".into()));
        }
        if self.min > self.max {
            return Err(bad(
                "p_max",
                self.max,
                format!("p_max >= p_min = {}", self.min),
            ));
        }
        Ok(())
    }

    /// Apply the limits to a raw pressure; the flag says whether a limit was active.
    #[inline]
    pub fn apply(&self, p: f64) -> (f64, bool) {
        if p < self.min {
            let floor = match self.mode {
                LimitMode::Floor => self.min,
                LimitMode::Zero => 0.0,
            };
            (floor, true)
        } else if p > self.max {
            (self.max, true)
        } else {
            (p, false)
        }
    }
}

/// An EOS with [`PressureLimits`] applied.
///
/// Contract:
/// * `pressure` is the inner pressure with the limits applied;
/// * where a limit is active `dp_drho` and `dp_du` are 0 (the limited pressure does not
///   change under small perturbations), as in the reference code;
/// * `sound_speed` and `bulk_modulus` are those of the **unlimited** inner EOS. The reference
///   code would get c² = 0 from zero derivatives; keeping the inner c keeps the CFL time step
///   and the FSISPH modulus weights safe for a floored particle;
/// * `specific_energy(ρ, p)` inverts the inner EOS when `p` is reachable: inside
///   [min, max], or `p = 0` in [`LimitMode::Zero`] (then the inner inverse of 0); otherwise an
///   error stating the reachable range;
/// * `ideal_gamma` passes through only if the limits cannot bind for a gas with u ≥ 0
///   (min ≤ 0, max = +∞), so PSPH never sees a clipped "ideal" gas.
#[derive(Clone, Debug)]
pub struct Limited<E> {
    inner: E,
    limits: PressureLimits,
}

impl<E: EquationOfState> Limited<E> {
    /// Wrap `inner`, validating the limits.
    pub fn new(inner: E, limits: PressureLimits) -> Result<Self, EosError> {
        limits.validate(inner.name())?;
        Ok(Self { inner, limits })
    }

    /// The limits.
    pub fn limits(&self) -> PressureLimits {
        self.limits
    }

    /// The unlimited EOS.
    pub fn inner(&self) -> &E {
        &self.inner
    }
}

impl<E: EquationOfState> EquationOfState for Limited<E> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn pressure(&self, rho: f64, u: f64) -> f64 {
        self.limits.apply(self.inner.pressure(rho, u)).0
    }
    fn dp_drho(&self, rho: f64, u: f64) -> f64 {
        if self.limits.apply(self.inner.pressure(rho, u)).1 {
            0.0
        } else {
            self.inner.dp_drho(rho, u)
        }
    }
    fn dp_du(&self, rho: f64, u: f64) -> f64 {
        if self.limits.apply(self.inner.pressure(rho, u)).1 {
            0.0
        } else {
            self.inner.dp_du(rho, u)
        }
    }
    fn sound_speed_squared(&self, rho: f64, u: f64) -> f64 {
        self.inner.sound_speed_squared(rho, u)
    }
    fn sound_speed(&self, rho: f64, u: f64) -> f64 {
        self.inner.sound_speed(rho, u)
    }
    fn bulk_modulus(&self, rho: f64, u: f64) -> f64 {
        self.inner.bulk_modulus(rho, u)
    }
    fn ideal_gamma(&self) -> Option<f64> {
        if self.limits.min <= 0.0 && self.limits.max == f64::INFINITY {
            self.inner.ideal_gamma()
        } else {
            None
        }
    }
    fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
        check_state(self.name(), rho, p)?;
        let l = &self.limits;
        let zero_reachable = l.mode == LimitMode::Zero && p == 0.0 && l.min > 0.0;
        if (l.min <= p && p <= l.max) || zero_reachable {
            self.inner.specific_energy(rho, p)
        } else {
            Err(EosError::NoSolution {
                eos: self.name().to_string(),
                rho,
                p,
                reason: format!(
                    "the pressure limits allow only [{}, {}] Pa{}",
                    l.min,
                    l.max,
                    if l.mode == LimitMode::Zero {
                        " or 0"
                    } else {
                        ""
                    }
                ),
            })
        }
    }
    fn reference_density(&self) -> Option<f64> {
        self.inner.reference_density()
    }
    fn evaluate(&self, rho: &[f64], u: &[f64], p: &mut [f64], c: &mut [f64]) {
        assert_lengths(rho, u, p, c);
        // c is the unlimited one by contract, so only P needs post-processing.
        self.inner.evaluate(rho, u, p, c);
        for pi in p.iter_mut() {
            *pi = self.limits.apply(*pi).0;
        }
    }
}

macro_rules! forward_eos {
    ($ty:ty) => {
        impl<E: EquationOfState + ?Sized> EquationOfState for $ty {
            fn name(&self) -> &str {
                (**self).name()
            }
            fn pressure(&self, rho: f64, u: f64) -> f64 {
                (**self).pressure(rho, u)
            }
            fn dp_drho(&self, rho: f64, u: f64) -> f64 {
                (**self).dp_drho(rho, u)
            }
            fn dp_du(&self, rho: f64, u: f64) -> f64 {
                (**self).dp_du(rho, u)
            }
            fn sound_speed_squared(&self, rho: f64, u: f64) -> f64 {
                (**self).sound_speed_squared(rho, u)
            }
            fn sound_speed(&self, rho: f64, u: f64) -> f64 {
                (**self).sound_speed(rho, u)
            }
            fn bulk_modulus(&self, rho: f64, u: f64) -> f64 {
                (**self).bulk_modulus(rho, u)
            }
            fn gamma_effective(&self, rho: f64, u: f64) -> f64 {
                (**self).gamma_effective(rho, u)
            }
            fn ideal_gamma(&self) -> Option<f64> {
                (**self).ideal_gamma()
            }
            fn specific_energy(&self, rho: f64, p: f64) -> Result<f64, EosError> {
                (**self).specific_energy(rho, p)
            }
            fn reference_density(&self) -> Option<f64> {
                (**self).reference_density()
            }
            fn evaluate(&self, rho: &[f64], u: &[f64], p: &mut [f64], c: &mut [f64]) {
                (**self).evaluate(rho, u, p, c)
            }
        }
    };
}

// So that `Limited<Box<dyn EquationOfState>>` and `Limited<Arc<dyn EquationOfState>>` work,
// and a boxed EOS can be passed wherever an `E: EquationOfState` is expected.
forward_eos!(Box<E>);
forward_eos!(Arc<E>);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{GammaLawGas, StiffenedGas};

    #[test]
    fn limits_validate_with_key_names() {
        let l = PressureLimits {
            min: 1.0,
            max: 0.0,
            mode: LimitMode::Floor,
        };
        let e = l.validate("gamma-law").unwrap_err();
        assert!(e.to_string().contains("`p_max`"), "{e}");
        let l = PressureLimits {
            min: f64::NAN,
            ..Default::default()
        };
        assert!(l.validate("x").is_err());
    }

    #[test]
    fn floor_and_zero_modes_and_derivative_contract() {
        // Stiffened water in tension: raw P = (γ−1)ρu − γP0 < 0 at u = 0.
        let w = StiffenedGas::new(6.2, 3.43e8).unwrap();
        let raw = w.pressure(1000.0, 0.0);
        assert!(raw < -1e9);
        let floor = Limited::new(
            w,
            PressureLimits {
                min: -1e6,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(floor.pressure(1000.0, 0.0), -1e6);
        assert_eq!(floor.dp_drho(1000.0, 0.0), 0.0);
        assert_eq!(floor.dp_du(1000.0, 0.0), 0.0);
        // Unlimited sound speed is kept (documented choice).
        assert_eq!(floor.sound_speed(1000.0, 1e6), w.sound_speed(1000.0, 1e6));
        let zero = Limited::new(
            w,
            PressureLimits {
                min: -1e6,
                mode: LimitMode::Zero,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(zero.pressure(1000.0, 0.0), 0.0);
        // Where no limit binds everything is the inner EOS.
        let u = w.specific_energy(1000.0, 1e5).unwrap();
        assert_eq!(zero.pressure(1000.0, u), w.pressure(1000.0, u));
        assert_eq!(zero.dp_du(1000.0, u), w.dp_du(1000.0, u));
        // Inverse: reachable pressures invert, unreachable ones are errors.
        assert_eq!(
            zero.specific_energy(1000.0, 1e5),
            w.specific_energy(1000.0, 1e5)
        );
        assert!(zero.specific_energy(1000.0, -2e6).is_err());
        let capped = Limited::new(
            w,
            PressureLimits {
                max: 1e9,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(capped.pressure(1000.0, 1e7), 1e9);
        assert!(capped.specific_energy(1000.0, 2e9).is_err());
    }

    #[test]
    fn batched_limits_match_scalar() {
        let g = Limited::new(
            Box::new(GammaLawGas::new(1.5).unwrap()) as Box<dyn EquationOfState>,
            PressureLimits {
                min: 0.5,
                max: 2.0,
                mode: LimitMode::Zero,
            },
        )
        .unwrap();
        let rho = [1.0, 1.0, 1.0];
        let u = [0.5, 2.0, 10.0];
        let (mut p, mut c) = ([0.0; 3], [0.0; 3]);
        g.evaluate(&rho, &u, &mut p, &mut c);
        assert_eq!(p, [0.0, 1.0, 2.0]);
        for i in 0..3 {
            assert_eq!(p[i], g.pressure(rho[i], u[i]));
            assert_eq!(c[i], g.sound_speed(rho[i], u[i]));
        }
        assert_eq!(g.ideal_gamma(), None);
    }
}
