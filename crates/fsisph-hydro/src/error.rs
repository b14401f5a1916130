use thiserror::Error;

/// Errors raised while evaluating the hydrodynamics.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum HydroError {
    /// A field became NaN or infinite.
    #[error("non-finite {field} at particle {index} (id {id}, material `{material}`): {value}")]
    NonFinite {
        /// Field name.
        field: &'static str,
        /// Particle index.
        index: usize,
        /// Stable particle id.
        id: u64,
        /// Material name.
        material: String,
        /// Offending value.
        value: f64,
    },
    /// A density or smoothing length is not positive.
    #[error("non-positive {field} at particle {index} (id {id}): {value}")]
    NonPositive {
        /// Field name.
        field: &'static str,
        /// Particle index.
        index: usize,
        /// Stable particle id.
        id: u64,
        /// Offending value.
        value: f64,
    },
    /// The specific internal energy became negative (unphysical for every built-in EOS:
    /// a gamma-law gas would have negative pressure and an imaginary sound speed).
    /// The message also gives where the particle is and its density and smoothing length,
    /// which is what locating the cause takes (a particle in a hole, a runaway h).
    #[error(
        "negative specific internal energy at particle {index} (id {id}, material `{material}`, \
         x = {position:?}, rho = {rho}, h = {h}): {value}"
    )]
    NegativeEnergy {
        /// Particle index.
        index: usize,
        /// Stable particle id.
        id: u64,
        /// Material name.
        material: String,
        /// Offending value.
        value: f64,
        /// Position (after the failed step).
        position: Vec<f64>,
        /// Density (after the failed step).
        rho: f64,
        /// Smoothing length (after the failed step).
        h: f64,
    },
    /// The formulation cannot handle a material (e.g. PSPH with a non-ideal EOS).
    #[error("formulation `{formulation}` cannot use material `{material}`: {reason}")]
    UnsupportedMaterial {
        /// Formulation name.
        formulation: &'static str,
        /// Material name.
        material: String,
        /// Why.
        reason: String,
    },
    /// A configuration value is out of range.
    #[error("`{key}` = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        /// Parameter name.
        key: &'static str,
        /// Value given.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
    /// A failed step could not be undone (e.g. a formulation that undoes one evaluation per
    /// step saw two).
    #[error("cannot undo the failed step: {reason}")]
    Undo {
        /// Why.
        reason: &'static str,
    },
    /// An error from the core data structures.
    #[error(transparent)]
    Core(#[from] sph_core::CoreError),
}

impl HydroError {
    /// A saved formulation state of `len` numbers that does not have the layout its
    /// `save_state_into` writes (a corrupt or foreign checkpoint).
    pub(crate) fn bad_state(len: usize) -> Self {
        Self::OutOfRange {
            key: "formulation state",
            value: len as f64,
            allowed: "the layout written by save_state",
        }
    }
}
