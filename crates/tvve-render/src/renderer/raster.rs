//! The z-buffer pass: every point projected and its key `(depth bits << 32) | index`
//! min-reduced into its pixel, so the nearest point wins and ties go to the lowest index.

use tvve_geom::{Cube, PointCloud};

use super::EMPTY;
use crate::projector::Projector;

/// The cloud's coordinates as separate arrays, so that the projection loop vectorises.
#[derive(Debug, Default, PartialEq)]
pub(super) struct PackedPoints {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// RVT-2's `norm_corr` factor for this cloud.
    pub(super) norm: f32,
}

impl PackedPoints {
    /// Copies the coordinates of `cloud` and remembers its `norm`.
    #[inline(always)]
    pub(super) fn fill(&mut self, cloud: &PointCloud<Cube>, norm: f32) {
        let xyz = cloud.xyz();
        for (axis, out) in [&mut self.x, &mut self.y, &mut self.z]
            .into_iter()
            .enumerate()
        {
            out.clear();
            out.extend(xyz.iter().map(|p| p[axis]));
        }
        self.norm = norm;
    }
}

/// RVT-2's `norm_corr`: coordinates are divided by the largest finite |coordinate| of the cloud.
#[inline(always)]
pub(super) fn coordinate_scale(xyz: &[[f32; 3]]) -> f32 {
    // For non-negative floats the bit patterns order like the values, and an integer max has no
    // NaN rules: this loop vectorises, the float version is one long dependency chain.
    let max_bits = xyz
        .iter()
        .flatten()
        .map(|v| v.to_bits() & 0x7FFF_FFFF)
        .map(|bits| if bits < 0x7F80_0000 { bits } else { 0 })
        .fold(0u32, u32::max);
    let m = f32::from_bits(max_bits);
    if m > 0.0 { 1.0 / m } else { 1.0 }
}

/// Points projected per block before their keys are scattered: the projection loop has no
/// branches and the scatter loop no tests.
const BLOCK: usize = 256;

/// Fills `zbuf` (`width * height` pixels plus one slot that absorbs culled points) with the
/// nearest point's key per pixel, [`EMPTY`] where none.
#[inline(always)]
pub(super) fn rasterise(points: &PackedPoints, proj: &Projector, zbuf: &mut Vec<u64>) {
    zbuf.clear();
    zbuf.resize(proj.width * proj.height + 1, EMPTY);
    if proj.perspective {
        rasterise_with::<true>(points, proj, zbuf)
    } else {
        rasterise_with::<false>(points, proj, zbuf)
    }
}

#[inline(always)]
fn rasterise_with<const PERSPECTIVE: bool>(
    points: &PackedPoints,
    proj: &Projector,
    zbuf: &mut [u64],
) {
    let discard = (zbuf.len() - 1) as u32;
    let mut pixels = [0u32; BLOCK];
    let mut keys = [0u64; BLOCK];
    let blocks = points
        .x
        .chunks(BLOCK)
        .zip(points.y.chunks(BLOCK))
        .zip(points.z.chunks(BLOCK));
    for (block, ((xs, ys), zs)) in blocks.enumerate() {
        let base = (block * BLOCK) as u64;
        let lanes = pixels
            .iter_mut()
            .zip(keys.iter_mut())
            .zip(xs.iter().zip(ys).zip(zs));
        for (j, ((pixel, key), ((&x, &y), &z))) in lanes.enumerate() {
            let (p, depth, inside) = proj.pixel_unchecked::<PERSPECTIVE>(x, y, z);
            *pixel = if inside { p } else { discard };
            // depth >= 0 when inside, so its bit pattern orders like the value; + 0.0 folds
            // -0.0 into +0.0.
            *key = (((depth + 0.0).to_bits() as u64) << 32) | (base + j as u64);
        }
        for (&pixel, &key) in pixels.iter().zip(&keys).take(xs.len()) {
            let slot = &mut zbuf[pixel as usize];
            *slot = (*slot).min(key);
        }
    }
}
