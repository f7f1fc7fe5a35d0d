//! Which cameras of an episode folder can be used: a camera is used when it has both a
//! `<cam>_rgb` and a `<cam>_depth` folder and a calibration in every observation; its masks when
//! `<cam>_mask` has every frame. A camera with only one of its folders, or no calibration, is a
//! [`ReadWarning`] and is left out; so is an image folder of a camera RLBench does not have. A
//! used camera with a missing rgb or depth frame is an error: its images are what it is for.

use std::path::Path;

use crate::DataError;
use crate::demo::{CAMERA_NAMES, Demo};
use crate::layout::frame_numbers;
use crate::warning::{ReadWarning, WarningKind};

/// The usable cameras and mask folders of an episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Cameras {
    /// Cameras with complete rgb and depth folders and calibrations, in RLBench's order.
    pub cameras: Vec<String>,
    /// Cameras among those whose mask folder has every frame.
    pub masks: Vec<String>,
    /// Cameras left out, each with the reason.
    pub skipped: Vec<(String, String)>,
}

const KINDS: [&str; 3] = ["rgb", "depth", "mask"];

/// Scans `dir`'s camera folders against `demo`; pushes warnings for what is left out.
pub(crate) fn scan_cameras(
    dir: &Path,
    demo: &Demo,
    warnings: &mut Vec<ReadWarning>,
) -> Result<Cameras, DataError> {
    let n = demo.observations.len();
    let pkl = dir.join("low_dim_obs.pkl");
    let mut out = Cameras::default();
    unknown_folders(dir, warnings)?;
    for cam in CAMERA_NAMES {
        let has = |kind: &str| dir.join(format!("{cam}_{kind}")).is_dir();
        let (rgb, depth, mask) = (has("rgb"), has("depth"), has("mask"));
        if !rgb && !depth {
            if mask {
                let reason = format!("{cam}_mask has no {cam}_rgb and {cam}_depth beside it");
                warnings.push(ReadWarning::new(
                    WarningKind::Camera,
                    dir.join(format!("{cam}_mask")),
                    format!("holds masks of camera {cam}, which has no rgb or depth folder"),
                    format!("camera {cam} is not used"),
                ));
                out.skipped.push((cam.to_string(), reason));
            }
            continue;
        }
        if !(rgb && depth) {
            let (have, lacks) = if rgb {
                ("rgb", "depth")
            } else {
                ("depth", "rgb")
            };
            warnings.push(ReadWarning::new(
                WarningKind::Camera,
                dir.join(format!("{cam}_{lacks}")),
                format!("missing (camera {cam} has a {cam}_{have} folder)"),
                format!("camera {cam} is not used"),
            ));
            out.skipped.push((
                cam.to_string(),
                format!("its {cam}_{lacks} folder is missing"),
            ));
            continue;
        }
        if let Some(t) = demo
            .observations
            .iter()
            .position(|o| !o.cameras.contains_key(cam))
        {
            warnings.push(ReadWarning::new(
                WarningKind::Camera,
                &pkl,
                format!("observation {t} misc has no {cam}_camera_* calibration, though {cam}_rgb and {cam}_depth exist"),
                format!("camera {cam} is not used"),
            ));
            out.skipped.push((
                cam.to_string(),
                format!("observation {t} has no calibration for it"),
            ));
            continue;
        }
        for kind in &KINDS[..2] {
            let folder = dir.join(format!("{cam}_{kind}"));
            let frames = frame_numbers(&folder)?;
            if let Some(missing) = first_missing(&frames, n) {
                return Err(DataError::Layout {
                    path: folder.join(format!("{missing}.png")),
                    problem: format!(
                        "missing: the demo has {n} observations, the folder {} images",
                        frames.len()
                    ),
                });
            }
        }
        out.cameras.push(cam.to_string());
        if mask {
            let folder = dir.join(format!("{cam}_mask"));
            let frames = frame_numbers(&folder)?;
            match first_missing(&frames, n) {
                None => out.masks.push(cam.to_string()),
                Some(missing) => warnings.push(ReadWarning::new(
                    WarningKind::Mask,
                    folder.join(format!("{missing}.png")),
                    format!(
                        "missing: the demo has {n} observations, {cam}_mask {} images",
                        frames.len()
                    ),
                    format!("masks of camera {cam} are not used"),
                )),
            }
        }
    }
    Ok(out)
}

fn first_missing(frames: &[usize], n: usize) -> Option<usize> {
    (0..n).find(|i| frames.binary_search(i).is_err())
}

/// Image folders (`X_rgb`, `X_depth`, `X_mask`) of cameras RLBench does not have.
fn unknown_folders(dir: &Path, warnings: &mut Vec<ReadWarning>) -> Result<(), DataError> {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(DataError::io(dir))? {
        let entry = entry.map_err(DataError::io(dir))?;
        if entry.path().is_dir() {
            names.push(entry.file_name().to_string_lossy().into_owned());
        }
    }
    names.sort();
    for name in names {
        let camera = KINDS
            .iter()
            .find_map(|k| name.strip_suffix(&format!("_{k}")));
        if let Some(cam) = camera
            && !CAMERA_NAMES.contains(&cam)
        {
            warnings.push(ReadWarning::new(
                WarningKind::UnknownFolder,
                dir.join(&name),
                format!(
                    "images of a camera `{cam}` RLBench does not have (it has {})",
                    CAMERA_NAMES.join(", ")
                ),
                "ignored",
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_camera_folders_and_missing_frames() {
        let dir = std::env::temp_dir().join(format!("tvve-scan-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for d in [
            "front_rgb",
            "gripper_cam_depth",
            "front_point_cloud",
            "notes",
        ] {
            std::fs::create_dir_all(dir.join(d)).unwrap();
        }
        let mut w = Vec::new();
        unknown_folders(&dir, &mut w).unwrap();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].path.ends_with("gripper_cam_depth"));
        assert_eq!(w[0].kind, WarningKind::UnknownFolder);
        assert_eq!(first_missing(&[0, 1, 3], 4), Some(2));
        assert_eq!(first_missing(&[0, 1, 2, 3, 9], 4), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
