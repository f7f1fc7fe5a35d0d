//! Errors of the renderer and the heatmap utilities.

use thiserror::Error;
use tvve_geom::GeomError;

/// What went wrong while rendering or decoding heatmaps.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RenderError {
    /// A camera or point was invalid.
    #[error(transparent)]
    Geom(#[from] GeomError),
    /// Nothing to render: the cloud has no points (RVT-2's renderer crashes here, reported as
    /// NVlabs/RVT#67 on its public tracker).
    #[error("cannot render an empty point cloud")]
    EmptyCloud,
    /// No views were requested.
    #[error("no views to render")]
    NoViews,
    /// More points than the 32-bit index of the z-buffer key can address.
    #[error("{points} points exceed the renderer's limit of {limit}")]
    TooManyPoints {
        /// Points given.
        points: usize,
        /// The limit (2^32 - 1).
        limit: usize,
    },
    /// A view with 2^31 pixels or more.
    #[error("a {width}x{height} view is too large (at most 2^31 - 1 pixels)")]
    ViewTooLarge {
        /// Width requested.
        width: usize,
        /// Height requested.
        height: usize,
    },
    /// Views of one render call must share one image size.
    #[error("view {view} is {got_width}x{got_height}, expected {width}x{height} like view 0")]
    MixedSizes {
        /// Index of the offending view.
        view: usize,
        /// Size of view 0.
        width: usize,
        /// Size of view 0.
        height: usize,
        /// Size of the offending view.
        got_width: usize,
        /// Size of the offending view.
        got_height: usize,
    },
    /// A heatmap whose size does not match its camera.
    #[error("heatmap {view} has {got} values, expected {expected} for its camera")]
    HeatmapSize {
        /// Index of the heatmap.
        view: usize,
        /// width * height of its camera.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A heatmap value that is NaN or infinite.
    #[error("heatmap {view} pixel {pixel} is not finite ({value})")]
    HeatmapNonFinite {
        /// Index of the heatmap.
        view: usize,
        /// Flat pixel index.
        pixel: usize,
        /// The value.
        value: f32,
    },
    /// A parameter outside its valid range.
    #[error("{what} must be > 0, got {value}")]
    NonPositive {
        /// Which parameter.
        what: String,
        /// The value.
        value: f64,
    },
}
