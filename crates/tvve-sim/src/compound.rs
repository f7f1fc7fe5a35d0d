//! Compound objects: a cup, a broom or a bulb built from several primitives that move as one
//! rigid body. Each part is its own [`WorldObject`](crate::WorldObject) (rendered, masked and
//! collided with its own shape) whose pose follows the owner's body.

use rapier3d::prelude::ColliderBuilder;
use tvve_geom::Pose;

use crate::convert::to_rapier;
use crate::object::{ObjectShape, ObjectSpec};
use crate::world::{World, WorldObject};

impl World {
    /// Adds a part to object `owner`, rigidly fixed to it (one more collider on the owner's
    /// rapier body). `spec.pose` is the part's pose in the owner's frame (a part of a part is
    /// placed relative to that part); grasping a part grasps the whole object. Returns its index.
    pub fn add_part(&mut self, owner: usize, spec: ObjectSpec) -> usize {
        let (owner, base) = self.objects[owner]
            .part_of
            .unwrap_or((owner, Pose::IDENTITY));
        let rel = base.compose(&spec.pose);
        let body = self.objects[owner].body;
        let shape = match spec.shape {
            ObjectShape::Cuboid { half } => {
                ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32)
            }
            ObjectShape::Sphere { radius } => ColliderBuilder::ball(radius as f32),
        };
        let collider = self.physics.colliders.insert_with_parent(
            shape.density(500.0).friction(0.9).position(to_rapier(&rel)),
            body,
            &mut self.physics.bodies,
        );
        let origin = self.object_pose(owner).compose(&rel);
        let mask_id = 10 + self.objects.len() as u32;
        self.objects.push(WorldObject {
            spec,
            body,
            collider: Some(collider),
            mask_id,
            origin,
            part_of: Some((owner, rel)),
        });
        self.objects.len() - 1
    }
}
