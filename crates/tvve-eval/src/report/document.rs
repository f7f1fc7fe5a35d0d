//! The `--json` document of an evaluation (`tvve eval --json`, the quickstart's `eval.json`):
//! the first entry's report at the top level (the documented keys), and every entry with its
//! average rank under `compare` when there are several.

use serde_json::{Value, json};

use super::tables::Entry;
use crate::EvalReport;
use crate::compare::average_ranks;

/// The JSON document of `entries` (at least one).
pub fn json_document(entries: &[Entry]) -> Value {
    let mut doc = serde_json::to_value(&entries[0].1).expect("report serialises");
    if entries.len() > 1 {
        let reports: Vec<&EvalReport> = entries.iter().map(|(_, r)| r).collect();
        let ranks = average_ranks(&reports);
        let list: Vec<Value> = entries
            .iter()
            .zip(ranks)
            .map(|((label, r), rank)| json!({"label": label, "average_rank": rank, "report": r}))
            .collect();
        doc["compare"] = Value::Array(list);
    }
    doc
}
