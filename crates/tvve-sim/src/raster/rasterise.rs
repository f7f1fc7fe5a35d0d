//! The camera renderer: triangle meshes seen by a perspective / pinhole [`Camera`] into an RGB
//! image, a depth image (camera z, exactly what [`Camera::depth_to_points`] back-projects) and
//! an object mask.
//!
//! Pipeline: vertices to camera space once per item (world-to-camera in f64, cast to f32);
//! Sutherland-Hodgman clipping in camera space against `z = near` and a guard band around the
//! image (so no projected coordinate blows up); projection with the camera's pixel affine; edge
//! functions in 8-bit sub-pixel fixed point sampled at pixel centres with the top-left rule
//! (shared edges are drawn exactly once); depth from each triangle's exact plane (1/z is affine
//! in screen space); a z-buffer (nearest wins, ties keep the earlier item / triangle). Shading is
//! deferred: one Lambert + ambient evaluation per visible pixel, with the material evaluated at
//! the world point reconstructed from the depth. No back-face culling: both windings render, and
//! faces seen from behind (the inside of a cabinet) are lit with their normals flipped.

use tvve_geom::Camera;

use super::{DrawItem, Lighting, Mesh};

/// A rendered view. All images are row-major with row 0 at the top.
#[derive(Debug, Clone, Default)]
pub struct RgbdImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Colour, u8, HWC (3 channels); black where nothing was drawn.
    pub rgb: Vec<u8>,
    /// Camera z (metres along the optical axis) at each pixel centre; NaN where nothing.
    pub depth: Vec<f32>,
    /// The visible item's `object_id`; 0 where nothing.
    pub mask: Vec<u32>,
}

impl RgbdImage {
    /// An empty (background) image of the given size.
    pub fn new(width: usize, height: usize) -> Self {
        let n = width * height;
        RgbdImage {
            width,
            height,
            rgb: vec![0; 3 * n],
            depth: vec![f32::NAN; n],
            mask: vec![0; n],
        }
    }
}

/// Why [`Rasteriser::try_render`] refused to draw (the output image is left untouched).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RasterError {
    /// The camera is orthographic; only perspective and pinhole cameras are supported.
    #[error("the rasteriser needs a perspective or pinhole camera, got an orthographic one")]
    Orthographic,
    /// The clipping planes are not `0 < near < far` (finite).
    #[error("clipping planes must satisfy 0 < near < far (finite), got near {near}, far {far}")]
    Planes {
        /// The near plane given.
        near: f32,
        /// The far plane given.
        far: f32,
    },
    /// A mesh is malformed.
    #[error("draw item {item} (object {object_id}): {what}")]
    BadMesh {
        /// Index of the item in the slice.
        item: usize,
        /// Its object id.
        object_id: u32,
        /// What is wrong.
        what: &'static str,
    },
}

/// Sub-pixel precision of the fixed-point rasteriser (8 bits).
const SUB: i64 = 256;
/// "No item" in the item buffer.
const NONE: u32 = u32::MAX;
/// Outcode bits 0..5 are the clipping planes (near, 4 guard-band sides); bit 5 is "beyond far",
/// used only to reject whole triangles (fragments beyond far are discarded per pixel).
const CLIP_BITS: u8 = 0b1_1111;
/// The most vertices a clipped polygon can have, with room for rounding.
const MAX_POLY: usize = 16;

/// A polygon vertex: camera-space position and camera-space normal.
#[derive(Debug, Clone, Copy, Default)]
struct Vtx {
    p: [f32; 3],
    n: [f32; 3],
}

/// Per-render constants.
struct Frame {
    affine: [f64; 4],
    near: f32,
    far: f32,
    /// Inside iff `a x + b y + c z + d >= 0`; near, left, right, top, bottom, far.
    planes: [[f32; 4]; 6],
    width: usize,
    height: usize,
    /// A whole number of pixels beyond the guard band: every snapped coordinate is > -guard.
    guard: f64,
}

