//! `tvve data ...`: the RLBench-format commands over `tvve-data`.

mod cache;
mod inspect;
mod synth;

use anyhow::{Context, Result};
use serde_json::json;
use tvve_data::{Episode, episode_keyframes};
use tvve_geom::{PlyFormat, write_ply};

use crate::cli::{DataKeyframesArgs, DataPointcloudArgs};

pub use cache::cache;
pub use inspect::inspect;
pub use synth::synth;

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

/// `tvve data pointcloud EPISODE --frame N --out FILE.ply [--cameras ...] [--bounds ...]`.
pub fn pointcloud(args: &DataPointcloudArgs) -> Result<()> {
    let episode = Episode::open(&args.episode)?;
    print_warnings(&episode);
    if args.frame >= episode.frames() {
        anyhow::bail!(
            "--frame {}: the episode has frames 0..{}",
            args.frame,
            episode.frames()
        );
    }
    let mut cloud = episode.point_cloud(args.frame, &args.cameras)?;
    let total = cloud.len();
    let bounds = match args.bounds.as_str() {
        "none" => None,
        spec => Some(crate::view_spec::parse_bounds(spec, &cloud)?),
    };
    if let Some(b) = bounds {
        cloud.crop(&b).context("--bounds")?;
    }
    write_ply(&args.out, &cloud, PlyFormat::BinaryLittleEndian)?;
    eprintln!(
        "frame {}: {} points ({} before cropping) -> {}",
        args.frame,
        cloud.len(),
        total,
        args.out.display()
    );
    Ok(())
}

/// The episode's read warnings (optional data missing or malformed), on stderr.
fn print_warnings(episode: &Episode) {
    for w in &episode.warnings {
        eprintln!("warning: {w}");
    }
}
