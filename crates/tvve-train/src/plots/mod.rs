//! PNG plots of a run, from its `metrics.jsonl`: `losses.png` (one panel per loss component of
//! the supervised stages), `rewards.png` (stage 2's reward components, raw) and `routing.png`
//! (task x expert usage of MVT-2's TaskMoE over the supervised steps, like the paper's routing
//! figure) and `validation.png` (held-out errors at each validation: millimetres, degrees,
//! accuracies). Each panel has its own y range, printed at its corners.

pub mod canvas;

use std::path::{Path, PathBuf};

use serde_json::Value;

pub use canvas::Canvas;
use canvas::{GRID, INK, PALETTE, WHITE};

use crate::TrainError;

const W: i64 = 900;
const PANEL_H: i64 = 120;
const MARGIN: i64 = 70;

/// Writes the plots of `run` and returns their paths (a plot without data is skipped).
pub fn plot_run(run: &Path) -> Result<Vec<PathBuf>, TrainError> {
    let path = run.join("metrics.jsonl");
    let text = std::fs::read_to_string(&path).map_err(|e| TrainError::io(&path, e))?;
    let records: Vec<Value> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(serde_json::from_str)
        .collect::<Result<_, _>>()
        .map_err(|e| TrainError::Data {
            path: path.display().to_string(),
            message: format!("not JSON lines: {e}"),
        })?;
    let mut written = Vec::new();
    let validation: Vec<&Value> = records
        .iter()
        .filter(|r| r["kind"] == "validation")
        .collect();
    let supervised: Vec<&Value> = records
        .iter()
        .filter(|r| r["stage"] != 2 && r["kind"] != "validation")
        .collect();
    let ppo: Vec<&Value> = records.iter().filter(|r| r["stage"] == 2).collect();
    let loss_names = [
        "loss",
        "coarse",
        "fine",
        "rotation",
        "gripper",
        "collision",
        "moe",
    ];
    if let Some(c) = panels("LOSSES BY STEP (STAGES 1 AND 3)", &supervised, &loss_names) {
        let out = run.join("losses.png");
        c.save(&out)?;
        written.push(out);
    }
    let reward_names = [
        "reward",
        "reward_fine",
        "reward_rotation",
        "reward_gripper",
        "reward_collision",
        "reward_confidence",
        "reward_diversity",
    ];
    if let Some(c) = panels("STAGE 2 REWARDS BY ROUND (RAW)", &ppo, &reward_names) {
        let out = run.join("rewards.png");
        c.save(&out)?;
        written.push(out);
    }
    let val_names = [
        "val_action_ok",
        "val_final_mm_median",
        "val_final_mm_p90",
        "val_stage1_mm_median",
        "val_rotation_exact",
        "val_gripper_accuracy",
        "val_collision_accuracy",
        "val_coarse_excess",
        "val_fine_excess",
    ];
    if let Some(c) = panels(
        "HELD-OUT VALIDATION BY CHECK (MM, SHARES, NATS)",
        &validation,
        &val_names,
    ) {
        let out = run.join("validation.png");
        c.save(&out)?;
        written.push(out);
    }
    if let Some(c) = routing(&supervised) {
        let out = run.join("routing.png");
        c.save(&out)?;
        written.push(out);
    }
    Ok(written)
}