/// Per-triangle constants: the plane's 1/z in pixel coordinates and the normal orientation.
struct Plane {
    pu: f64,
    pv: f64,
    p0: f64,
    flip: f32,
    item: u32,
}

/// The frame's buffers: z, interpolated camera-space normal (unnormalised) and item index.
#[derive(Debug, Default)]
struct Target {
    z: Vec<f32>,
    normal: Vec<[f32; 3]>,
    item: Vec<u32>,
}

/// A reusable triangle rasteriser (buffers grow to the largest view and mesh seen, then are
/// reused; drawing allocates nothing per triangle).
#[derive(Debug, Default)]
pub struct Rasteriser {
    cam: Vec<[f32; 3]>,
    nrm: Vec<[f32; 3]>,
    code: Vec<u8>,
    target: Target,
}

impl Rasteriser {
    /// A rasteriser with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Renders `items` seen by `camera` into `out` (resized to the camera's image), clipping
    /// triangles against `near` (metres) and discarding fragments beyond `far`.
    ///
    /// Never panics: where [`Self::try_render`] would refuse (an orthographic camera, bad planes,
    /// a malformed mesh), `out` becomes an empty (background) image of the camera's size.
    pub fn render(
        &mut self,
        camera: &Camera,
        near: f32,
        far: f32,
        items: &[DrawItem],
        light: &Lighting,
        out: &mut RgbdImage,
    ) {
        if self
            .try_render(camera, near, far, items, light, out)
            .is_err()
        {
            let (w, h) = (camera.width(), camera.height());
            *out = RgbdImage::new(w, h);
        }
    }

