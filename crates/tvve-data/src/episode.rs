//! One episode folder: `low_dim_obs.pkl`, the descriptions, and per camera `<cam>_rgb`,
//! `<cam>_depth`, `<cam>_mask` folders of `N.png` frames. Opening checks the structure (which
//! cameras exist, that every camera has one image per observation); images are decoded on
//! demand, with RLBench's depth codec and the frame's own calibration.
//!
//! Opening is tolerant of what is optional (see [`crate::ReadWarning`]): descriptions, the
//! variation number, masks and incomplete cameras become [`Episode::warnings`]; only
//! `low_dim_obs.pkl` and the rgb/depth frames of the cameras used are errors.

use std::path::{Path, PathBuf};

use tvve_geom::{Camera, PointCloud, World};

use crate::DataError;
use crate::demo::{CameraCalibration, Demo};
use crate::image_io::{RgbImage, decode_mask_png, depth_from_rgb, read_rgb_png};
use crate::layout::episode_ref;
use crate::pickle_file::read_pickle_file;
use crate::scan::scan_cameras;
use crate::sidecar::{read_descriptions, read_variation};
use crate::warning::ReadWarning;

/// An opened episode.
#[derive(Debug, Clone)]
pub struct Episode {
    dir: PathBuf,
    /// The low-dimensional demo.
    pub demo: Demo,
    /// Cameras with both rgb and depth folders (and calibrations), in RLBench's order.
    pub cameras: Vec<String>,
    /// Cameras among [`Episode::cameras`] whose mask folder has every frame.
    pub mask_cameras: Vec<String>,
    /// Language instructions of the variation (`variation_descriptions.pkl`); when that file
    /// is missing or unusable, the one instruction of [`crate::INSTRUCTION_FALLBACK_RULE`]
    /// (and [`Episode::descriptions_fallback`] is true).
    pub descriptions: Vec<String>,
    /// True when [`Episode::descriptions`] is the fallback instruction.
    pub descriptions_fallback: bool,
    /// The variation (`variation_number.pkl`, else the Demo's, else the folder's).
    pub variation: Option<i64>,
    /// The task, from the folder names (`unknown_task` when they do not say).
    pub task: String,
    /// What optional parts were missing or malformed, and what was done instead.
    pub warnings: Vec<ReadWarning>,
    /// Cameras with folders that are not used, with the reason.
    skipped: Vec<(String, String)>,
}

/// Which images of a camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageKind {
    /// Colour.
    Rgb,
    /// Depth (24-bit codec).
    Depth,
    /// Object handles.
    Mask,
}

impl ImageKind {
    fn suffix(self) -> &'static str {
        match self {
            ImageKind::Rgb => "rgb",
            ImageKind::Depth => "depth",
            ImageKind::Mask => "mask",
        }
    }
}

