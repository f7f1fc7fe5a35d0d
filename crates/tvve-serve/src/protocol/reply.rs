//! The `/act` reply (always JSON): the action in RLBench's layout, the task it acted as, the
//! stage-2 virtual cameras in the world frame, MVEP's view parameters and per-stage timings.

use serde::{Deserialize, Serialize};
use tvve_model::pipeline::{Action, StageTimings};

/// A successful reply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActReply {
    /// `[x y z qx qy qz qw gripper_open ignore_collisions]`: world frame, metres, quaternion
    /// xyzw with w >= 0, the two flags as 0 or 1.
    pub action: [f64; 9],
    /// The task the model acted as.
    pub task: String,
    /// True when the request named no task and the server chose it.
    pub task_inferred: bool,
    /// The request's cameras that were fused, in request order.
    pub cameras_used: Vec<String>,
    /// Points of the fused cloud inside the scene bounds.
    pub points: usize,
    /// The stage-2 virtual cameras, camera-to-world in the world frame (OpenCV axes).
    pub virtual_cameras: Vec<VirtualCamera>,
    /// Their look-at parameters (null for fixed views).
    pub view_params: Vec<Option<ViewParams>>,
    /// Wall time of each part, milliseconds.
    pub timings_ms: TimingsMs,
}

/// A virtual camera's pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VirtualCamera {
    /// Eye position, world frame, metres.
    pub position: [f64; 3],
    /// Camera-to-world rotation, xyzw.
    pub rotation_xyzw: [f64; 4],
}

/// The paper's five view parameters, in the zoomed cube frame: angles in radians, `r` in cube
/// units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ViewParams {
    /// Polar angle of the eye from +z.
    pub theta: f64,
    /// Azimuth of the eye from +x.
    pub phi: f64,
    /// Distance of the eye from the zoom centre.
    pub r: f64,
    /// Polar angle of the up vector.
    pub theta_up: f64,
    /// Azimuth of the up vector.
    pub phi_up: f64,
}

/// Milliseconds per part of the request.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TimingsMs {
    /// Crop, normalise, render the stage-1 views.
    pub stage1_render: f64,
    /// MVT-1 and its heatmap search.
    pub mvt1: f64,
    /// FPS and MVEP.
    pub mvep: f64,
    /// Zoom and the stage-2 render.
    pub stage2_render: f64,
    /// MVT-2, the action head, the stage-2 search.
    pub mvt2_head: f64,
    /// Decoding, validation, back-projection and fusion of the cameras.
    pub point_cloud: f64,
    /// Waiting for the model worker.
    pub queue_wait: f64,
    /// From the request's arrival to the reply.
    pub total: f64,
}

impl TimingsMs {
    /// The model's stage timings with the server's own.
    pub fn new(stages: &StageTimings, point_cloud: f64, queue_wait: f64, total: f64) -> Self {
        TimingsMs {
            stage1_render: stages.stage1_render,
            mvt1: stages.mvt1,
            mvep: stages.mvep,
            stage2_render: stages.stage2_render,
            mvt2_head: stages.mvt2_head,
            point_cloud,
            queue_wait,
            total,
        }
    }
}

/// The action's virtual cameras.
pub fn virtual_cameras(action: &Action) -> Vec<VirtualCamera> {
    action
        .cameras_world
        .iter()
        .map(|p| VirtualCamera {
            position: [p.translation.x, p.translation.y, p.translation.z],
            rotation_xyzw: p.rotation.to_xyzw(),
        })
        .collect()
}

/// The action's view parameters.
pub fn view_params(action: &Action) -> Vec<Option<ViewParams>> {
    action
        .view_params
        .iter()
        .map(|p| {
            p.map(|p| ViewParams {
                theta: p.theta,
                phi: p.phi,
                r: p.r,
                theta_up: p.theta_up,
                phi_up: p.phi_up,
            })
        })
        .collect()
}
