//! `RUN/metrics.jsonl`: one JSON object per step (stage, step, learning rate, every loss
//! component, the heatmap floor, wall time, TaskMoE usage per task), appended and flushed so a
//! crash loses at most the line being written.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::Path;

use serde_json::{Value, json};
use tvve_model::taskmoe::RoutingStats;

use crate::TrainError;

/// Appends step records to a JSONL file.
pub struct MetricsWriter {
    out: BufWriter<File>,
    path: String,
}

impl MetricsWriter {
    /// Opens `path` for appending (created if missing).
    pub fn append(path: &Path) -> Result<Self, TrainError> {
        let f = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| TrainError::io(path, e))?;
        Ok(MetricsWriter {
            out: BufWriter::new(f),
            path: path.display().to_string(),
        })
    }

    /// Writes one record and flushes it.
    pub fn write(&mut self, record: &Value) -> Result<(), TrainError> {
        let io = |e: std::io::Error| TrainError::Io {
            path: self.path.clone(),
            message: e.to_string(),
        };
        serde_json::to_writer(&mut self.out, record).map_err(|e| io(std::io::Error::other(e)))?;
        self.out.write_all(b"\n").map_err(io)?;
        self.out.flush().map_err(io)
    }
}

/// Routing usage as JSON: per MVT, per task name, the gate and expert fractions.
pub fn routing_json(stats: &[RoutingStats], tasks: &[String]) -> Value {
    let per_mvt: Vec<Value> = stats
        .iter()
        .map(|s| {
            if s.gate_counts.is_empty() {
                return Value::Null;
            }
            let mut m = serde_json::Map::new();
            for (t, name) in tasks.iter().enumerate() {
                let used: u64 = s.gate_counts[t * s.gates..(t + 1) * s.gates].iter().sum();
                if used > 0 {
                    m.insert(
                        name.clone(),
                        json!({"gates": s.gate_usage(t), "experts": s.expert_usage(t)}),
                    );
                }
            }
            json!({
                "tasks": m,
                "dropped_at_gate": s.dropped_at_gate,
                "dropped_at_expert": s.dropped_at_expert,
                "tokens": s.tokens,
            })
        })
        .collect();
    Value::Array(per_mvt)
}
