//! The feature pass: the splatted winner of every pixel becomes its 10 channels (RVT-2
//! semantics; see [`crate::channel`]).

use tvve_geom::{Cube, PointCloud};

use super::EMPTY;
use super::splat::Splat;
use crate::features::channel;

/// A z-buffer resolved through the splat, row by row.
pub(super) struct SplattedView<'a> {
    pub(super) zbuf: &'a [u64],
    pub(super) splat: &'a Splat,
    pub(super) width: usize,
    pub(super) height: usize,
}

impl SplattedView<'_> {
    /// Writes channels 0-6 of one view (`data` holds its 10 planes) and the point index per
    /// pixel. `row` is scratch space.
    #[inline(always)]
    pub(super) fn write_point_features(
        &self,
        cloud: &PointCloud<Cube>,
        norm: f32,
        data: &mut [f32],
        index: &mut [u32],
        row: &mut Vec<u64>,
    ) {
        let n = self.width * self.height;
        let (mut depth_sum, mut valid) = (0.0f64, 0usize);
        let mut planes = data.chunks_exact_mut(n);
        let mut plane = || {
            planes
                .next()
                .expect("the feature buffer holds 10 planes per view")
        };
        let [x, y, z, r, g, b, depth] = [
            plane(),
            plane(),
            plane(),
            plane(),
            plane(),
            plane(),
            plane(),
        ];
        let w = self.width;
        row.resize(w, EMPTY);
        // A plain loop, not a closure: it must inline into the caller's SIMD code paths.
        for rr in 0..self.height {
            self.splat.row(self.zbuf, w, self.height, rr, row);
            let keys = &row[..];
            let span = rr * w..(rr + 1) * w;
            let out = (
                &mut x[span.clone()],
                &mut y[span.clone()],
                &mut z[span.clone()],
            );
            let (xs, ys, zs) = out;
            let (rs, gs, bs) = (
                &mut r[span.clone()],
                &mut g[span.clone()],
                &mut b[span.clone()],
            );
            let (ds, is) = (&mut depth[span.clone()], &mut index[span]);
            for (c, &key) in keys.iter().enumerate() {
                let (f, d, i) = if key == EMPTY {
                    ([0.0; 6], -1.0, u32::MAX)
                } else {
                    let i = (key & 0xFFFF_FFFF) as u32;
                    let d = f32::from_bits((key >> 32) as u32);
                    depth_sum += d as f64;
                    valid += 1;
                    let (p, c) = (cloud.xyz()[i as usize], cloud.rgb()[i as usize]);
                    (
                        [p[0] * norm, p[1] * norm, p[2] * norm, c[0], c[1], c[2]],
                        d,
                        i,
                    )
                };
                xs[c] = f[0];
                ys[c] = f[1];
                zs[c] = f[2];
                rs[c] = f[3];
                gs[c] = f[4];
                bs[c] = f[5];
                ds[c] = d;
                is[c] = i;
            }
        }
        // RVT-2 subtracts the mean depth over the pixels that show a point. Raw depths are >= 0,
        // so the -1 of empty pixels tells them apart.
        if valid > 0 {
            let mean = (depth_sum / valid as f64) as f32;
            depth
                .iter_mut()
                .for_each(|d| *d = if *d >= 0.0 { *d - mean } else { -1.0 });
        }
    }
}

/// `np.linspace(-1, 1, n)[i]`.
fn linspace_at(i: usize, n: usize) -> f32 {
    if n <= 1 {
        -1.0
    } else {
        (-1.0 + 2.0 * i as f64 / (n - 1) as f64) as f32
    }
}

/// Channels 7-9 (view index, row, column as `linspace(-1, 1, ..)`), constant per shape.
pub(super) fn write_location(
    view: usize,
    views: usize,
    width: usize,
    height: usize,
    data: &mut [f32],
) {
    let n = width * height;
    let loc = &mut data[channel::VIEW * n..];
    let (view_plane, rc) = loc.split_at_mut(n);
    let (row_plane, col_plane) = rc.split_at_mut(n);
    view_plane.fill(linspace_at(view, views));
    let cols: Vec<f32> = (0..width).map(|c| linspace_at(c, width)).collect();
    for r in 0..height {
        row_plane[r * width..(r + 1) * width].fill(linspace_at(r, height));
        col_plane[r * width..(r + 1) * width].copy_from_slice(&cols);
    }
}
