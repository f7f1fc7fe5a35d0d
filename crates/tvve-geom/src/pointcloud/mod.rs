//! Point clouds in typed frames, the world -> cube -> zoomed-cube transforms, farthest point
//! sampling, and PLY input/output.

mod cloud;
mod fps;
mod fps_grid;
#[cfg(test)]
mod fps_reference;
mod frame;
mod ply;
mod transform;

pub use cloud::{PointCloud, bounding_box};
pub use fps::farthest_point_sampling;
pub use frame::{Cube, CubePoint, Frame, Point, World, WorldPoint};
pub use ply::{PlyError, PlyFormat, read_ply, read_ply_from, write_ply, write_ply_to};
pub use transform::Similarity;
