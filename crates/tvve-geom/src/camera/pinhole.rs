//! Real RGB-D cameras: the RLBench / PyRep calibration convention, converted in exactly one place,
//! and depth images back-projected into world points.
//!
//! PyRep stores `K = [[-f, 0, W/2], [0, -f, H/2], [0, 0, 1]]` (negative focal lengths) and the
//! camera-to-world extrinsic `E`, and back-projects pixel (column u, row v) with depth d as
//! `world = E * [K^-1 (u d, v d, d)]` (`pointcloud_from_depth_and_camera_params`). Its camera axes
//! are OpenCV's with x and y negated, and its pixel index is the coordinate itself (no half-pixel
//! centre). [`Camera::from_pyrep`] turns that into our convention without changing any geometry.

use nalgebra::{Matrix3, Matrix4, Vector3};

use super::{Camera, Projection};
use crate::{GeomError, PointCloud, Pose, World};

impl Camera {
    /// A pinhole camera from RLBench `misc` calibration: `intrinsics` (PyRep, negative focal
    /// lengths) and `extrinsics` (camera-to-world, PyRep axes), for `width` x `height` images.
    pub fn from_pyrep(
        intrinsics: &Matrix3<f64>,
        extrinsics: &Matrix4<f64>,
        width: usize,
        height: usize,
    ) -> Result<Camera, GeomError> {
        for (i, v) in intrinsics.iter().enumerate() {
            GeomError::check_finite(&format!("intrinsics entry {i}"), *v)?;
        }
        let (fx, fy) = (intrinsics[(0, 0)], intrinsics[(1, 1)]);
        // PyRep: x_pyrep = (u - cx) d / fx with fx < 0; ours: x_cv = (u' - cx') d / fx' with
        // fx' = -fx > 0, x_cv = -x_pyrep, and u' = u + 0.5 (pixel centres), so cx' = cx + 0.5.
        let projection = Projection::Pinhole {
            fx: -fx,
            fy: -fy,
            cx: intrinsics[(0, 2)] + 0.5,
            cy: intrinsics[(1, 2)] + 0.5,
        };
        let pyrep = Pose::from_matrix4(extrinsics)?;
        let flip = Pose::from_rotation_matrix(
            &Matrix3::from_diagonal(&nalgebra::Vector3::new(-1.0, -1.0, 1.0)),
            nalgebra::Vector3::zeros(),
        );
        Camera::new(pyrep.compose(&flip), projection, width, height)
    }

