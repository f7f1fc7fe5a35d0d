//! A scripted demonstration recorded like RLBench, for fixtures and `tvve data synth`: the
//! gripper approaches a box, grasps it, lifts, carries and releases it, pausing at each waypoint,
//! seen by RLBench's four static cameras. Images come from a caller-supplied RGB-D renderer of a
//! static scene (rendered once per camera; nothing moves in them), so this module knows nothing
//! of rendering, and the low-dimensional trajectory is exactly known.

use std::collections::BTreeMap;

use tvve_geom::{Camera, CameraCalibration, GeomError, Quaternion, rlbench_camera_rig};

use crate::demo::{Demo, Observation};
use crate::image_io::RgbImage;
use crate::pickle::Value;
use crate::write::{CameraFrame, EpisodeRecord};

/// One waypoint of the script: where the tool tip goes, the gripper state on arrival, and the
/// `ignore_collisions` flag of the motion into it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Tool tip position, world metres.
    pub position: [f64; 3],
    /// Gripper open on arrival.
    pub open: bool,
    /// The motion into this waypoint may ignore collisions.
    pub ignore_collisions: bool,
}

/// Frames spent moving between waypoints, and standing still at each.
const MOVE_FRAMES: usize = 6;
const PAUSE_FRAMES: usize = 2;

/// The pick-and-place script for a box whose top is at `(x, y, top_z)`, placed at `(px, py)`.
pub fn pick_and_place(x: f64, y: f64, top_z: f64, px: f64, py: f64) -> Vec<Waypoint> {
    let w = |position, open, ignore_collisions| Waypoint {
        position,
        open,
        ignore_collisions,
    };
    vec![
        w([x, y, top_z + 0.15], true, false),
        w([x, y, top_z - 0.01], true, true),
        w([x, y, top_z - 0.01], false, true),
        w([x, y, top_z + 0.2], false, false),
        w([px, py, top_z + 0.2], false, false),
        w([px, py, top_z + 0.01], false, true),
        w([px, py, top_z + 0.01], true, true),
        w([px, py, top_z + 0.2], true, false),
    ]
}

/// The frames at which the script arrives at each waypoint.
pub fn arrival_frames(waypoints: usize) -> Vec<usize> {
    (1..=waypoints)
        .map(|k| k * (MOVE_FRAMES + PAUSE_FRAMES) - PAUSE_FRAMES)
        .collect()
}

/// Records `script` from a start pose above the table: the low-dimensional demo (tip pose
/// pointing down, fake but consistent joint states whose velocities are zero exactly while
/// paused) and, per camera of RLBench's rig at `size` px, the images `render` returns for it.
pub fn record_episode(
    script: &[Waypoint],
    size: usize,
    render: impl Fn(&Camera) -> (Vec<u8>, Vec<f32>),
    descriptions: Vec<String>,
    variation: i64,
) -> Result<EpisodeRecord, GeomError> {
    let rig = rlbench_camera_rig(size)?;
    let cameras: BTreeMap<String, CameraCalibration> =
        rig.iter().map(|(n, c)| (n.to_string(), *c)).collect();
    // Tool pointing down: a half turn about x.
    let down = Quaternion::from_xyzw([1.0, 0.0, 0.0, 0.0])?.to_xyzw();
    let mut observations = Vec::new();
    let mut here = [0.3, 0.0, 1.2];
    let mut open = true;
    let push =
        |p: [f64; 3], v: f64, open: bool, ignore: bool, observations: &mut Vec<Observation>| {
            let t = observations.len() as f64;
            observations.push(Observation {
                joint_velocities: (0..7).map(|j| v * (1.0 + j as f64 * 0.1)).collect(),
                joint_positions: (0..7).map(|j| 0.1 * j as f64 + 0.01 * t).collect(),
                joint_forces: Some(vec![0.0; 7]),
                gripper_open: if open { 1.0 } else { 0.0 },
                gripper_pose: [p[0], p[1], p[2], down[0], down[1], down[2], down[3]],
                gripper_matrix: None,
                gripper_joint_positions: Some(if open { [0.04, 0.04] } else { [0.0, 0.0] }),
                gripper_touch_forces: None,
                task_low_dim_state: None,
                ignore_collisions: Some(ignore),
                cameras: cameras.clone(),
                misc_extra: Vec::new(),
            });
        };
    push(here, 0.0, open, false, &mut observations);
    for wp in script {
        for step in 1..=MOVE_FRAMES {
            let a = step as f64 / MOVE_FRAMES as f64;
            let p = std::array::from_fn(|i| here[i] + a * (wp.position[i] - here[i]));
            // Moving: well above the 0.1 stop threshold, and slowing to 0 on the last step.
            let speed = if step == MOVE_FRAMES { 0.0 } else { 0.5 };
            let state = if step == MOVE_FRAMES { wp.open } else { open };
            push(p, speed, state, wp.ignore_collisions, &mut observations);
        }
        for _ in 0..PAUSE_FRAMES {
            push(
                wp.position,
                0.0,
                wp.open,
                wp.ignore_collisions,
                &mut observations,
            );
        }
        here = wp.position;
        open = wp.open;
    }
    // Drop the trailing pause so the episode ends on arrival at the last waypoint.
    observations.truncate(observations.len() - PAUSE_FRAMES);
    let n = observations.len();
    let mut frames = Vec::new();
    for (name, calib) in &rig {
        let camera = calib.camera(size, size)?;
        let (rgb, depth) = render(&camera);
        let frame = CameraFrame {
            rgb: RgbImage {
                width: size,
                height: size,
                data: rgb,
            },
            depth,
            mask: None,
        };
        frames.push((name.to_string(), vec![frame; n]));
    }
    Ok(EpisodeRecord {
        demo: Demo {
            observations,
            random_seed: Value::None,
            variation_number: Some(variation),
            extra: Vec::new(),
        },
        cameras: frames,
        descriptions,
        variation,
    })
}
