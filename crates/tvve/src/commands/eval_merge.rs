//! `tvve eval merge`: the N shard files of `tvve eval --shard I/N --json FILE` combined into
//! the unsharded evaluation's tables and JSON document (the same code summarises both, so the
//! numbers are the same; only the latencies measured on other machines differ from a run on
//! one), and optionally its Markdown report.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use tvve_eval::report::{ReportInput, write_report};
use tvve_eval::shard::{ShardFile, merge};

use super::eval_output::{document, print_tables, write_json};

#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// The shard files, all N of one evaluation, in any order.
    #[arg(required = true, value_name = "SHARD.json")]
    pub shards: Vec<PathBuf>,
    /// Write the merged JSON document (as `tvve eval --json` does) to a file, or to stdout
    /// without a value.
    #[arg(long, num_args = 0..=1, default_missing_value = "-")]
    pub json: Option<PathBuf>,
    /// Write a Markdown report with SVG charts into this folder (without the learned-views
    /// figure, which shards do not record).
    #[arg(long)]
    pub report: Option<PathBuf>,
}

pub fn run(args: &MergeArgs) -> Result<()> {
    let files = args
        .shards
        .iter()
        .map(|path| {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            serde_json::from_str::<ShardFile>(&text).with_context(|| {
                format!(
                    "{}: not a shard file of `tvve eval --shard I/N --json FILE`",
                    path.display()
                )
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let entries = merge(&files)?;
    eprintln!("merged {} shards of {} entries", files.len(), entries.len());
    print_tables(&entries);
    if let Some(dir) = &args.report {
        let input = ReportInput {
            title: "tvve evaluation".into(),
            entries: entries.clone(),
            traces: Vec::new(),
            notes: vec![format!(
                "merged from {} shards: `tvve {}`",
                files.len(),
                std::env::args().skip(1).collect::<Vec<_>>().join(" ")
            )],
        };
        let path = write_report(dir, &input)?;
        eprintln!("report: {}", path.display());
    }
    if let Some(target) = &args.json {
        write_json(target, &document(&entries, files[0].extra.clone()))?;
    }
    Ok(())
}
