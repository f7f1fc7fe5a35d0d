//! Pure conversions from tvve's types to what a Rerun archetype takes: a camera's frustum as
//! pinhole intrinsics, a heatmap as a translucent overlay, a cloud thinned to a point budget.

use nalgebra::Vector3;
use tvve_geom::{Camera, PointCloud, Projection, World};

/// A camera drawn as a Rerun pinhole: intrinsics in pixels and how far its frustum reaches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frustum {
    /// Focal lengths `(fx, fy)`, pixels.
    pub focal: [f32; 2],
    /// Principal point `(cx, cy)`, pixels.
    pub principal: [f32; 2],
    /// Image size `(width, height)`, pixels.
    pub resolution: [f32; 2],
    /// Depth of the image plane (metres): where the camera looks.
    pub image_plane_distance: f32,
}

/// The frustum of `camera` (world frame) looking at `target`. Rerun's pinhole is a perspective
/// model; an orthographic virtual camera (RVT-2's cube views, MVEP's look-at views) is drawn as
/// the pinhole whose cross-section at the target's depth is exactly its window, so the frustum
/// ends on the region the view shows.
pub fn frustum(camera: &Camera, target: Vector3<f64>) -> Frustum {
    let depth = camera.to_camera(target).z;
    let depth = if depth.is_finite() && depth > 1e-6 {
        depth
    } else {
        1.0
    };
    let (ax, bx, ay, by) = camera.pixel_affine();
    let scale = match camera.projection() {
        Projection::Orthographic { .. } => depth,
        Projection::Perspective { .. } | Projection::Pinhole { .. } => 1.0,
    };
    Frustum {
        focal: [(ax * scale) as f32, (ay * scale) as f32],
        principal: [bx as f32, by as f32],
        resolution: [camera.width() as f32, camera.height() as f32],
        image_plane_distance: depth as f32,
    }
}

/// The colour heatmap overlays are drawn in (RGB).
pub const HEATMAP_COLOUR: [u8; 3] = [255, 64, 0];

/// A heatmap (probabilities, row-major) as RGBA: [`HEATMAP_COLOUR`] with opacity proportional
/// to the probability, the peak opaque, so it lies over the view it belongs to. Non-finite
/// values are transparent; an all-zero map is all transparent.
pub fn heatmap_rgba(probabilities: &[f32]) -> Vec<u8> {
    let peak = probabilities
        .iter()
        .copied()
        .filter(|p| p.is_finite())
        .fold(0.0f32, f32::max);
    let [r, g, b] = HEATMAP_COLOUR;
    probabilities
        .iter()
        .flat_map(|&p| {
            let a = if peak > 0.0 && p.is_finite() {
                (p.max(0.0) / peak * 255.0).round() as u8
            } else {
                0
            };
            [r, g, b, a]
        })
        .collect()
}

/// At most `budget` points of `cloud` (every k-th, so the thinning is even over the cloud's
/// order), positions in metres and colours as u8.
pub fn thinned_cloud(cloud: &PointCloud<World>, budget: usize) -> (Vec<[f32; 3]>, Vec<[u8; 3]>) {
    let stride = cloud.len().div_ceil(budget.max(1)).max(1);
    let keep = (0..cloud.len()).step_by(stride);
    let positions = keep.clone().map(|i| cloud.xyz()[i]).collect();
    let colours = keep
        .map(|i| cloud.rgb()[i].map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8))
        .collect();
    (positions, colours)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tvve_geom::{Pose, look_at};

    fn camera(projection: Projection) -> Camera {
        let pose = look_at(
            Vector3::new(0.0, -2.0, 1.0),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.0, 0.0, 1.0),
        )
        .unwrap();
        Camera::new(pose, projection, 64, 48).unwrap()
    }

    #[test]
    fn orthographic_frustum_ends_on_its_window() {
        let cam = camera(Projection::Orthographic { half_width: 0.5 });
        let f = frustum(&cam, Vector3::new(0.0, 0.0, 1.0));
        assert!((f.image_plane_distance - 2.0).abs() < 1e-6);
        // Half the image width at the plane, in metres: (W / 2) * d / fx = the window's 0.5.
        let half = f.resolution[0] / 2.0 * f.image_plane_distance / f.focal[0];
        assert!((half - 0.5).abs() < 1e-6, "{half}");
        assert_eq!(f.principal, [32.0, 24.0]);
    }

    #[test]
    fn perspective_frustum_keeps_its_focal_length() {
        let cam = camera(Projection::Perspective { fov_y_deg: 90.0 });
        let f = frustum(&cam, Vector3::new(0.0, 0.0, 1.0));
        assert!((f.focal[1] - 24.0).abs() < 1e-5, "{:?}", f.focal);
        // A target behind the camera falls back to a unit-deep frustum.
        let behind = frustum(&cam, Vector3::new(0.0, -5.0, 1.0));
        assert_eq!(behind.image_plane_distance, 1.0);
        let _ = Pose::IDENTITY;
    }

    #[test]
    fn heatmap_peak_is_opaque_and_zero_is_clear() {
        let rgba = heatmap_rgba(&[0.0, 0.25, 0.5, f32::NAN]);
        let alpha: Vec<u8> = rgba.chunks(4).map(|p| p[3]).collect();
        assert_eq!(alpha, vec![0, 128, 255, 0]);
        assert_eq!(&rgba[..3], &HEATMAP_COLOUR);
        assert!(heatmap_rgba(&[0.0; 4]).chunks(4).all(|p| p[3] == 0));
    }

    #[test]
    fn thinning_respects_the_budget() {
        let cloud = tvve_render::scene::tabletop_cloud(3, 32).unwrap();
        let (p, c) = thinned_cloud(&cloud, 100);
        assert!(p.len() <= 100 && p.len() >= 50, "{}", p.len());
        assert_eq!(p.len(), c.len());
        assert_eq!(p[0], cloud.xyz()[0]);
        let (all, _) = thinned_cloud(&cloud, usize::MAX);
        assert_eq!(all.len(), cloud.len());
    }
}
