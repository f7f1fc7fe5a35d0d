//! PLACEHOLDER being replaced by the PLY helper.
use super::{Frame, PointCloud, World};
use std::path::{Path, PathBuf};
/// PLY encodings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyFormat {
    /// text
    Ascii,
    /// binary
    BinaryLittleEndian,
}
/// PLY errors.
#[derive(Debug, thiserror::Error)]
pub enum PlyError {
    /// io
    #[error("{path}: {source}")]
    Io {
        /// p
        path: PathBuf,
        /// s
        #[source]
        source: std::io::Error,
    },
}
/// Reads.
pub fn read_ply(path: &Path) -> Result<PointCloud<World>, PlyError> {
    let _ = path;
    todo!()
}
/// Writes.
pub fn write_ply<F: Frame>(
    path: &Path,
    cloud: &PointCloud<F>,
    format: PlyFormat,
) -> Result<(), PlyError> {
    let _ = (path, cloud, format);
    todo!()
}
