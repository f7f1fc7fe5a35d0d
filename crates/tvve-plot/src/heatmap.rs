//! A labelled table of shares in 0..=1 drawn as shaded cells (white to blue) with the percent
//! written in each, rows and columns named on the axes: the task x expert routing figure.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::PlotError;
use crate::svg::{FONT, save_svg};

/// Row and column names and the share of each cell, `values[row][column]` in 0..=1.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// One name per row (y axis, top to bottom).
    pub rows: Vec<String>,
    /// One name per column (x axis, left to right).
    pub columns: Vec<String>,
    /// `rows.len()` rows of `columns.len()` shares.
    pub values: Vec<Vec<f64>>,
}

/// Draws `table` under `title` into the SVG at `path`; `x_desc` and `y_desc` describe the
/// columns and rows. Non-finite shares are drawn as empty (grey, no number) cells.
pub fn heatmap(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    table: &Table,
) -> Result<(), PlotError> {
    let (rows, cols) = (table.rows.len(), table.columns.len());
    if rows == 0 || cols == 0 {
        return Err(PlotError::NoData {
            plot: title.to_owned(),
        });
    }
    if let Some((r, v)) = table
        .values
        .iter()
        .enumerate()
        .find(|(_, v)| v.len() != cols)
    {
        return Err(PlotError::Shape {
            plot: title.to_owned(),
            message: format!("row {r} has {} values for {cols} columns", v.len()),
        });
    }
    if table.values.len() != rows {
        return Err(PlotError::Shape {
            plot: title.to_owned(),
            message: format!("{} rows of values for {rows} row names", table.values.len()),
        });
    }
    let label_w = table.rows.iter().map(|r| r.len()).max().unwrap_or(0) as u32 * 8 + 40;
    let size = (label_w + 60 * cols as u32 + 40, 110 + 44 * rows as u32);
    save_svg(path, size, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 20))
            .margin(10)
            .x_label_area_size(48)
            .y_label_area_size(label_w)
            .build_cartesian_2d(0.0..cols as f64, 0.0..rows as f64)?;
        let column_name = |v: &f64| {
            let i = v.floor() as usize;
            if v.fract() == 0.5 && i < cols {
                table.columns[i].clone()
            } else {
                String::new()
            }
        };
        // Row 0 at the top: y = rows - 0.5 is its centre.
        let row_name = |v: &f64| {
            let i = v.floor() as usize;
            if v.fract() == 0.5 && i < rows {
                table.rows[rows - 1 - i].clone()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .x_labels(2 * cols + 1)
            .y_labels(2 * rows + 1)
            .x_label_formatter(&column_name)
            .y_label_formatter(&row_name)
            .draw()?;
        let cell = |r: usize, c: usize| {
            let y = (rows - 1 - r) as f64;
            [(c as f64, y + 1.0), (c as f64 + 1.0, y)]
        };
        for (r, row) in table.values.iter().enumerate() {
            for (c, &u) in row.iter().enumerate() {
                let fill = if u.is_finite() {
                    let shade = (255.0 * (1.0 - u.clamp(0.0, 1.0).sqrt())) as u8;
                    RGBColor(shade, shade, 255)
                } else {
                    RGBColor(200, 200, 200)
                };
                let mut rect = Rectangle::new(cell(r, c), fill.filled());
                rect.set_margin(1, 1, 1, 1);
                chart.draw_series(std::iter::once(rect))?;
                if u.is_finite() {
                    let ink = if u > 0.5 { WHITE } else { BLACK };
                    let style = (FONT, 13)
                        .into_font()
                        .color(&ink)
                        .pos(Pos::new(HPos::Center, VPos::Center));
                    let centre = (c as f64 + 0.5, (rows - 1 - r) as f64 + 0.5);
                    chart.draw_series(std::iter::once(Text::new(
                        format!("{:.0}%", 100.0 * u),
                        centre,
                        style,
                    )))?;
                }
            }
        }
        Ok(())
    })
}
