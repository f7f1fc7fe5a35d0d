//! The one place that opens a `plotters` SVG drawing: [`save_svg`] draws into a string and
//! writes the file atomically (temp file + rename, as checkpoints), and [`PALETTE`] gives every
//! plot the same series colours. SVG text is written as `<text>` elements, so no font files
//! are needed to draw or to view the plots.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::PlotError;
use tvve_run::write_atomic;

/// The drawing area a plot draws on.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// What a drawing closure returns; any `plotters` error converts into it with `?`.
pub type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Distinct series colours (matplotlib's tab10, first eight).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(80, 80, 80),
];

/// The colour of series `i` (the palette repeats).
pub fn series_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The font of titles, axis descriptions and labels.
pub const FONT: &str = "sans-serif";

/// Draws a `width` x `height` SVG with `draw` on a white background and writes it to `path`.
pub fn save_svg(
    path: &Path,
    (width, height): (u32, u32),
    draw: impl FnOnce(&Area) -> DrawResult,
) -> Result<(), PlotError> {
    let draw_error = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_error(&e))?;
        draw(&root).map_err(|e| draw_error(&e))?;
        root.present().map_err(|e| draw_error(&e))?;
    }
    write_atomic(path, svg.as_bytes()).map_err(|e| PlotError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// A number as an axis or cell label: three decimals, or scientific when very large or small.
pub fn short(v: f64) -> String {
    if v.abs() >= 1e4 || (v != 0.0 && v.abs() < 0.01) {
        format!("{v:.2e}")
    } else if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    }
}
