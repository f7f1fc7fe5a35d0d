//! The point-cloud renderer: a signed float z-buffer per view, RVT-2's min-depth splat, then the
//! 10 feature channels. Replaces RVT-2's CUDA `render_feature_pointcloud` without its quirk that
//! points behind the eye win the depth test (anchors note §2a): they are culled here.
//!
//! Per view: (1) every point is projected and its key `(depth bits << 32) | index` min-reduced
//! into its pixel, so the nearest point wins and ties go to the lowest index (deterministic);
//! (2) each pixel takes the minimum key over its splat neighbourhood; (3) the winner's features
//! are written. Views run in parallel (rayon), and a [`Renderer`] keeps its buffers between calls.

use rayon::prelude::*;
use tvve_geom::{Camera, Cube, PointCloud};

use crate::features::{FEATURE_CHANNELS, channel};
use crate::projector::Projector;
use crate::{FeatureImages, RenderError, RenderOptions};

const EMPTY: u64 = u64::MAX;

/// Reusable render state: one key buffer pair per view.
#[derive(Debug, Default)]
pub struct Renderer {
    options: RenderOptions,
    scratch: Vec<ViewScratch>,
}

#[derive(Debug, Default, Clone)]
struct ViewScratch {
    zbuf: Vec<u64>,
    splat: Vec<u64>,
}

impl Renderer {
    /// A renderer with the given splat settings.
    pub fn new(options: RenderOptions) -> Self {
        Renderer {
            options,
            scratch: Vec::new(),
        }
    }

    /// The settings.
    pub fn options(&self) -> RenderOptions {
        self.options
    }

    /// Renders `cloud` (cube frame) into one feature image per camera. All cameras must share
    /// one image size.
    pub fn render(&mut self, cloud: &PointCloud<Cube>, cameras: &[Camera]) -> Result<FeatureImages, RenderError> {
        let mut out = FeatureImages::default();
        self.render_into(cloud, cameras, &mut out)?;
        Ok(out)
    }

    /// Like [`Self::render`], reusing `out`'s allocation.
    pub fn render_into(
        &mut self,
        cloud: &PointCloud<Cube>,
        cameras: &[Camera],
        out: &mut FeatureImages,
    ) -> Result<(), RenderError> {
        let (width, height) = check_inputs(cloud, cameras)?;
        let projectors: Vec<Projector> = cameras.iter().map(Projector::new).collect();
        let n = width * height;
        self.scratch.resize_with(cameras.len(), ViewScratch::default);
        out.resize(cameras.len(), width, height);
        let norm = coordinate_scale(cloud.xyz());
        let offsets = self.options.splat_offsets();
        let views = cameras.len();
        out.data
            .par_chunks_mut(FEATURE_CHANNELS * n)
            .zip(out.point_index.par_chunks_mut(n))
            .zip(self.scratch.par_iter_mut())
            .zip(projectors.par_iter())
            .enumerate()
            .for_each(|(view, (((data, index), scratch), proj))| {
                scratch.zbuf.clear();
                scratch.zbuf.resize(n, EMPTY);
                rasterise(cloud.xyz(), proj, &mut scratch.zbuf);
                splat(&scratch.zbuf, &mut scratch.splat, width, height, &offsets);
                let loc = PixelLocation::new(view, views);
                write_features(cloud, &scratch.splat, norm, width, height, loc, data, index);
            });
        Ok(())
    }

    /// Renders a batch of clouds, each with its own cameras, in parallel over the batch.
    pub fn render_batch(
        options: RenderOptions,
        jobs: &[(&PointCloud<Cube>, &[Camera])],
    ) -> Result<Vec<FeatureImages>, RenderError> {
        jobs.par_iter()
            .map_init(
                || Renderer::new(options),
                |r, (cloud, cams)| r.render(cloud, cams),
            )
            .collect()
    }
}

fn check_inputs(cloud: &PointCloud<Cube>, cameras: &[Camera]) -> Result<(usize, usize), RenderError> {
    if cloud.is_empty() {
        return Err(RenderError::EmptyCloud);
    }
    let limit = u32::MAX as usize - 1;
    if cloud.len() > limit {
        return Err(RenderError::TooManyPoints {
            points: cloud.len(),
            limit,
        });
    }
    let first = cameras.first().ok_or(RenderError::NoViews)?;
    let (width, height) = (first.width(), first.height());
    for (view, c) in cameras.iter().enumerate() {
        if c.width() != width || c.height() != height {
            return Err(RenderError::MixedSizes {
                view,
                width,
                height,
                got_width: c.width(),
                got_height: c.height(),
            });
        }
    }
    Ok((width, height))
}