    /// [`Self::render`], but an orthographic camera, planes not `0 < near < far` (finite), or a
    /// mesh whose normals do not match its positions or whose indices are out of range is an
    /// error, and `out` is then left untouched.
    pub fn try_render(
        &mut self,
        camera: &Camera,
        near: f32,
        far: f32,
        items: &[DrawItem],
        light: &Lighting,
        out: &mut RgbdImage,
    ) -> Result<(), RasterError> {
        if !camera.is_perspective() {
            return Err(RasterError::Orthographic);
        }
        if !(near > 0.0 && far > near && far.is_finite()) {
            return Err(RasterError::Planes { near, far });
        }
        for (item, it) in items.iter().enumerate() {
            let bad = |what| RasterError::BadMesh {
                item,
                object_id: it.object_id,
                what,
            };
            let n = it.mesh.positions.len();
            if it.mesh.normals.len() != n {
                return Err(bad("normals and positions differ in length"));
            }
            if it.mesh.triangles.iter().flatten().any(|&i| i as usize >= n) {
                return Err(bad("triangle index out of range"));
            }
        }
        let frame = Frame::new(camera, near, far);
        let pixels = frame.width * frame.height;
        let t = &mut self.target;
        t.z.clear();
        t.z.resize(pixels, f32::INFINITY);
        t.normal.resize(pixels, [0.0; 3]);
        t.item.clear();
        t.item.resize(pixels, NONE);
        let world_to_cam = camera.camera_to_world().inverse();
        for (k, it) in items.iter().enumerate() {
            let m = world_to_cam.compose(&it.pose).to_matrix4();
            let m: [[f32; 4]; 3] =
                std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)] as f32));
            self.draw_item(&frame, it.mesh, &m, k as u32);
        }
        self.resolve(camera, &frame, items, light, out);
        Ok(())
    }

    fn draw_item(&mut self, frame: &Frame, mesh: &Mesh, m: &[[f32; 4]; 3], item: u32) {
        self.cam.clear();
        self.nrm.clear();
        self.code.clear();
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            let c: [f32; 3] = std::array::from_fn(|r| dot3(&m[r], *p) + m[r][3]);
            self.cam.push(c);
            self.nrm.push(std::array::from_fn(|r| dot3(&m[r], *n)));
            self.code.push(frame.outcode(c));
        }
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| i as usize);
            let (ca, cb, cc) = (self.code[a], self.code[b], self.code[c]);
            if ca & cb & cc != 0 {
                continue;
            }
            let v = [a, b, c].map(|i| Vtx {
                p: self.cam[i],
                n: self.nrm[i],
            });
            let Some(plane) = Plane::new(frame, &v, item) else {
                continue;
            };
            let clip = (ca | cb | cc) & CLIP_BITS;
            if clip == 0 {
                self.target.triangle(frame, &plane, v);
                continue;
            }
            let (mut a, mut b) = ([Vtx::default(); MAX_POLY], [Vtx::default(); MAX_POLY]);
            a[..3].copy_from_slice(&v);
            let (mut poly, mut scratch) = (&mut a, &mut b);
            let mut len = 3;
            for (bit, pl) in frame.planes[..5].iter().enumerate() {
                if clip & (1 << bit) != 0 {
                    len = clip_polygon(&poly[..len], pl, scratch);
                    std::mem::swap(&mut poly, &mut scratch);
                }
            }
            for k in 1..len.saturating_sub(1) {
                self.target
                    .triangle(frame, &plane, [poly[0], poly[k], poly[k + 1]]);
            }
        }
    }

    /// Deferred shading: one material + Lambert evaluation per covered pixel.
    fn resolve(
        &self,
        camera: &Camera,
        frame: &Frame,
        items: &[DrawItem],
        light: &Lighting,
        out: &mut RgbdImage,
    ) {
        let (w, h) = (frame.width, frame.height);
        out.width = w;
        out.height = h;
        out.rgb.resize(3 * w * h, 0);
        out.depth.resize(w * h, f32::NAN);
        out.mask.resize(w * h, 0);
        let c2w = camera.camera_to_world();
        let r = c2w.rotation.to_matrix();
        let tr = c2w.translation;
        // The light direction in camera axes (the normals are).
        let l = nalgebra::Vector3::from(light.direction.map(f64::from));
        let l = if l.norm() > 0.0 { l.normalize() } else { l };
        let l = (r.transpose() * l).map(|v| v as f32).into();
        let [ax, bx, ay, by] = frame.affine;
        for row in 0..h {
            let ty = (row as f64 + 0.5 - by) / ay;
            for col in 0..w {
                let i = row * w + col;
                let item = self.target.item[i];
                if item == NONE {
                    out.rgb[3 * i..3 * i + 3].fill(0);
                    out.depth[i] = f32::NAN;
                    out.mask[i] = 0;
                    continue;
                }
                let it = &items[item as usize];
                let z = self.target.z[i];
                let d = z as f64;
                let tx = (col as f64 + 0.5 - bx) / ax;
                let p = r * nalgebra::Vector3::new(tx * d, ty * d, d) + tr;
                let base = it.material.colour_at([p.x as f32, p.y as f32, p.z as f32]);
                let rgb = light.shade(base, self.target.normal[i], l);
                out.rgb[3 * i..3 * i + 3].copy_from_slice(&rgb);
                out.depth[i] = z;
                out.mask[i] = it.object_id;
            }
        }
    }
}

impl Frame {
    fn new(camera: &Camera, near: f32, far: f32) -> Self {
        let (ax, bx, ay, by) = camera.pixel_affine();
        let (width, height) = (camera.width(), camera.height());
        let (w, h) = (width as f64, height as f64);
        // The guard band: projected coordinates stay within [-g, size + g].
        let g = w.max(h);
        let p = |a: f64, b: f64, c: f64, d: f64| [a as f32, b as f32, c as f32, d as f32];
        Frame {
            affine: [ax, bx, ay, by],
            near,
            far,
            planes: [
                p(0.0, 0.0, 1.0, -(near as f64)),
                p(ax, 0.0, bx + g, 0.0),
                p(-ax, 0.0, w + g - bx, 0.0),
                p(0.0, ay, by + g, 0.0),
                p(0.0, -ay, h + g - by, 0.0),
                p(0.0, 0.0, -1.0, far as f64),
            ],
            width,
            height,
            guard: g + 16.0,
        }
    }

    fn outcode(&self, c: [f32; 3]) -> u8 {
        let mut code = 0;
        for (bit, pl) in self.planes.iter().enumerate() {
            if plane_dist(pl, c) < 0.0 {
                code |= 1 << bit;
            }
        }
        code
    }

