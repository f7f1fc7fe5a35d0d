//! Reading heatmaps at the projection of 3D points, shared by the dense search and the
//! branch-and-bound search so that both score a voxel identically.

use nalgebra::{Matrix3x4, Vector3, Vector4};
use tvve_geom::Camera;

use crate::RenderError;

/// One view's heatmap with its camera flattened for repeated projection (f64).
pub(crate) struct ViewSampler<'a> {
    pub(crate) map: &'a [f32],
    pub(crate) width: usize,
    pub(crate) height: usize,
    world_to_camera: Matrix3x4<f64>,
    affine: (f64, f64, f64, f64),
    perspective: bool,
}

impl<'a> ViewSampler<'a> {
    /// Checks that there is one finite map of the camera's size per camera.
    pub(crate) fn build(maps: &[&'a [f32]], cameras: &[Camera]) -> Result<Vec<Self>, RenderError> {
        if cameras.is_empty() {
            return Err(RenderError::NoViews);
        }
        if maps.len() != cameras.len() {
            return Err(RenderError::HeatmapSize {
                view: maps.len().min(cameras.len()),
                expected: cameras.len(),
                got: maps.len(),
            });
        }
        let mut out = Vec::with_capacity(maps.len());
        for (view, (map, cam)) in maps.iter().zip(cameras).enumerate() {
            let expected = cam.width() * cam.height();
            if map.len() != expected {
                return Err(RenderError::HeatmapSize {
                    view,
                    expected,
                    got: map.len(),
                });
            }
            if let Some((pixel, &value)) = map.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(RenderError::HeatmapNonFinite { view, pixel, value });
            }
            let m = cam.camera_to_world().inverse().to_matrix4();
            out.push(ViewSampler {
                map,
                width: cam.width(),
                height: cam.height(),
                world_to_camera: m.fixed_view::<3, 4>(0, 0).into_owned(),
                affine: cam.pixel_affine(),
                perspective: cam.is_perspective(),
            });
        }
        Ok(out)
    }

    /// Continuous pixel coordinates of `p`, `None` when it is behind the camera.
    #[inline]
    pub(crate) fn project(&self, p: Vector3<f64>) -> Option<(f64, f64)> {
        let c = self.world_to_camera * Vector4::new(p.x, p.y, p.z, 1.0);
        let (ax, bx, ay, by) = self.affine;
        if self.perspective {
            (c.z > 0.0).then(|| (ax * c.x / c.z + bx, ay * c.y / c.z + by))
        } else {
            (c.z >= 0.0).then(|| (ax * c.x + bx, ay * c.y + by))
        }
    }

    /// The heatmap at the projection of `p` (0 when behind or outside).
    #[inline]
    pub(crate) fn sample(&self, p: Vector3<f64>) -> f64 {
        match self.project(p) {
            Some((u, v)) => bilinear(self.map, self.width, self.height, u, v),
            None => 0.0,
        }
    }
}

/// The score of a 3D point: the mean over views of each heatmap at its projection.
pub(crate) fn score_point(views: &[ViewSampler], p: Vector3<f64>) -> f64 {
    views.iter().map(|v| v.sample(p)).sum::<f64>() / views.len() as f64
}

/// Bilinear interpolation of a row-major `width x height` map at continuous `(u, v)`, with pixel
/// centres at `i + 0.5` and zero outside the image.
#[inline]
pub(crate) fn bilinear(map: &[f32], width: usize, height: usize, u: f64, v: f64) -> f64 {
    let (x, y) = (u - 0.5, v - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let at = |xi: i64, yi: i64| -> f64 {
        if xi >= 0 && yi >= 0 && (xi as usize) < width && (yi as usize) < height {
            map[yi as usize * width + xi as usize] as f64
        } else {
            0.0
        }
    };
    // Skip zero-weight taps so that a voxel centred on a pixel reads exactly that pixel.
    let mut s = (1.0 - fy) * (1.0 - fx) * at(x0, y0);
    if fx > 0.0 {
        s += (1.0 - fy) * fx * at(x0 + 1, y0);
    }
    if fy > 0.0 {
        s += fy * (1.0 - fx) * at(x0, y0 + 1);
        if fx > 0.0 {
            s += fy * fx * at(x0 + 1, y0 + 1);
        }
    }
    s
}

/// Centre of voxel `i` of a `grid`-voxel axis spanning [-1, 1] (RVT-2:
/// `linspace(-1 + 1/grid, 1 - 1/grid, grid)`).
#[inline]
pub(crate) fn voxel_centre(i: usize, grid: usize) -> f64 {
    -1.0 + (2 * i + 1) as f64 / grid as f64
}
