//! From a decoded request to the model's input: every shape and value checked (errors name the
//! field and the value), the task chosen, the cameras back-projected and fused into one world
//! cloud, invalid pixels dropped and the cloud cropped to the scene bounds. Runs on a blocking
//! thread of the server, never on the model worker.

use nalgebra::Matrix4;
use tvve_geom::{PointCloud, SceneBounds, World};
use tvve_model::pipeline::StepOptions;
use tvve_run::GripperState;

use crate::ApiError;
use crate::camera::opencv_camera;
use crate::protocol::{ActRequest, CameraFrame, GripperInput};
use crate::task::{TaskChoice, choose_task};

/// Largest accepted image side, pixels.
pub const MAX_SIDE: usize = 8192;

/// Panda finger position when fully open (m), the default when a request sends none.
pub const FINGER_OPEN: f64 = 0.04;

/// What a request is checked against.
#[derive(Debug, Clone)]
pub struct RequestRules {
    /// The run's tasks.
    pub tasks: Vec<String>,
    /// Scene bounds the cloud is cropped to.
    pub bounds: SceneBounds,
    /// If set, only these cameras are fused; the request's others are ignored.
    pub cameras: Option<Vec<String>>,
}

/// A request ready for the model.
#[derive(Debug, Clone)]
pub struct PreparedRequest {
    /// The fused cloud, world frame, cropped to the bounds.
    pub cloud: PointCloud<World>,
    /// The gripper's proprioception.
    pub gripper: GripperState,
    /// The instruction.
    pub instruction: String,
    /// The task.
    pub task: TaskChoice,
    /// The step's options (views, seed, bounds).
    pub options: StepOptions,
    /// The episode's policy step (the time input).
    pub step: usize,
    /// The cameras that were fused.
    pub cameras_used: Vec<String>,
}

/// Checks `request` and builds its cloud.
pub fn prepare(request: ActRequest, rules: &RequestRules) -> Result<PreparedRequest, ApiError> {
    if request.instruction.trim().is_empty() {
        return Err(ApiError::invalid("instruction", "the instruction is empty"));
    }
    let task = choose_task(request.task.as_deref(), &request.instruction, &rules.tasks)?;
    let gripper = check_gripper(&request.gripper)?;
    if request.cameras.is_empty() {
        return Err(ApiError::invalid("cameras", "no camera in the request"));
    }
    for (i, c) in request.cameras.iter().enumerate() {
        if c.name.is_empty() {
            return Err(ApiError::invalid(
                format!("cameras[{i}].name"),
                "empty name",
            ));
        }
        if let Some(j) = request.cameras[..i].iter().position(|o| o.name == c.name) {
            return Err(ApiError::invalid(
                format!("cameras[{i}].name"),
                format!("`{}` is also the name of cameras[{j}]", c.name),
            ));
        }
    }
    let used: Vec<(usize, &CameraFrame)> = request
        .cameras
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            rules
                .cameras
                .as_ref()
                .is_none_or(|only| only.contains(&c.name))
        })
        .collect();
    if used.is_empty() {
        let names: Vec<&str> = request.cameras.iter().map(|c| c.name.as_str()).collect();
        return Err(ApiError::invalid(
            "cameras",
            format!(
                "none of the request's cameras ({}) is one this server fuses ({})",
                names.join(", "),
                rules.cameras.as_deref().unwrap_or_default().join(", ")
            ),
        ));
    }
    let mut cloud = PointCloud::with_capacity(used.iter().map(|(_, c)| c.depth.len()).sum());
    for &(i, c) in &used {
        cloud.extend(&camera_points(c, &format!("cameras[{i}]"))?);
    }
    cloud.drop_non_finite();
    let valid = cloud.len();
    let cameras_used: Vec<String> = used.iter().map(|(_, c)| c.name.clone()).collect();
    if cloud.crop(&rules.bounds).is_err() {
        let (lo, hi) = (rules.bounds.min(), rules.bounds.max());
        return Err(ApiError::invalid(
            "cameras",
            format!(
                "none of the {valid} valid points of {} lies inside the scene bounds \
                 [{}, {}, {}, {}, {}, {}] (world frame, metres): check the extrinsics \
                 (camera-to-world) and the depth units, or the server's --bounds",
                cameras_used.join(", "),
                lo[0],
                lo[1],
                lo[2],
                hi[0],
                hi[1],
                hi[2]
            ),
        ));
    }
    let mut options = StepOptions::inference(rules.bounds);
    options.views = request.views;
    options.seed = request.seed;
    Ok(PreparedRequest {
        cloud,
        gripper,
        instruction: request.instruction,
        task,
        options,
        step: request.step,
        cameras_used,
    })
}

fn check_gripper(g: &GripperInput) -> Result<GripperState, ApiError> {
    if let Some(pose) = g.pose {
        for (i, v) in pose.iter().enumerate() {
            if !v.is_finite() {
                return Err(ApiError::invalid(
                    format!("gripper.pose[{i}]"),
                    format!("must be finite, got {v}"),
                ));
            }
        }
        if pose[3..].iter().map(|q| q * q).sum::<f64>() < 1e-12 {
            return Err(ApiError::invalid(
                "gripper.pose",
                "the quaternion [qx qy qz qw] (elements 3..7) has zero norm",
            ));
        }
    }
    let default = if g.open { FINGER_OPEN } else { 0.0 };
    let fingers = g.fingers.unwrap_or([default; 2]);
    for (i, v) in fingers.iter().enumerate() {
        if !v.is_finite() {
            return Err(ApiError::invalid(
                format!("gripper.fingers[{i}]"),
                format!("must be finite, got {v}"),
            ));
        }
    }
    Ok(GripperState {
        open: g.open,
        fingers,
    })
}

