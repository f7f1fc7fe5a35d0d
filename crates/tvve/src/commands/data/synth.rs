//! `tvve data synth --out DIR`: synthetic RLBench-format episodes (PerAct layout) of a scripted
//! pick-and-place of a box on a table, rendered by the built-in ray-caster.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use tvve_data::synthetic::{pick_and_place, record_episode};
use tvve_data::write_episode;
use tvve_geom::SeededRng;
use tvve_render::scene::{TABLE_TOP_Z, TabletopScene};

#[derive(Debug, Args)]
pub struct DataSynthArgs {
    /// Output dataset root (PerAct layout: ROOT/synthetic_pick/all_variations/episodes/episodeN).
    #[arg(long)]
    pub out: PathBuf,
    /// Number of episodes.
    #[arg(long, default_value_t = 2)]
    pub episodes: usize,
    /// Seed of box positions and colours.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Camera image size in pixels (RLBench: 128).
    #[arg(long, default_value_t = 128)]
    pub size: usize,
}

/// The task name synthetic episodes are filed under.
const TASK: &str = "synthetic_pick";

pub fn synth(args: &DataSynthArgs) -> Result<()> {
    if args.size == 0 || args.episodes == 0 {
        bail!("--size and --episodes must be > 0");
    }
    let mut rng = SeededRng::new(args.seed);
    for i in 0..args.episodes {
        let (x, y) = (rng.uniform(0.0, 0.35), rng.uniform(-0.25, 0.0));
        let (px, py) = (rng.uniform(0.0, 0.35), rng.uniform(0.1, 0.3));
        let colour = [
            rng.uniform(0.2, 1.0),
            rng.uniform(0.2, 1.0),
            rng.uniform(0.2, 1.0),
        ];
        let half = [0.03, 0.03, 0.03];
        let scene = TabletopScene::table_and_box(x, y, half, colour);
        let script = pick_and_place(x, y, TABLE_TOP_Z + 2.0 * half[2], px, py);
        let descriptions = vec![
            "pick up the box and put it down on the right".to_string(),
            "move the box to the right".to_string(),
        ];
        let record = record_episode(
            &script,
            args.size,
            |cam| {
                let f = scene.render("synthetic", cam);
                (f.rgb, f.depth)
            },
            descriptions,
            0,
        )?;
        let dir = args
            .out
            .join(TASK)
            .join("all_variations/episodes")
            .join(format!("episode{i}"));
        write_episode(&dir, &record)?;
        eprintln!(
            "wrote {} ({} frames)",
            dir.display(),
            record.demo.observations.len()
        );
    }
    Ok(())
}
