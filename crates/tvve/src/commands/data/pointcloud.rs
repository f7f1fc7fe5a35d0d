//! `tvve data pointcloud EPISODE --frame N --out FILE.ply`: one frame's fused world cloud as PLY.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use tvve_data::Episode;
use tvve_geom::{PlyFormat, write_ply};

use super::print_warnings;

#[derive(Debug, Args)]
pub struct DataPointcloudArgs {
    /// The episode folder.
    pub episode: PathBuf,
    /// Frame index.
    #[arg(long)]
    pub frame: usize,
    /// Output PLY (binary little-endian).
    #[arg(long)]
    pub out: PathBuf,
    /// Cameras to fuse, comma-separated (default: all in the episode).
    #[arg(long, value_delimiter = ',')]
    pub cameras: Vec<String>,
    /// Crop to bounds: `none`, `rlbench`, `fit` or `x0,y0,z0,x1,y1,z1`.
    #[arg(long, default_value = "none", allow_hyphen_values = true)]
    pub bounds: String,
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
