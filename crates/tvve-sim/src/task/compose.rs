//! Helpers of the tasks that build objects from several primitives and push them around:
//!
//! - [`weld`]: an object made of several primitives (a ring of four bars, a mug with a handle
//!   loop, a drawer's box of boards), each its own world object, held together by fixed joints.
//!   An object is one primitive (its shape drives physics, collision checks and rendering alike),
//!   so this is how a task builds a shape with a hole or a cavity without a new shape kind. The
//!   attach-on-close grasp makes the held part kinematic and the joints carry the rest. The
//!   planner knows only the held part: it takes the others for obstacles where they were, so the
//!   experts carry a welded object with collision checks off.

use rapier3d::prelude::{FixedJointBuilder, RigidBodyActivation, RigidBodyType};
use tvve_geom::{Pose, Quaternion};

use crate::World;
use crate::articulation::part_groups;
use crate::convert::to_rapier;
use crate::object::ObjectRole;

/// Joins object `child` rigidly to object `root` at their current relative pose, with contacts
/// between the two off (they may touch). A fixed child becomes dynamic; the child never sleeps,
/// so it follows a root that only moves when grasped (a drawer).
pub(super) fn weld(world: &mut World, root: usize, child: usize) {
    let (a, b) = (world.objects[root].body, world.objects[child].body);
    let rel = world
        .object_pose(root)
        .inverse()
        .compose(&world.object_pose(child));
    let body = &mut world.physics.bodies[b];
    if body.is_fixed() {
        body.set_body_type(RigidBodyType::Dynamic, true);
    }
    *body.activation_mut() = RigidBodyActivation::cannot_sleep();
    // A part of a drawer or hinge moves with it, through the furniture it is mounted in.
    let jointed = matches!(
        world.objects[root].spec.role,
        ObjectRole::Sliding { .. } | ObjectRole::Revolute { .. }
    );
    if let (true, Some(c)) = (jointed, world.objects[child].collider) {
        world.physics.colliders[c].set_collision_groups(part_groups());
    }
    let identity = Pose {
        rotation: Quaternion::IDENTITY,
        translation: nalgebra::Vector3::zeros(),
    };
    let joint = FixedJointBuilder::new()
        .local_frame1(to_rapier(&rel))
        .local_frame2(to_rapier(&identity))
        .contacts_enabled(false);
    world.physics.impulse_joints.insert(a, b, joint, true);
}

/// The yaw of a rotation about world z.
pub(super) fn yaw_of(rotation: &Quaternion) -> f64 {
    let r = rotation.to_matrix();
    r[(1, 0)].atan2(r[(0, 0)])
}

/// `a` wrapped into (-pi, pi].
pub(super) fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = a.rem_euclid(t);
    if w > std::f64::consts::PI { w - t } else { w }
}
