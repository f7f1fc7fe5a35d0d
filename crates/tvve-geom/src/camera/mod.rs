//! Cameras: one [`Camera`] type for RGB-D sensors (pinhole, RLBench convention converted at the
//! edge), RVT-2's fixed orthographic cube views, and the paper's five-parameter look-at views.

#[allow(clippy::module_inception)]
mod camera;
mod cube;
mod lookat;
mod pinhole;
mod rlbench;

pub use camera::{Camera, ImagePoint, Projection};
pub use cube::{CubeView, DEFAULT_VIEW_SIZE, cube_cameras};
pub use lookat::{LookAtParams, UP_PARALLEL_EPS, look_at};
pub use rlbench::{CameraCalibration, rlbench_camera_rig};
