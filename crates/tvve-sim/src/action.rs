//! The action of RLBench's `MoveArmThenGripper(EndEffectorPoseViaPlanning, Discrete)`:
//! `[x y z qx qy qz qw gripper_open ignore_collisions]`, validated before anything moves.

use tvve_geom::{Pose, Quaternion, SceneBounds};

use crate::error::InvalidAction;

/// A validated action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Action {
    /// Target tool pose (quaternion normalised, w >= 0).
    pub pose: Pose,
    /// Open (true) or close the gripper after the motion.
    pub gripper_open: bool,
    /// Plan without collision checks.
    pub ignore_collisions: bool,
}

impl Action {
    /// Parses and checks an action vector against the workspace `bounds` (RLBench's planning
    /// mode clips to the workspace with a 1e-7 tolerance; outside is invalid).
    pub fn parse(v: &[f64; 9], bounds: &SceneBounds) -> Result<Action, InvalidAction> {
        if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(InvalidAction::NonFinite { index, value });
        }
        let (lo, hi) = (bounds.min(), bounds.max());
        if (0..3).any(|i| v[i] < lo[i] - 1e-7 || v[i] > hi[i] + 1e-7) {
            return Err(InvalidAction::OutOfBounds {
                x: v[0],
                y: v[1],
                z: v[2],
            });
        }
        let rotation = Quaternion::from_xyzw([v[3], v[4], v[5], v[6]])
            .map_err(|_| InvalidAction::ZeroQuaternion)?;
        Ok(Action {
            pose: Pose {
                rotation,
                translation: nalgebra::Vector3::new(v[0], v[1], v[2]),
            },
            gripper_open: v[7] > 0.5,
            ignore_collisions: v[8] > 0.5,
        })
    }

    /// The action vector.
    pub fn to_vector(&self) -> [f64; 9] {
        let t = self.pose.translation;
        let q = self.pose.rotation.to_xyzw();
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        [
            t.x,
            t.y,
            t.z,
            q[0],
            q[1],
            q[2],
            q[3],
            b(self.gripper_open),
            b(self.ignore_collisions),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_actions_are_typed_errors() {
        let b = SceneBounds::RLBENCH;
        let ok = [0.2, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
        assert!(Action::parse(&ok, &b).is_ok());
        let mut nan = ok;
        nan[4] = f64::NAN;
        assert!(matches!(
            Action::parse(&nan, &b),
            Err(InvalidAction::NonFinite { index: 4, .. })
        ));
        let mut out = ok;
        out[2] = 0.3;
        assert!(matches!(
            Action::parse(&out, &b),
            Err(InvalidAction::OutOfBounds { .. })
        ));
        let mut zero = ok;
        zero[3..7].copy_from_slice(&[0.0; 4]);
        assert_eq!(Action::parse(&zero, &b), Err(InvalidAction::ZeroQuaternion));
        let mut unnormalised = ok;
        unnormalised[3..7].copy_from_slice(&[0.0, 0.0, 0.0, -2.0]);
        let a = Action::parse(&unnormalised, &b).unwrap();
        assert_eq!(
            a.pose.rotation.to_xyzw(),
            [0.0, 0.0, 0.0, 1.0],
            "normalised, w >= 0"
        );
    }
}
