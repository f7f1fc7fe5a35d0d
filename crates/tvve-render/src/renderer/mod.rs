//! The point-cloud renderer: a signed float z-buffer per view, RVT-2's min-depth splat, then the
//! 10 feature channels. Replaces RVT-2's CUDA `render_feature_pointcloud` without its quirk that
//! points behind the eye win the depth test (anchors note §2a): they are culled here.
//!
//! Per view: (1) [`raster`]: every point is projected and its key `(depth bits << 32) | index`
//! min-reduced into its pixel, so the nearest point wins and ties go to the lowest index
//! (deterministic); (2) [`splat`]: each pixel takes the minimum key over its splat
//! neighbourhood; (3) [`features`]: the winner's features are written. Views run in parallel
//! (rayon), and a [`Renderer`] keeps its buffers between calls.

mod features;
mod raster;
mod splat;

use rayon::prelude::*;
use tvve_geom::{Camera, Cube, PointCloud};

use crate::features::FEATURE_CHANNELS;
use crate::projector::Projector;
use crate::{FeatureImages, RenderError, RenderOptions};
use features::{SplattedView, write_location};
use raster::{PackedPoints, coordinate_scale, rasterise};
use splat::Splat;

/// Key of a pixel no point covers (every real key is smaller).
const EMPTY: u64 = u64::MAX;

/// Reusable render state: the packed cloud and one z-buffer per view.
#[derive(Debug, Default)]
pub struct Renderer {
    options: RenderOptions,
    points: PackedPoints,
    scratch: Vec<ViewScratch>,
}

#[derive(Debug, Default, Clone)]
struct ViewScratch {
    zbuf: Vec<u64>,
    row: Vec<u64>,
}

impl Renderer {
    /// A renderer with the given splat settings.
    pub fn new(options: RenderOptions) -> Self {
        Renderer {
            options,
            points: PackedPoints::default(),
            scratch: Vec::new(),
        }
    }

    /// The settings.
    pub fn options(&self) -> RenderOptions {
        self.options
    }

    /// Renders `cloud` (cube frame) into one feature image per camera. All cameras must share
    /// one image size.
    pub fn render(
        &mut self,
        cloud: &PointCloud<Cube>,
        cameras: &[Camera],
    ) -> Result<FeatureImages, RenderError> {
        let mut out = FeatureImages::default();
        self.render_into(cloud, cameras, &mut out)?;
        Ok(out)
    }

