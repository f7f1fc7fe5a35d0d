//! Training samples from an episode, as RVT-2 / ARP / TAVP build them with keyframe-to-keyframe
//! sampling (TAVP's `k2k_sample_ratios` = 1.0): the observation at the start and at every
//! keyframe but the last, paired with the action at the next keyframe.

use tvve_geom::{PointCloud, Quaternion, SceneBounds, World};

use crate::keyframes::{KeyframeInput, discover_keyframes};
use crate::{DataError, Demo, Episode};

/// Which frame's `ignore_collisions` labels the action into keyframe `k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CollisionLabelFrame {
    /// Frame `k - 1`: recorded while the arm moved into `k`, so it is the flag of that motion
    /// (PerAct's `obs_tm1`, RVT-2's `_get_action`). The default: taking another frame is the
    /// label bug reported as NVlabs/RVT#91 on RVT's public tracker (48 % instead of 92 % on
    /// slide_block_to_color_target).
    #[default]
    BeforeKeyframe,
    /// Frame `k` (ARP's choice).
    AtKeyframe,
    /// The sample's observation frame (what RVT's replay buffer ends up storing).
    AtObservation,
}

/// Metres added on each side of the scene bounds, per axis, when samples are kept for the SE(3)
/// augmentation, so that every point it can move into the bounds is there. It translates by up
/// to 12.5 % of the extent (0.125 m per axis for RLBench's bounds) and turns by up to 45 degrees
/// about the target: a point of the bounds comes from at most `0.177 + 2 sin(22.5 deg) x
/// (1.414 + 0.177) = 1.39 m` away in x-y, and from at most 0.125 m away in z (the turn is
/// about z). The z margin is what keeps the floor out.
pub const AUGMENTATION_MARGIN: [f64; 3] = [1.4, 1.4, 0.13];

/// How samples are built.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleOptions {
    /// Points outside are cropped. Training loads with the scene bounds plus
    /// [`AUGMENTATION_MARGIN`], so that the SE(3) augmentation moves real points into the
    /// bounds' edges, and the model crops to the scene bounds after it (RVT-2 augments the
    /// whole cloud, then `move_pc_in_bound` crops).
    pub bounds: SceneBounds,
    /// Cameras to fuse (empty: all the episode has).
    pub cameras: Vec<String>,
    /// Where the collision label comes from.
    pub collision_frame: CollisionLabelFrame,
    /// Used when the data has no `ignore_collisions` (stock RLBench): false, so the motion
    /// planner avoids collisions.
    pub default_ignore_collisions: bool,
}

impl Default for SampleOptions {
    fn default() -> Self {
        SampleOptions {
            bounds: SceneBounds::RLBENCH,
            cameras: Vec::new(),
            collision_frame: CollisionLabelFrame::default(),
            default_ignore_collisions: false,
        }
    }
}

/// The action the policy must output: the gripper pose at the next keyframe.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TargetAction {
    /// World position, metres.
    pub position: [f64; 3],
    /// Orientation, xyzw with w >= 0.
    pub quaternion: [f64; 4],
    /// Gripper open at the keyframe.
    pub gripper_open: bool,
    /// Whether the motion into the keyframe may ignore collisions.
    pub ignore_collisions: bool,
}

impl TargetAction {
    /// RLBench's action vector `[x y z qx qy qz qw gripper_open ignore_collisions]`.
    pub fn to_vector(&self) -> [f64; 9] {
        let p = self.position;
        let q = self.quaternion;
        let b = |v: bool| if v { 1.0 } else { 0.0 };
        [
            p[0],
            p[1],
            p[2],
            q[0],
            q[1],
            q[2],
            q[3],
            b(self.gripper_open),
            b(self.ignore_collisions),
        ]
    }
}

/// One supervised example.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrainingSample {
    /// Task name.
    pub task: String,
    /// Variation index (-1 when unknown).
    pub variation: i64,
    /// The variation's instructions (training picks one).
    pub instructions: Vec<String>,
    /// The observation frame.
    pub frame: usize,
    /// The keyframe the action comes from.
    pub keyframe: usize,
    /// Keyframe index of the observation: 0 for the episode start, `i` for the `i`-th keyframe
    /// (the policy step it corresponds to in closed loop; PerAct / RVT-2's time input).
    pub step: usize,
    /// Fused, cropped world cloud of the observation.
    pub cloud: PointCloud<World>,
    /// `[gripper_open, finger joint 0, finger joint 1]` at the observation (ARP / TAVP).
    pub proprio: [f32; 3],
    /// The target.
    pub action: TargetAction,
}

/// The keyframes of an episode.
pub fn episode_keyframes(episode: &Episode) -> Vec<usize> {
    demo_keyframes(&episode.demo)
}

/// The keyframes of a demo (PerAct's discovery on its gripper states and joint velocities).
pub fn demo_keyframes(demo: &Demo) -> Vec<usize> {
    let inputs: Vec<KeyframeInput> = demo
        .observations
        .iter()
        .map(|o| KeyframeInput {
            gripper_open: o.gripper_open,
            joint_velocities: &o.joint_velocities,
        })
        .collect();
    discover_keyframes(&inputs)
}

/// All samples of an episode: (0 -> k1), (k1 -> k2), ..., in order.
pub fn episode_samples(
    episode: &Episode,
    task: &str,
    options: &SampleOptions,
) -> Result<Vec<TrainingSample>, DataError> {
    let keyframes = episode_keyframes(episode);
    let starts = std::iter::once(0).chain(keyframes.iter().copied());
    starts
        .zip(keyframes.iter().copied())
        .enumerate()
        .map(|(step, (frame, keyframe))| sample(episode, task, frame, keyframe, step, options))
        .collect()
}

fn sample(
    episode: &Episode,
    task: &str,
    frame: usize,
    keyframe: usize,
    step: usize,
    options: &SampleOptions,
) -> Result<TrainingSample, DataError> {
    let obs = &episode.demo.observations;
    let (now, target) = (&obs[frame], &obs[keyframe]);
    let label_frame = match options.collision_frame {
        CollisionLabelFrame::BeforeKeyframe => keyframe.saturating_sub(1),
        CollisionLabelFrame::AtKeyframe => keyframe,
        CollisionLabelFrame::AtObservation => frame,
    };
    let ignore_collisions = obs[label_frame]
        .ignore_collisions
        .unwrap_or(options.default_ignore_collisions);
    let pose = target.gripper_pose;
    let pkl = episode.dir().join("low_dim_obs.pkl");
    let quaternion = Quaternion::from_xyzw([pose[3], pose[4], pose[5], pose[6]])
        .map_err(|e| {
            DataError::field(
                &pkl,
                format!("observation {keyframe} gripper_pose"),
                e.to_string(),
            )
        })?
        .to_xyzw();
    let mut cloud = episode.point_cloud(frame, &options.cameras)?;
    // An empty crop is kept as an empty cloud: the caller decides (the renderer rejects it).
    let _ = cloud.crop(&options.bounds);
    let fingers = now.gripper_joint_positions.unwrap_or([0.0; 2]);
    Ok(TrainingSample {
        task: task.to_string(),
        variation: episode.variation.unwrap_or(-1),
        instructions: episode.descriptions.clone(),
        frame,
        keyframe,
        step,
        cloud,
        proprio: [
            now.gripper_open as f32,
            fingers[0] as f32,
            fingers[1] as f32,
        ],
        action: TargetAction {
            position: [pose[0], pose[1], pose[2]],
            quaternion,
            gripper_open: target.gripper_open > 0.5,
            ignore_collisions,
        },
    })
}
