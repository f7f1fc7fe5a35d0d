//! Choosing between the two grasps that differ by a half turn about the approach axis. The jaws
//! are symmetric, so both hold an object the same way, but the Panda's last joint reaches only
//! +-166 degrees: an expert whose grasps turn the hand a long way (a broom swung towards a
//! dustpan, a seat turned on its hinge, a hand turned from a drawer's handle to a block on top of
//! the chest) must pick the half turn that keeps joint 7 inside its range, or the planner's
//! inverse kinematics jumps to another arm configuration mid-motion.

use tvve_geom::{Pose, Quaternion};

use crate::World;
use crate::planner::goal_ik;
use crate::robot::{JOINT_LIMITS, JointVector, solve_ik};

/// A joint moving more than this (radians) between two keyframes means the inverse kinematics
/// left the arm's configuration for another one: the arm sweeps round on the way.
const JUMP: f64 = 1.5;

/// One keyframe of an expert: the tool position, its rotation, and whether the hand may take the
/// other half turn from this keyframe on (the expert says where: the hand empty, in free space;
/// never while it holds something or works close to furniture).
pub(super) type Keyframe = ([f64; 3], Quaternion, bool);

/// The keyframe rotations, each segment of them as given or turned by a half turn about the
/// tool's z axis. The first keyframe and each one marked as a place to turn start a segment.
/// Segment by segment, in order, the choice is the one that lets inverse kinematics, chained
/// from the arm's joints with the planner's settings, solve every pose without a jump to
/// another arm configuration (no joint moving more than [`JUMP`]) and with joint 7 farthest
/// from its limits; where neither solves a segment, it stays as given.
pub(super) fn wrist_friendly(world: &World, keyframes: &[Keyframe]) -> Vec<Quaternion> {
    let half_turn = Quaternion::from_axis_angle(nalgebra::Vector3::z(), std::f64::consts::PI);
    let mut rotations = Vec::with_capacity(keyframes.len());
    let mut q = world.arm.q;
    let mut start = 0;
    while start < keyframes.len() {
        let mut end = start + 1;
        while end < keyframes.len() && !keyframes[end].2 {
            end += 1;
        }
        let given: Vec<Quaternion> = keyframes[start..end].iter().map(|k| k.1).collect();
        let turned: Vec<Quaternion> = given.iter().map(|r| *r * half_turn).collect();
        let (a, b) = (
            chain(world, &q, &keyframes[start..end], &given),
            chain(world, &q, &keyframes[start..end], &turned),
        );
        let better = |a: &Chain, b: &Chain| {
            (b.smooth && !a.smooth) || (b.smooth == a.smooth && b.margin > a.margin)
        };
        let (chosen, end_q) = match (a, b) {
            (Some(a), Some(b)) if better(&a, &b) => (turned, Some(b.end)),
            (None, Some(b)) => (turned, Some(b.end)),
            (Some(a), _) => (given, Some(a.end)),
            (None, None) => (given, None),
        };
        rotations.extend(chosen);
        // Where neither solves, go on from where the arm was: later segments are still judged.
        if let Some(end_q) = end_q {
            q = end_q;
        }
        start = end;
    }
    rotations
}

/// Inverse kinematics chained through some keyframes.
struct Chain {
    /// No joint jumped between keyframes.
    smooth: bool,
    /// The smallest distance of joint 7 from a limit (radians).
    margin: f64,
    /// The joints at the last keyframe.
    end: JointVector,
}

/// Chains inverse kinematics from `q` through `keyframes` with `rotations`; `None` when a pose
/// is out of reach.
fn chain(
    world: &World,
    q: &JointVector,
    keyframes: &[Keyframe],
    rotations: &[Quaternion],
) -> Option<Chain> {
    let (lo, hi) = JOINT_LIMITS[6];
    let mut q = *q;
    let (mut smooth, mut margin) = (true, f64::INFINITY);
    for ((p, _, _), r) in keyframes.iter().zip(rotations) {
        let pose = Pose {
            rotation: *r,
            translation: (*p).into(),
        };
        let next = solve_ik(&world.kinematics, &pose, &q, &goal_ik()).ok()?;
        smooth &= q.iter().zip(&next).all(|(a, b)| (a - b).abs() < JUMP);
        margin = margin.min((next[6] - lo).min(hi - next[6]));
        q = next;
    }
    Some(Chain {
        smooth,
        margin,
        end: q,
    })
}
