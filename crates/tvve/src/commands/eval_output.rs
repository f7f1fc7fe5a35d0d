//! What `tvve eval` and `tvve eval merge` both print and write: the tables on stderr and the
//! `--json` document.

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;
use tvve_eval::report::{Entry, json_document};

/// The `--json` document: the entries' reports, the first one at the top level, and the
/// command's `extra` fields beside them.
pub fn document(entries: &[Entry], extra: serde_json::Map<String, Value>) -> Value {
    let mut doc = json_document(entries);
    for (key, value) in extra {
        doc[key] = value;
    }
    doc
}

/// Writes `doc` pretty-printed to `target` (`-`: stdout).
pub fn write_json(target: &Path, doc: &Value) -> Result<()> {
    let text = serde_json::to_string_pretty(doc)?;
    if target == Path::new("-") {
        println!("{text}");
    } else {
        std::fs::write(target, text + "\n")
            .with_context(|| format!("writing {}", target.display()))?;
        eprintln!("json: {}", target.display());
    }
    Ok(())
}

/// The success table and the first-action table on stderr.
pub fn print_tables(entries: &[Entry]) {
    eprintln!("\n{}", tvve_eval::report::tables::success_table(entries));
    if let Some(t) = tvve_eval::report::tables::first_action_table(entries) {
        eprintln!("{t}");
    }
}
