//! Look-at cameras: RVT-2's `lookat_to_cam_pose` (forward = normalize(at - eye),
//! right = normalize(forward x up), camera up = right x forward, OpenCV axes
//! [right, -up, forward]) and the paper's five-parameter view (Appendix B, "Camera Pose
//! Parameterization": eye from spherical (theta, phi, r), up from (theta_up, phi_up), always
//! looking at the origin, frame by Gram-Schmidt).

use nalgebra::{Matrix3, Vector3};

use super::{Camera, Projection};
use crate::{GeomError, Pose};

/// Below this sine of the angle between up and the view direction, the up vector is treated as
/// parallel to the view and a fallback is used (the official code has no guard and divides by ~0).
pub const UP_PARALLEL_EPS: f64 = 1e-6;

/// The camera-to-world pose of a camera at `eye` looking at `target` with approximate `up`.
///
/// Fallback when `up` is (nearly) parallel to the view direction, or zero: world +z, or world +y
/// when the view itself is within ~25 degrees of vertical. The fallback is deterministic, and the
/// returned frame is always orthonormal and right-handed.
pub fn look_at(
    eye: Vector3<f64>,
    target: Vector3<f64>,
    up: Vector3<f64>,
) -> Result<Pose, GeomError> {
    for v in eye.iter().chain(target.iter()).chain(up.iter()) {
        GeomError::check_finite("look-at eye/target/up", *v)?;
    }
    let d = target - eye;
    let dist = d.norm();
    if dist < 1e-12 {
        return Err(GeomError::NonPositive {
            what: "look-at distance from eye to target".into(),
            value: dist,
        });
    }
    let forward = d / dist;
    let up = chosen_up(forward, up);
    let right = forward.cross(&up).normalize();
    let cam_up = right.cross(&forward);
    let r = Matrix3::from_columns(&[right, -cam_up, forward]);
    Ok(Pose::from_rotation_matrix(&r, eye))
}

fn chosen_up(forward: Vector3<f64>, up: Vector3<f64>) -> Vector3<f64> {
    let n = up.norm();
    if n > 0.0 && forward.cross(&(up / n)).norm() > UP_PARALLEL_EPS {
        return up / n;
    }
    if forward.z.abs() < 0.9 {
        Vector3::z()
    } else {
        Vector3::y()
    }
}

/// The paper's camera parameters `p = (theta, phi, r, theta_up, phi_up)`, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LookAtParams {
    /// Polar angle of the eye from +z.
    pub theta: f64,
    /// Azimuth of the eye from +x.
    pub phi: f64,
    /// Distance of the eye from the origin (> 0; MVEP uses 0.75..1.3).
    pub r: f64,
    /// Polar angle of the up vector.
    pub theta_up: f64,
    /// Azimuth of the up vector.
    pub phi_up: f64,
}

impl LookAtParams {
    /// Checks the parameters: all finite, `r > 0`.
    pub fn validate(&self) -> Result<(), GeomError> {
        GeomError::check_finite("look-at theta", self.theta)?;
        GeomError::check_finite("look-at phi", self.phi)?;
        GeomError::check_positive("look-at r", self.r)?;
        GeomError::check_finite("look-at theta_up", self.theta_up)?;
        GeomError::check_finite("look-at phi_up", self.phi_up)?;
        Ok(())
    }

    /// Eq. (position): `t = r (sin theta cos phi, sin theta sin phi, cos theta)`.
    pub fn eye(&self) -> Vector3<f64> {
        spherical(self.theta, self.phi) * self.r
    }

    /// Eq. (up_vector): the unit vector at `(theta_up, phi_up)`.
    pub fn up(&self) -> Vector3<f64> {
        spherical(self.theta_up, self.phi_up)
    }

    /// The camera-to-world pose, looking at the origin.
    pub fn pose(&self) -> Result<Pose, GeomError> {
        self.validate()?;
        look_at(self.eye(), Vector3::zeros(), self.up())
    }

    /// A square camera of `size` pixels with this pose.
    pub fn camera(&self, projection: Projection, size: usize) -> Result<Camera, GeomError> {
        Camera::new(self.pose()?, projection, size, size)
    }
}

fn spherical(theta: f64, phi: f64) -> Vector3<f64> {
    Vector3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{PI, TAU};

    proptest! {
        /// The frame is orthonormal, right-handed, and its forward axis points at the origin.
        #[test]
        fn frame_is_orthonormal_and_looks_at_origin(theta in 0.0f64..PI, phi in 0.0f64..TAU,
                                                    r in 0.1f64..3.0, tu in 0.0f64..PI, pu in 0.0f64..TAU) {
            let p = LookAtParams { theta, phi, r, theta_up: tu, phi_up: pu };
            let pose = p.pose().unwrap();
            let m = pose.rotation.to_matrix();
            prop_assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-9);
            prop_assert!((m.determinant() - 1.0).abs() < 1e-9);
            let forward = m.column(2).into_owned();
            let to_origin = -p.eye().normalize();
            prop_assert!((forward - to_origin).norm() < 1e-9);
            prop_assert!((pose.translation - p.eye()).norm() < 1e-12);
            // The origin projects to the image centre.
            let cam = p.camera(Projection::Orthographic { half_width: 1.0 }, 224).unwrap();
            let c = cam.project(Vector3::zeros()).unwrap();
            prop_assert!((c.u - 112.0).abs() < 1e-9 && (c.v - 112.0).abs() < 1e-9);
            prop_assert!((c.depth - r).abs() < 1e-9);
        }
    }

    #[test]
    fn up_parallel_to_view_falls_back_deterministically() {
        // Eye on +z looking down, up = +z: parallel. Fallback is +y, as the top cube view.
        let p = LookAtParams {
            theta: 0.0,
            phi: 0.0,
            r: 1.0,
            theta_up: 0.0,
            phi_up: 0.0,
        };
        let a = p.pose().unwrap();
        let b = p.pose().unwrap();
        assert_eq!(a, b);
        let top = look_at(Vector3::z(), Vector3::zeros(), Vector3::y()).unwrap();
        assert!(a.rotation.angle_to(top.rotation) < 1e-9);
        // Horizontal view with up along it: fallback is +z.
        let side = look_at(Vector3::x(), Vector3::zeros(), -Vector3::x()).unwrap();
        let expected = look_at(Vector3::x(), Vector3::zeros(), Vector3::z()).unwrap();
        assert!(side.rotation.angle_to(expected.rotation) < 1e-9);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let mut p = LookAtParams {
            theta: 1.0,
            phi: 1.0,
            r: 0.0,
            theta_up: 0.0,
            phi_up: 0.0,
        };
        assert!(p.pose().unwrap_err().to_string().contains("look-at r"));
        p.r = 1.0;
        p.phi = f64::INFINITY;
        assert!(p.pose().unwrap_err().to_string().contains("phi"));
        assert!(look_at(Vector3::x(), Vector3::x(), Vector3::z()).is_err());
    }
}
