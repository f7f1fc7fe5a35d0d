//! How kinematic bodies reach their pose for a control step. Rapier moves a kinematic body to
//! its next pose within one physics step, so a body given the control step's whole motion at
//! once moves as many times faster than the tool as there are substeps, for one substep, and kicks
//! With [`World::smooth_kinematics`](crate::World::smooth_kinematics) the motion is split
//! evenly over the substeps instead.

use rapier3d::prelude::{PhysicsWorld, RigidBodyHandle};
use tvve_geom::{Pose, Quaternion};

use crate::convert::{from_rapier, to_rapier};

/// Advances physics by one control step of `substeps` physics steps, moving each kinematic body
/// in `targets` to its pose: all at once in the first substep, or evenly over the substeps when
/// `smooth`.
pub(crate) fn step_to(
    physics: &mut PhysicsWorld,
    targets: &[(RigidBodyHandle, Pose)],
    substeps: usize,
    smooth: bool,
) {
    let starts: Vec<Pose> = targets
        .iter()
        .map(|(b, _)| from_rapier(physics.bodies[*b].position()))
        .collect();
    for s in 1..=substeps {
        if s == 1 || smooth {
            for ((body, to), from) in targets.iter().zip(&starts) {
                let pose = if smooth && s < substeps {
                    between(from, to, s as f64 / substeps as f64)
                } else {
                    *to
                };
                physics.bodies[*body].set_next_kinematic_position(to_rapier(&pose));
            }
        }
        physics.step();
    }
}

/// The pose a fraction `t` of the way from `a` to `b` (linear in position, slerp in rotation).
fn between(a: &Pose, b: &Pose, t: f64) -> Pose {
    let unit = |q: &Quaternion| {
        let [x, y, z, w] = q.to_xyzw();
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
    };
    let (qa, qb) = (unit(&a.rotation), unit(&b.rotation));
    let r = qa.try_slerp(&qb, t, 1e-9).unwrap_or(qb);
    Pose {
        rotation: Quaternion::from_xyzw([r.i, r.j, r.k, r.w]).unwrap_or(b.rotation),
        translation: a.translation + (b.translation - a.translation) * t,
    }
}
