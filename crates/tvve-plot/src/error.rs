//! Why a plot could not be drawn: no finite data, a drawing failure inside `plotters`, or the
//! file could not be written. Each names the plot or the file.

/// A plot that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing to draw: every series was empty once non-finite values were skipped.
    #[error("plot `{plot}`: no finite data to draw")]
    NoData {
        /// The plot's title.
        plot: String,
    },
    /// The input has the wrong shape (e.g. a row with fewer values than there are columns).
    #[error("plot `{plot}`: {message}")]
    Shape {
        /// The plot's title.
        plot: String,
        /// What does not fit.
        message: String,
    },
    /// The records to plot are unreadable (a `metrics.jsonl` line that is not JSON).
    #[error("data {path}: {message}")]
    Records {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// `plotters` failed while drawing.
    #[error("drawing {path}: {message}")]
    Draw {
        /// The file being drawn.
        path: String,
        /// The drawing error.
        message: String,
    },
    /// The SVG could not be written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
}
