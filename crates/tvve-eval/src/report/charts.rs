//! The report's bar charts as SVG, drawn with `plotters`: horizontal grouped bars (one row per
//! task or condition, one bar per compared policy, with a legend and a ticked percent axis)
//! and a stacked latency bar per policy (one colour per pipeline stage, total in ms at the end).
//! Non-finite values draw no bar.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use tvve_plot::{Area, FONT, PlotError, save_svg, series_colour, short};

/// Height of one bar, pixels.
const BAR_PX: u32 = 14;
const WIDTH: u32 = 900;

/// The label of row `i` (0 = top) of `rows` when `v` is its centre on a y axis `0..rows.len()`
/// that grows upwards; empty between rows.
fn row_label(names: &[&str], v: f64) -> String {
    let n = names.len();
    let i = v.floor() as usize;
    if v.fract() == 0.5 && i < n {
        names[n - 1 - i].chars().take(32).collect()
    } else {
        String::new()
    }
}

fn label_width(names: &[&str]) -> u32 {
    names
        .iter()
        .map(|n| n.chars().count().min(32))
        .max()
        .unwrap_or(0) as u32
        * 8
        + 30
}

/// A chart with f64 axes on an SVG area.
type BarAxes<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The axes of a horizontal bar chart: one row per name (top to bottom; row k spans y in
/// `[r-1-k, r-k]`), values from 0 to 1.3 x `max` along x with ticks and `x_desc`.
fn bar_axes<'a, 'b>(
    root: &'a Area<'b>,
    title: &str,
    names: &[&str],
    max: f64,
    x_desc: &str,
) -> Result<BarAxes<'a, 'b>, Box<dyn std::error::Error>> {
    let r = names.len();
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(label_width(names))
        .build_cartesian_2d(0.0..max * 1.3, 0.0..r as f64)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_desc(x_desc)
        .x_labels(6)
        .x_label_formatter(&|v| short(*v))
        .y_labels(2 * r + 1)
        .y_label_formatter(&|v| row_label(names, *v))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    Ok(chart)
}

/// Grouped horizontal bars into the SVG at `path`: `rows` = (label, one value per series),
/// values in `0..=max`, `x_desc` the value axis description (e.g. "success (%)").
pub fn grouped_bars(
    path: &Path,
    title: &str,
    x_desc: &str,
    rows: &[(String, Vec<f64>)],
    series: &[String],
    max: f64,
) -> Result<(), PlotError> {
    if rows.is_empty() || series.is_empty() {
        return Err(PlotError::NoData {
            plot: title.to_owned(),
        });
    }
    if let Some((label, v)) = rows.iter().find(|(_, v)| v.len() != series.len()) {
        return Err(PlotError::Shape {
            plot: title.to_owned(),
            message: format!(
                "row `{label}` has {} values for {} series",
                v.len(),
                series.len()
            ),
        });
    }
    let names: Vec<&str> = rows.iter().map(|(l, _)| l.as_str()).collect();
    let n = series.len();
    let row_px = BAR_PX * n as u32 + 12;
    let height = 130 + 18 * n as u32 + row_px * rows.len() as u32;
    let r = rows.len();
    save_svg(path, (WIDTH, height), |root| {
        let mut chart = bar_axes(root, title, &names, max, x_desc)?;
        // Row k (0 = top) spans y in [r-1-k, r-k]; its bars fill the middle 80 %.
        let bar = |k: usize, i: usize| {
            let top = (r - k) as f64 - 0.1 - 0.8 * i as f64 / n as f64;
            (top, top - 0.8 / n as f64)
        };
        for (i, name) in series.iter().enumerate() {
            let colour = series_colour(i);
            let bars = rows.iter().enumerate().filter_map(|(k, (_, v))| {
                let v = v[i];
                v.is_finite().then(|| {
                    let (y0, y1) = bar(k, i);
                    Rectangle::new([(0.0, y0), (v.clamp(0.0, max), y1)], colour.filled())
                })
            });
            chart
                .draw_series(bars)?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
            let style =
                TextStyle::from((FONT, 11).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
            let values = rows.iter().enumerate().filter_map(|(k, (_, v))| {
                let v = v[i];
                let (y0, y1) = bar(k, i);
                v.is_finite().then(|| {
                    let x = v.clamp(0.0, max) + max * 0.01;
                    Text::new(format!("{v:.1}"), (x, 0.5 * (y0 + y1)), style.clone())
                })
            });
            chart.draw_series(values)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font((FONT, 12))
            .draw()?;
        Ok(())
    })
}

/// Stacked latency bars into the SVG at `path`: one bar per `series` (a policy), segments =
/// `stages` (name, ms per series), the total written after each bar.
pub fn latency_bars(
    path: &Path,
    series: &[String],
    stages: &[(String, Vec<f64>)],
) -> Result<(), PlotError> {
    let title = "Latency per policy step";
    if series.is_empty() || stages.is_empty() {
        return Err(PlotError::NoData {
            plot: title.to_owned(),
        });
    }
    let ms = |k: usize, i: usize| {
        stages[k]
            .1
            .get(i)
            .copied()
            .filter(|v| v.is_finite() && *v > 0.0)
            .unwrap_or(0.0)
    };
    let totals: Vec<f64> = (0..series.len())
        .map(|i| (0..stages.len()).map(|k| ms(k, i)).sum())
        .collect();
    let max = totals.iter().copied().fold(0.0, f64::max);
    if max <= 0.0 {
        return Err(PlotError::NoData {
            plot: title.to_owned(),
        });
    }
    let names: Vec<&str> = series.iter().map(String::as_str).collect();
    let r = series.len();
    let height = 150 + 18 * stages.len() as u32 + 36 * r as u32;
    save_svg(path, (WIDTH, height), |root| {
        let mut chart = bar_axes(root, title, &names, max, "milliseconds per step")?;
        let row_y = |i: usize| ((r - i) as f64 - 0.2, (r - 1 - i) as f64 + 0.2);
        for (k, (stage, _)) in stages.iter().enumerate() {
            let colour = series_colour(k);
            let segments = (0..r).filter_map(|i| {
                let start: f64 = (0..k).map(|j| ms(j, i)).sum();
                let (y0, y1) = row_y(i);
                (ms(k, i) > 0.0)
                    .then(|| Rectangle::new([(start, y0), (start + ms(k, i), y1)], colour.filled()))
            });
            chart
                .draw_series(segments)?
                .label(stage.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
        }
        let style = TextStyle::from((FONT, 12).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
        chart.draw_series(totals.iter().enumerate().map(|(i, &t)| {
            let (y0, y1) = row_y(i);
            Text::new(
                format!("{t:.0} ms"),
                (t + max * 0.01, 0.5 * (y0 + y1)),
                style.clone(),
            )
        }))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font((FONT, 12))
            .draw()?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(x, width)` of every `<rect>` filled with `colour`, in file order.
    fn rects(svg: &str, colour: RGBColor) -> Vec<(f64, f64)> {
        let fill = format!("fill=\"#{:02X}{:02X}{:02X}\"", colour.0, colour.1, colour.2);
        let attr = |tag: &str, name: &str| -> f64 {
            let key = format!(" {name}=\"");
            let p = tag.find(&key).unwrap() + key.len();
            tag[p..p + tag[p..].find('"').unwrap()].parse().unwrap()
        };
        svg.split("<rect")
            .skip(1)
            .map(|t| &t[..t.find('>').unwrap()])
            .filter(|t| t.contains(&fill))
            .map(|t| (attr(t, "x"), attr(t, "width")))
            .collect()
    }

    /// The (trimmed) contents of every `<text>` element.
    fn texts(svg: &str) -> Vec<&str> {
        svg.split("</text>")
            .filter_map(|part| part.rsplit_once('>').map(|(_, t)| t.trim()))
            .collect()
    }

    fn scratch(tag: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("tvve-charts-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn grouped_bars_are_as_long_as_their_values() {
        let dir = scratch("bars");
        let path = dir.join("success.svg");
        let rows = vec![
            ("open_drawer".to_string(), vec![25.0, 100.0]),
            ("reach_target".to_string(), vec![50.0, f64::NAN]),
        ];
        let series = vec!["learned".to_string(), "fixed".to_string()];
        grouped_bars(
            &path,
            "Success per task",
            "success (%)",
            &rows,
            &series,
            100.0,
        )
        .unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let labels = texts(&svg);
        for want in [
            "Success per task",
            "success (%)",
            "open_drawer",
            "reach_target",
            "learned",
            "fixed",
            "25.0",
            "100.0",
        ] {
            assert!(labels.contains(&want), "{want} in {labels:?}");
        }
        assert!(!svg.contains("NaN"));
        // Bars start at the same x; 25 and 50 % are in ratio 1:2 (the 12 px legend swatch aside).
        let learned: Vec<(f64, f64)> = rects(&svg, series_colour(0))
            .into_iter()
            .filter(|r| r.1 > 12.0)
            .collect();
        assert_eq!(learned.len(), 2, "{learned:?}");
        assert_eq!(learned[0].0, learned[1].0);
        assert!(
            (learned[1].1 / learned[0].1 - 2.0).abs() < 0.05,
            "{learned:?}"
        );
        // The NaN bar is not drawn: fixed has only its 100 % bar, four times the 25 % one.
        let fixed: Vec<(f64, f64)> = rects(&svg, series_colour(1))
            .into_iter()
            .filter(|r| r.1 > 12.0)
            .collect();
        assert_eq!(fixed.len(), 1);
        assert!((fixed[0].1 / learned[0].1 - 4.0).abs() < 0.1);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn latency_segments_stack_and_bad_input_is_named() {
        let dir = scratch("latency");
        let path = dir.join("latency.svg");
        let series = vec!["learned".to_string()];
        let stages = vec![
            ("render".to_string(), vec![10.0]),
            ("mvt1".to_string(), vec![30.0]),
        ];
        latency_bars(&path, &series, &stages).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let labels = texts(&svg);
        for want in [
            "render",
            "mvt1",
            "learned",
            "40 ms",
            "milliseconds per step",
        ] {
            assert!(labels.contains(&want), "{want} in {labels:?}");
        }
        let render = rects(&svg, series_colour(0));
        let mvt1 = rects(&svg, series_colour(1));
        let (a, b) = (render[0], mvt1[0]);
        // The second segment starts where the first ends and is three times as long.
        assert!((a.0 + a.1 - b.0).abs() <= 1.0, "{a:?} {b:?}");
        assert!((b.1 / a.1 - 3.0).abs() < 0.1);

        let none: Vec<(String, Vec<f64>)> = vec![("render".into(), vec![0.0])];
        let err = latency_bars(&dir.join("zero.svg"), &series, &none).unwrap_err();
        assert!(matches!(err, PlotError::NoData { .. }), "{err}");
        let err = grouped_bars(&dir.join("e.svg"), "Empty", "%", &[], &series, 100.0).unwrap_err();
        assert_eq!(err.to_string(), "plot `Empty`: no finite data to draw");
        let short_row = vec![("a".to_string(), vec![1.0, 2.0])];
        let err =
            grouped_bars(&dir.join("s.svg"), "S", "%", &short_row, &series, 100.0).unwrap_err();
        assert!(
            err.to_string()
                .contains("row `a` has 2 values for 1 series"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
