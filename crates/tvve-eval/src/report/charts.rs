//! The report's bar charts, drawn with the training plots' raster: horizontal grouped bars
//! (one row per task or condition, one bar per compared policy, 0-100 %) and a stacked latency
//! bar per policy (one colour per pipeline stage).

use tvve_train::plots::Canvas;
use tvve_train::plots::canvas::{GRID, INK, PALETTE, Rgb};

const LABEL_W: i64 = 250;
const BAR_H: i64 = 10;
const PLOT_W: i64 = 500;

/// One colour per series.
pub fn series_colour(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// Grouped horizontal bars: `rows` = (label, one value per series), values in `0..=max`.
pub fn grouped_bars(
    title: &str,
    rows: &[(String, Vec<f64>)],
    series: &[String],
    max: f64,
) -> Canvas {
    let n = series.len().max(1) as i64;
    let row_h = n * BAR_H + 8;
    let legend_h = 14 * n + 8;
    let top = 30 + legend_h;
    let height = top + rows.len() as i64 * row_h + 40;
    let width = LABEL_W + PLOT_W + 90;
    let mut c = Canvas::new(width as usize, height as usize);
    c.text(10, 8, title, 2, INK);
    for (i, s) in series.iter().enumerate() {
        let y = 30 + 14 * i as i64;
        c.rect(10, y, 20, y + 8, series_colour(i));
        c.text(26, y + 1, s, 1, INK);
    }
    let x0 = LABEL_W;
    let bottom = top + rows.len() as i64 * row_h;
    for k in 0..=4 {
        let x = x0 + PLOT_W * k / 4;
        c.line((x, top - 4), (x, bottom), GRID, 1);
        let label = format!("{:.0}", max * k as f64 / 4.0);
        c.text(
            x - Canvas::text_width(&label, 1) / 2,
            bottom + 6,
            &label,
            1,
            INK,
        );
    }
    for (r, (label, values)) in rows.iter().enumerate() {
        let y = top + r as i64 * row_h;
        let shown: String = label.chars().take(30).collect();
        c.text(
            x0 - 8 - Canvas::text_width(&shown, 2),
            y + row_h / 2 - 6,
            &shown,
            2,
            INK,
        );
        for (i, v) in values.iter().enumerate() {
            let by = y + i as i64 * BAR_H;
            let len = (PLOT_W as f64 * (v / max).clamp(0.0, 1.0)).round() as i64;
            if len > 0 {
                c.rect(x0, by, x0 + len, by + BAR_H - 2, series_colour(i));
            }
            let value = format!("{v:.1}");
            c.text(x0 + len + 4, by + 1, &value, 1, INK);
        }
    }
    c.line((x0, top - 4), (x0, bottom), INK, 1);
    c
}

/// Stacked latency bars: one per series, segments = `stages` (name, ms per series).
pub fn latency_bars(series: &[String], stages: &[(String, Vec<f64>)]) -> Canvas {
    let rows = series.len() as i64;
    let legend_top = 30;
    let top = legend_top + 14 * stages.len() as i64 + 12;
    let height = top + rows * 26 + 40;
    let width = LABEL_W + PLOT_W + 90;
    let mut c = Canvas::new(width as usize, height as usize);
    c.text(10, 8, "LATENCY PER STEP (MS)", 2, INK);
    for (k, (name, _)) in stages.iter().enumerate() {
        let y = legend_top + 14 * k as i64;
        c.rect(10, y, 20, y + 8, series_colour(k));
        c.text(26, y + 1, name, 1, INK);
    }
    let totals: Vec<f64> = (0..series.len())
        .map(|i| {
            stages
                .iter()
                .map(|(_, v)| v.get(i).copied().unwrap_or(0.0))
                .sum()
        })
        .collect();
    let max = totals.iter().cloned().fold(1e-9, f64::max);
    let x0 = LABEL_W;
    for (i, s) in series.iter().enumerate() {
        let y = top + 26 * i as i64;
        let shown: String = s.chars().take(30).collect();
        c.text(
            x0 - 8 - Canvas::text_width(&shown, 2),
            y + 4,
            &shown,
            2,
            INK,
        );
        let mut x = x0 as f64;
        for (k, (_, v)) in stages.iter().enumerate() {
            let w = PLOT_W as f64 * v.get(i).copied().unwrap_or(0.0) / max;
            if w >= 1.0 {
                c.rect(
                    x.round() as i64,
                    y,
                    (x + w).round() as i64 - 1,
                    y + 16,
                    series_colour(k),
                );
            }
            x += w;
        }
        let total = format!("{:.0}", totals[i]);
        c.text(x.round() as i64 + 6, y + 5, &total, 1, INK);
    }
    c.line((x0, top - 4), (x0, top + 26 * rows), INK, 1);
    c
}
