//! Task objects: their shape (one primitive, used for physics, collision checks and rendering),
//! colour, and role (graspable, static, or a sensor-like target that nothing collides with).

use tvve_geom::Pose;

use crate::raster::{Material, Mesh};

/// The primitive an object is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectShape {
    /// Box with half sides (metres).
    Cuboid {
        /// Half extents along the object's x, y, z.
        half: [f64; 3],
    },
    /// Sphere.
    Sphere {
        /// Radius (metres).
        radius: f64,
    },
}

impl ObjectShape {
    /// The render mesh.
    pub fn mesh(&self) -> Mesh {
        match *self {
            ObjectShape::Cuboid { half } => Mesh::cuboid(half.map(|h| h as f32)),
            ObjectShape::Sphere { radius } => Mesh::sphere(radius as f32, 10, 16),
        }
    }

    /// Half height along world z when upright (to place it on the table).
    pub fn half_height(&self) -> f64 {
        match *self {
            ObjectShape::Cuboid { half } => half[2],
            ObjectShape::Sphere { radius } => radius,
        }
    }
}

/// How an object takes part in the simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectRole {
    /// Moved by physics and graspable.
    Graspable,
    /// Fixed furniture the arm must not hit.
    Fixed,
    /// A visual marker (like RLBench's target spheres): rendered, not collidable.
    Marker,
    /// A push button: rendered, not collidable; pressed when the tool centre comes within
    /// 1 cm of its top face, inside its footprint (the world logs the order of presses).
    Button,
    /// A part on a revolute joint (a tap handle, a seat): it turns about the world `axis` through
    /// the world point `pivot`, between 0 and `travel` radians (counter-clockwise about the axis)
    /// from where it was created, when pushed or pulled by its grasp point `grip` (object frame).
    /// A real rapier joint with limits and friction ([`crate::World::add`]).
    Revolute {
        /// Rotation axis, world frame, unit length.
        axis: [f64; 3],
        /// A point on the axis, world frame.
        pivot: [f64; 3],
        /// Maximum rotation, radians.
        travel: f64,
        /// The grasp point in the object's frame.
        grip: [f64; 3],
    },
    /// A part on a prismatic joint (a drawer, a plug): it slides along `axis` (world, unit)
    /// between 0 and `travel` metres from where it was created, when pushed, or pulled by its
    /// handle. A real rapier joint with limits and friction ([`crate::World::add`]).
    Sliding {
        /// Direction of opening, world frame, unit length.
        axis: [f64; 3],
        /// Maximum opening, metres.
        travel: f64,
        /// The handle's centre in the object's frame (where the gripper grasps it).
        handle: [f64; 3],
    },
}

/// Everything needed to create an object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSpec {
    /// Name (tasks find objects by it).
    pub name: String,
    /// Shape.
    pub shape: ObjectShape,
    /// Appearance.
    pub material: Material,
    /// Initial world pose.
    pub pose: Pose,
    /// Role.
    pub role: ObjectRole,
}
