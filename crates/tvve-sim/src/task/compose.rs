//! Helpers of the tasks that build objects from several primitives and push them around:
//!
//! - [`weld`]: an object made of several primitives (a ring of four bars, a mug with a handle
//!   loop, a drawer's box of boards), each its own world object, held together by fixed joints.
//!   An object is one primitive (its shape drives physics, collision checks and rendering alike),
//!   so this is how a task builds a shape with a hole or a cavity without a new shape kind. The
//!   attach-on-close grasp makes the held part kinematic and the joints carry the rest. The
//!   planner knows only the held part: it takes the others for obstacles where they were, so the
//!   experts carry a welded object with collision checks off.
//! - [`contact_physics`]: the world settings for an arm that touches what it handles.

use rapier3d::prelude::{FixedJointBuilder, RigidBodyActivation, RigidBodyType};
use tvve_geom::{Pose, Quaternion};

use crate::World;
use crate::convert::to_rapier;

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

/// Rapier's predictive contacts reach this far (its default is 2 cm).
const PREDICTION: f32 = 0.005;

/// Settings for tasks whose arm and held objects touch other objects (each fixes a failure of
/// the experts seen with arm contacts on):
/// - kinematic bodies move evenly over a control step ([`World::smooth_kinematics`]), so a held
///   stick pushes a cube instead of kicking it;
/// - predictive contacts reach only 5 mm: with rapier's default 2 cm, open fingers coming down
///   1.5 cm beside a mug shove it before they touch;
/// - contact pairs are recomputed every step: rapier reuses a pair's contacts until the two
///   bodies have moved 5 cm apart, so fingers that opened 1.5 cm still "touch" the mug they let
///   go of and drag it up with them.
pub(super) fn contact_physics(world: &mut World) {
    world.smooth_kinematics = true;
    let p = &mut world.physics.integration_parameters;
    p.normalized_prediction_distance = PREDICTION;
    p.contact_recycling = false;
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
