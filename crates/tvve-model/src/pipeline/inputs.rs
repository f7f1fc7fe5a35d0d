//! Host-side inputs of a step: the observation and target types, and their preparation for one
//! stage (crop, frame change, rendering, ground-truth heatmaps, FPS points for MVEP). Pure
//! geometry, parallel over the batch; no burn here.

use nalgebra::Vector3;
use rayon::prelude::*;
use tvve_geom::{
    Camera, Cube, CubePoint, PointCloud, SceneBounds, SeededRng, Similarity, World, WorldPoint,
    farthest_point_sampling,
};
use tvve_render::{FeatureImages, GT_SIGMA_PX, GtHeatmap, RenderOptions, Renderer, gt_heatmaps};

use crate::ModelError;

/// The instruction as the model's text encoder expects it.
#[derive(Debug, Clone, PartialEq)]
pub enum Language {
    /// Word ids and padding mask (learned embedding), `max_tokens` long.
    Tokens {
        /// Ids.
        ids: Vec<i64>,
        /// True = padding.
        pad: Vec<bool>,
    },
    /// Precomputed token features `[tokens, dim]` row-major (MiniLM), with padding mask.
    Features {
        /// Values.
        values: Vec<f32>,
        /// True = padding, one per token.
        pad: Vec<bool>,
    },
}

/// What the policy sees at one keyframe step.
#[derive(Debug, Clone)]
pub struct Observation {
    /// The fused RGB-D cloud in the world frame (rgb in [0, 1]).
    pub cloud: PointCloud<World>,
    /// Proprioception, `proprio_dim` long.
    pub proprio: Vec<f32>,
    /// The instruction.
    pub language: Language,
    /// Task index (< `num_tasks`).
    pub task: usize,
}

/// The next keyframe, as training labels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionTarget {
    /// Gripper position, world frame.
    pub position: WorldPoint,
    /// Rotation bins (x, y, z), each < `rotation_bins`.
    pub rotation_bins: [usize; 3],
    /// Gripper open after the move.
    pub gripper_open: bool,
    /// Plan ignoring collisions.
    pub ignore_collisions: bool,
}

/// One sample prepared for one stage.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The cloud in this stage's render frame.
    pub cloud: PointCloud<Cube>,
    /// The cameras it was rendered with.
    pub cameras: Vec<Camera>,
    /// The rendered views.
    pub images: FeatureImages,
    /// Target heatmaps (with a target).
    pub targets: Option<Vec<GtHeatmap>>,
    /// Continuous pixel `(u, v)` of the target in each view, projected even when outside the
    /// image (None behind a camera or without a target).
    pub target_pixels: Vec<Option<(f64, f64)>>,
}

/// Stage 1: crop to `bounds`, place in the cube, render the fixed views.
pub fn prepare_stage1(
    obs: &Observation,
    target: Option<&ActionTarget>,
    bounds: &SceneBounds,
    cameras: &[Camera],
    render: RenderOptions,
) -> Result<(Prepared, Similarity<World, Cube>), ModelError> {
    let mut cloud = obs.cloud.clone();
    cloud.drop_non_finite();
    cloud
        .crop(bounds)
        .map_err(|e| ModelError::input("observation cloud", e.to_string()))?;
    let to_cube = Similarity::place_in_cube(bounds);
    let cube = to_cube.apply_cloud(&cloud);
    let target_cube = target.map(|t| to_cube.apply(t.position));
    Ok((render_stage(cube, target_cube, cameras, render)?, to_cube))
}

/// Stage 2: the stage-1 cube cloud zoomed around `centre`, rendered with `cameras`.
pub fn prepare_stage2(
    stage1_cloud: &PointCloud<Cube>,
    zoom: &Similarity<Cube, Cube>,
    target_cube: Option<CubePoint>,
    cameras: &[Camera],
    render: RenderOptions,
) -> Result<Prepared, ModelError> {
    let cloud = zoom.apply_cloud(stage1_cloud);
    render_stage(cloud, target_cube.map(|t| zoom.apply(t)), cameras, render)
}

fn render_stage(
    cloud: PointCloud<Cube>,
    target: Option<CubePoint>,
    cameras: &[Camera],
    render: RenderOptions,
) -> Result<Prepared, ModelError> {
    let images = Renderer::new(render).render(&cloud, cameras)?;
    let (targets, target_pixels) = match target {
        Some(t) => {
            let p = Vector3::from(t.xyz);
            let maps = gt_heatmaps(p, cameras, GT_SIGMA_PX)?;
            let pixels = cameras
                .iter()
                .map(|c| c.project(p).map(|ip| (ip.u, ip.v)))
                .collect();
            (Some(maps), pixels)
        }
        None => (None, vec![None; cameras.len()]),
    };
    Ok(Prepared {
        cloud,
        cameras: cameras.to_vec(),
        images,
        targets,
        target_pixels,
    })
}

/// MVEP's input: `n` points `(xyz, rgb)` by farthest point sampling. Clouds larger than
/// `8 n` are first thinned to a seeded uniform subset of `8 n` points, which keeps FPS (cost
/// `O(points * n)`) within the step budget while preserving its coverage.
pub fn mvep_points(cloud: &PointCloud<Cube>, n: usize, seed: u64) -> Vec<[f32; 6]> {
    let limit = 8 * n;
    let (xyz, rgb): (Vec<[f32; 3]>, Vec<[f32; 3]>) = if cloud.len() > limit {
        let mut rng = SeededRng::new(seed);
        let picked: Vec<usize> = (0..limit).map(|_| rng.below(cloud.len())).collect();
        picked
            .iter()
            .map(|&i| (cloud.xyz()[i], cloud.rgb()[i]))
            .unzip()
    } else {
        (cloud.xyz().to_vec(), cloud.rgb().to_vec())
    };
    if xyz.is_empty() {
        return vec![[0.0; 6]; n];
    }
    farthest_point_sampling(&xyz, n, seed)
        .into_iter()
        .map(|i| {
            let (p, c) = (xyz[i], rgb[i]);
            [p[0], p[1], p[2], c[0], c[1], c[2]]
        })
        .collect()
}

/// A sample prepared for stage 1 and its world-to-cube map.
pub(crate) type Stage1 = (Prepared, Similarity<World, Cube>);

/// Prepares stage 1 for a batch in parallel.
pub(crate) fn prepare_stage1_batch(
    observations: &[Observation],
    targets: Option<&[ActionTarget]>,
    bounds: &SceneBounds,
    cameras: &[Camera],
    render: RenderOptions,
) -> Result<Vec<Stage1>, ModelError> {
    observations
        .par_iter()
        .enumerate()
        .map(|(i, obs)| prepare_stage1(obs, targets.map(|t| &t[i]), bounds, cameras, render))
        .collect()
}
