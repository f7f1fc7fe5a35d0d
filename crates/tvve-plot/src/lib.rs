//! Training and evaluation plots as SVG, drawn with `plotters` (axes with ticks and units,
//! legends, raw and smoothed curves): [`line_panels`] for curves over steps, [`heatmap`] for
//! shares in a table, [`save_svg`] for any other figure (the evaluation report's bar charts),
//! and [`plot_run`], which draws a training run's `metrics.jsonl`; plus [`quantile`], the
//! summary statistic the validation and evaluation tables and charts share.
//!
//! Training (tvve-train) and evaluation (tvve-eval) both draw with it, so neither depends on
//! the other for its figures. It draws no raster images and needs no font files.

#![warn(missing_docs)]

mod error;
mod heatmap;
mod lines;
mod run;
mod stats;
mod svg;

pub use error::PlotError;
pub use heatmap::{Table, heatmap};
pub use lines::{Series, line_panels, moving_mean, smoothing_window};
pub use run::{RUN_PLOTS, plot_run};
pub use stats::quantile;
pub use svg::{Area, DrawResult, FONT, PALETTE, save_svg, series_colour, short};

#[cfg(test)]
mod tests;
