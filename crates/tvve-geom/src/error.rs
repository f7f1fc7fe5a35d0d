//! The one error type of `tvve-geom`: every variant names the value that broke a rule, so that a
//! caller can report "camera `front`: fx = NaN" instead of a panic deep in a projection.

use thiserror::Error;

/// What went wrong in a geometric construction or transform.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GeomError {
    /// A parameter that must be finite was NaN or infinite.
    #[error("{what} must be finite, got {value}")]
    NonFinite {
        /// Which parameter (for example `look-at r` or `intrinsics fx`).
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A parameter that must be strictly positive was zero or negative.
    #[error("{what} must be > 0, got {value}")]
    NonPositive {
        /// Which parameter.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// An image or grid with a zero dimension.
    #[error("{what} must have non-zero size, got {width}x{height}")]
    ZeroSize {
        /// Which image or grid.
        what: String,
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
    },
    /// Two buffers that must have equal lengths do not.
    #[error("{what}: expected {expected} elements, got {got}")]
    LengthMismatch {
        /// Which buffer.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// Bounds whose minimum is not below their maximum on some axis.
    #[error("bounds axis {axis}: min {min} must be < max {max}")]
    InvalidBounds {
        /// 0, 1 or 2 for x, y, z.
        axis: usize,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// A point cloud with no points left (after dropping invalid points or cropping). The anchors
    /// crash on this during evaluation (reported as NVlabs/RVT#67 on RVT's public tracker); here
    /// it is a value the caller handles.
    #[error("point cloud is empty after {stage} ({before} points before)")]
    EmptyCloud {
        /// The step that emptied it, for example `crop to scene bounds`.
        stage: String,
        /// How many points there were before that step.
        before: usize,
    },
    /// A quaternion of (near) zero norm cannot be normalised.
    #[error("quaternion {xyzw:?} has zero norm")]
    ZeroQuaternion {
        /// The raw components, xyzw.
        xyzw: [f64; 4],
    },
    /// A rotation bin outside `0..72`.
    #[error("rotation bin {axis} = {bin} is outside 0..{bins}")]
    BinOutOfRange {
        /// 0, 1 or 2 for x, y, z.
        axis: usize,
        /// The bin given.
        bin: i64,
        /// Number of bins per axis.
        bins: i64,
    },
}

impl GeomError {
    /// Checks that `value` is finite.
    pub fn check_finite(what: &str, value: f64) -> Result<f64, GeomError> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(GeomError::NonFinite {
                what: what.to_string(),
                value,
            })
        }
    }

    /// Checks that `value` is finite and strictly positive.
    pub fn check_positive(what: &str, value: f64) -> Result<f64, GeomError> {
        Self::check_finite(what, value)?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(GeomError::NonPositive {
                what: what.to_string(),
                value,
            })
        }
    }
}