/// One camera's world points (with non-finite points for invalid pixels still in).
fn camera_points(c: &CameraFrame, field: &str) -> Result<PointCloud<World>, ApiError> {
    let (w, h) = (c.width, c.height);
    for (name, v) in [("width", w), ("height", h)] {
        if v == 0 || v > MAX_SIDE {
            return Err(ApiError::invalid(
                format!("{field}.{name}"),
                format!("must be in 1..={MAX_SIDE}, got {v}"),
            ));
        }
    }
    let n = w * h;
    if c.rgb.len() != 3 * n {
        return Err(ApiError::invalid(
            format!("{field}.rgb"),
            format!(
                "expected height x width x 3 = {h} x {w} x 3 = {} values (u8, HWC), got {}",
                3 * n,
                c.rgb.len()
            ),
        ));
    }
    if c.depth.len() != n {
        return Err(ApiError::invalid(
            format!("{field}.depth"),
            format!(
                "expected height x width = {h} x {w} = {n} values (f32 metres), got {}",
                c.depth.len()
            ),
        ));
    }
    if let Some(i) = c.depth.iter().position(|d| d.is_infinite() || *d <= 0.0) {
        return Err(ApiError::invalid(
            format!("{field}.depth"),
            format!(
                "pixel (row {}, column {}) has depth {}: depth must be > 0 metres, or NaN \
                 (JSON: null) for an invalid pixel, never 0 or infinite",
                i / w,
                i % w,
                c.depth[i]
            ),
        ));
    }
    let k = check_intrinsics(&c.intrinsics, &format!("{field}.intrinsics"))?;
    let e = check_extrinsics(&c.extrinsics, &format!("{field}.extrinsics"))?;
    let camera =
        opencv_camera(k, &e, w, h).map_err(|err| ApiError::invalid(field, err.to_string()))?;
    camera
        .depth_to_points(&c.depth, &c.rgb)
        .map_err(|err| ApiError::invalid(field, err.to_string()))
}

/// An error naming the first non-finite entry `NAME[r][c]` of a matrix's rows.
fn check_finite<'a>(
    rows: impl Iterator<Item = &'a [f64]>,
    name: &str,
    field: &str,
) -> Result<(), ApiError> {
    for (r, row) in rows.enumerate() {
        if let Some((c, v)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ApiError::invalid(
                field,
                format!("{name}[{r}][{c}] must be finite, got {v}"),
            ));
        }
    }
    Ok(())
}

/// `[fx, fy, cx, cy]` of an OpenCV `K` without skew.
fn check_intrinsics(k: &[[f64; 3]; 3], field: &str) -> Result<[f64; 4], ApiError> {
    check_finite(k.iter().map(|row| row.as_slice()), "K", field)?;
    let zeros = [
        (0, 1, 0.0),
        (1, 0, 0.0),
        (2, 0, 0.0),
        (2, 1, 0.0),
        (2, 2, 1.0),
    ];
    for (r, c, want) in zeros {
        if k[r][c] != want {
            return Err(ApiError::invalid(
                field,
                format!(
                    "K[{r}][{c}] = {} but must be {want}: K is [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] \
                     (no skew)",
                    k[r][c]
                ),
            ));
        }
    }
    let (fx, fy) = (k[0][0], k[1][1]);
    if fx <= 0.0 || fy <= 0.0 {
        return Err(ApiError::invalid(
            field,
            format!(
                "fx = {fx}, fy = {fy}: OpenCV focal lengths are > 0 (RLBench/PyRep stores them \
                 negated: negate fx and fy and the extrinsics' x and y columns)"
            ),
        ));
    }
    Ok([fx, fy, k[0][2], k[1][2]])
}

/// The camera-to-world matrix, checked to be a rigid transform.
fn check_extrinsics(e: &[[f64; 4]; 4], field: &str) -> Result<Matrix4<f64>, ApiError> {
    check_finite(e.iter().map(|row| row.as_slice()), "E", field)?;
    if e[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(ApiError::invalid(
            field,
            format!("the last row is {:?}, must be [0, 0, 0, 1]", e[3]),
        ));
    }
    let m = Matrix4::from_fn(|r, c| e[r][c]);
    let rot = m.fixed_view::<3, 3>(0, 0).into_owned();
    let off = (rot.transpose() * rot - nalgebra::Matrix3::identity())
        .abs()
        .max();
    let det = rot.determinant();
    if off > 1e-3 || det <= 0.0 {
        return Err(ApiError::invalid(
            field,
            format!(
                "the upper-left 3x3 is not a rotation (|R^T R - I| = {off:.3e}, det = {det:.4}): \
                 extrinsics are a rigid camera-to-world transform in metres"
            ),
        ));
    }
    Ok(m)
}

#[cfg(test)]
mod tests;
