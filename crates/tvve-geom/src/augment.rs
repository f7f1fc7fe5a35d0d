//! RVT-2's SE(3) augmentation (`apply_se3_aug_con`): a random translation of up to +-12.5 % of the
//! bounds' extent and a random yaw of up to +-45 degrees about the gripper position, applied to
//! the cloud and to the target action alike, so the action keeps its pose relative to the scene.

use nalgebra::Vector3;

use crate::{Pose, Quaternion, SceneBounds, SeededRng, World, pointcloud::PointCloud};

/// Ranges of the augmentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3Augmentation {
    /// Max translation per axis as a fraction of the bounds' extent (RVT-2: 0.125).
    pub translation_fraction: f64,
    /// Max yaw about world z in degrees (RVT-2: 45).
    pub max_yaw_deg: f64,
}

impl Default for Se3Augmentation {
    fn default() -> Self {
        Se3Augmentation {
            translation_fraction: 0.125,
            max_yaw_deg: 45.0,
        }
    }
}

/// One sampled augmentation: `p' = Rz(yaw) (p - pivot) + pivot + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3Perturbation {
    /// Rotation about world z, radians.
    pub yaw: f64,
    /// The rotation pivot: the target gripper position.
    pub pivot: Vector3<f64>,
    /// World translation, metres, already clamped so the action stays in bounds.
    pub translation: Vector3<f64>,
}

impl Se3Augmentation {
    /// Samples a perturbation for an action at `action.translation`. The translation is clamped so
    /// that the moved action position stays inside `bounds` (RVT-2 resamples until it does).
    pub fn sample(
        &self,
        action: &Pose,
        bounds: &SceneBounds,
        rng: &mut SeededRng,
    ) -> Se3Perturbation {
        let extent = bounds.extent();
        let a = action.translation;
        let (lo, hi) = (bounds.min(), bounds.max());
        let translation = Vector3::from_fn(|i, _| {
            let limit = self.translation_fraction * extent[i];
            let t = rng.uniform(-limit, limit);
            t.clamp(lo[i] - a[i], hi[i] - a[i])
                .clamp(-limit.max(0.0), limit.max(0.0))
        });
        let max_yaw = self.max_yaw_deg.to_radians();
        Se3Perturbation {
            yaw: rng.uniform(-max_yaw, max_yaw),
            pivot: a,
            translation,
        }
    }
}

impl Se3Perturbation {
    /// The perturbation as a rigid transform of the world.
    pub fn as_pose(&self) -> Pose {
        let rotation = Quaternion::from_axis_angle(Vector3::z(), self.yaw);
        let translation = self.pivot + self.translation - rotation.rotate(self.pivot);
        Pose {
            rotation,
            translation,
        }
    }

    /// Applies it to a cloud and to the target action, consistently.
    pub fn apply(&self, cloud: &PointCloud<World>, action: &Pose) -> (PointCloud<World>, Pose) {
        let t = self.as_pose();
        let m = t.rotation.to_matrix().cast::<f32>();
        let tr = t.translation.cast::<f32>();
        let mut out = cloud.clone();
        for p in out.xyz_mut() {
            let v = m * Vector3::from(*p) + tr;
            *p = [v.x, v.y, v.z];
        }
        (out, t.compose(action))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_stays_in_bounds_and_keeps_its_relation_to_the_cloud() {
        let bounds = SceneBounds::RLBENCH;
        let aug = Se3Augmentation::default();
        let mut rng = SeededRng::new(5);
        // An action at the edge of the bounds: clamping must keep it inside.
        let action = Pose::from_position_xyzw([0.69, -0.49, 0.61], [0.0, 1.0, 0.0, 0.0]).unwrap();
        let cloud = PointCloud::<World>::new(
            vec![[0.1, 0.2, 0.8], [0.6, -0.4, 0.7], [0.69, -0.49, 0.61]],
            vec![[0.0; 3]; 3],
        )
        .unwrap();
        for _ in 0..200 {
            let pert = aug.sample(&action, &bounds, &mut rng);
            assert!(pert.yaw.abs() <= 45f64.to_radians());
            for i in 0..3 {
                assert!(pert.translation[i].abs() <= 0.125 + 1e-12);
            }
            let (moved, new_action) = pert.apply(&cloud, &action);
            assert!(bounds.contains(new_action.translation.into()));
            // Every point keeps its coordinates in the gripper frame.
            for (p, q) in cloud.xyz().iter().zip(moved.xyz()) {
                let before = action.inverse().transform_point(Vector3::from(*p).cast());
                let after = new_action
                    .inverse()
                    .transform_point(Vector3::from(*q).cast());
                assert!((before - after).norm() < 1e-5, "{before} vs {after}");
            }
        }
    }

    #[test]
    fn same_seed_same_perturbation() {
        let a = Pose::IDENTITY;
        let b = SceneBounds::new([-1.0; 3], [1.0; 3]).unwrap();
        let s = Se3Augmentation::default();
        let p1 = s.sample(&a, &b, &mut SeededRng::new(9));
        let p2 = s.sample(&a, &b, &mut SeededRng::new(9));
        assert_eq!(p1, p2);
    }
}