/// One panel per named series present in the records.
fn panels(title: &str, records: &[&Value], names: &[&str]) -> Option<Canvas> {
    let series: Vec<(&str, Vec<f64>)> = names
        .iter()
        .map(|n| {
            (
                *n,
                records
                    .iter()
                    .filter_map(|r| r[*n].as_f64())
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|(_, v)| v.len() >= 2)
        .collect();
    if series.is_empty() {
        return None;
    }
    let h = 40 + series.len() as i64 * (PANEL_H + 20);
    let mut c = Canvas::new(W as usize, h as usize);
    c.text(MARGIN, 12, title, 2, INK);
    for (i, (name, values)) in series.iter().enumerate() {
        let top = 40 + i as i64 * (PANEL_H + 20);
        draw_panel(&mut c, top, name, values, PALETTE[i % PALETTE.len()]);
    }
    Some(c)
}

fn draw_panel(c: &mut Canvas, top: i64, name: &str, values: &[f64], colour: canvas::Rgb) {
    let (x0, x1) = (MARGIN, W - 20);
    let (y0, y1) = (top, top + PANEL_H);
    let lo = values.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    for k in 1..4 {
        let y = y0 + k * PANEL_H / 4;
        c.line((x0, y), (x1, y), GRID, 1);
    }
    c.line((x0, y0), (x0, y1), INK, 1);
    c.line((x0, y1), (x1, y1), INK, 1);
    let n = values.len();
    let point = |i: usize, v: f64| {
        let x = x0 + ((x1 - x0) as f64 * i as f64 / (n - 1).max(1) as f64) as i64;
        let y = y1 - ((y1 - y0) as f64 * (v - lo) / span) as i64;
        (x, y)
    };
    for i in 1..n {
        c.line(point(i - 1, values[i - 1]), point(i, values[i]), colour, 2);
    }
    c.text(x0 + 8, y0 + 4, &name.to_uppercase(), 2, colour);
    c.text(4, y0, &short(hi), 1, INK);
    c.text(4, y1 - 5, &short(lo), 1, INK);
    let last = format!("LAST {}", short(values[n - 1]));
    c.text(x1 - Canvas::text_width(&last, 1), y0 + 4, &last, 1, INK);
    c.text(
        x1 - Canvas::text_width(&n.to_string(), 1),
        y1 + 4,
        &n.to_string(),
        1,
        INK,
    );
}

fn short(v: f64) -> String {
    if v.abs() >= 1000.0 || (v != 0.0 && v.abs() < 0.01) {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}

/// Mean expert usage per task of MVT-2 (or MVT-1 when MVT-2 has none) over the records.
fn routing(records: &[&Value]) -> Option<Canvas> {
    let mut tasks: Vec<String> = Vec::new();
    let mut sums: Vec<Vec<f64>> = Vec::new();
    let mut counts: Vec<usize> = Vec::new();
    for r in records {
        let Some(mvts) = r["routing"].as_array() else {
            continue;
        };
        let Some(m) = mvts.iter().rev().find(|m| m["tasks"].is_object()) else {
            continue;
        };
        for (task, usage) in m["tasks"].as_object().into_iter().flatten() {
            let Some(experts) = usage["experts"].as_array() else {
                continue;
            };
            let i = match tasks.iter().position(|t| t == task) {
                Some(i) => i,
                None => {
                    tasks.push(task.clone());
                    sums.push(vec![0.0; experts.len()]);
                    counts.push(0);
                    tasks.len() - 1
                }
            };
            for (s, e) in sums[i].iter_mut().zip(experts) {
                *s += e.as_f64().unwrap_or(0.0);
            }
            counts[i] += 1;
        }
    }
    if tasks.is_empty() {
        return None;
    }
    let experts = sums[0].len() as i64;
    let cell = 36;
    let label_w = tasks
        .iter()
        .map(|t| Canvas::text_width(t, 2))
        .max()
        .unwrap_or(0)
        + 20;
    let w = label_w + experts * cell + 40;
    let h = 60 + tasks.len() as i64 * cell + 40;
    let mut c = Canvas::new(w as usize, h as usize);
    c.text(10, 12, "TASK X EXPERT USAGE (MVT-2)", 2, INK);
    for (i, task) in tasks.iter().enumerate() {
        let y = 50 + i as i64 * cell;
        c.text(10, y + cell / 2 - 5, task, 2, INK);
        for e in 0..experts {
            let u = sums[i][e as usize] / counts[i].max(1) as f64;
            let shade = (255.0 * (1.0 - u.clamp(0.0, 1.0).sqrt())) as u8;
            let x = label_w + e * cell;
            c.rect(x, y, x + cell - 2, y + cell - 2, [shade, shade, 255]);
            let pct = format!("{:.0}", 100.0 * u);
            let ink = if shade < 128 { WHITE } else { INK };
            c.text(x + 4, y + cell / 2 - 3, &pct, 1, ink);
        }
    }
    for e in 0..experts {
        let x = label_w + e * cell + cell / 2 - 4;
        c.text(x, 54 + tasks.len() as i64 * cell, &e.to_string(), 2, INK);
    }
    Some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plots_a_small_metrics_file() {
        let run = std::env::temp_dir().join(format!("tvve-plots-{}", std::process::id()));
        std::fs::create_dir_all(&run).unwrap();
        let mut lines = String::new();
        for step in 0..5 {
            lines += &format!(
                "{{\"stage\":1,\"step\":{step},\"loss\":{},\"coarse\":{},\"routing\":[null,{{\"tasks\":{{\"open_drawer\":{{\"experts\":[0.5,0.5,0.0]}}}}}}]}}\n",
                10.0 - step as f64,
                5.0 - 0.5 * step as f64
            );
        }
        lines +=
            "{\"stage\":2,\"step\":0,\"reward\":0.1}\n{\"stage\":2,\"step\":1,\"reward\":0.3}\n";
        for (step, mm) in [(2, 80.0), (4, 40.0)] {
            lines += &format!(
                "{{\"stage\":1,\"step\":{step},\"kind\":\"validation\",\"val_final_mm_median\":{mm}}}\n"
            );
        }
        std::fs::write(run.join("metrics.jsonl"), lines).unwrap();
        let written = plot_run(&run).unwrap();
        let names: Vec<String> = written
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            ["losses.png", "rewards.png", "validation.png", "routing.png"]
        );
        for p in &written {
            assert!(std::fs::metadata(p).unwrap().len() > 100);
        }
        std::fs::remove_dir_all(run).unwrap();
    }
}
