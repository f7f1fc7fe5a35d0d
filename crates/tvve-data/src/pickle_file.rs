//! A pickle file read from disk: its bytes, then [`crate::pickle::read_pickle`], with the
//! file's path in the error ([`DataError::Io`] or [`DataError::Pickle`]). The episode reads
//! `low_dim_obs.pkl` through it and the sidecar reader the descriptions and variation number.

use std::path::Path;

use crate::DataError;
use crate::pickle::{Value, read_pickle};

/// Reads and decodes a pickle file.
pub(crate) fn read_pickle_file(path: &Path) -> Result<Value, DataError> {
    let bytes = std::fs::read(path).map_err(DataError::io(path))?;
    read_pickle(&bytes).map_err(|source| DataError::Pickle {
        path: path.to_path_buf(),
        source,
    })
}
