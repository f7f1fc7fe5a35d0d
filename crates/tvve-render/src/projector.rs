//! A camera flattened to the few f32 numbers the raster loop needs: world-to-camera rows and the
//! pixel affine. Built once per view and render call, so the per-point loop does 9 multiply-adds,
//! (a divide for perspective) and two compares.

use tvve_geom::Camera;

/// Precomputed projection of one view.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Projector {
    /// Rows of the 3x4 world-to-camera matrix.
    m: [[f32; 4]; 3],
    ax: f32,
    bx: f32,
    ay: f32,
    by: f32,
    perspective: bool,
    pub(crate) width: usize,
    pub(crate) height: usize,
}

impl Projector {
    pub(crate) fn new(camera: &Camera) -> Self {
        let w2c = camera.camera_to_world().inverse().to_matrix4();
        let m = std::array::from_fn(|r| std::array::from_fn(|c| w2c[(r, c)] as f32));
        let (ax, bx, ay, by) = camera.pixel_affine();
        Projector {
            m,
            ax: ax as f32,
            bx: bx as f32,
            ay: ay as f32,
            by: by as f32,
            perspective: camera.is_perspective(),
            width: camera.width(),
            height: camera.height(),
        }
    }

    /// The flat pixel index and depth of `p`, or `None` when it is behind the camera or outside
    /// the image (NaN coordinates fail every compare and are dropped too).
    #[inline(always)]
    pub(crate) fn pixel(&self, p: &[f32; 3]) -> Option<(usize, f32)> {
        let m = &self.m;
        let cx = m[0][0] * p[0] + m[0][1] * p[1] + m[0][2] * p[2] + m[0][3];
        let cy = m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2] + m[1][3];
        let cz = m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2] + m[2][3];
        let (u, v) = if self.perspective {
            if !(cz > 0.0) {
                return None;
            }
            let inv = 1.0 / cz;
            (self.ax * cx * inv + self.bx, self.ay * cy * inv + self.by)
        } else {
            if !(cz >= 0.0) {
                return None;
            }
            (self.ax * cx + self.bx, self.ay * cy + self.by)
        };
        if u >= 0.0 && v >= 0.0 && u < self.width as f32 && v < self.height as f32 {
            Some((v as usize * self.width + u as usize, cz))
        } else {
            None
        }
    }

    /// The 16 numbers of this view in the NumPy peer's layout: the 3x4 matrix row-major, then
    /// ax, bx, ay, by (`benches/peers/numpy_render.py`).
    pub(crate) fn peer_layout(&self) -> [f32; 16] {
        let mut out = [0.0; 16];
        for r in 0..3 {
            out[4 * r..4 * r + 4].copy_from_slice(&self.m[r]);
        }
        out[12..].copy_from_slice(&[self.ax, self.bx, self.ay, self.by]);
        out
    }
}
