//! Atomic file writes: a temporary file in the same folder, fsync, rename. A crash at any point
//! leaves either the previous file or the complete new one, never a half-written file under the
//! real name (checkpoints, run files, plots and reports all go through [`write_atomic`]).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::RunError;

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    let tmp = temp_path(path);
    let io = |e: std::io::Error| RunError::io(path, e);
    {
        let mut f = fs::File::create(&tmp).map_err(io)?;
        f.write_all(bytes).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    fs::rename(&tmp, path).map_err(io)
}

/// The temporary name `path` is written under before the rename (`.NAME.tmp`).
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_crash_between_write_and_rename_leaves_the_old_file() {
        let dir = std::env::temp_dir().join(format!("tvve-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("model.safetensors");
        write_atomic(&path, b"old complete").unwrap();
        // Simulated crash: the temporary file is written but never renamed.
        fs::write(temp_path(&path), b"new, half writ").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"old complete");
        // The next save replaces both cleanly.
        write_atomic(&path, b"new complete").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new complete");
        assert!(!temp_path(&path).exists());
        fs::remove_dir_all(&dir).unwrap();
    }
}
