//! `tvve data synth --out DIR`: synthetic RLBench-format episodes (PerAct layout) of a scripted
//! pick-and-place of a box on a table, rendered by the built-in ray-caster.

use anyhow::{Result, bail};
use tvve_data::synthetic::{pick_and_place, record_episode};
use tvve_data::write_episode;
use tvve_geom::SeededRng;
use tvve_render::scene::{TABLE_TOP_Z, TabletopScene};

use crate::cli::DataSynthArgs;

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
