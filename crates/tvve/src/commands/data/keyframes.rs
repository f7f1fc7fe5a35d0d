//! `tvve data keyframes EPISODE [--json]`: an episode's keyframes (PerAct's keypoint discovery).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde_json::json;
use tvve_data::{Episode, episode_keyframes};

use super::print_warnings;

#[derive(Debug, Args)]
pub struct DataKeyframesArgs {
    /// The episode folder (holding low_dim_obs.pkl).
    pub episode: PathBuf,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `tvve data keyframes EPISODE [--json]`.
pub fn keyframes(args: &DataKeyframesArgs) -> Result<()> {
    let episode = Episode::open(&args.episode)?;
    print_warnings(&episode);
    let keyframes = episode_keyframes(&episode);
    if args.json {
        println!(
            "{}",
            json!({"keyframes": keyframes, "frames": episode.frames()})
        );
    } else {
        eprintln!(
            "{} frames, {} keyframes: {keyframes:?}",
            episode.frames(),
            keyframes.len()
        );
    }
    Ok(())
}