impl Episode {
    /// Opens the episode in `dir`, checking its structure. Optional parts that are missing or
    /// malformed become [`Episode::warnings`].
    pub fn open(dir: &Path) -> Result<Episode, DataError> {
        let pkl = dir.join("low_dim_obs.pkl");
        let demo = Demo::from_value(&read_pickle_file(&pkl)?, &pkl)?;
        if demo.observations.is_empty() {
            return Err(DataError::field(&pkl, "_observations", "no observations"));
        }
        // Absolute, so that `tvve data keyframes .` still finds the task and variation folders.
        let place = episode_ref(&dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf()))?;
        let mut warnings = Vec::new();
        let scan = scan_cameras(dir, &demo, &mut warnings)?;
        let descriptions = read_descriptions(dir, &place.task, &mut warnings);
        let variation = read_variation(dir, demo.variation_number, place.variation, &mut warnings);
        Ok(Episode {
            dir: dir.to_path_buf(),
            demo,
            cameras: scan.cameras,
            mask_cameras: scan.masks,
            descriptions: descriptions.texts,
            descriptions_fallback: descriptions.fallback,
            variation,
            task: place.task,
            warnings,
            skipped: scan.skipped,
        })
    }

    /// The episode folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Number of frames (observations).
    pub fn frames(&self) -> usize {
        self.demo.observations.len()
    }

    /// The path of one image.
    pub fn image_path(&self, camera: &str, kind: ImageKind, frame: usize) -> PathBuf {
        self.dir
            .join(format!("{camera}_{}", kind.suffix()))
            .join(format!("{frame}.png"))
    }

    /// The calibration of `camera` at `frame`.
    pub fn calibration(&self, camera: &str, frame: usize) -> Result<&CameraCalibration, DataError> {
        let pkl = self.dir.join("low_dim_obs.pkl");
        let obs = self.demo.observations.get(frame).ok_or_else(|| {
            DataError::field(
                &pkl,
                format!("observation {frame}"),
                format!("out of range (episode has {} frames)", self.frames()),
            )
        })?;
        obs.cameras.get(camera).ok_or_else(|| {
            DataError::field(
                &pkl,
                format!("observation {frame} misc {camera}_camera_*"),
                "missing",
            )
        })
    }

    /// The calibrated camera (RLBench convention converted by [`Camera::from_pyrep`]).
    pub fn camera(
        &self,
        camera: &str,
        frame: usize,
        width: usize,
        height: usize,
    ) -> Result<Camera, DataError> {
        let c = self.calibration(camera, frame)?;
        Camera::from_pyrep(&c.intrinsics, &c.extrinsics, width, height).map_err(|e| {
            DataError::field(
                self.dir.join("low_dim_obs.pkl"),
                format!("observation {frame} misc {camera}_camera_*"),
                e.to_string(),
            )
        })
    }

    /// One decoded RGB image.
    pub fn rgb(&self, camera: &str, frame: usize) -> Result<RgbImage, DataError> {
        read_rgb_png(&self.image_path(camera, ImageKind::Rgb, frame))
    }

    /// One depth image in metres. An all-zero image (every pixel on the near plane) is an error.
    pub fn depth(&self, camera: &str, frame: usize) -> Result<(usize, usize, Vec<f32>), DataError> {
        let path = self.image_path(camera, ImageKind::Depth, frame);
        let img = read_rgb_png(&path)?;
        let c = self.calibration(camera, frame)?;
        let d = depth_from_rgb(img, c.near, c.far, &path)?;
        Ok((d.width, d.height, d.metres))
    }

    /// One mask image as object handles. A camera outside [`Episode::mask_cameras`] is an
    /// error naming its mask folder.
    pub fn mask(&self, camera: &str, frame: usize) -> Result<(usize, usize, Vec<u32>), DataError> {
        let path = self.image_path(camera, ImageKind::Mask, frame);
        if !self.mask_cameras.iter().any(|c| c == camera) {
            return Err(DataError::Layout {
                path: self.dir.join(format!("{camera}_mask")),
                problem: format!("camera {camera} has no complete mask folder"),
            });
        }
        let bytes = std::fs::read(&path).map_err(DataError::io(&path))?;
        let m = decode_mask_png(&bytes, &path)?;
        Ok((m.width, m.height, m.handles))
    }

    /// The world point cloud of `frame` from `cameras` (all present cameras when empty), with
    /// non-finite points dropped. All images must share one size.
    pub fn point_cloud(
        &self,
        frame: usize,
        cameras: &[String],
    ) -> Result<PointCloud<World>, DataError> {
        let chosen = if cameras.is_empty() {
            &self.cameras[..]
        } else {
            cameras
        };
        if chosen.is_empty() {
            return Err(DataError::Layout {
                path: self.dir.clone(),
                problem: "no camera with rgb and depth folders to make a point cloud from".into(),
            });
        }
        let mut cloud = PointCloud::default();
        let mut size: Option<(usize, usize)> = None;
        for cam in chosen {
            if !self.cameras.contains(cam) {
                let why = match self.skipped.iter().find(|(c, _)| c == cam) {
                    Some((_, reason)) => format!("camera {cam} is not used: {reason}"),
                    None => format!("camera {cam} not in this episode"),
                };
                return Err(DataError::Layout {
                    path: self.dir.join(format!("{cam}_rgb")),
                    problem: format!("{why} (has {})", self.cameras.join(", ")),
                });
            }
            let rgb = self.rgb(cam, frame)?;
            let (w, h, depth) = self.depth(cam, frame)?;
            let (ew, eh) = *size.get_or_insert((rgb.width, rgb.height));
            for (path, gw, gh) in [
                (
                    self.image_path(cam, ImageKind::Rgb, frame),
                    rgb.width,
                    rgb.height,
                ),
                (self.image_path(cam, ImageKind::Depth, frame), w, h),
            ] {
                if (gw, gh) != (ew, eh) {
                    return Err(DataError::ImageSize {
                        path,
                        width: ew,
                        height: eh,
                        got_width: gw,
                        got_height: gh,
                    });
                }
            }
            let camera = self.camera(cam, frame, w, h)?;
            let points = camera.depth_to_points(&depth, &rgb.data).map_err(|e| {
                DataError::field(
                    self.image_path(cam, ImageKind::Depth, frame),
                    "depth",
                    e.to_string(),
                )
            })?;
            cloud.extend(&points);
        }
        cloud.drop_non_finite();
        Ok(cloud)
    }
}
