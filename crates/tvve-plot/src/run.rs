//! The plots of a training run, from its `metrics.jsonl`: which records and fields go into
//! which figure, and their units. [`plot_run`] writes `losses.svg` (the supervised stages' loss
//! components by step), `rewards.svg` (stage 2's raw reward components by PPO round),
//! `validation.svg` (held-out errors by step) and `routing.svg` (task x expert usage of MVT-2's
//! TaskMoE over the supervised steps, like the paper's routing figure).

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::PlotError;
use crate::heatmap::{Table, heatmap};
use crate::lines::{Series, line_panels};

/// The file names [`plot_run`] writes, in its order.
pub const RUN_PLOTS: [&str; 4] = ["losses.svg", "rewards.svg", "validation.svg", "routing.svg"];

const LOSSES: [(&str, &str); 7] = [
    ("loss", "nats (weighted sum)"),
    ("coarse", "nats"),
    ("fine", "nats"),
    ("rotation", "nats"),
    ("gripper", "nats"),
    ("collision", "nats"),
    ("moe", "aux loss"),
];

const REWARDS: [(&str, &str); 7] = [
    ("reward", "reward (weighted)"),
    ("reward_fine", "nats (loss gap)"),
    ("reward_rotation", "nats (loss gap)"),
    ("reward_gripper", "nats (loss gap)"),
    ("reward_collision", "nats (loss gap)"),
    ("reward_confidence", "-nats (entropy)"),
    ("reward_diversity", "diversity"),
];

const VALIDATION: [(&str, &str); 9] = [
    ("val_action_ok", "share"),
    ("val_final_mm_median", "mm"),
    ("val_final_mm_p90", "mm"),
    ("val_stage1_mm_median", "mm"),
    ("val_rotation_exact", "share"),
    ("val_gripper_accuracy", "share"),
    ("val_collision_accuracy", "share"),
    ("val_coarse_excess", "nats"),
    ("val_fine_excess", "nats"),
];

/// Writes the plots of `run` and returns their paths; a plot without data is skipped.
pub fn plot_run(run: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let path = run.join("metrics.jsonl");
    let text = std::fs::read_to_string(&path).map_err(|e| PlotError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let records: Vec<Value> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(serde_json::from_str)
        .collect::<Result<_, _>>()
        .map_err(|e| PlotError::Records {
            path: path.display().to_string(),
            message: format!("not JSON lines: {e}"),
        })?;
    let validation: Vec<&Value> = records
        .iter()
        .filter(|r| r["kind"] == "validation")
        .collect();
    let supervised: Vec<&Value> = records
        .iter()
        .filter(|r| r["stage"] != 2 && r["kind"] != "validation")
        .collect();
    let ppo: Vec<&Value> = records.iter().filter(|r| r["stage"] == 2).collect();
    let figures = [
        (
            "Losses by step (stages 1 and 3)",
            "step",
            &supervised,
            &LOSSES[..],
        ),
        (
            "Stage 2 rewards by round (raw)",
            "PPO round",
            &ppo,
            &REWARDS[..],
        ),
        ("Held-out validation", "step", &validation, &VALIDATION[..]),
    ];
    let mut written = Vec::new();
    for ((title, x_label, records, fields), name) in figures.into_iter().zip(RUN_PLOTS) {
        let series = series_of(records, fields);
        if series.is_empty() {
            continue;
        }
        let out = run.join(name);
        line_panels(&out, title, x_label, &series)?;
        written.push(out);
    }
    if let Some(table) = routing(&supervised) {
        let out = run.join(RUN_PLOTS[3]);
        heatmap(
            &out,
            "Task x expert usage (MVT-2 TaskMoE, mean over steps)",
            "expert",
            "task",
            &table,
        )?;
        written.push(out);
    }
    Ok(written)
}

/// One series per field with at least two finite values, x = the record's `step` (its index
/// among `records` when it has none).
fn series_of(records: &[&Value], fields: &[(&str, &str)]) -> Vec<Series> {
    fields
        .iter()
        .map(|(name, unit)| {
            let points = records
                .iter()
                .enumerate()
                .filter_map(|(i, r)| {
                    let x = r["step"].as_f64().unwrap_or(i as f64);
                    r[*name].as_f64().map(|y| (x, y))
                })
                .filter(|(_, y)| y.is_finite())
                .collect::<Vec<_>>();
            Series::new(*name, *unit, points)
        })
        .filter(|s| s.points.len() >= 2)
        .collect()
}

/// Mean expert usage per task of MVT-2 (or MVT-1 when MVT-2 has none) over the records.
fn routing(records: &[&Value]) -> Option<Table> {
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
    let experts = sums.iter().map(Vec::len).max().filter(|&e| e > 0)?;
    let values = sums
        .iter()
        .zip(&counts)
        .map(|(s, &n)| {
            (0..experts)
                .map(|e| s.get(e).map_or(f64::NAN, |v| v / n.max(1) as f64))
                .collect()
        })
        .collect();
    Some(Table {
        rows: tasks,
        columns: (0..experts).map(|e| e.to_string()).collect(),
        values,
    })
}
