//! The camera renderer of the simulator: triangle [`Mesh`]es placed as [`DrawItem`]s with
//! procedural [`Material`]s, rasterised by a [`Rasteriser`] into RGB, depth (exactly what
//! [`tvve_geom::Camera::depth_to_points`] back-projects) and an object mask ([`RgbdImage`]).

mod material;
mod mesh;
mod rasterise;

pub use material::{Lighting, Material, Texture};
pub use mesh::{DrawItem, Mesh};
pub use rasterise::{RasterError, Rasteriser, RgbdImage};
