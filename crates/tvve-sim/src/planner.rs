//! Motion for one action, as RLBench's `EndEffectorPoseViaPlanning`: a straight Cartesian path
//! first, then a joint-space path to the IK solution, then (when checking collisions) a detour via
//! a raised waypoint. With `ignore_collisions` = 0 every configuration along the path is checked
//! against the scene, the held object included; the result is one joint configuration per
//! control step.

use nalgebra::Vector3;
use rapier3d::prelude::{Capsule, ColliderHandle, Cuboid, Shape, Vector};
use tvve_geom::Pose;

use crate::arm_shape::{ArmPart, arm_parts};
use crate::convert::to_rapier;
use crate::error::InvalidAction;
use crate::object::ObjectShape;
use crate::robot::{IkOptions, JointVector, solve_ik};
use crate::world::World;

/// Tool travel per control step (0.05 s): 0.5 m/s.
const MAX_STEP_M: f64 = 0.025;
/// Tool rotation per control step.
const MAX_STEP_RAD: f64 = 0.15;
/// Joint travel per control step.
const MAX_STEP_JOINT: f64 = 0.1;
/// Heights of the detour above the higher end of the motion, tried in turn.
const DETOUR_LIFTS: [f64; 3] = [0.15, 0.3, 0.45];
/// No detour goes above this height (the top of RLBench's workspace).
const MAX_DETOUR_Z: f64 = 1.55;

/// The inverse kinematics settings of a motion's goal. Restarts cost time only when a solve
/// fails; near the edge of the workspace they matter.
pub(crate) fn goal_ik() -> IkOptions {
    IkOptions {
        restarts: 48,
        max_iterations: 400,
        ..IkOptions::default()
    }
}

/// Plans the motion to `target`; `finger` is the opening during the motion.
pub fn plan_motion(
    world: &World,
    target: &Pose,
    ignore_collisions: bool,
) -> Result<Vec<JointVector>, InvalidAction> {
    let start = world.arm.q;
    let goal = solve_ik(&world.kinematics, target, &start, &goal_ik())
        .map_err(|e| InvalidAction::Unreachable(e.to_string()))?;
    let free =
        |path: &[JointVector]| ignore_collisions || path.iter().all(|q| !in_collision(world, q));
    if let Some(path) = cartesian_path(world, &start, target)
        && free(&path)
    {
        return Ok(path);
    }
    let direct = joint_path(&start, &goal);
    if free(&direct) {
        return Ok(direct);
    }
    // Detour: straight up, across, straight down, at increasing heights.
    let from = world.kinematics.tcp(&start);
    for lift in DETOUR_LIFTS {
        let z = (from.translation.z.max(target.translation.z) + lift).min(MAX_DETOUR_Z);
        let up = Pose {
            rotation: from.rotation,
            translation: Vector3::new(from.translation.x, from.translation.y, z),
        };
        let over = Pose {
            rotation: target.rotation,
            translation: Vector3::new(target.translation.x, target.translation.y, z),
        };
        if let Some(path) = segments(world, &start, &[up, over, *target], &goal_ik())
            && free(&path)
        {
            return Ok(path);
        }
    }
    Err(InvalidAction::PathInCollision(format!(
        "from ({:.3}, {:.3}, {:.3}) to ({:.3}, {:.3}, {:.3})",
        from.translation.x,
        from.translation.y,
        from.translation.z,
        target.translation.x,
        target.translation.y,
        target.translation.z
    )))
}

/// A path through tool poses in turn: each leg straight when it can be, else in joint space.
fn segments(
    world: &World,
    start: &JointVector,
    poses: &[Pose],
    ik: &IkOptions,
) -> Option<Vec<JointVector>> {
    let mut q = *start;
    let mut path = Vec::new();
    for p in poses {
        let leg = match cartesian_path(world, &q, p) {
            Some(leg) => leg,
            None => joint_path(&q, &solve_ik(&world.kinematics, p, &q, ik).ok()?),
        };
        q = *leg.last()?;
        path.extend(leg);
    }
    Some(path)
}

