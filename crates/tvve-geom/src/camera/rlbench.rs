//! RLBench's calibration record (`misc['<cam>_camera_{extrinsics,intrinsics,near,far}']`, PyRep
//! convention) and RLBench's static camera rig, so that fixtures and the built-in simulator
//! produce data calibrated exactly like the real thing (reference note §1, fixture values).

use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

use super::{Camera, look_at};
use crate::GeomError;

/// One camera's calibration as RLBench stores it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraCalibration {
    /// Camera-to-world 4x4, PyRep axes (OpenCV's with x and y negated).
    pub extrinsics: Matrix4<f64>,
    /// PyRep intrinsics `[[-f, 0, W/2], [0, -f, H/2], [0, 0, 1]]`.
    pub intrinsics: Matrix3<f64>,
    /// Near plane, metres.
    pub near: f64,
    /// Far plane, metres.
    pub far: f64,
}

impl CameraCalibration {
    /// The camera for `width x height` images (converted by [`Camera::from_pyrep`]).
    pub fn camera(&self, width: usize, height: usize) -> Result<Camera, GeomError> {
        Camera::from_pyrep(&self.intrinsics, &self.extrinsics, width, height)
    }

    /// A calibration in PyRep's convention for a camera at `eye` looking at `target` (z up),
    /// with vertical field of view `fov_deg`, for square `size` images.
    pub fn looking_at(
        eye: Vector3<f64>,
        target: Vector3<f64>,
        fov_deg: f64,
        size: usize,
        near: f64,
        far: f64,
    ) -> Result<Self, GeomError> {
        let cv = look_at(eye, target, Vector3::z())?.to_matrix4();
        let half = size as f64 / 2.0;
        let f = -half / (fov_deg.to_radians() / 2.0).tan();
        Ok(CameraCalibration {
            extrinsics: cv * Matrix4::from_diagonal(&Vector4::new(-1.0, -1.0, 1.0, 1.0)),
            intrinsics: Matrix3::new(f, 0.0, half, 0.0, f, half, 0.0, 0.0, 1.0),
            near,
            far,
        })
    }
}

/// RLBench's four static cameras (positions, 40 degree field of view and near/far planes of the
/// reference fixture), aimed at the workspace, for square `size` images.
pub fn rlbench_camera_rig(
    size: usize,
) -> Result<Vec<(&'static str, CameraCalibration)>, GeomError> {
    let target = Vector3::new(0.25, 0.0, 0.752);
    [
        ("front", Vector3::new(1.35, 0.0, 1.58), 4.5),
        ("left_shoulder", Vector3::new(-0.175, 0.2, 1.98), 3.2),
        ("right_shoulder", Vector3::new(-0.175, -0.2, 1.98), 3.2),
        ("overhead", Vector3::new(-0.175, 0.0, 2.43), 3.3),
    ]
    .into_iter()
    .map(|(name, eye, far)| {
        Ok((
            name,
            CameraCalibration::looking_at(eye, target, 40.0, size, 0.01, far)?,
        ))
    })
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rig_matches_rlbench_focal_length_and_sees_the_target() {
        let rig = rlbench_camera_rig(128).unwrap();
        assert_eq!(rig.len(), 4);
        for (name, c) in &rig {
            // Reference fixture: f = -175.84 at 128 px, 40 degrees.
            assert!((c.intrinsics[(0, 0)] + 175.84).abs() < 0.01, "{name}");
            let cam = c.camera(128, 128).unwrap();
            assert_eq!(
                cam.pixel_of(Vector3::new(0.25, 0.0, 0.752)),
                Some((64, 64)),
                "{name}"
            );
        }
    }
}
