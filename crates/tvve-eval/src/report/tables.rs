//! The report's Markdown tables, as pure functions of the evaluation reports: success per task
//! (mean +- std over repeats) with the mean and the average rank, success per perturbation
//! condition, the first action's error against the expert's, and latency per pipeline stage.

use std::collections::BTreeSet;
use std::fmt::Write;

use crate::EvalReport;
use crate::compare::average_ranks;

/// A labelled report (one column of the tables).
pub type Entry = (String, EvalReport);

/// Rows = tasks (then Mean and Avg. rank), columns = entries; cells `mean ± std` in percent.
pub fn success_table(entries: &[Entry]) -> String {
    let tasks: BTreeSet<&String> = entries.iter().flat_map(|(_, r)| r.tasks.keys()).collect();
    let mut s = header(entries, "Task");
    for task in tasks {
        let cells: Vec<String> = entries
            .iter()
            .map(|(_, r)| match r.tasks.get(task) {
                Some(t) => format!("{:.1} ± {:.1}", t.success_mean, t.success_std),
                None => "–".into(),
            })
            .collect();
        let _ = writeln!(s, "| {task} | {} |", cells.join(" | "));
    }
    let means: Vec<String> = entries
        .iter()
        .map(|(_, r)| format!("**{:.1} ± {:.1}**", r.mean, r.mean_std))
        .collect();
    let _ = writeln!(s, "| **Mean** | {} |", means.join(" | "));
    if entries.len() > 1 {
        let reports: Vec<&EvalReport> = entries.iter().map(|(_, r)| r).collect();
        let ranks: Vec<String> = average_ranks(&reports)
            .iter()
            .map(|r| format!("{r:.2}"))
            .collect();
        let _ = writeln!(s, "| Avg. rank | {} |", ranks.join(" | "));
    }
    s
}

/// Rows = conditions of the suites, columns = entries; cells = mean success over tasks.
pub fn condition_table(entries: &[Entry]) -> Option<String> {
    let conditions: BTreeSet<&String> = entries
        .iter()
        .flat_map(|(_, r)| r.conditions.keys())
        .collect();
    if conditions.is_empty() {
        return None;
    }
    let mut s = header(entries, "Perturbation");
    for cond in conditions {
        let cells: Vec<String> = entries
            .iter()
            .map(|(_, r)| {
                r.conditions
                    .get(cond)
                    .map(|c| format!("{:.1}", c.mean))
                    .unwrap_or_else(|| "–".into())
            })
            .collect();
        let _ = writeln!(s, "| {cond} | {} |", cells.join(" | "));
    }
    Some(s)
}

/// Rows = tasks, columns = entries; cells = the first action's median position error (mm) and
/// rotation error (deg) against the expert's first keyframe of the same scenes. None when no
/// entry measured it (baselines without a first action).
pub fn first_action_table(entries: &[Entry]) -> Option<String> {
    let tasks: BTreeSet<&String> = entries
        .iter()
        .flat_map(|(_, r)| r.tasks.iter())
        .filter(|(_, t)| t.first_action.is_some())
        .map(|(name, _)| name)
        .collect();
    if tasks.is_empty() {
        return None;
    }
    let mut s = header(entries, "First action vs expert (mm / deg, median)");
    for task in tasks {
        let cells: Vec<String> = entries
            .iter()
            .map(
                |(_, r)| match r.tasks.get(task).and_then(|t| t.first_action.as_ref()) {
                    Some(f) => {
                        format!("{:.0} / {:.0}", f.position_mm_median, f.rotation_deg_median)
                    }
                    None => "–".into(),
                },
            )
            .collect();
        let _ = writeln!(s, "| {task} | {} |", cells.join(" | "));
    }
    Some(s)
}

/// Stages of the latency table, in pipeline order.
pub const LATENCY_STAGES: [&str; 6] = [
    "point_cloud",
    "stage1_render",
    "mvt1",
    "mvep",
    "stage2_render",
    "mvt2_head",
];

/// Rows = stages (then total, p50, p99), columns = entries with model latency; ms.
pub fn latency_table(entries: &[Entry]) -> Option<String> {
    let with: Vec<&Entry> = entries
        .iter()
        .filter(|(_, r)| !r.latency_ms.is_empty())
        .collect();
    if with.is_empty() {
        return None;
    }
    let owned: Vec<Entry> = with.iter().map(|e| (*e).clone()).collect();
    let mut s = header(&owned, "Stage (ms per step)");
    let rows = LATENCY_STAGES
        .iter()
        .chain(["total", "total_p50", "total_p99"].iter());
    for stage in rows {
        let cells: Vec<String> = with
            .iter()
            .map(|(_, r)| {
                r.latency_ms
                    .get(*stage)
                    .map(|v| format!("{v:.1}"))
                    .unwrap_or_else(|| "–".into())
            })
            .collect();
        let _ = writeln!(s, "| {stage} | {} |", cells.join(" | "));
    }
    Some(s)
}

fn header(entries: &[Entry], first: &str) -> String {
    let names: Vec<&str> = entries.iter().map(|(l, _)| l.as_str()).collect();
    let rule: Vec<&str> = entries.iter().map(|_| "---:").collect();
    format!(
        "| {first} | {} |\n|---|{}|\n",
        names.join(" | "),
        rule.join("|")
    )
}
