use thiserror::Error;

/// Errors raised when constructing or naming kernels.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KernelError {
    /// A kernel name that no [`crate::KernelKind`] has.
    #[error("unknown kernel `{name}`; allowed: {allowed}")]
    UnknownKernel {
        /// The name that was given.
        name: String,
        /// The allowed names, comma separated.
        allowed: &'static str,
    },
    /// A numeric parameter outside its allowed range (or not finite).
    #[error("parameter `{parameter}` = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        /// Name of the parameter.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// Human-readable allowed range, e.g. `"[16, 2^24]"`.
        allowed: &'static str,
    },
}
