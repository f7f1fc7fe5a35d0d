//! The public types of a step: where stage-2 views come from, the step options, the losses and
//! outputs of a training pass, and the action of an inference step with its timings.

use burn::tensor::Tensor;
use serde::Serialize;
use tvve_geom::{Camera, Cube, LookAtParams, Pose, SceneBounds, Similarity, World};
use tvve_render::FeatureImages;

use crate::layers::to_vec;
use crate::mvep::{MvepOutput, VIEW_PARAMS};
use crate::taskmoe::RoutingStats;

/// Where the stage-2 views come from (the paper's view ablation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ViewSource {
    /// MVEP's views (sampled or its mean, see [`StepOptions::sample_views`]).
    Learned,
    /// The three fixed cube views of stage 1 (RVT-2's stage 2).
    Fixed,
    /// Uniformly random views in MVEP's ranges.
    Random,
}

impl ViewSource {
    /// The CLI and table name: `learned`, `fixed` or `random`.
    pub fn name(self) -> &'static str {
        match self {
            ViewSource::Learned => "learned",
            ViewSource::Fixed => "fixed",
            ViewSource::Random => "random",
        }
    }
}

/// How a step runs.
#[derive(Debug, Clone)]
pub struct StepOptions {
    /// Stage-2 views.
    pub views: ViewSource,
    /// With learned views: sample from the policy (PPO) instead of taking its mean.
    pub sample_views: bool,
    /// Add the training noise (+- `zoom_noise`) to the zoom centre.
    pub zoom_noise: bool,
    /// Seed of every random choice of the step (noise, samples, FPS, random views).
    pub seed: u64,
    /// Scene bounds the cloud is cropped to and normalised by.
    pub bounds: SceneBounds,
    /// Teacher forcing with rotation-bin noise (`head.teacher_noise_bins`); training only.
    pub teacher_noise: bool,
}

impl StepOptions {
    /// Stage-1 training: fixed views, zoom noise on.
    pub fn training(seed: u64, bounds: SceneBounds) -> Self {
        StepOptions {
            views: ViewSource::Fixed,
            sample_views: false,
            zoom_noise: true,
            seed,
            bounds,
            teacher_noise: true,
        }
    }

    /// Inference with learned, deterministic views.
    pub fn inference(bounds: SceneBounds) -> Self {
        StepOptions {
            views: ViewSource::Learned,
            sample_views: false,
            zoom_noise: false,
            seed: 0,
            bounds,
            teacher_noise: false,
        }
    }
}

/// Per-sample losses `[batch]` and the TaskMoE total `[1]`.
#[derive(Debug, Clone)]
pub struct LossTerms {
    /// Stage-1 heatmaps.
    pub coarse: Tensor<1>,
    /// Stage-2 heatmaps.
    pub fine: Tensor<1>,
    /// Three rotation axes.
    pub rotation: Tensor<1>,
    /// Gripper open.
    pub gripper: Tensor<1>,
    /// Ignore collisions.
    pub collision: Tensor<1>,
    /// TaskMoE auxiliary terms of both MVTs.
    pub moe: Tensor<1>,
    /// The floor of `coarse + fine`: the entropy of their soft targets (constant).
    pub heatmap_floor: Tensor<1>,
    /// The floor of `coarse` alone (the part of `heatmap_floor` from stage 1).
    pub coarse_floor: Tensor<1>,
}

impl LossTerms {
    /// Eq. L_s1 plus the TaskMoE terms, averaged over the batch: `[1]`.
    pub fn total(&self) -> Tensor<1> {
        (self.coarse.clone()
            + self.fine.clone()
            + self.rotation.clone()
            + self.gripper.clone()
            + self.collision.clone())
        .mean()
            + self.moe.clone()
    }

    /// `total - heatmap floor`: the part of the loss training can remove (the KL divergence of
    /// the heatmaps, plus the other terms), `[1]`.
    pub fn excess(&self) -> Tensor<1> {
        self.total() - self.heatmap_floor.clone().mean()
    }

    /// Host values of the batch means, by name (for metrics).
    pub fn means(&self) -> Vec<(&'static str, f64)> {
        [
            ("coarse", &self.coarse),
            ("fine", &self.fine),
            ("rotation", &self.rotation),
            ("gripper", &self.gripper),
            ("collision", &self.collision),
            ("moe", &self.moe),
        ]
        .into_iter()
        .map(|(n, t)| (n, to_vec(t.clone().mean())[0] as f64))
        .collect()
    }
}