    /// Like [`Self::render`], reusing `out`'s allocation (and its constant pixel-location
    /// channels when the shape is unchanged).
    pub fn render_into(
        &mut self,
        cloud: &PointCloud<Cube>,
        cameras: &[Camera],
        out: &mut FeatureImages,
    ) -> Result<(), RenderError> {
        let (width, height) = check_inputs(cloud, cameras)?;
        let views = cameras.len();
        let projectors: Vec<Projector> = cameras.iter().map(Projector::new).collect();
        let n = width * height;
        self.scratch.resize_with(views, ViewScratch::default);
        let write_loc = out.needs_location(views, width, height);
        out.resize(views, width, height);
        pack_points(&mut self.points, cloud);
        let points = &self.points;
        let splat = Splat::new(&self.options);
        out.data
            .par_chunks_mut(FEATURE_CHANNELS * n)
            .zip(out.point_index.par_chunks_mut(n))
            .zip(self.scratch.par_iter_mut())
            .zip(projectors.par_iter())
            .enumerate()
            .for_each(|(view, (((data, index), scratch), proj))| {
                render_view(cloud, points, proj, &splat, scratch, data, index);
                if write_loc {
                    write_location(view, views, width, height, data);
                }
            });
        out.location_for = Some((views, width, height));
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

// The two per-view passes are compiled at every SIMD level and run at `tvve_simd`'s active one
// (the CPU's best unless `TVVE_SIMD` names another); `*_at` runs a given level's, for the
// test that every level gives the same images. Callees are `#[inline(always)]` so that
// they inherit the level's features.
tvve_simd::simd_dispatched! {
    /// Copies the cloud into [`PackedPoints`] with RVT-2's coordinate scale.
    fn pack_points / pack_points_at(points: &mut PackedPoints, cloud: &PointCloud<Cube>) {
        points.fill(cloud, coordinate_scale(cloud.xyz()));
    }
}

tvve_simd::simd_dispatched! {
    /// Raster, splat and features of one view.
    fn render_view / render_view_at(
        cloud: &PointCloud<Cube>,
        points: &PackedPoints,
        proj: &Projector,
        splat: &Splat,
        scratch: &mut ViewScratch,
        data: &mut [f32],
        index: &mut [u32],
    ) {
        rasterise(points, proj, &mut scratch.zbuf);
        let n = proj.width * proj.height;
        let resolved = SplattedView {
            zbuf: &scratch.zbuf[..n],
            splat,
            width: proj.width,
            height: proj.height,
        };
        resolved.write_point_features(cloud, points.norm, data, index, &mut scratch.row);
    }
}

fn check_inputs(
    cloud: &PointCloud<Cube>,
    cameras: &[Camera],
) -> Result<(usize, usize), RenderError> {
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
    // Pixel indices are computed in i32 in the raster loop.
    if width
        .checked_mul(height)
        .is_none_or(|n| n >= i32::MAX as usize)
    {
        return Err(RenderError::ViewTooLarge { width, height });
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use tvve_geom::{LookAtParams, Projection, SeededRng, cube_cameras};
    use tvve_simd::SimdLevel;

    /// Every SIMD level this CPU has gives the portable path's images bit for bit, and so do
    /// the packed points.
    #[test]
    fn every_level_gives_the_portable_images() {
        let mut rng = SeededRng::new(3);
        let xyz = (0..5000)
            .map(|_| [0; 3].map(|_: i32| rng.uniform(-1.2, 1.2) as f32))
            .collect();
        let rgb = (0..5000)
            .map(|_| [0; 3].map(|_: i32| rng.next_f64() as f32))
            .collect();
        let cloud = PointCloud::<Cube>::new(xyz, rgb).unwrap();
        let mut cams = cube_cameras(64).unwrap();
        cams.push(
            LookAtParams {
                theta: 1.0,
                phi: 2.0,
                r: 2.0,
                theta_up: 0.0,
                phi_up: 0.0,
            }
            .camera(Projection::Perspective { fov_y_deg: 50.0 }, 64)
            .unwrap(),
        );
        for options in [
            RenderOptions::rvt2(224),
            RenderOptions {
                splat_radius_px: 2.5,
            },
        ] {
            let mut points = PackedPoints::default();
            points.fill(&cloud, coordinate_scale(cloud.xyz()));
            let splat = Splat::new(&options);
            let n = 64 * 64;
            let render_at = |level: SimdLevel, proj: &Projector| {
                let mut data = vec![0.0; FEATURE_CHANNELS * n];
                let mut index = vec![0; n];
                let mut scratch = ViewScratch::default();
                // SAFETY: `available` lists only levels this CPU has.
                unsafe {
                    render_view_at(
                        level,
                        &cloud,
                        &points,
                        proj,
                        &splat,
                        &mut scratch,
                        &mut data,
                        &mut index,
                    )
                };
                (data.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), index)
            };
            for level in SimdLevel::available() {
                let mut packed = PackedPoints::default();
                // SAFETY: as above.
                unsafe { pack_points_at(level, &mut packed, &cloud) };
                assert!(packed == points, "packed points at {level}");
                for cam in &cams {
                    let proj = Projector::new(cam);
                    let (data, index) = render_at(level, &proj);
                    assert!(index.iter().any(|&i| i != u32::MAX));
                    assert!(
                        render_at(SimdLevel::Portable, &proj) == (data, index),
                        "{level}"
                    );
                }
            }
        }
    }
}
