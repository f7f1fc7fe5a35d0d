//! Compound objects: a cup, a broom, a ring of four bars, a mug with a handle loop or a drawer's
//! box of boards, built from several primitives that move as one rigid body. An object is one
//! primitive (its shape drives physics, collision checks and rendering alike), so this is how a
//! task builds a shape with a hole or a cavity without a new shape kind. Each part is its own
//! [`WorldObject`](crate::WorldObject) (rendered, masked and collided with its own shape) and one
//! more collider on the owner's rapier body, so its pose follows the owner's, whether the owner
//! is loose, carried by the tool, or slides or turns on a joint ([`crate::articulation`]). The
//! planner ([`crate::in_collision`]) checks every part: those of the held object where the tool
//! carries them, all others where they are.

use rapier3d::prelude::ColliderBuilder;
use tvve_geom::Pose;

use crate::articulation;
use crate::convert::to_rapier;
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::world::{World, WorldObject};

impl World {
    /// Adds a part to object `owner`, rigidly fixed to it (one more collider on the owner's
    /// rapier body). `spec.pose` is the part's pose in the owner's frame (a part of a part is
    /// placed relative to that part); grasping a part grasps the whole object. The part collides
    /// as its owner does (a part of a drawer or hinge passes through the furniture it is mounted
    /// in, as the owner does); its own role says only whether the fingers close on it
    /// ([`ObjectRole::Graspable`]) or not (e.g. [`ObjectRole::Fixed`] for a drawer's boards).
    /// Returns its index.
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
        let shape = match self.objects[owner].spec.role {
            ObjectRole::Fixed => shape.collision_groups(articulation::furniture_groups()),
            ObjectRole::Sliding { .. } | ObjectRole::Revolute { .. } => {
                shape.collision_groups(articulation::part_groups())
            }
            _ => shape,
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

    /// [`World::add_part`] with `spec.pose` given in the world (at the owner's current pose):
    /// for a task that lays out an object's parts in world coordinates.
    pub fn add_part_at(&mut self, owner: usize, mut spec: ObjectSpec) -> usize {
        spec.pose = self.object_pose(owner).inverse().compose(&spec.pose);
        self.add_part(owner, spec)
    }
}