    /// Fixed-point pixel coordinates of a camera-space point (z > 0).
    fn snap(&self, p: [f32; 3]) -> [i64; 2] {
        let [ax, bx, ay, by] = self.affine;
        let (x, y, z) = (p[0] as f64, p[1] as f64, p[2] as f64);
        let u = ax * x / z + bx;
        let v = ay * y / z + by;
        // Round to nearest; coordinates are >= -guard, so shifting them positive makes the
        // truncating cast a floor (and avoids a libm call).
        let snap = |x: f64| ((x + self.guard) * SUB as f64 + 0.5) as i64 - self.guard as i64 * SUB;
        [snap(u), snap(v)]
    }
}

impl Plane {
    /// The triangle's plane `g . p = d` gives `1/z = (g.x s + g.y t + g.z) / d` on the ray
    /// `(s, t, 1)`; `None` for degenerate triangles or planes through the eye (seen edge-on).
    fn new(frame: &Frame, v: &[Vtx; 3], item: u32) -> Option<Self> {
        let p = v.map(|v| v.p.map(f64::from));
        let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
        let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
        let g = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let d = g[0] * p[0][0] + g[1] * p[0][1] + g[2] * p[0][2];
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        let [ax, bx, ay, by] = frame.affine;
        let nsum: [f64; 3] = std::array::from_fn(|k| (v[0].n[k] + v[1].n[k] + v[2].n[k]) as f64);
        let nd = g[0] * nsum[0] + g[1] * nsum[1] + g[2] * nsum[2];
        // The normals face the eye iff they agree with g exactly when the eye is on g's side
        // (d < 0); otherwise this face is seen from behind and is lit from its other side.
        let flip = if nd * d > 0.0 { -1.0 } else { 1.0 };
        Some(Plane {
            pu: g[0] / (ax * d),
            pv: g[1] / (ay * d),
            p0: (g[2] - g[0] * bx / ax - g[1] * by / ay) / d,
            flip,
            item,
        })
    }
}

impl Target {
    /// Draws one (clipped) triangle, every vertex at z >= near and inside the guard band.
    fn triangle(&mut self, frame: &Frame, plane: &Plane, mut v: [Vtx; 3]) {
        let mut s = v.map(|v| frame.snap(v.p));
        let area = orient(s[0], s[1], s[2]);
        if area == 0 {
            return;
        }
        if area < 0 {
            s.swap(1, 2);
            v.swap(1, 2);
        }
        // Perspective-correct normal weights: n / z is affine in screen space (scale is free,
        // the normal is normalised when shading).
        let nw = v.map(|v| v.n.map(|c| c * plane.flip / v.p[2]));
        let (near, far, width) = (frame.near, frame.far, frame.width);
        raster_triangle(s, width, frame.height, |col, row, e| {
            let i = row * width + col;
            let iz = plane.pv * (row as f64 + 0.5) + plane.p0 + plane.pu * (col as f64 + 0.5);
            let z = (1.0 / iz) as f32;
            if !(z >= near && z <= far && z < self.z[i]) {
                return;
            }
            let e = e.map(|e| e as f32);
            self.z[i] = z;
            self.normal[i] =
                std::array::from_fn(|k| e[0] * nw[0][k] + e[1] * nw[1][k] + e[2] * nw[2][k]);
            self.item[i] = plane.item;
        });
    }
}

