use thiserror::Error;

/// Errors raised when building a strength model or calling a batched routine.
///
/// Every variant names the offending parameter or slice, so a scene-file mistake can be
/// fixed from the message alone.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StrengthError {
    /// A model parameter is NaN, infinite or outside its allowed range.
    #[error("strength parameter `{name}` = {value} is outside the allowed range {allowed}")]
    InvalidParameter {
        /// Name of the parameter, as spelled in a scene file.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Human-readable allowed range, e.g. "[0, inf)".
        allowed: &'static str,
    },
    /// Two slices passed to a batched routine have different lengths.
    #[error("slice `{field}` has {found} entries, expected {expected}")]
    LengthMismatch {
        /// Name of the offending slice.
        field: &'static str,
        /// The length of the first (reference) slice.
        expected: usize,
        /// The length of the offending slice.
        found: usize,
    },
    /// A library material name that the built-in table does not hold.
    #[error("unknown strength library material `{name}` (known: {known})")]
    UnknownMaterial {
        /// The name asked for.
        name: String,
        /// Comma-separated list of the names the library holds.
        known: String,
    },
}
