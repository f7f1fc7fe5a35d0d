//! Real robots' cameras: OpenCV-convention calibration converted into a [`Camera`], once, here
//! (the counterpart of `Camera::from_pyrep` for RLBench data).
//!
//! OpenCV: `K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]` with positive focal lengths in pixels,
//! and pixel `(u, v)` (column, row) has its centre at the integer coordinates, so a camera point
//! `(x, y, z)` lands at `u = fx x / z + cx`, `v = fy y / z + cy`. The camera axes are x right,
//! y down, z forward, and depth is z (along the optical axis, not along the ray). tvve's
//! cameras use the same axes but put pixel `i`'s centre at `i + 0.5`, so the principal point
//! moves by half a pixel and nothing else changes. Extrinsics are camera-to-world
//! (`world = E [x y z 1]^T`), the world frame in metres.

use nalgebra::Matrix4;
use tvve_geom::{Camera, GeomError, Pose, Projection};

/// A camera from OpenCV intrinsics `fx, fy, cx, cy` and a camera-to-world 4x4 (OpenCV axes).
pub fn opencv_camera(
    [fx, fy, cx, cy]: [f64; 4],
    camera_to_world: &Matrix4<f64>,
    width: usize,
    height: usize,
) -> Result<Camera, GeomError> {
    let projection = Projection::Pinhole {
        fx,
        fy,
        cx: cx + 0.5,
        cy: cy + 0.5,
    };
    Camera::new(
        Pose::from_matrix4(camera_to_world)?,
        projection,
        width,
        height,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector3, Vector4};

    /// OpenCV's projection written out (`cv2.projectPoints` without distortion).
    fn opencv_pixel(k: [f64; 4], e: &Matrix4<f64>, p: Vector3<f64>) -> (f64, f64) {
        let c = e.try_inverse().unwrap() * Vector4::new(p.x, p.y, p.z, 1.0);
        (k[0] * c.x / c.z + k[2], k[1] * c.y / c.z + k[3])
    }

    #[test]
    fn back_projected_pixels_reproject_onto_their_opencv_pixel() {
        let k = [525.0, 520.0, 319.5, 239.5];
        let e = tvve_geom::look_at(
            Vector3::new(1.2, 0.3, 1.6),
            Vector3::new(0.2, 0.0, 0.8),
            Vector3::z(),
        )
        .unwrap()
        .to_matrix4();
        let (w, h) = (640, 480);
        let cam = opencv_camera(k, &e, w, h).unwrap();
        let depth: Vec<f32> = (0..w * h).map(|i| 0.8 + (i % 11) as f32 * 0.05).collect();
        let rgb = vec![0u8; 3 * w * h];
        let cloud = cam.depth_to_points(&depth, &rgb).unwrap();
        for &(row, col) in &[(0usize, 0usize), (240, 320), (479, 639), (17, 500)] {
            let p = cloud.xyz()[row * w + col];
            let p = Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            let (u, v) = opencv_pixel(k, &e, p);
            assert!((u - col as f64).abs() < 1e-3, "u {u} vs column {col}");
            assert!((v - row as f64).abs() < 1e-3, "v {v} vs row {row}");
            // The depth is the camera z.
            let c = e.try_inverse().unwrap() * Vector4::new(p.x, p.y, p.z, 1.0);
            assert!((c.z - depth[row * w + col] as f64).abs() < 1e-5);
        }
        // The principal point's pixel looks along the optical axis.
        let centre = cam.unproject(320.0, 240.0, 1.0);
        let axis = e.fixed_view::<3, 1>(0, 2).into_owned();
        let eye = e.fixed_view::<3, 1>(0, 3).into_owned();
        assert!(((centre - eye) - axis).norm() < 1e-9);
    }

    #[test]
    fn rejects_a_negative_focal_length() {
        let err = opencv_camera([-100.0, 100.0, 2.0, 2.0], &Matrix4::identity(), 4, 4).unwrap_err();
        assert!(err.to_string().contains("fx"), "{err}");
    }
}
