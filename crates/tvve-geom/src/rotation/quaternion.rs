//! Unit quaternions in the xyzw order that RLBench, RVT-2 and scipy use on disk, kept canonical
//! (w >= 0) so that q and -q, which are the same rotation, always compare and serialise alike.

use nalgebra::{Matrix3, Vector3};

use crate::GeomError;

/// A unit quaternion, components in xyzw order, canonical with `w >= 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl Quaternion {
    /// The identity rotation.
    pub const IDENTITY: Quaternion = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// Normalises `xyzw` and flips its sign so that `w >= 0`.
    ///
    /// Errors on non-finite components or a norm below 1e-12 (no rotation can be read from it).
    pub fn from_xyzw(xyzw: [f64; 4]) -> Result<Self, GeomError> {
        for (name, v) in ["qx", "qy", "qz", "qw"].iter().zip(xyzw) {
            GeomError::check_finite(&format!("quaternion {name}"), v)?;
        }
        let norm = xyzw.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm < 1e-12 {
            return Err(GeomError::ZeroQuaternion { xyzw });
        }
        let sign = if xyzw[3] < 0.0 { -1.0 } else { 1.0 };
        let s = sign / norm;
        Ok(Quaternion {
            x: xyzw[0] * s,
            y: xyzw[1] * s,
            z: xyzw[2] * s,
            w: xyzw[3] * s,
        })
    }

    /// The components in xyzw order.
    pub fn to_xyzw(self) -> [f64; 4] {
        [self.x, self.y, self.z, self.w]
    }

    /// Rotation by `angle` radians about `axis` (normalised here; a zero axis gives the identity).
    pub fn from_axis_angle(axis: Vector3<f64>, angle: f64) -> Self {
        let n = axis.norm();
        if n < 1e-15 || !angle.is_finite() {
            return Self::IDENTITY;
        }
        let (s, c) = (angle / 2.0).sin_cos();
        let a = axis / n * s;
        Self::canonical(a.x, a.y, a.z, c)
    }

    /// The rotation matrix (maps vectors of the rotated frame into the reference frame).
    pub fn to_matrix(self) -> Matrix3<f64> {
        let Quaternion { x, y, z, w } = self;
        Matrix3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        )
    }

    /// The quaternion of a rotation matrix (Shepperd's method: pivot on the largest of the trace
    /// and the diagonal, which keeps it stable near 180 degrees). `m` is assumed orthonormal.
    pub fn from_matrix(m: &Matrix3<f64>) -> Self {
        let trace = m[(0, 0)] + m[(1, 1)] + m[(2, 2)];
        let (x, y, z, w) = if trace > m[(0, 0)].max(m[(1, 1)]).max(m[(2, 2)]) {
            let s = 2.0 * (1.0 + trace).sqrt();
            (
                (m[(2, 1)] - m[(1, 2)]) / s,
                (m[(0, 2)] - m[(2, 0)]) / s,
                (m[(1, 0)] - m[(0, 1)]) / s,
                s / 4.0,
            )
        } else if m[(0, 0)] >= m[(1, 1)] && m[(0, 0)] >= m[(2, 2)] {
            let s = 2.0 * (1.0 + m[(0, 0)] - m[(1, 1)] - m[(2, 2)]).sqrt();
            (
                s / 4.0,
                (m[(0, 1)] + m[(1, 0)]) / s,
                (m[(0, 2)] + m[(2, 0)]) / s,
                (m[(2, 1)] - m[(1, 2)]) / s,
            )
        } else if m[(1, 1)] >= m[(2, 2)] {
            let s = 2.0 * (1.0 + m[(1, 1)] - m[(0, 0)] - m[(2, 2)]).sqrt();
            (
                (m[(0, 1)] + m[(1, 0)]) / s,
                s / 4.0,
                (m[(1, 2)] + m[(2, 1)]) / s,
                (m[(0, 2)] - m[(2, 0)]) / s,
            )
        } else {
            let s = 2.0 * (1.0 + m[(2, 2)] - m[(0, 0)] - m[(1, 1)]).sqrt();
            (
                (m[(0, 2)] + m[(2, 0)]) / s,
                (m[(1, 2)] + m[(2, 1)]) / s,
                s / 4.0,
                (m[(1, 0)] - m[(0, 1)]) / s,
            )
        };
        Self::canonical(x, y, z, w)
    }

    /// The inverse rotation.
    pub fn inverse(self) -> Quaternion {
        Self::canonical(-self.x, -self.y, -self.z, self.w)
    }

    /// Rotates a vector.
    pub fn rotate(self, v: Vector3<f64>) -> Vector3<f64> {
        self.to_matrix() * v
    }

    /// The angle in radians of the rotation that takes `self` to `other` (0..=pi).
    pub fn angle_to(self, other: Quaternion) -> f64 {
        // atan2 of the relative rotation's vector and scalar parts: exact near 0, unlike acos.
        let d = self.inverse() * other;
        2.0 * (d.x * d.x + d.y * d.y + d.z * d.z).sqrt().atan2(d.w.abs())
    }

    /// Renormalises (products accumulate rounding) and makes `w >= 0`.
    fn canonical(x: f64, y: f64, z: f64, w: f64) -> Quaternion {
        let n = (x * x + y * y + z * z + w * w).sqrt();
        let s = if w < 0.0 { -1.0 / n } else { 1.0 / n };
        Quaternion {
            x: x * s,
            y: y * s,
            z: z * s,
            w: w * s,
        }
    }
}

