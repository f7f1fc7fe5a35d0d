//! Articulated parts on real joints: a drawer on a prismatic rail, a tap handle or a toilet seat
//! on a revolute hinge. Each is a dynamic rapier body joined to the world by a joint with limits
//! (RLBench's drawers and hinges are joints too), without gravity, and held in place by joint
//! friction (a velocity motor towards rest with a bounded force), so it stays where it is left
//! and moves only when something pushes it harder than that.
//!
//! The gripper moves a part in two ways, both through the physics: the arm's bodies push it by
//! contact, and a closed grasp on the handle joins a kinematic grip body, which follows the tool,
//! to the handle point by a ball joint. The rail or hinge then decides where the part goes; no
//! code projects the tool's motion onto the joint.
//!
//! Parts pass through the fixed furniture they are mounted in (a drawer inside its cabinet, a
//! handle on the tap body) and through each other (the drawers of a chest, 1 mm apart): their
//! colliders, the boards of a drawer's box included ([`World::add_part`]), are in [`PART`] and
//! collide neither with [`FURNITURE`] (fixed objects, the table and the floor) nor with other
//! parts; their joints keep them in place. They collide with the arm and with loose objects.

use rapier3d::prelude::{
    GenericJoint, Group, ImpulseJointHandle, InteractionGroups, InteractionTestMode,
    PrismaticJointBuilder, RevoluteJointBuilder, RigidBodyBuilder, RigidBodyHandle,
    SphericalJointBuilder, Vector,
};
use tvve_geom::{Pose, Quaternion};

use crate::World;
use crate::convert::to_rapier;
use crate::object::ObjectRole;

/// Collision group of fixed furniture (fixed objects, the table, the floor).
pub(crate) const FURNITURE: Group = Group::GROUP_1;
/// Collision group of jointed parts: they collide with everything but furniture and parts.
pub(crate) const PART: Group = Group::GROUP_2;

/// Collision groups of a furniture collider.
pub(crate) fn furniture_groups() -> InteractionGroups {
    InteractionGroups::new(FURNITURE, Group::ALL, InteractionTestMode::And)
}

/// Collision groups of a jointed part's collider.
pub(crate) fn part_groups() -> InteractionGroups {
    InteractionGroups::new(
        PART,
        Group::ALL.difference(FURNITURE).difference(PART),
        InteractionTestMode::And,
    )
}

/// Joint friction of a drawer or a plug: the largest force (N) that holds it still.
const SLIDE_FRICTION: f32 = 20.0;
/// Joint friction of a hinge: the largest torque (N m) that holds it still.
const HINGE_FRICTION: f32 = 2.0;
/// How hard the friction motor brakes towards rest (rapier's motor damping factor).
const BRAKE: f32 = 50.0;

/// The body of a part: dynamic, without gravity (its joint friction holds it), never asleep
/// (a sleeping body ignores its joint motor).
pub(crate) fn part_body(pose: &Pose) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .pose(to_rapier(pose))
        .gravity_scale(0.0)
        .can_sleep(false)
}

/// Joins part `i` (a [`ObjectRole::Sliding`] or [`ObjectRole::Revolute`] object, at its
/// creation pose) to the world's anchor by its rail or hinge, with limits `[0, travel]` and
/// joint friction. The two joint frames coincide at creation (joint coordinate 0), their x axis
/// (rapier's free axis) along the rail or hinge.
pub(crate) fn mount(world: &mut World, i: usize) {
    let origin = world.objects[i].origin;
    let (mut joint, axis, at): (GenericJoint, _, _) = match world.objects[i].spec.role {
        ObjectRole::Sliding { axis, travel, .. } => (
            PrismaticJointBuilder::new(Vector::X)
                .limits([0.0, travel as f32])
                .motor_velocity(0.0, BRAKE)
                .motor_max_force(SLIDE_FRICTION)
                .contacts_enabled(false)
                .build()
                .into(),
            axis,
            origin.translation,
        ),
        ObjectRole::Revolute {
            axis,
            pivot,
            travel,
            ..
        } => (
            RevoluteJointBuilder::new(Vector::X)
                .limits([0.0, travel as f32])
                .motor_velocity(0.0, BRAKE)
                .motor_max_force(HINGE_FRICTION)
                .contacts_enabled(false)
                .build()
                .into(),
            axis,
            nalgebra::Vector3::from(pivot),
        ),
        _ => return,
    };
    // The world frame of the joint: at the pivot (or the part's origin), x along the axis.
    let frame = Pose {
        rotation: x_onto(axis.into()),
        translation: at,
    };
    joint.set_local_frame1(to_rapier(&frame));
    joint.set_local_frame2(to_rapier(&origin.inverse().compose(&frame)));
    let (anchor, body) = (world.anchor, world.objects[i].body);
    world
        .physics
        .impulse_joints
        .insert(anchor, body, joint, true);
}

/// The grip of a closed grasp on a part's handle: a kinematic body at the tool and the ball
/// joint that ties the handle point to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Grip {
    /// The kinematic body that follows the tool.
    pub body: RigidBodyHandle,
    /// The ball joint between it and the part.
    pub joint: ImpulseJointHandle,
}

/// Grasps part `i` at `point` (world): a grip body at the tool, joined to the part at that point.
pub(crate) fn grip(world: &mut World, i: usize, point: nalgebra::Vector3<f64>) -> Grip {
    let tcp = world.tcp();
    let body = world
        .physics
        .bodies
        .insert(RigidBodyBuilder::kinematic_position_based().pose(to_rapier(&tcp)));
    let part_pose = world.object_pose(i);
    let joint = SphericalJointBuilder::new()
        .local_anchor1(vec3(tcp.inverse().transform_point(point)))
        .local_anchor2(vec3(part_pose.inverse().transform_point(point)))
        .contacts_enabled(false);
    let joint = world
        .physics
        .impulse_joints
        .insert(body, world.objects[i].body, joint, true);
    Grip { body, joint }
}

/// Lets go of a grip: the joint and the grip body go. The hand lets go at rest (the environment
/// holds the part one control step after the motion), and the part rests with it: whatever speed
/// it still carries is dropped, so that nothing drags it on.
pub(crate) fn let_go(world: &mut World, grip: Grip, part: usize) {
    world.physics.impulse_joints.remove(grip.joint, true);
    let body = &mut world.physics.bodies[world.objects[part].body];
    if body.is_dynamic() {
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(Vector::ZERO, true);
    }
    let physics = &mut world.physics;
    physics.bodies.remove(
        grip.body,
        &mut physics.islands,
        &mut physics.colliders,
        &mut physics.impulse_joints,
        &mut physics.multibody_joints,
        &mut physics.soft_bodies,
        true,
    );
}

/// The shortest rotation taking the x axis onto the unit vector `a`.
fn x_onto(a: nalgebra::Vector3<f64>) -> Quaternion {
    let x = nalgebra::Vector3::x();
    let cross = x.cross(&a);
    if cross.norm() < 1e-9 {
        let flip = if a.x < 0.0 { std::f64::consts::PI } else { 0.0 };
        return Quaternion::from_axis_angle(nalgebra::Vector3::z(), flip);
    }
    Quaternion::from_axis_angle(cross.normalize(), x.dot(&a).clamp(-1.0, 1.0).acos())
}

fn vec3(v: nalgebra::Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}