/// The tool moving on a straight line (position lerp, rotation slerp), IK at each step from the
/// previous one; `None` when a step is unreachable or the joints jump.
fn cartesian_path(world: &World, start: &JointVector, target: &Pose) -> Option<Vec<JointVector>> {
    let from = world.kinematics.tcp(start);
    let dist = (target.translation - from.translation).norm();
    let angle = from.rotation.angle_to(target.rotation);
    let steps = ((dist / MAX_STEP_M).max(angle / MAX_STEP_RAD).ceil() as usize).max(1);
    let ik = IkOptions {
        restarts: 0,
        ..IkOptions::default()
    };
    let mut q = *start;
    let mut path = Vec::with_capacity(steps);
    for k in 1..=steps {
        let a = k as f64 / steps as f64;
        let pose = Pose {
            rotation: slerp(from.rotation, target.rotation, a),
            translation: from.translation + (target.translation - from.translation) * a,
        };
        let next = solve_ik(&world.kinematics, &pose, &q, &ik).ok()?;
        if next
            .iter()
            .zip(&q)
            .any(|(a, b)| (a - b).abs() > 3.0 * MAX_STEP_JOINT)
        {
            return None;
        }
        q = next;
        path.push(q);
    }
    Some(path)
}

/// Linear interpolation in joint space, at most [`MAX_STEP_JOINT`] per joint and step.
fn joint_path(from: &JointVector, to: &JointVector) -> Vec<JointVector> {
    let max = from
        .iter()
        .zip(to)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let steps = ((max / MAX_STEP_JOINT).ceil() as usize).max(1);
    (1..=steps)
        .map(|k| {
            let a = k as f64 / steps as f64;
            std::array::from_fn(|j| from[j] + a * (to[j] - from[j]))
        })
        .collect()
}

fn slerp(a: tvve_geom::Quaternion, b: tvve_geom::Quaternion, t: f64) -> tvve_geom::Quaternion {
    let (qa, qb) = (a.to_xyzw(), b.to_xyzw());
    let mut dot: f64 = qa.iter().zip(&qb).map(|(x, y)| x * y).sum();
    let qb = if dot < 0.0 {
        dot = -dot;
        qb.map(|v| -v)
    } else {
        qb
    };
    let mixed: [f64; 4] = if dot > 0.9995 {
        std::array::from_fn(|i| qa[i] + t * (qb[i] - qa[i]))
    } else {
        let theta = dot.acos();
        let (sa, sb) = (
            ((1.0 - t) * theta).sin() / theta.sin(),
            (t * theta).sin() / theta.sin(),
        );
        std::array::from_fn(|i| sa * qa[i] + sb * qb[i])
    };
    tvve_geom::Quaternion::from_xyzw(mixed).unwrap_or(b)
}

/// Whether the arm at `q` (or the object it holds) intersects anything in the scene.
pub fn in_collision(world: &World, q: &JointVector) -> bool {
    let held = world.arm.held.map(|(i, _)| i);
    // Every collider of the held object's body (a compound object has several).
    let held_body = held.map(|i| world.objects[i].body);
    let not_held = |h: ColliderHandle| {
        held_body.is_none() || world.physics.colliders.get(h).and_then(|c| c.parent()) != held_body
    };
    let query = world.physics.query_pipeline();
    let parts = arm_parts(&world.kinematics, q, world.arm.finger);
    let hits = |pose: &Pose, shape: &dyn Shape, skip_table: bool| {
        query
            .intersect_shape(to_rapier(pose), shape)
            .any(|(h, _): (ColliderHandle, _)| {
                not_held(h)
                    && !(skip_table && h == world.table)
                    && !world.arm_bodies.iter().any(|(_, c)| *c == h)
            })
    };
    for (k, part) in parts.iter().enumerate() {
        let hit = match *part {
            ArmPart::Capsule {
                pose,
                half_height,
                radius,
            } => hits(
                &pose,
                &Capsule::new_z(half_height as f32, radius as f32),
                k == 0,
            ),
            ArmPart::Cuboid { pose, half } => hits(
                &pose,
                &Cuboid::new(Vector::new(half[0] as f32, half[1] as f32, half[2] as f32)),
                false,
            ),
        };
        if hit {
            return true;
        }
    }
    let Some((owner, rel)) = world.arm.held else {
        return false;
    };
    // The held object and its parts, carried by the tool at `q`.
    let carried = world.kinematics.tcp(q).compose(&rel);
    for (i, o) in world.objects.iter().enumerate() {
        let part = match o.part_of {
            Some((of, part)) if of == owner => part,
            None if i == owner => Pose::IDENTITY,
            _ => continue,
        };
        let pose = carried.compose(&part);
        let hit = match o.spec.shape {
            ObjectShape::Cuboid { half } => hits(
                &pose,
                &Cuboid::new(Vector::new(half[0] as f32, half[1] as f32, half[2] as f32)),
                false,
            ),
            ObjectShape::Sphere { radius } => {
                hits(&pose, &rapier3d::prelude::Ball::new(radius as f32), false)
            }
        };
        if hit {
            return true;
        }
    }
    false
}
