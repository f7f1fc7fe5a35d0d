//! The crate's error type: every variant names what was wrong and where.

/// Errors from configuration, inputs and the host-side geometry the model calls.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A configuration file or text is invalid.
    #[error("config {source_name}: {message}")]
    Config {
        /// File path or preset name.
        source_name: String,
        /// What is wrong (names the key or field).
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// An input does not fit the model (shape, range, task id, empty cloud).
    #[error("input {field}: {message}")]
    Input {
        /// The offending field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// Geometry (cameras, transforms) rejected a value.
    #[error(transparent)]
    Geom(#[from] tvve_geom::GeomError),
    /// The renderer rejected an input.
    #[error(transparent)]
    Render(#[from] tvve_render::RenderError),
}

impl ModelError {
    /// An input error for `field`.
    pub fn input(field: impl Into<String>, message: impl Into<String>) -> Self {
        ModelError::Input {
            field: field.into(),
            message: message.into(),
        }
    }
}
