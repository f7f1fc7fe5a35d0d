//! How kinematic bodies reach their pose for a control step. Rapier moves a kinematic body to
//! its next pose within one physics step, so a body given the control step's whole motion at
//! once moves SUBSTEPS times faster than the tool, for one substep, and kicks what it touches.
//! With [`World::smooth_kinematics`] the motion is split evenly over the substeps instead.

use rapier3d::prelude::RigidBodyHandle;
use tvve_geom::{Pose, Quaternion};

use crate::convert::{from_rapier, to_rapier};
use crate::world::{SUBSTEPS, World};

/// Advances physics by one control step, moving each kinematic body in `targets` to its pose:
/// all at once in the first substep, or evenly over the substeps when the world asks for it.
pub(crate) fn step_to(world: &mut World, targets: &[(RigidBodyHandle, Pose)]) {
    let smooth = world.smooth_kinematics;
    let starts: Vec<Pose> = targets
        .iter()
        .map(|(b, _)| from_rapier(world.physics.bodies[*b].position()))
        .collect();
    for s in 1..=SUBSTEPS {
        if s == 1 || smooth {
            for ((body, to), from) in targets.iter().zip(&starts) {
                let pose = if smooth && s < SUBSTEPS {
                    between(from, to, s as f64 / SUBSTEPS as f64)
                } else {
                    *to
                };
                world.physics.bodies[*body].set_next_kinematic_position(to_rapier(&pose));
            }
        }
        world.physics.step();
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
