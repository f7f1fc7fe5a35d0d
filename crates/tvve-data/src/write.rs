//! Writing episodes in RLBench's layout, so that demos from tvve's simulator feed RLBench-based
//! tools: `low_dim_obs.pkl` (a protocol-3 pickle Python loads as `rlbench.demo.Demo`), PerAct's
//! per-episode `variation_descriptions.pkl` and `variation_number.pkl`, and per camera the rgb,
//! depth (24-bit codec between the frame's near and far planes) and mask PNGs.

use std::path::Path;

use crate::DataError;
use crate::codec::{encode_depth, encode_mask};
use crate::demo::Demo;
use crate::image_io::{RgbImage, write_rgb_png};
use crate::pickle::{Value, write_pickle};

/// One camera's images at one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFrame {
    /// Colour image.
    pub rgb: RgbImage,
    /// Depth in metres along the optical axis (NaN = no return, stored as the far plane).
    pub depth: Vec<f32>,
    /// Object handles per pixel, if rendered.
    pub mask: Option<Vec<u32>>,
}

/// Everything one episode folder holds.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    /// The low-dimensional demo (its observations carry each camera's calibration).
    pub demo: Demo,
    /// Per camera name, one [`CameraFrame`] per observation.
    pub cameras: Vec<(String, Vec<CameraFrame>)>,
    /// The variation's instructions.
    pub descriptions: Vec<String>,
    /// The variation index.
    pub variation: i64,
}

/// Writes `record` into `dir` (created if missing).
pub fn write_episode(dir: &Path, record: &EpisodeRecord) -> Result<(), DataError> {
    std::fs::create_dir_all(dir).map_err(DataError::io(dir))?;
    let n = record.demo.observations.len();
    for (cam, frames) in &record.cameras {
        if frames.len() != n {
            return Err(DataError::Layout {
                path: dir.join(format!("{cam}_rgb")),
                problem: format!("{} frames for {n} observations", frames.len()),
            });
        }
        for kind in ["rgb", "depth", "mask"] {
            if kind != "mask" || frames.iter().any(|f| f.mask.is_some()) {
                let folder = dir.join(format!("{cam}_{kind}"));
                std::fs::create_dir_all(&folder).map_err(DataError::io(&folder))?;
            }
        }
        for (t, frame) in frames.iter().enumerate() {
            let calib = record.demo.observations[t]
                .cameras
                .get(cam)
                .ok_or_else(|| {
                    DataError::field(
                        dir.join("low_dim_obs.pkl"),
                        format!("observation {t} misc {cam}_camera_*"),
                        "missing calibration",
                    )
                })?;
            let (w, h) = (frame.rgb.width, frame.rgb.height);
            write_rgb_png(&dir.join(format!("{cam}_rgb/{t}.png")), &frame.rgb)?;
            let depth = image_from(
                w,
                h,
                &frame.depth,
                |d| encode_depth(*d, calib.near, calib.far),
                &dir.join(format!("{cam}_depth/{t}.png")),
            )?;
            write_rgb_png(&dir.join(format!("{cam}_depth/{t}.png")), &depth)?;
            if let Some(mask) = &frame.mask {
                let path = dir.join(format!("{cam}_mask/{t}.png"));
                write_rgb_png(&path, &image_from(w, h, mask, |m| encode_mask(*m), &path)?)?;
            }
        }
    }
    write_pickle_file(&dir.join("low_dim_obs.pkl"), &record.demo.to_value())?;
    let descriptions = Value::List(
        record
            .descriptions
            .iter()
            .map(|d| Value::Str(d.clone()))
            .collect(),
    );
    write_pickle_file(&dir.join("variation_descriptions.pkl"), &descriptions)?;
    write_pickle_file(
        &dir.join("variation_number.pkl"),
        &Value::Int(record.variation),
    )
}

fn image_from<T>(
    w: usize,
    h: usize,
    values: &[T],
    encode: impl Fn(&T) -> [u8; 3],
    path: &Path,
) -> Result<RgbImage, DataError> {
    if values.len() != w * h {
        return Err(DataError::ImageSize {
            path: path.to_path_buf(),
            width: w,
            height: h,
            got_width: values.len(),
            got_height: 1,
        });
    }
    Ok(RgbImage {
        width: w,
        height: h,
        data: values.iter().flat_map(encode).collect(),
    })
}

/// Writes a pickle atomically (temp file + rename).
fn write_pickle_file(path: &Path, value: &Value) -> Result<(), DataError> {
    let tmp = path.with_extension("pkl.tmp");
    std::fs::write(&tmp, write_pickle(value)).map_err(DataError::io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(DataError::io(path))
}
