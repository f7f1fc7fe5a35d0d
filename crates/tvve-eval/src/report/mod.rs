//! The evaluation report: `report.md` with the tables of [`tables`], and the figures it shows:
//! the SVG charts of [`charts`], `success.svg` (per task, per compared policy),
//! `perturbation.svg` (per suite condition) and `latency.svg` (per-stage breakdown), and the
//! raster `views.png` (the learned virtual views of a few steps, [`views`]). Everything is
//! derived from the [`crate::EvalReport`]s and traces passed in. [`json_document`] is the same
//! evaluation as one JSON document.

pub mod charts;
mod document;
pub mod raster;
pub mod tables;
pub mod views;

use std::fmt::Write;
use std::path::{Path, PathBuf};

use crate::EvalError;
use crate::policy::ViewTrace;
pub use document::json_document;
pub use tables::Entry;

/// What a report shows.
#[derive(Debug, Clone, Default)]
pub struct ReportInput {
    /// Title line.
    pub title: String,
    /// Compared evaluations (label, report).
    pub entries: Vec<Entry>,
    /// Traced steps for the views figure.
    pub traces: Vec<ViewTrace>,
    /// Free lines under the title (commands used, run folders, caveats).
    pub notes: Vec<String>,
}

/// Writes `report.md` and its PNGs into `dir`; returns the Markdown path.
pub fn write_report(dir: &Path, input: &ReportInput) -> Result<PathBuf, EvalError> {
    std::fs::create_dir_all(dir).map_err(|e| EvalError::io(dir, e))?;
    let chart_error = EvalError::Plot;
    let labels: Vec<String> = input.entries.iter().map(|(l, _)| l.clone()).collect();
    let mut md = format!("# {}\n\n", input.title);
    for n in &input.notes {
        let _ = writeln!(md, "- {n}");
    }
    if let Some((_, first)) = input.entries.first() {
        let _ = writeln!(
            md,
            "\n{} episodes per task x {} repeats from evaluation seeds (offset {}); success in %, mean ± std over repeats.\n",
            first.episodes, first.repeats, first.seed
        );
    }
    md.push_str("## Success per task\n\n");
    md.push_str(&tables::success_table(&input.entries));
    let rows: Vec<(String, Vec<f64>)> = task_rows(&input.entries);
    charts::grouped_bars(
        &dir.join("success.svg"),
        "Success per task",
        "success (%)",
        &rows,
        &labels,
        100.0,
    )
    .map_err(chart_error)?;
    md.push_str("\n![success per task](success.svg)\n\n");
    if let Some(t) = tables::first_action_table(&input.entries) {
        md.push_str(
            "## First action against the expert's\n\nThe policy's first action of each episode \
             against the scripted expert's first keyframe on the same scene: a large error here \
             means the episode went wrong at once (often the wrong object of the instruction).\n\n",
        );
        md.push_str(&t);
        md.push('\n');
    }
    if let Some(t) = tables::condition_table(&input.entries) {
        md.push_str("## Success by perturbation (mean over tasks, %)\n\n");
        md.push_str(&t);
        charts::grouped_bars(
            &dir.join("perturbation.svg"),
            "Success by perturbation (mean over tasks)",
            "success (%)",
            &condition_rows(&input.entries),
            &labels,
            100.0,
        )
        .map_err(chart_error)?;
        md.push_str("\n![success by perturbation](perturbation.svg)\n\n");
    }
    if let Some(t) = tables::latency_table(&input.entries) {
        md.push_str("## Latency per policy step\n\n");
        md.push_str(&t);
        let with: Vec<&Entry> = input
            .entries
            .iter()
            .filter(|(_, r)| !r.latency_ms.is_empty())
            .collect();
        let series: Vec<String> = with.iter().map(|(l, _)| l.clone()).collect();
        let stages: Vec<(String, Vec<f64>)> = tables::LATENCY_STAGES
            .iter()
            .map(|s| {
                let v = with
                    .iter()
                    .map(|(_, r)| r.latency_ms.get(*s).copied().unwrap_or(0.0))
                    .collect();
                (s.to_string(), v)
            })
            .collect();
        // All-zero timings (nothing measured) leave the table without a chart.
        match charts::latency_bars(&dir.join("latency.svg"), &series, &stages) {
            Ok(()) => md.push_str("\n![latency](latency.svg)\n\n"),
            Err(tvve_plot::PlotError::NoData { .. }) => {}
            Err(e) => return Err(chart_error(e)),
        }
    }
    if !input.traces.is_empty() {
        md.push_str("## What the policy looked at\n\n");
        md.push_str(
            "Left: the scene cloud, the stage-2 cameras (coloured squares, lines of sight to the \
             stage-1 point) and the predicted gripper position (red cross). Right: each stage-2 \
             view with its heatmap (red to yellow = more likely). Rows, top to bottom:\n\n",
        );
        for (i, t) in input.traces.iter().enumerate() {
            let _ = writeln!(md, "{}. {}", i + 1, views::row_caption(t));
        }
        let path = dir.join("views.png");
        views::views_figure(&input.traces)
            .save(&path)
            .map_err(|e| EvalError::io(&path, e))?;
        md.push_str("\n![views](views.png)\n\n");
    }
    md.push_str("## Outcomes\n\n| Policy | Outcomes |\n|---|---|\n");
    for (label, r) in &input.entries {
        let parts: Vec<String> = r.outcomes.iter().map(|(k, v)| format!("{k} {v}")).collect();
        let _ = writeln!(md, "| {label} | {} |", parts.join(", "));
    }
    let path = dir.join("report.md");
    std::fs::write(&path, md).map_err(|e| EvalError::io(&path, e))?;
    Ok(path)
}

fn task_rows(entries: &[Entry]) -> Vec<(String, Vec<f64>)> {
    let mut tasks: Vec<&String> = entries.iter().flat_map(|(_, r)| r.tasks.keys()).collect();
    tasks.sort();
    tasks.dedup();
    let mut rows: Vec<(String, Vec<f64>)> = tasks
        .into_iter()
        .map(|t| {
            let v = entries
                .iter()
                .map(|(_, r)| r.tasks.get(t).map(|x| x.success_mean).unwrap_or(0.0))
                .collect();
            (t.clone(), v)
        })
        .collect();
    rows.push(("MEAN".into(), entries.iter().map(|(_, r)| r.mean).collect()));
    rows
}

fn condition_rows(entries: &[Entry]) -> Vec<(String, Vec<f64>)> {
    let mut names: Vec<&String> = entries
        .iter()
        .flat_map(|(_, r)| r.conditions.keys())
        .collect();
    names.sort();
    names.dedup();
    names
        .into_iter()
        .map(|c| {
            let v = entries
                .iter()
                .map(|(_, r)| r.conditions.get(c).map(|x| x.mean).unwrap_or(0.0))
                .collect();
            (c.clone(), v)
        })
        .collect()
}
