//! Geometry for tvve: everything between "a camera saw this" and "the renderer draws this".
//!
//! - [`rotation`]: canonical xyzw quaternions, scipy-compatible extrinsic xyz Euler angles with
//!   RVT-2's gimbal fix, and the 72-bin rotation codec of the action head.
//! - [`Pose`]: SE(3) transforms (camera extrinsics are camera-to-world).
//! - [`camera`]: pinhole RGB-D cameras (the RLBench/PyRep convention is handled only in
//!   [`Camera::from_pyrep`]), RVT-2's cube views, the paper's look-at views.
//! - [`pointcloud`]: clouds in typed frames ([`World`], [`Cube`]), cropping, the cube
//!   normalisation and zoom as exact [`Similarity`] transforms, farthest point sampling, PLY.
//! - [`Se3Augmentation`]: RVT-2's training-time SE(3) augmentation.
//!
//! It does not render (that is `tvve-render`) and knows nothing of learning or files other than PLY.
//!
//! ```
//! use tvve_geom::{Similarity, SceneBounds, CubeView, WorldPoint};
//! let to_cube = Similarity::place_in_cube(&SceneBounds::RLBENCH);
//! let p = to_cube.apply(WorldPoint::new([0.2, 0.0, 1.1])); // the scene centre -> origin
//! let top = CubeView::Top.camera(224).unwrap();
//! assert_eq!(top.pixel_of(p.xyz.into()), Some((112, 112)));
//! ```
#![warn(missing_docs)]

mod augment;
mod bounds;
pub mod camera;
mod error;
pub mod pointcloud;
mod pose;
mod rng;
pub mod rotation;

pub use augment::{Se3Augmentation, Se3Perturbation};
pub use bounds::SceneBounds;
pub use camera::{
    Camera, CameraCalibration, CubeView, ImagePoint, LookAtParams, Projection, cube_cameras,
    look_at, rlbench_camera_rig,
};
pub use error::GeomError;
pub use pointcloud::{
    Cube, CubePoint, Frame, PlyError, PlyFormat, Point, PointCloud, Similarity, World, WorldPoint,
    bounding_box, farthest_point_sampling, read_ply, read_ply_from, write_ply, write_ply_to,
};
pub use pose::Pose;
pub use rng::SeededRng;
pub use rotation::Quaternion;