    /// Back-projects a depth image (metres along the optical axis, row-major, row 0 = top; NaN =
    /// invalid) with its RGB image (u8, HWC) into world points. Every pixel gives a point; invalid
    /// depths give non-finite points that [`PointCloud::drop_non_finite`] removes and counts.
    pub fn depth_to_points(
        &self,
        depth: &[f32],
        rgb: &[u8],
    ) -> Result<PointCloud<World>, GeomError> {
        let n = self.width() * self.height();
        if depth.len() != n {
            return Err(GeomError::LengthMismatch {
                what: "depth image (width * height)".into(),
                expected: n,
                got: depth.len(),
            });
        }
        if rgb.len() != 3 * n {
            return Err(GeomError::LengthMismatch {
                what: "rgb image (width * height * 3)".into(),
                expected: 3 * n,
                got: rgb.len(),
            });
        }
        // `unproject` per pixel, with the pose and the pixel affine hoisted out of the loop.
        let r = self.camera_to_world().rotation.to_matrix();
        let t = self.camera_to_world().translation;
        let (ax, bx, ay, by) = self.pixel_affine();
        let perspective = self.is_perspective();
        let mut cloud = PointCloud::with_capacity(n);
        for row in 0..self.height() {
            let ty = (row as f64 + 0.5 - by) / ay;
            for col in 0..self.width() {
                let i = row * self.width() + col;
                let d = depth[i] as f64;
                let tx = (col as f64 + 0.5 - bx) / ax;
                let c = if perspective {
                    Vector3::new(tx * d, ty * d, d)
                } else {
                    Vector3::new(tx, ty, d)
                };
                let p = r * c + t;
                let px = &rgb[3 * i..3 * i + 3];
                cloud.push(
                    [p.x as f32, p.y as f32, p.z as f32],
                    [
                        px[0] as f32 / 255.0,
                        px[1] as f32 / 255.0,
                        px[2] as f32 / 255.0,
                    ],
                );
            }
        }
        Ok(cloud)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// RLBench's front camera at 128 px (reference note §1): f = -175.84, at (1.35, 0, 1.58).
    fn front_extrinsics() -> Matrix4<f64> {
        // Looks along -x, tilted down; PyRep axes: x left(-y world)... built from a look-at.
        let fwd = Vector3::new(-1.0, 0.0, -0.5).normalize();
        let cv = crate::look_at(
            Vector3::new(1.35, 0.0, 1.58),
            Vector3::new(1.35, 0.0, 1.58) + fwd,
            Vector3::z(),
        )
        .unwrap()
        .to_matrix4();
        // PyRep axes are OpenCV's with x, y negated.
        cv * Matrix4::from_diagonal(&nalgebra::Vector4::new(-1.0, -1.0, 1.0, 1.0))
    }

    /// The PyRep formula written out, the way RLBench computes it.
    fn pyrep_point(k: &Matrix3<f64>, e: &Matrix4<f64>, u: f64, v: f64, d: f64) -> Vector3<f64> {
        let cam = k.try_inverse().unwrap() * Vector3::new(u * d, v * d, d);
        let w = e * nalgebra::Vector4::new(cam.x, cam.y, cam.z, 1.0);
        Vector3::new(w.x, w.y, w.z)
    }

    #[test]
    fn matches_pyrep_back_projection_exactly() {
        let f = -175.84;
        let k = Matrix3::new(f, 0.0, 64.0, 0.0, f, 64.0, 0.0, 0.0, 1.0);
        let e = front_extrinsics();
        let cam = Camera::from_pyrep(&k, &e, 128, 128).unwrap();
        let depth: Vec<f32> = (0..128 * 128).map(|i| 1.0 + (i % 7) as f32 * 0.1).collect();
        let rgb = vec![200u8; 3 * 128 * 128];
        let cloud = cam.depth_to_points(&depth, &rgb).unwrap();
        for &(row, col) in &[(0usize, 0usize), (64, 64), (127, 3), (17, 100)] {
            let d = depth[row * 128 + col] as f64;
            let expected = pyrep_point(&k, &e, col as f64, row as f64, d);
            let got = cloud.xyz()[row * 128 + col];
            for i in 0..3 {
                assert!(
                    (got[i] as f64 - expected[i]).abs() < 1e-5,
                    "{row},{col}: {got:?} vs {expected}"
                );
            }
            // And projecting back lands in the same pixel.
            let px = cam.pixel_of(Vector3::new(got[0] as f64, got[1] as f64, got[2] as f64));
            assert_eq!(px, Some((row, col)));
        }
        assert!((cloud.rgb()[0][0] - 200.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn nan_depth_gives_droppable_points_and_sizes_are_checked() {
        let k = Matrix3::new(-100.0, 0.0, 2.0, 0.0, -100.0, 2.0, 0.0, 0.0, 1.0);
        let cam = Camera::from_pyrep(&k, &Matrix4::identity(), 4, 4).unwrap();
        let mut depth = vec![1.0f32; 16];
        depth[5] = f32::NAN;
        let mut cloud = cam.depth_to_points(&depth, &[0u8; 48]).unwrap();
        assert_eq!(cloud.drop_non_finite(), 1);
        assert!(cam.depth_to_points(&depth[..15], &[0u8; 48]).is_err());
        let mut bad = k;
        bad[(0, 0)] = f64::NAN;
        assert!(Camera::from_pyrep(&bad, &Matrix4::identity(), 4, 4).is_err());
    }
}