/// RVT-2's `norm_corr`: coordinates are divided by the largest |coordinate| of the cloud.
fn coordinate_scale(xyz: &[[f32; 3]]) -> f32 {
    let m = xyz
        .iter()
        .flat_map(|p| p.iter())
        .filter(|v| v.is_finite())
        .fold(0.0f32, |m, v| m.max(v.abs()));
    if m > 0.0 { 1.0 / m } else { 1.0 }
}

/// Z-buffer pass: nearest point per pixel, lowest index on equal depth.
fn rasterise(xyz: &[[f32; 3]], proj: &Projector, zbuf: &mut [u64]) {
    for (i, p) in xyz.iter().enumerate() {
        if let Some((pixel, depth)) = proj.pixel(p) {
            // depth >= 0, so its bit pattern orders like the value; + 0.0 folds -0.0 into +0.0.
            let key = (((depth + 0.0).to_bits() as u64) << 32) | i as u64;
            let slot = &mut zbuf[pixel];
            if key < *slot {
                *slot = key;
            }
        }
    }
}

/// Splat pass: each pixel takes the nearest point among those covering it.
fn splat(zbuf: &[u64], out: &mut Vec<u64>, width: usize, height: usize, offsets: &[(isize, isize)]) {
    out.clear();
    out.extend_from_slice(zbuf);
    for &(dy, dx) in offsets {
        if dy == 0 && dx == 0 {
            continue;
        }
        let rows = (0.max(-dy) as usize)..(height as isize - 0.max(dy)).max(0) as usize;
        let cols = (0.max(-dx) as usize)..(width as isize - 0.max(dx)).max(0) as usize;
        for r in rows {
            let src_row = (r as isize + dy) as usize;
            let dst = &mut out[r * width + cols.start..r * width + cols.end];
            let s0 = (src_row * width) as isize + cols.start as isize + dx;
            let src = &zbuf[s0 as usize..s0 as usize + dst.len()];
            for (d, s) in dst.iter_mut().zip(src) {
                *d = (*d).min(*s);
            }
        }
    }
}

/// The constant pixel-location channels of one view.
#[derive(Clone, Copy)]
struct PixelLocation {
    view_value: f32,
}

impl PixelLocation {
    fn new(view: usize, views: usize) -> Self {
        PixelLocation {
            view_value: linspace_at(view, views),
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

#[allow(clippy::too_many_arguments)]
fn write_features(
    cloud: &PointCloud<Cube>,
    keys: &[u64],
    norm: f32,
    width: usize,
    height: usize,
    loc: PixelLocation,
    data: &mut [f32],
    index: &mut [u32],
) {
    let n = width * height;
    let (planes, rest) = data.split_at_mut(channel::DEPTH * n);
    let (depth_plane, loc_planes) = rest.split_at_mut(n);
    let (xyz, rgb) = (cloud.xyz(), cloud.rgb());
    let mut depth_sum = 0.0f64;
    let mut valid = 0usize;
    for (pixel, &key) in keys.iter().enumerate() {
        if key == EMPTY {
            for c in 0..channel::DEPTH {
                planes[c * n + pixel] = 0.0;
            }
            depth_plane[pixel] = -1.0;
            index[pixel] = u32::MAX;
            continue;
        }
        let i = (key & 0xFFFF_FFFF) as usize;
        let depth = f32::from_bits((key >> 32) as u32);
        let (p, c) = (xyz[i], rgb[i]);
        planes[pixel] = p[0] * norm;
        planes[n + pixel] = p[1] * norm;
        planes[2 * n + pixel] = p[2] * norm;
        planes[3 * n + pixel] = c[0];
        planes[4 * n + pixel] = c[1];
        planes[5 * n + pixel] = c[2];
        depth_plane[pixel] = depth;
        index[pixel] = i as u32;
        depth_sum += depth as f64;
        valid += 1;
    }
    if valid > 0 {
        let mean = (depth_sum / valid as f64) as f32;
        for (d, &i) in depth_plane.iter_mut().zip(index.iter()) {
            if i != u32::MAX {
                *d -= mean;
            }
        }
    }
    let (view_plane, rc) = loc_planes.split_at_mut(n);
    let (row_plane, col_plane) = rc.split_at_mut(n);
    view_plane.fill(loc.view_value);
    for r in 0..height {
        let rv = linspace_at(r, height);
        row_plane[r * width..(r + 1) * width].fill(rv);
        for (c, v) in col_plane[r * width..(r + 1) * width].iter_mut().enumerate() {
            *v = linspace_at(c, width);
        }
    }
}
