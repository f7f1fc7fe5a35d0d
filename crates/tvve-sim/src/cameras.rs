//! The five RLBench cameras: the four static ones of [`rlbench_camera_rig`] and the wrist camera
//! (60 degree field of view) riding on the hand, looking along the approach direction.

use nalgebra::{Matrix3, Matrix4, Vector4};
use tvve_geom::{CameraCalibration, GeomError, Pose, rlbench_camera_rig};

/// Camera names in the order they are rendered and recorded.
pub const SIM_CAMERAS: [&str; 5] = [
    "front",
    "left_shoulder",
    "right_shoulder",
    "overhead",
    "wrist",
];

/// The wrist camera sits this far behind the tool centre point, along the approach axis, and
/// this far to the side of the hand across the finger axis (tool x; the hand is long along
/// tool y), so that the hand does not fill its view.
const WRIST_BACK: f64 = 0.08;
const WRIST_SIDE: f64 = 0.05;

/// Calibrations of all five cameras for a tool pose, for square `size` images.
pub fn camera_calibrations(
    tcp: &Pose,
    size: usize,
) -> Result<Vec<(&'static str, CameraCalibration)>, GeomError> {
    let mut cams = rlbench_camera_rig(size)?;
    cams.push(("wrist", wrist_calibration(tcp, size)));
    let order = |n: &str| {
        SIM_CAMERAS
            .iter()
            .position(|c| *c == n)
            .unwrap_or(usize::MAX)
    };
    cams.sort_by_key(|(n, _)| order(n));
    Ok(cams)
}

/// The wrist camera: the tool's frame (z = approach, y = finger opening) moved back along z;
/// OpenCV axes are exactly the tool axes, converted to PyRep's convention.
fn wrist_calibration(tcp: &Pose, size: usize) -> CameraCalibration {
    let r = tcp.rotation.to_matrix();
    let eye = tcp.translation - r.column(2) * WRIST_BACK + r.column(0) * WRIST_SIDE;
    let mut cv = Matrix4::identity();
    cv.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    cv.fixed_view_mut::<3, 1>(0, 3).copy_from(&eye);
    let half = size as f64 / 2.0;
    let f = -half / 30f64.to_radians().tan();
    CameraCalibration {
        extrinsics: cv * Matrix4::from_diagonal(&Vector4::new(-1.0, -1.0, 1.0, 1.0)),
        intrinsics: Matrix3::new(f, 0.0, half, 0.0, f, half, 0.0, 0.0, 1.0),
        near: 0.01,
        far: 3.5,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn five_cameras_and_the_wrist_looks_along_the_tool() {
        let tcp = Pose::from_position_xyzw([0.2, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0]).unwrap();
        let cams = camera_calibrations(&tcp, 64).unwrap();
        let names: Vec<_> = cams.iter().map(|c| c.0).collect();
        assert_eq!(names, SIM_CAMERAS);
        let wrist = cams[4].1.camera(64, 64).unwrap();
        // A point ahead of the camera along the tool axis is at the image centre.
        let ahead = tcp.translation + tcp.rotation.to_matrix() * Vector3::new(0.05, 0.0, 0.3);
        assert_eq!(wrist.pixel_of(ahead), Some((32, 32)));
    }
}
