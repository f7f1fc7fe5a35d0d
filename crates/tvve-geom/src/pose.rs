//! Rigid transforms (SE(3)): a rotation and a translation, with the composition and inversion
//! that camera extrinsics, gripper poses and augmentation need.

use nalgebra::{Matrix3, Matrix4, Vector3};

use crate::{GeomError, Quaternion};

/// A rigid transform `p -> R p + t`. As a camera extrinsic it is camera-to-world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The rotation R.
    pub rotation: Quaternion,
    /// The translation t (metres in the world frame).
    pub translation: Vector3<f64>,
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rotation: Quaternion::IDENTITY,
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A pose from a position and an xyzw quaternion, as RLBench stores `gripper_pose`.
    pub fn from_position_xyzw(position: [f64; 3], xyzw: [f64; 4]) -> Result<Self, GeomError> {
        for (name, v) in ["x", "y", "z"].iter().zip(position) {
            GeomError::check_finite(&format!("position {name}"), v)?;
        }
        Ok(Pose {
            rotation: Quaternion::from_xyzw(xyzw)?,
            translation: Vector3::from(position),
        })
    }

    /// A pose from an orthonormal rotation matrix and a translation.
    pub fn from_rotation_matrix(rotation: &Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Pose {
            rotation: Quaternion::from_matrix(rotation),
            translation,
        }
    }

    /// A pose from a homogeneous 4x4 matrix (its upper-left 3x3 must be a rotation).
    pub fn from_matrix4(m: &Matrix4<f64>) -> Result<Self, GeomError> {
        for (i, v) in m.iter().enumerate() {
            GeomError::check_finite(&format!("pose matrix entry {i}"), *v)?;
        }
        let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        Ok(Self::from_rotation_matrix(
            &r,
            Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        ))
    }

    /// The homogeneous 4x4 matrix.
    pub fn to_matrix4(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.rotation.to_matrix());
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// `self * other`: apply `other` first, then `self`.
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * other.rotation,
            translation: self.rotation.rotate(other.translation) + self.translation,
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Pose {
        let inv = self.rotation.inverse();
        Pose {
            rotation: inv,
            translation: -inv.rotate(self.translation),
        }
    }

    /// Transforms a point.
    pub fn transform_point(&self, p: Vector3<f64>) -> Vector3<f64> {
        self.rotation.rotate(p) + self.translation
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn any_pose() -> impl Strategy<Value = Pose> {
        (
            prop::array::uniform4(-1.0f64..1.0).prop_filter("non-degenerate", |v| {
                v.iter().map(|a| a * a).sum::<f64>() > 1e-3
            }),
            prop::array::uniform3(-2.0f64..2.0),
        )
            .prop_map(|(q, t)| Pose::from_position_xyzw(t, q).unwrap())
    }

    proptest! {
        #[test]
        fn inverse_undoes_and_matrix_round_trips(a in any_pose(), b in any_pose(),
                                                 p in prop::array::uniform3(-3.0f64..3.0)) {
            let p = Vector3::from(p);
            let back = a.inverse().transform_point(a.transform_point(p));
            prop_assert!((back - p).norm() < 1e-9);
            let ab = a.compose(&b);
            prop_assert!((ab.transform_point(p) - a.transform_point(b.transform_point(p))).norm() < 1e-9);
            prop_assert!((ab.to_matrix4() - a.to_matrix4() * b.to_matrix4()).norm() < 1e-9);
            let m = Pose::from_matrix4(&a.to_matrix4()).unwrap();
            prop_assert!((m.translation - a.translation).norm() < 1e-12);
            prop_assert!(m.rotation.angle_to(a.rotation) < 1e-7);
        }
    }

    #[test]
    fn rejects_non_finite_matrix() {
        let mut m = Matrix4::identity();
        m[(1, 3)] = f64::INFINITY;
        assert!(Pose::from_matrix4(&m).is_err());
    }
}
