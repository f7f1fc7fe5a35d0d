//! The CPU point-cloud renderer of tvve and its heatmap utilities.
//!
//! - [`Renderer`]: a cloud in the cube frame -> one 10-channel [`FeatureImages`] per camera
//!   (cube, look-at orthographic or perspective, any size), in RVT-2's channel semantics, with a
//!   signed z-buffer (points behind a camera are culled) and RVT-2's splat. Parallel over views
//!   and over batches; buffers are reused between calls.
//! - [`heatmap`]: ground-truth heatmaps of a 3D point (with an explicit "not visible"), and
//!   heatmaps back to the most likely 3D point without building the 224^3 grid.
//! - [`scene`]: a procedural RGB-D tabletop, the fixture for demos, benches and tests.
//!
//! It knows nothing of learning (no burn): the model crate calls it.
//!
//! ```
//! use tvve_geom::{PointCloud, Cube, cube_cameras};
//! use tvve_render::{Renderer, RenderOptions, channel};
//! let cloud = PointCloud::<Cube>::new(vec![[0.0, 0.0, 0.0]], vec![[1.0, 0.0, 0.0]]).unwrap();
//! let cams = cube_cameras(224).unwrap();
//! let images = Renderer::new(RenderOptions::default()).render(&cloud, &cams).unwrap();
//! assert_eq!(images.at(0, channel::R, 112, 112), 1.0); // the point, red, at the centre of "top"
//! ```
#![warn(missing_docs)]

mod error;
mod features;
pub mod heatmap;
pub mod numpy_peer;
mod options;
mod projector;
mod renderer;
pub mod scene;

pub use error::RenderError;
pub use features::{FEATURE_CHANNELS, FeatureImages, channel};
pub use heatmap::{
    GT_SIGMA_PX, GtHeatmap, MostLikelyPoint, gt_heatmaps, most_likely_point,
    most_likely_point_dense,
};
pub use options::RenderOptions;
pub use renderer::Renderer;
