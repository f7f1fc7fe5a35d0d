//! The figure of what the policy looked at (paper Appendix E): per traced step, a 3D sketch of
//! the scene cloud with the stage-2 camera positions and their lines of sight to the stage-1
//! point, then each stage-2 view with its heatmap laid over it. `tvve viz` draws the same rows.
//! The figure is a raster (PNG) because it is made of rendered pixels; it holds no text: each
//! row's caption comes from [`row_caption`] and is written beside the figure.

use super::raster::{Canvas, Rgb, series_rgb as series_colour};
use crate::policy::ViewTrace;
use nalgebra::Vector3;

const SKETCH: i64 = 300;
const GAP: i64 = 10;
const LABEL_H: i64 = 4;
/// Half the side of the sketched region around the stage-1 point, metres.
const SKETCH_HALF_M: f64 = 0.45;

/// The caption of a trace's row: task, episode, step and the views' source.
pub fn row_caption(t: &ViewTrace) -> String {
    format!(
        "{} episode {} step {} - {} views",
        t.task, t.episode, t.step, t.views
    )
}

/// One row per trace, in order (captions: [`row_caption`]).
pub fn views_figure(traces: &[ViewTrace]) -> Canvas {
    let scale = |t: &ViewTrace| if t.size <= 128 { 2 } else { 1 };
    let row_w =
        |t: &ViewTrace| SKETCH + GAP + t.views_rgb.len() as i64 * (t.size as i64 * scale(t) + GAP);
    let row_h = |t: &ViewTrace| LABEL_H + SKETCH.max(t.size as i64 * scale(t)) + GAP;
    let width = traces.iter().map(row_w).max().unwrap_or(SKETCH) + GAP;
    let height = traces.iter().map(row_h).sum::<i64>().max(SKETCH) + GAP;
    let mut c = Canvas::new(width as usize, height as usize);
    let mut y = GAP;
    for t in traces {
        let top = y + LABEL_H;
        sketch(&mut c, GAP, top, t);
        let s = scale(t);
        for (v, rgb) in t.views_rgb.iter().enumerate() {
            let x = GAP + SKETCH + GAP + v as i64 * (t.size as i64 * s + GAP);
            let heat = t.heatmaps.get(v).map(Vec::as_slice).unwrap_or(&[]);
            view_with_heatmap(&mut c, x, top, t.size, s, rgb, heat);
            c.rect(x, top, x + 12, top + 12, series_colour(v));
        }
        y += row_h(t);
    }
    c
}

/// A view (u8 RGB HWC) at `scale`, with `heat` (probabilities) blended in red to yellow where it
/// is above its mean.
pub fn view_with_heatmap(
    c: &mut Canvas,
    x: i64,
    y: i64,
    size: usize,
    scale: i64,
    rgb: &[u8],
    heat: &[f32],
) {
    // Relative to the map's mean, so a flat (undecided) map shows as no overlay at all.
    let peak = heat.iter().cloned().fold(0.0f32, f32::max);
    let mean = heat.iter().sum::<f32>() / heat.len().max(1) as f32;
    let span = (peak - mean).max(1e-12);
    for row in 0..size {
        for col in 0..size {
            let i = row * size + col;
            let base = [rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]];
            let h = heat
                .get(i)
                .map(|p| ((p - mean) / span).clamp(0.0, 1.0))
                .unwrap_or(0.0);
            let hot = [255.0, 255.0 * h, 0.0];
            let a = 0.75 * h;
            let px: Rgb =
                std::array::from_fn(|k| (base[k] as f32 * (1.0 - a) + hot[k] * a).round() as u8);
            let (px0, py0) = (x + col as i64 * scale, y + row as i64 * scale);
            c.rect(px0, py0, px0 + scale - 1, py0 + scale - 1, px);
        }
    }
}

/// The scene seen obliquely from the front-right, centred on the stage-1 point: cloud points
/// far to near, camera eyes as coloured squares with lines of sight, the action as a cross.
pub fn sketch(c: &mut Canvas, x: i64, y: i64, t: &ViewTrace) {
    c.rect(x, y, x + SKETCH - 1, y + SKETCH - 1, [248, 248, 248]);
    let centre = Vector3::from(t.stage1_point);
    let (az, el) = (35f64.to_radians(), 30f64.to_radians());
    let towards_viewer = Vector3::new(az.cos() * el.cos(), az.sin() * el.cos(), el.sin());
    let right = Vector3::z().cross(&towards_viewer).normalize();
    let up = towards_viewer.cross(&right);
    let px_per_m = SKETCH as f64 / (2.0 * SKETCH_HALF_M);
    let project = |p: Vector3<f64>| {
        let d = p - centre;
        (
            x + SKETCH / 2 + (d.dot(&right) * px_per_m).round() as i64,
            y + SKETCH / 2 - (d.dot(&up) * px_per_m).round() as i64,
            d.dot(&towards_viewer),
        )
    };
    let inside = |u: i64, v: i64| u >= x && v >= y && u < x + SKETCH && v < y + SKETCH;
    let mut points: Vec<(i64, i64, f64, Rgb)> = t
        .cloud
        .iter()
        .map(|(p, rgb)| {
            let (u, v, depth) = project(Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64));
            (u, v, depth, rgb.map(|k| (k.clamp(0.0, 1.0) * 255.0) as u8))
        })
        .filter(|&(u, v, _, _)| inside(u, v) && inside(u + 1, v + 1))
        .collect();
    points.sort_by(|a, b| a.2.total_cmp(&b.2));
    for (u, v, _, colour) in points {
        c.rect(u, v, u + 1, v + 1, colour);
    }
    let (tu, tv, _) = project(centre);
    for (k, pose) in t.cameras_world.iter().enumerate() {
        let (u, v, _) = project(pose.translation);
        c.line((u, v), (tu, tv), series_colour(k), 1);
        c.rect(u - 4, v - 4, u + 4, v + 4, series_colour(k));
    }
    let (au, av, _) = project(Vector3::from(t.action_position));
    c.line((au - 6, av - 6), (au + 6, av + 6), [220, 0, 0], 2);
    c.line((au - 6, av + 6), (au + 6, av - 6), [220, 0, 0], 2);
}
