use thiserror::Error;

/// Everything that can go wrong when building a neighbour table or a space-filling-curve order.
///
/// Every variant names the offending particle (or axis) and the allowed range, so that a caller
/// can report the problem without re-checking its input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NeighborError {
    /// `positions` and `radii` have different lengths.
    #[error(
        "{positions} positions but {radii} support radii: the two slices must have the same length"
    )]
    LengthMismatch {
        /// Number of positions.
        positions: usize,
        /// Number of support radii.
        radii: usize,
    },
    /// More particles than a `u32` neighbour index can address.
    #[error("{n} particles: at most {max} are supported (neighbour indices are u32)")]
    TooManyParticles {
        /// Number of particles passed.
        n: usize,
        /// The largest supported number.
        max: usize,
    },
    /// A position component is NaN or infinite.
    #[error("position of particle {index} is not finite along axis {axis}: {value}")]
    NonFinitePosition {
        /// Particle index.
        index: usize,
        /// Axis (0 = x).
        axis: usize,
        /// The value found.
        value: f64,
    },
    /// A support radius is not finite or not strictly positive.
    #[error("support radius of particle {index} is {value}: it must be finite and > 0")]
    InvalidRadius {
        /// Particle index.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A periodic axis has a box that is not finite or has `lo >= hi`.
    #[error("periodic axis {axis}: box [{lo}, {hi}) must be finite with lo < hi")]
    InvalidDomain {
        /// Axis (0 = x).
        axis: usize,
        /// Lower bound given.
        lo: f64,
        /// Upper bound given.
        hi: f64,
    },
    /// A particle lies outside the box along a periodic axis.
    #[error(
        "particle {index} lies outside the periodic box along axis {axis}: {value} is not in [{lo}, {hi})"
    )]
    OutsidePeriodicBox {
        /// Particle index.
        index: usize,
        /// Axis (0 = x).
        axis: usize,
        /// The coordinate found.
        value: f64,
        /// Lower bound of the box (inclusive).
        lo: f64,
        /// Upper bound of the box (exclusive).
        hi: f64,
    },
    /// A support radius is not smaller than half the box length along a periodic axis, so the
    /// minimum-image convention would be ambiguous.
    #[error(
        "support radius {radius} of particle {index} must be < {half} (half the periodic box length along axis {axis})"
    )]
    RadiusTooLarge {
        /// Particle index.
        index: usize,
        /// Axis (0 = x).
        axis: usize,
        /// The radius used for the search (including any Verlet skin).
        radius: f64,
        /// Half the box length along `axis`: the exclusive upper limit.
        half: f64,
    },
    /// The Verlet skin is negative or not finite.
    #[error("Verlet skin is {0}: it must be finite and >= 0")]
    InvalidSkin(f64),
}
