//! The NumPy peer of the renderer (`benches/peers/numpy_render.py`, embedded here): the same job
//! as [`crate::Renderer`] with RVT-2's plus splat, in vectorised NumPy. `tvve bench render` times
//! it against ours on the same cloud, and a test checks that both produce the same values, so the
//! ratio compares equal work. Needs a Python with NumPy; nothing here runs without being asked.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

use thiserror::Error;
use tvve_geom::{Camera, Cube, PointCloud};

use crate::projector::Projector;

/// The peer script.
pub const NUMPY_PEER_SCRIPT: &str = include_str!("../../../benches/peers/numpy_render.py");

/// What one run of the peer measured and produced.
#[derive(Debug, Clone)]
pub struct PeerRun {
    /// Median milliseconds of one render of all views.
    pub ms_median: f64,
    /// `numpy.__version__`.
    pub numpy_version: String,
    /// The last rendered images, `[view][channel][row][col]` like [`crate::FeatureImages::data`].
    pub images: Vec<f32>,
}

/// Why the peer did not run.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PeerError {
    /// A temporary file could not be written or read.
    #[error("numpy peer: {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The interpreter could not be started.
    #[error("could not start {python:?} (is python3 installed?)")]
    Spawn {
        /// The interpreter asked for.
        python: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The script exited with an error (typically: NumPy is missing).
    #[error("numpy peer failed (is numpy installed?): {stderr}")]
    Failed {
        /// What it printed on stderr.
        stderr: String,
    },
    /// The script printed something other than its JSON report, or views are not square.
    #[error("numpy peer: {0}")]
    Invalid(String),
}

/// Runs the peer on `cloud` with `cameras` (square, one size): `warmup` untimed renders, then
/// `repeats` timed ones.
pub fn run_numpy_peer(
    python: &str,
    cloud: &PointCloud<Cube>,
    cameras: &[Camera],
    repeats: usize,
    warmup: usize,
) -> Result<PeerRun, PeerError> {
    let size = cameras.first().map_or(0, Camera::width);
    if cameras
        .iter()
        .any(|c| c.width() != size || c.height() != size)
        || size == 0
    {
        return Err(PeerError::Invalid(
            "views must be square and of one size".into(),
        ));
    }
    static RUNS: AtomicUsize = AtomicUsize::new(0);
    let run = RUNS.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("tvve-numpy-peer-{}-{run}", std::process::id()));
    let result = run_in(&dir, python, cloud, cameras, size, repeats, warmup);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn run_in(
    dir: &Path,
    python: &str,
    cloud: &PointCloud<Cube>,
    cameras: &[Camera],
    size: usize,
    repeats: usize,
    warmup: usize,
) -> Result<PeerRun, PeerError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PeerError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let [script, cloud_file, cams_file, out_file] =
        ["numpy_render.py", "cloud.f32", "cams.f32", "out.f32"].map(|f| dir.join(f));
    std::fs::write(&script, NUMPY_PEER_SCRIPT).map_err(io(&script))?;
    let flat: Vec<f32> = cloud
        .xyz()
        .iter()
        .zip(cloud.rgb())
        .flat_map(|(p, c)| p.iter().chain(c).copied())
        .collect();
    std::fs::write(&cloud_file, f32_bytes(&flat)).map_err(io(&cloud_file))?;
    let cams: Vec<f32> = cameras
        .iter()
        .flat_map(|c| Projector::new(c).peer_layout())
        .collect();
    std::fs::write(&cams_file, f32_bytes(&cams)).map_err(io(&cams_file))?;
    let output = Command::new(python)
        .arg(&script)
        .arg("--cloud")
        .arg(&cloud_file)
        .arg("--cameras")
        .arg(&cams_file)
        .arg("--out")
        .arg(&out_file)
        .args(["--size", &size.to_string()])
        .args([
            "--repeats",
            &repeats.to_string(),
            "--warmup",
            &warmup.to_string(),
        ])
        .output()
        .map_err(|source| PeerError::Spawn {
            python: python.to_string(),
            source,
        })?;
    if !output.status.success() {
        return Err(PeerError::Failed {
            stderr: String::from_utf8_lossy(&output.stderr).trim().to_string(),
        });
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let ms_median = json_field(&stdout, "ms_median")
        .and_then(|v| v.parse::<f64>().ok())
        .ok_or_else(|| PeerError::Invalid(format!("no ms_median in {stdout:?}")))?;
    let numpy_version = json_field(&stdout, "numpy").unwrap_or_default();
    let bytes = std::fs::read(&out_file).map_err(io(&out_file))?;
    let images = bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok(PeerRun {
        ms_median,
        numpy_version,
        images,
    })
}

/// The raw value of `"key": value` in the peer's one-line flat JSON (no JSON dependency here).
fn json_field(json: &str, key: &str) -> Option<String> {
    let start = json.find(&format!("\"{key}\""))? + key.len() + 2;
    let rest = json[start..].trim_start().strip_prefix(':')?.trim_start();
    let end = rest.find([',', '}']).unwrap_or(rest.len());
    Some(rest[..end].trim().trim_matches('"').to_string())
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_fields_of_the_peer_report() {
        let line = r#"{"ms_median": 8.25, "ms_min": 7.9, "repeats": 20, "numpy": "2.4.6"}"#;
        assert_eq!(json_field(line, "ms_median").as_deref(), Some("8.25"));
        assert_eq!(json_field(line, "numpy").as_deref(), Some("2.4.6"));
        assert_eq!(json_field(line, "missing"), None);
    }
}