/// Calls `frag(col, row, [e0, e1, e2])` for every pixel whose centre is inside the triangle `v`
/// (fixed point, `SUB` per pixel, positive orientation), with the top-left rule on edges; `e_k`
/// is the (non-negative) edge function opposite vertex k.
fn raster_triangle(
    v: [[i64; 2]; 3],
    width: usize,
    height: usize,
    mut frag: impl FnMut(usize, usize, [i64; 3]),
) {
    debug_assert!(orient(v[0], v[1], v[2]) > 0);
    let half = SUB / 2;
    let lo = |k: usize| v.iter().map(|p| p[k]).min().unwrap_or(0);
    let hi = |k: usize| v.iter().map(|p| p[k]).max().unwrap_or(0);
    // Pixels whose centre c = i * SUB + half lies in [lo, hi].
    let first = |m: i64| (-(half - m).div_euclid(SUB)).max(0);
    let last = |m: i64, size: usize| (m - half).div_euclid(SUB).min(size as i64 - 1);
    let (c0, c1) = (first(lo(0)), last(hi(0), width));
    let (r0, r1) = (first(lo(1)), last(hi(1), height));
    if c0 > c1 || r0 > r1 {
        return;
    }
    let start = [c0 * SUB + half, r0 * SUB + half];
    // Edge k runs from vertex k+1 to k+2; inside is E >= 0, with E = 0 only on top-left edges.
    let mut e_row = [0i64; 3];
    let mut step_x = [0i64; 3];
    let mut step_y = [0i64; 3];
    for k in 0..3 {
        let (a, b) = (v[(k + 1) % 3], v[(k + 2) % 3]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let top_left = dy < 0 || (dy == 0 && dx > 0);
        e_row[k] = dx * (start[1] - a[1]) - dy * (start[0] - a[0]) - i64::from(!top_left);
        step_x[k] = -dy * SUB;
        step_y[k] = dx * SUB;
    }
    for row in r0..=r1 {
        // The row's span, solved exactly from e_k + step_x[k] * n >= 0 (same set as testing
        // every pixel, without the tests).
        let (mut lo, mut hi) = (0, c1 - c0);
        for k in 0..3 {
            let (e, s) = (e_row[k], step_x[k]);
            match s.signum() {
                1 => lo = lo.max(-e.div_euclid(s)),
                -1 => hi = hi.min(e.div_euclid(-s)),
                _ if e < 0 => hi = -1,
                _ => {}
            }
        }
        if lo <= hi {
            let mut e: [i64; 3] = std::array::from_fn(|k| e_row[k] + step_x[k] * lo);
            for col in c0 + lo..=c0 + hi {
                frag(col as usize, row as usize, e);
                for k in 0..3 {
                    e[k] += step_x[k];
                }
            }
        }
        for k in 0..3 {
            e_row[k] += step_y[k];
        }
    }
}

/// One Sutherland-Hodgman pass; intersections are always computed from the inside vertex
/// towards the outside one, so a shared edge is cut at the same point by both its triangles.
fn clip_polygon(poly: &[Vtx], pl: &[f32; 4], out: &mut [Vtx; MAX_POLY]) -> usize {
    let mut len = 0;
    let mut push = |v: Vtx| {
        if len < MAX_POLY {
            out[len] = v;
            len += 1;
        }
    };
    for (k, &cur) in poly.iter().enumerate() {
        let next = poly[(k + 1) % poly.len()];
        let (dc, dn) = (plane_dist(pl, cur.p), plane_dist(pl, next.p));
        let (ic, inn) = (dc >= 0.0, dn >= 0.0);
        if ic {
            push(cur);
        }
        if ic != inn {
            let (a, b, da, db) = if ic {
                (cur, next, dc, dn)
            } else {
                (next, cur, dn, dc)
            };
            let t = da / (da - db);
            let lerp = |x: [f32; 3], y: [f32; 3]| std::array::from_fn(|i| x[i] + t * (y[i] - x[i]));
            push(Vtx {
                p: lerp(a.p, b.p),
                n: lerp(a.n, b.n),
            });
        }
    }
    len
}

fn plane_dist(pl: &[f32; 4], p: [f32; 3]) -> f32 {
    pl[0] * p[0] + pl[1] * p[1] + pl[2] * p[2] + pl[3]
}

fn dot3(a: &[f32], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Twice the signed area of (a, b, c) in fixed point (positive: clockwise on screen, y down).
fn orient(a: [i64; 2], b: [i64; 2], c: [i64; 2]) -> i64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

#[cfg(test)]
#[path = "rasterise_tests.rs"]
mod tests;
