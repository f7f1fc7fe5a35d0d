//! One episode folder: `low_dim_obs.pkl`, the descriptions, and per camera `<cam>_rgb`,
//! `<cam>_depth`, `<cam>_mask` folders of `N.png` frames. Opening checks the structure (which
//! cameras exist, that every camera has one image per observation); images are decoded on
//! demand, with RLBench's depth codec and the frame's own calibration.

use std::path::{Path, PathBuf};

use tvve_geom::{Camera, PointCloud, World};

use crate::DataError;
use crate::codec::{decode_depth, decode_mask};
use crate::demo::{CAMERA_NAMES, CameraCalibration, Demo};
use crate::image_io::{RgbImage, read_rgb_png};
use crate::layout::frame_numbers;
use crate::pickle::{Value, read_pickle};

/// An opened episode.
#[derive(Debug, Clone)]
pub struct Episode {
    dir: PathBuf,
    /// The low-dimensional demo.
    pub demo: Demo,
    /// Cameras with both rgb and depth folders, in RLBench's order.
    pub cameras: Vec<String>,
    /// Language instructions of the variation (`variation_descriptions.pkl`).
    pub descriptions: Vec<String>,
    /// The variation (`variation_number.pkl`, else the Demo's, else the folder's).
    pub variation: Option<i64>,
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
    /// Opens the episode in `dir`, checking its structure.
    pub fn open(dir: &Path) -> Result<Episode, DataError> {
        let pkl = dir.join("low_dim_obs.pkl");
        let demo = Demo::from_value(&read_pickle_file(&pkl)?, &pkl)?;
        let cameras: Vec<String> = CAMERA_NAMES
            .iter()
            .filter(|c| {
                dir.join(format!("{c}_rgb")).is_dir() || dir.join(format!("{c}_depth")).is_dir()
            })
            .map(|c| c.to_string())
            .collect();
        let episode = Episode {
            dir: dir.to_path_buf(),
            descriptions: read_descriptions(dir)?,
            variation: read_variation(dir)?.or(demo.variation_number),
            demo,
            cameras,
        };
        episode.check_structure()?;
        Ok(episode)
    }

    /// The episode folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Number of frames (observations).
    pub fn frames(&self) -> usize {
        self.demo.observations.len()
    }

    /// Every camera present has rgb and depth folders with exactly frames `0..n`, and a
    /// calibration in every observation.
    fn check_structure(&self) -> Result<(), DataError> {
        let n = self.frames();
        if n == 0 {
            return Err(DataError::field(
                self.dir.join("low_dim_obs.pkl"),
                "_observations",
                "no observations",
            ));
        }
        for cam in &self.cameras {
            for kind in [ImageKind::Rgb, ImageKind::Depth] {
                let folder = self.dir.join(format!("{cam}_{}", kind.suffix()));
                if !folder.is_dir() {
                    return Err(DataError::Layout {
                        path: folder,
                        problem: format!("camera {cam} has no {} folder", kind.suffix()),
                    });
                }
                let frames = frame_numbers(&folder)?;
                if let Some(missing) = (0..n).find(|i| frames.binary_search(i).is_err()) {
                    return Err(DataError::Layout {
                        path: folder.join(format!("{missing}.png")),
                        problem: format!(
                            "missing: the demo has {n} observations, the folder {} images",
                            frames.len()
                        ),
                    });
                }
            }
            if let Some(t) = self
                .demo
                .observations
                .iter()
                .position(|o| !o.cameras.contains_key(cam))
            {
                return Err(DataError::field(
                    self.dir.join("low_dim_obs.pkl"),
                    format!("observation {t} misc {cam}_camera_*"),
                    "missing calibration for a camera that has images",
                ));
            }
        }
        Ok(())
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
        if img.data.iter().all(|&b| b == 0) {
            return Err(DataError::AllZeroDepth { path });
        }
        let c = self.calibration(camera, frame)?;
        let depth = img
            .data
            .chunks_exact(3)
            .map(|p| decode_depth([p[0], p[1], p[2]], c.near, c.far))
            .collect();
        Ok((img.width, img.height, depth))
    }

    /// One mask image as object handles.
    pub fn mask(&self, camera: &str, frame: usize) -> Result<(usize, usize, Vec<u32>), DataError> {
        let img = read_rgb_png(&self.image_path(camera, ImageKind::Mask, frame))?;
        let handles = img
            .data
            .chunks_exact(3)
            .map(|p| decode_mask([p[0], p[1], p[2]]))
            .collect();
        Ok((img.width, img.height, handles))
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
        let mut cloud = PointCloud::default();
        let mut size: Option<(usize, usize)> = None;
        for cam in chosen {
            if !self.cameras.contains(cam) {
                return Err(DataError::Layout {
                    path: self.dir.join(format!("{cam}_rgb")),
                    problem: format!(
                        "camera {cam} not in this episode (has {})",
                        self.cameras.join(", ")
                    ),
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

/// Reads and decodes a pickle file.
pub(crate) fn read_pickle_file(path: &Path) -> Result<Value, DataError> {
    let bytes = std::fs::read(path).map_err(DataError::io(path))?;
    read_pickle(&bytes).map_err(|source| DataError::Pickle {
        path: path.to_path_buf(),
        source,
    })
}

/// `variation_descriptions.pkl` of the episode, or of its variation folder (stock layout).
fn read_descriptions(dir: &Path) -> Result<Vec<String>, DataError> {
    let candidates = [
        dir.join("variation_descriptions.pkl"),
        dir.join("../../variation_descriptions.pkl"),
    ];
    let Some(path) = candidates.into_iter().find(|p| p.is_file()) else {
        return Ok(Vec::new());
    };
    match read_pickle_file(&path)? {
        Value::List(items) | Value::Tuple(items) => items
            .iter()
            .map(|v| match v {
                Value::Str(s) => Ok(s.clone()),
                other => Err(DataError::field(
                    &path,
                    "description",
                    format!("expected a string, got {}", other.type_name()),
                )),
            })
            .collect(),
        other => Err(DataError::field(
            &path,
            "<root>",
            format!("expected a list of strings, got {}", other.type_name()),
        )),
    }
}

fn read_variation(dir: &Path) -> Result<Option<i64>, DataError> {
    let path = dir.join("variation_number.pkl");
    if !path.is_file() {
        return Ok(None);
    }
    match read_pickle_file(&path)? {
        Value::Int(v) => Ok(Some(v)),
        other => Err(DataError::field(
            &path,
            "<root>",
            format!("expected an int, got {}", other.type_name()),
        )),
    }
}
