use thiserror::Error;

/// Errors raised by the exact solutions, norms and diagnostics of this crate.
///
/// Bad input is always reported with the name of the parameter and its allowed range;
/// no function of this crate panics on bad input or returns a silent NaN.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// A scalar parameter is non-finite or outside its allowed range.
    #[error("parameter `{name}` = {value} is outside the allowed range {allowed}")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// The value passed.
        value: f64,
        /// Human-readable allowed range.
        allowed: &'static str,
    },
    /// The Riemann problem generates a vacuum (cavitation) between the two waves: the
    /// pressure-positivity condition is violated (validation.md §1.1).
    #[error(
        "Riemann problem generates vacuum: u_R - u_L = {delta_u} >= critical {critical_delta_u} \
         (the two rarefactions cannot meet at a pressure above {p_min})"
    )]
    Vacuum {
        /// The velocity jump u_R − u_L of the initial data.
        delta_u: f64,
        /// The largest jump compatible with a non-vacuum star state,
        /// −(f_L(p_min) + f_R(p_min)); 2c_L/(γ_L−1) + 2c_R/(γ_R−1) for gamma-law gases.
        critical_delta_u: f64,
        /// The lowest admissible star pressure, −min(P∞_L, P∞_R) (0 for gamma-law gases).
        p_min: f64,
    },
    /// An iterative solve did not converge within its iteration limit.
    #[error("{what} did not converge in {iterations} iterations")]
    NoConvergence {
        /// What was being solved.
        what: &'static str,
        /// Iterations spent.
        iterations: usize,
    },
    /// Two input arrays that must have the same length do not.
    #[error("array `{name}` has {found} entries, expected {expected}")]
    LengthMismatch {
        /// Name of the offending array.
        name: &'static str,
        /// Required length (that of the first array).
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// No sample lies in the requested window.
    #[error("no sample lies in the window [{a}, {b}]")]
    EmptyWindow {
        /// Lower window bound.
        a: f64,
        /// Upper window bound.
        b: f64,
    },
    /// A profile never crosses the requested level.
    #[error("the profile never crosses the level {level}")]
    NoCrossing {
        /// The level searched for.
        level: f64,
    },
}

/// Check that `value` is finite and satisfies `ok`, or name it in an error.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    allowed: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<f64, AnalysisError> {
    if value.is_finite() && ok(value) {
        Ok(value)
    } else {
        Err(AnalysisError::InvalidParameter {
            name,
            value,
            allowed,
        })
    }
}