impl std::ops::Mul for Quaternion {
    type Output = Quaternion;

    /// The Hamilton product `self * other`: first `other`, then `self`.
    fn mul(self, b: Quaternion) -> Quaternion {
        let a = self;
        Self::canonical(
            a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
            a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn any_quaternion() -> impl Strategy<Value = Quaternion> {
        prop::array::uniform4(-1.0f64..1.0)
            .prop_filter("non-degenerate", |v| {
                v.iter().map(|a| a * a).sum::<f64>() > 1e-3
            })
            .prop_map(|v| Quaternion::from_xyzw(v).unwrap())
    }

    #[test]
    fn normalises_and_makes_w_non_negative() {
        let q = Quaternion::from_xyzw([0.0, 0.0, 0.0, -2.0]).unwrap();
        assert_eq!(q.to_xyzw(), [0.0, 0.0, 0.0, 1.0]);
        let q = Quaternion::from_xyzw([1.0, 2.0, 3.0, -4.0]).unwrap();
        let n = 30f64.sqrt();
        let expected = [-1.0 / n, -2.0 / n, -3.0 / n, 4.0 / n];
        for (a, b) in q.to_xyzw().iter().zip(expected) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn rejects_zero_and_non_finite() {
        assert!(matches!(
            Quaternion::from_xyzw([0.0; 4]),
            Err(GeomError::ZeroQuaternion { .. })
        ));
        let err = Quaternion::from_xyzw([0.0, f64::NAN, 0.0, 1.0]).unwrap_err();
        assert!(err.to_string().contains("qy"), "{err}");
    }

    #[test]
    fn quarter_turn_about_z_maps_x_to_y() {
        let q = Quaternion::from_axis_angle(Vector3::z(), std::f64::consts::FRAC_PI_2);
        let v = q.rotate(Vector3::x());
        assert!((v - Vector3::y()).norm() < 1e-12);
    }

    proptest! {
        #[test]
        fn matrix_round_trip(q in any_quaternion()) {
            let m = q.to_matrix();
            prop_assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-12);
            prop_assert!((m.determinant() - 1.0).abs() < 1e-12);
            let back = Quaternion::from_matrix(&m);
            for (a, b) in back.to_xyzw().iter().zip(q.to_xyzw()) {
                prop_assert!((a - b).abs() < 1e-9, "{:?} vs {:?}", back, q);
            }
        }

        #[test]
        fn product_matches_matrix_product(a in any_quaternion(), b in any_quaternion()) {
            let m = (a * b).to_matrix();
            prop_assert!((m - a.to_matrix() * b.to_matrix()).norm() < 1e-12);
            prop_assert!((a * a.inverse()).angle_to(Quaternion::IDENTITY) < 1e-7);
        }
    }
}