/// Everything a training pass produces.
#[derive(Debug, Clone)]
pub struct StepOutput {
    /// The losses.
    pub losses: LossTerms,
    /// Routing statistics of MVT-1 and MVT-2 (merge them for totals).
    pub routing: [RoutingStats; 2],
    /// MVEP's distribution (learned views only).
    pub policy: Option<MvepOutput>,
    /// The pre-squash samples (or means) behind the learned views, `[batch * K]`.
    pub view_samples: Vec<[f32; VIEW_PARAMS]>,
    /// MVEP's input points `[batch, N, 6]` (learned views only), so that PPO can re-evaluate
    /// the policy on exactly what it saw.
    pub mvep_input: Option<Tensor<3>>,
    /// The stage-2 camera parameters, `[batch * K]` (fixed views: None).
    pub view_params: Vec<Option<LookAtParams>>,
    /// Stage-2 heatmap logits `[batch, K, H, W]` (stage 2's confidence reward).
    pub fine_heatmaps: Tensor<4>,
}

/// What one inference step saw: the rendered views and the heatmap probabilities of both
/// stages (row-major `size x size` per view; stage-1 cameras in the cube frame, stage-2 ones
/// are [`Action::cameras`]).
#[derive(Debug, Clone)]
pub struct ActTrace {
    /// The three fixed cube cameras.
    pub stage1_cameras: Vec<Camera>,
    /// Stage-1 views.
    pub stage1_images: FeatureImages,
    /// MVT-1's heatmaps (probabilities, one map per view).
    pub stage1_heatmaps: Vec<Vec<f32>>,
    /// Stage-2 views (fixed, random or MVEP's).
    pub stage2_images: FeatureImages,
    /// The stage-2 heatmaps.
    pub stage2_heatmaps: Vec<Vec<f32>>,
    /// Stage 1's cube frame to the world (RVT-2's `place_pc_in_cube`, inverted).
    pub cube_to_world: Similarity<Cube, World>,
    /// Stage 2's zoom around the stage-1 point (cube frame to the zoomed frame).
    pub zoom: Similarity<Cube, Cube>,
}

impl ActTrace {
    /// The stage-1 cameras in the world frame (metres): what a viewer draws as frusta.
    pub fn stage1_cameras_world(&self) -> Vec<Camera> {
        self.stage1_cameras
            .iter()
            .map(|c| c.through(&self.cube_to_world))
            .collect()
    }

    /// `cameras` (an action's stage-2 cameras, zoomed frame) in the world frame; their poses
    /// are the action's `cameras_world`.
    pub fn stage2_cameras_world(&self, cameras: &[Camera]) -> Vec<Camera> {
        zoomed_cameras_to_world(cameras, &self.zoom, &self.cube_to_world)
    }
}

/// Cameras of stage 2's zoomed frame in the world frame: the zoom undone, then the cube left.
pub(crate) fn zoomed_cameras_to_world(
    cameras: &[Camera],
    zoom: &Similarity<Cube, Cube>,
    cube_to_world: &Similarity<Cube, World>,
) -> Vec<Camera> {
    let unzoom = zoom.inverse();
    cameras
        .iter()
        .map(|c| c.through(&unzoom).through(cube_to_world))
        .collect()
}

/// Wall time of each part of an inference step, milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimings {
    /// Crop, normalise and render the stage-1 views.
    pub stage1_render: f64,
    /// MVT-1 and the stage-1 heatmap search.
    pub mvt1: f64,
    /// FPS and MVEP.
    pub mvep: f64,
    /// Zoom and render the stage-2 views.
    pub stage2_render: f64,
    /// MVT-2, the head, the stage-2 search.
    pub mvt2_head: f64,
    /// Of `mvt1` and `mvt2_head`: the two heatmap point searches (exact branch and bound, whose
    /// cost grows as the heatmaps flatten: an untrained model's are nearly uniform).
    pub search: f64,
}

/// The policy's action in the world frame.
#[derive(Debug, Clone)]
pub struct Action {
    /// Gripper position (m).
    pub position: [f64; 3],
    /// Gripper orientation, quaternion xyzw.
    pub rotation_xyzw: [f64; 4],
    /// Open after the move.
    pub gripper_open: bool,
    /// Plan ignoring collisions.
    pub ignore_collisions: bool,
    /// The predicted bins.
    pub rotation_bins: [usize; 3],
    /// The stage-1 point (world frame, m).
    pub stage1_point: [f64; 3],
    /// The stage-2 cameras (zoomed cube frame).
    pub cameras: Vec<Camera>,
    /// Their look-at parameters (None for fixed views).
    pub view_params: Vec<Option<LookAtParams>>,
    /// The same cameras' poses in the world frame (camera-to-world, metres; the zoom and cube
    /// placement only scale and translate, so the rotation is the cube frame's).
    pub cameras_world: Vec<Pose>,
    /// Per-stage wall time.
    pub timings: StageTimings,
}

impl Action {
    /// `[x y z qx qy qz qw gripper_open ignore_collisions]` (RLBench's action layout).
    pub fn to_vector(&self) -> [f64; 9] {
        let [x, y, z] = self.position;
        let [qx, qy, qz, qw] = self.rotation_xyzw;
        [
            x,
            y,
            z,
            qx,
            qy,
            qz,
            qw,
            self.gripper_open as u8 as f64,
            self.ignore_collisions as u8 as f64,
        ]
    }
}
