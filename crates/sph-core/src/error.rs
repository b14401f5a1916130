use thiserror::Error;

/// Errors raised by the core data structures.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// Two fields of a particle set have different lengths.
    #[error("particle field `{field}` has {found} entries, expected {expected}")]
    LengthMismatch {
        /// Name of the offending field.
        field: &'static str,
        /// Length of the position array.
        expected: usize,
        /// Length of the offending field.
        found: usize,
    },
    /// A permutation passed to [`crate::Particles::reorder`] is not a bijection of `0..n`.
    #[error("invalid permutation: {0}")]
    InvalidPermutation(String),
    /// A field holds NaN or infinity.
    #[error("particle {index}: field `{field}` is not finite ({value})")]
    NonFinite {
        /// Name of the field.
        field: &'static str,
        /// Particle index.
        index: usize,
        /// The value found (NaN or ±inf, or the first non-finite component).
        value: f64,
    },
    /// A field holds a finite value outside its allowed range.
    #[error("particle {index}: field `{field}` = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        /// Name of the field.
        field: &'static str,
        /// Particle index.
        index: usize,
        /// The value found.
        value: f64,
        /// Human-readable allowed range, e.g. "(0, inf)".
        allowed: &'static str,
    },
    /// A material name was registered twice.
    #[error("material `{0}` is defined twice")]
    DuplicateMaterial(String),
    /// A particle refers to a material that the table does not hold.
    #[error("material id {id} is not defined (the table holds {count} materials)")]
    UnknownMaterial {
        /// The id found.
        id: u16,
        /// Number of materials in the table.
        count: usize,
    },
    /// More materials than a [`crate::MaterialId`] can index.
    #[error("too many materials (at most {max})")]
    TooManyMaterials {
        /// The maximum number of materials.
        max: usize,
    },
}
