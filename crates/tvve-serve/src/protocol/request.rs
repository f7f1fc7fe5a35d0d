//! The internal `/act` request both encodings decode into: plain arrays, payload references
//! resolved, defaults applied. Nothing here is validated beyond "these are the right types";
//! shapes and values are [`crate::validate`]'s.

use tvve_model::pipeline::ViewSource;

use super::wire::{Array, ArrayRef, Dtype, Views, WireCamera, WireGripper, WireRequest};
use crate::ApiError;

/// A decoded request.
#[derive(Debug, Clone, PartialEq)]
pub struct ActRequest {
    /// The cameras, in request order.
    pub cameras: Vec<CameraFrame>,
    /// The gripper's state.
    pub gripper: GripperInput,
    /// The instruction.
    pub instruction: String,
    /// The task's name, if given.
    pub task: Option<String>,
    /// Stage-2 view source (default learned).
    pub views: ViewSource,
    /// Seed of the step (default 0).
    pub seed: u64,
    /// The episode's policy step (default 0).
    pub step: usize,
}

/// One camera of a request.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFrame {
    /// Its name.
    pub name: String,
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// RGB u8 HWC.
    pub rgb: Vec<u8>,
    /// Depth in metres, NaN = invalid.
    pub depth: Vec<f32>,
    /// OpenCV `K`, rows.
    pub intrinsics: [[f64; 3]; 3],
    /// Camera-to-world, rows.
    pub extrinsics: [[f64; 4]; 4],
}

/// The gripper's state as sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperInput {
    /// `[x y z qx qy qz qw]`, if sent.
    pub pose: Option<[f64; 7]>,
    /// Open.
    pub open: bool,
    /// Finger positions, if sent.
    pub fingers: Option<[f64; 2]>,
}

impl WireRequest {
    /// Resolves the payload references of a binary frame (`payload` is None for a JSON body,
    /// where a reference is an error).
    pub fn resolve(self, payload: Option<&[u8]>) -> Result<ActRequest, ApiError> {
        let cameras = self
            .cameras
            .into_iter()
            .enumerate()
            .map(|(i, c)| resolve_camera(c, i, payload))
            .collect::<Result<Vec<_>, _>>()?;
        let WireGripper {
            pose,
            open,
            fingers,
        } = self.gripper;
        Ok(ActRequest {
            cameras,
            gripper: GripperInput {
                pose,
                open,
                fingers,
            },
            instruction: self.instruction,
            task: self.task,
            views: match self.views.unwrap_or(Views::Learned) {
                Views::Learned => ViewSource::Learned,
                Views::Fixed => ViewSource::Fixed,
                Views::Random => ViewSource::Random,
            },
            seed: self.seed.unwrap_or(0),
            step: self.step.unwrap_or(0),
        })
    }
}

fn resolve_camera(
    c: WireCamera,
    i: usize,
    payload: Option<&[u8]>,
) -> Result<CameraFrame, ApiError> {
    let rgb = match c.rgb {
        Array::Inline(v) => v,
        Array::Ref(r) => slice(&r, Dtype::U8, payload, &format!("cameras[{i}].rgb"))?.to_vec(),
    };
    let depth = match c.depth {
        Array::Inline(v) => v.into_iter().map(|d| d.unwrap_or(f32::NAN)).collect(),
        Array::Ref(r) => slice(&r, Dtype::F32, payload, &format!("cameras[{i}].depth"))?
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect(),
    };
    Ok(CameraFrame {
        name: c.name,
        width: c.width,
        height: c.height,
        rgb,
        depth,
        intrinsics: c.intrinsics.matrix(),
        extrinsics: c.extrinsics.matrix(),
    })
}

/// The bytes a reference names, checked against the expected dtype and the payload's size.
fn slice<'a>(
    r: &ArrayRef,
    dtype: Dtype,
    payload: Option<&'a [u8]>,
    field: &str,
) -> Result<&'a [u8], ApiError> {
    let Some(payload) = payload else {
        return Err(ApiError::invalid(
            field,
            "an array reference {offset, len, dtype} needs the binary encoding \
             (Content-Type: application/x-tvve); JSON bodies carry the values inline",
        ));
    };
    if r.dtype != dtype {
        return Err(ApiError::invalid(
            format!("{field}.dtype"),
            format!("expected \"{}\", got \"{}\"", dtype.name(), r.dtype.name()),
        ));
    }
    let end = r
        .len
        .checked_mul(dtype.size())
        .and_then(|n| n.checked_add(r.offset));
    match end {
        Some(end) if end <= payload.len() => Ok(&payload[r.offset..end]),
        _ => Err(ApiError::invalid(
            field,
            format!(
                "offset {} + {} x {} bytes runs past the payload's {} bytes",
                r.offset,
                r.len,
                dtype.size(),
                payload.len()
            ),
        )),
    }
}
