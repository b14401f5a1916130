//! Error type of the crate.

/// Everything that can go wrong when building or inverting an equation of state.
///
/// Every variant names the EOS (its registry name) and, where there is one, the offending
/// key and its allowed range, so that a scene loader can report it without more context.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EosError {
    /// A parameter is outside its physically or numerically valid range.
    #[error("{eos}: parameter `{key}` = {value} is out of range (allowed: {allowed})")]
    InvalidParameter {
        /// Registry name of the EOS, e.g. `"stiffened-gas"`.
        eos: String,
        /// The parameter's key as written in a scene file.
        key: String,
        /// The rejected value.
        value: f64,
        /// Human-readable allowed range, e.g. `"gamma > 1"`.
        allowed: String,
    },
    /// A parameter needed to build the EOS was given neither directly nor through `material`.
    #[error("{eos}: missing parameter `{key}` (give it, or name a library `material`: {})", .materials.join(", "))]
    MissingParameter {
        /// Registry name of the EOS.
        eos: String,
        /// The missing key.
        key: String,
        /// Library materials that would supply it.
        materials: Vec<String>,
    },
    /// The parameter table could not be deserialised (unknown key, wrong type, ...).
    #[error("{eos}: {message}")]
    Config {
        /// Registry name of the EOS.
        eos: String,
        /// The deserialiser's message, e.g. "unknown field `gama`, expected one of ...".
        message: String,
    },
    /// The `type` of an EOS spec is not registered.
    #[error("unknown equation of state type `{name}`; registered types: {}", .known.join(", "))]
    UnknownType {
        /// The requested type name.
        name: String,
        /// Registered names, sorted.
        known: Vec<String>,
    },
    /// An EOS spec table has no string `type` key.
    #[error("equation of state spec needs a string key `type`; registered types: {}", .known.join(", "))]
    MissingType {
        /// Registered names, sorted.
        known: Vec<String>,
    },
    /// A library material name is unknown for this EOS type.
    #[error("{eos}: unknown library material `{name}`; available: {}", .known.join(", "))]
    UnknownMaterial {
        /// Registry name of the EOS.
        eos: String,
        /// The requested material.
        name: String,
        /// Materials available for this EOS.
        known: Vec<String>,
    },
    /// [`EosRegistry::register`](crate::EosRegistry::register) was called with a name that
    /// is already taken.
    #[error("an equation of state named `{0}` is already registered")]
    AlreadyRegistered(String),
    /// A thermodynamic state passed to the EOS is invalid (e.g. a non-positive density).
    #[error("{eos}: invalid state `{key}` = {value} (allowed: {allowed})")]
    InvalidState {
        /// Registry name of the EOS.
        eos: String,
        /// `"rho"` or `"p"`.
        key: String,
        /// The rejected value.
        value: f64,
        /// Allowed range.
        allowed: String,
    },
    /// No specific energy reproduces the requested pressure at this density.
    #[error("{eos}: no specific energy gives P = {p} Pa at rho = {rho} kg/m^3: {reason}")]
    NoSolution {
        /// Registry name of the EOS.
        eos: String,
        /// Density.
        rho: f64,
        /// Requested pressure.
        p: f64,
        /// Why, e.g. the reachable pressure range.
        reason: String,
    },
    /// Slices passed to batched evaluation have different lengths.
    #[error("batched EOS evaluation: slice lengths differ (rho {rho}, u {u}, p {p}, c {c})")]
    LengthMismatch {
        /// Length of the density slice.
        rho: usize,
        /// Length of the specific-energy slice.
        u: usize,
        /// Length of the pressure output slice.
        p: usize,
        /// Length of the sound-speed output slice.
        c: usize,
    },
}

/// Check that `value` is finite and satisfies `ok`; otherwise an [`EosError::InvalidParameter`].
pub(crate) fn check(
    eos: &str,
    key: &str,
    value: f64,
    ok: bool,
    allowed: &str,
) -> Result<f64, EosError> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(EosError::InvalidParameter {
            eos: eos.to_string(),
            key: key.to_string(),
            value,
            allowed: allowed.to_string(),
        })
    }
}

/// Validate the state arguments of `specific_energy`: finite positive density, finite pressure.
pub(crate) fn check_state(eos: &str, rho: f64, p: f64) -> Result<(), EosError> {
    if !(rho.is_finite() && rho > 0.0) {
        return Err(EosError::InvalidState {
            eos: eos.to_string(),
            key: "rho".into(),
            value: rho,
            allowed: "finite rho > 0".into(),
        });
    }
    if !p.is_finite() {
        return Err(EosError::InvalidState {
            eos: eos.to_string(),
            key: "p".into(),
            value: p,
            allowed: "finite pressure".into(),
        });
    }
    Ok(())
}
