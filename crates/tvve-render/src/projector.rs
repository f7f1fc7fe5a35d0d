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
    pub(crate) perspective: bool,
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

    /// The flat pixel index and depth of `p`, branch-free: `(pixel, depth, inside)`, where `pixel` is only
    /// meaningful when `inside`. The arithmetic order matches the NumPy peer exactly.
    #[inline(always)]
    pub(crate) fn pixel_unchecked<const PERSPECTIVE: bool>(
        &self,
        x: f32,
        y: f32,
        z: f32,
    ) -> (u32, f32, bool) {
        let m = &self.m;
        let cx = m[0][0] * x + m[0][1] * y + m[0][2] * z + m[0][3];
        let cy = m[1][0] * x + m[1][1] * y + m[1][2] * z + m[1][3];
        let cz = m[2][0] * x + m[2][1] * y + m[2][2] * z + m[2][3];
        let (u, v, in_front) = if PERSPECTIVE {
            let inv = 1.0 / cz;
            (
                self.ax * (cx * inv) + self.bx,
                self.ay * (cy * inv) + self.by,
                cz > 0.0,
            )
        } else {
            (self.ax * cx + self.bx, self.ay * cy + self.by, cz >= 0.0)
        };
        let inside =
            in_front & (u >= 0.0) & (v >= 0.0) & (u < self.width as f32) & (v < self.height as f32);
        // Zero when outside, so that the conversions below never see NaN or out-of-range values.
        let (u, v) = if inside { (u, v) } else { (0.0, 0.0) };
        // SAFETY: u and v are finite and in [0, width) x [0, height), and `check_inputs` caps
        // width * height below 2^31, so they fit in i32 (signed: SSE2 converts those natively).
        let (col, row) = unsafe { (u.to_int_unchecked::<i32>(), v.to_int_unchecked::<i32>()) };
        let pixel = (row * self.width as i32 + col) as u32;
        (pixel, cz, inside)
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
