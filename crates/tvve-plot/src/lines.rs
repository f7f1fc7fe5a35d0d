//! Curves over training time, one panel per series: the raw values as a thin pale line and a
//! centred moving mean as a thick one, each in the legend, with the x axis (steps, rounds) and
//! the y axis (the series' unit) ticked and described. Non-finite points are skipped, so a
//! diverged value leaves a gap in the data instead of breaking the axis range.

use std::path::Path;

use plotters::prelude::*;

use crate::PlotError;
use crate::svg::{FONT, save_svg, series_colour, short};

/// One curve: its name (panel caption and legend), the unit of its values (y axis) and its
/// points `(x, y)` in drawing order.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Shown above the panel and in the legend.
    pub name: String,
    /// The y axis description, e.g. `"nats"` or `"mm"`.
    pub unit: String,
    /// The points; non-finite ones are skipped.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series from its name, unit and points.
    pub fn new(name: impl Into<String>, unit: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            unit: unit.into(),
            points,
        }
    }
}

const WIDTH: u32 = 960;
const PANEL_H: u32 = 230;
const TITLE_H: u32 = 40;

/// The moving-mean window for `n` points: about a twentieth of them, odd, at least 1.
pub fn smoothing_window(n: usize) -> usize {
    (n / 20) | 1
}

/// The centred moving mean of `values` over `window` points (fewer at both ends).
pub fn moving_mean(values: &[f64], window: usize) -> Vec<f64> {
    let half = window / 2;
    (0..values.len())
        .map(|i| {
            let part = &values[i.saturating_sub(half)..(i + half + 1).min(values.len())];
            part.iter().sum::<f64>() / part.len() as f64
        })
        .collect()
}

/// Draws one panel per series (series without a finite point are left out) into the SVG at
/// `path`, under `title`, with `x_label` under every x axis. Errors if nothing is left to draw.
pub fn line_panels(
    path: &Path,
    title: &str,
    x_label: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    // (palette index, series, its finite points)
    type Drawn<'s> = (usize, &'s Series, Vec<(f64, f64)>);
    let finite: Vec<Drawn> = series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let points = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect::<Vec<_>>();
            (i, s, points)
        })
        .filter(|(_, _, p)| !p.is_empty())
        .collect();
    if finite.is_empty() {
        return Err(PlotError::NoData {
            plot: title.to_owned(),
        });
    }
    let height = TITLE_H + PANEL_H * finite.len() as u32;
    save_svg(path, (WIDTH, height), |root| {
        let body = root.titled(title, (FONT, 22))?;
        let panels = body.split_evenly((finite.len(), 1));
        for ((i, s, points), area) in finite.iter().zip(&panels) {
            panel(area, s, points, x_label, series_colour(*i))?;
        }
        Ok(())
    })
}

/// `lo..hi` widened by 5 % (or by a unit step when all values are equal).
fn padded(lo: f64, hi: f64) -> std::ops::Range<f64> {
    if hi > lo {
        let pad = 0.05 * (hi - lo);
        lo - pad..hi + pad
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        lo - pad..hi + pad
    }
}

fn panel(
    area: &crate::svg::Area,
    s: &Series,
    points: &[(f64, f64)],
    x_label: &str,
    colour: RGBColor,
) -> crate::svg::DrawResult {
    let (xs, ys): (Vec<f64>, Vec<f64>) = points.iter().copied().unzip();
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let last = ys[ys.len() - 1];
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("{} (last {})", s.name, short(last)),
            (FONT, 16).into_font().color(&colour),
        )
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(padded(min(&xs), max(&xs)), padded(min(&ys), max(&ys)))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(&s.unit)
        .x_labels(10)
        .y_labels(5)
        .y_label_formatter(&|v| short(*v))
        .x_label_formatter(&|v| short(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let raw = colour.mix(0.35);
    chart
        .draw_series(LineSeries::new(points.iter().copied(), raw))?
        .label(format!("{} raw", s.name))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], raw));
    let window = smoothing_window(points.len());
    if window > 1 {
        let smooth: Vec<(f64, f64)> = xs.iter().copied().zip(moving_mean(&ys, window)).collect();
        chart
            .draw_series(LineSeries::new(smooth, colour.stroke_width(2)))?
            .label(format!("{} moving mean of {window}", s.name))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font((FONT, 12))
        .draw()?;
    Ok(())
}
