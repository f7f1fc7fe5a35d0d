//! `tvve render`: a cloud from an episode frame, a PLY file or the built-in tabletop -> cropped, normalised into
//! the cube -> rendered into the requested views -> PNGs and a `views.json` describing them.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use serde_json::json;
use tvve_geom::{PlyFormat, PointCloud, Projection, Similarity, World, read_ply, write_ply};
use tvve_render::scene::{TabletopScene, rlbench_like_cameras};
use tvve_render::{RenderOptions, Renderer};

use crate::png_out::{view_depth, write_png};
use crate::view_spec::{parse_bounds, parse_views};

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// An RLBench-format episode folder: renders the fused cloud of `--frame` from all its
    /// cameras.
    #[arg(conflicts_with_all = ["ply", "demo"], required_unless_present_any = ["ply", "demo"], requires = "frame")]
    pub episode: Option<PathBuf>,
    /// Frame of the episode.
    #[arg(long)]
    pub frame: Option<usize>,
    /// PLY file to render (ascii or binary little-endian; x y z, optional red green blue).
    #[arg(long, conflicts_with = "demo")]
    pub ply: Option<PathBuf>,
    /// Render the built-in procedural tabletop (seen by 4 RLBench-like RGB-D cameras) instead of
    /// a PLY file; also writes it as `scene.ply` into the output folder.
    #[arg(long)]
    pub demo: bool,
    /// Seed of the demo scene.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Views: `cube` (RVT-2's top, front, right) or `lookat:THETA,PHI,R,THETA_UP,PHI_UP[;...]`
    /// with angles in degrees (the paper's look-at parameters; the camera looks at the cube
    /// centre from distance R in cube units, e.g. `lookat:60,30,1.2,0,0`).
    #[arg(long, default_value = "cube")]
    pub views: String,
    /// Projection of look-at views: orthographic (2x2 window, as the official code) or
    /// perspective (vertical field of view `--fov`).
    #[arg(long, value_enum, default_value_t = ProjectionArg::Orthographic)]
    pub projection: ProjectionArg,
    /// Vertical field of view in degrees for `--projection perspective`.
    #[arg(long, default_value_t = 60.0)]
    pub fov: f64,
    /// Image size in pixels (square).
    #[arg(long, default_value_t = 224)]
    pub size: usize,
    /// Scene bounds: `rlbench` ([-0.3,-0.5,0.6,0.7,0.5,1.6]), `fit` (the cloud's bounding box),
    /// or `x0,y0,z0,x1,y1,z1` in metres.
    #[arg(long, default_value = "rlbench", allow_hyphen_values = true)]
    pub bounds: String,
    /// Splat radius in pixels (default: RVT-2's 0.012 cube units at this size; 1.344 px at 224).
    #[arg(long)]
    pub splat_radius: Option<f32>,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProjectionArg {
    Orthographic,
    Perspective,
}

/// Camera size of the demo's RGB-D sensors (RLBench's 128 px).
const DEMO_SENSOR_SIZE: usize = 128;

pub fn run(args: &RenderArgs) -> Result<()> {
    if args.size == 0 {
        bail!("--size must be > 0");
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut cloud = match (&args.episode, &args.ply) {
        (Some(dir), _) => {
            let episode = tvve_data::Episode::open(dir)?;
            let frame = args.frame.unwrap_or(0);
            if frame >= episode.frames() {
                bail!(
                    "--frame {frame}: the episode has frames 0..{}",
                    episode.frames()
                );
            }
            episode.point_cloud(frame, &[])?
        }
        (None, Some(path)) => read_ply(path)?,
        (None, None) => demo_cloud(args.seed, &args.out)?,
    };
    let dropped = cloud.drop_non_finite();
    let bounds = parse_bounds(&args.bounds, &cloud)?;
    let total = cloud.len() + dropped;
    let cropped = cloud.crop(&bounds).with_context(|| {
        format!(
            "no point of the cloud lies inside --bounds {}; try --bounds fit",
            args.bounds
        )
    })?;
    let cube = Similarity::place_in_cube(&bounds).apply_cloud(&cloud);

    let projection = match args.projection {
        ProjectionArg::Orthographic => Projection::Orthographic { half_width: 1.0 },
        ProjectionArg::Perspective => Projection::Perspective {
            fov_y_deg: args.fov,
        },
    };
    let views = parse_views(&args.views, projection, args.size)?;
    let cameras: Vec<_> = views.iter().map(|v| v.camera).collect();
    let options = match args.splat_radius {
        Some(r) => RenderOptions { splat_radius_px: r },
        None => RenderOptions::rvt2(args.size),
    };
    let images = Renderer::new(options).render(&cube, &cameras)?;

    let mut described = Vec::new();
    for (i, view) in views.iter().enumerate() {
        let stem = format!("{i}_{}", view.name);
        let (w, h) = (images.width(), images.height());
        write_png(
            &args.out.join(format!("{stem}_rgb.png")),
            w,
            h,
            true,
            &images.rgb_u8(i),
        )?;
        write_png(
            &args.out.join(format!("{stem}_depth.png")),
            w,
            h,
            false,
            &view_depth(&images, i),
        )?;
        let pose = view.camera.camera_to_world().to_matrix4();
        described.push(json!({
            "name": view.name,
            "files": [format!("{stem}_rgb.png"), format!("{stem}_depth.png")],
            "eye_cube": view.camera.eye().as_slice(),
            "camera_to_cube": (0..4).map(|r| (0..4).map(|c| pose[(r, c)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "covered_pixels": images.covered_pixels(i),
        }));
    }
    let bounds_flat = [bounds.min(), bounds.max()].concat();
    let summary = json!({
        "points_read": total,
        "points_non_finite": dropped,
        "points_outside_bounds": cropped,
        "points_rendered": cube.len(),
        "bounds": bounds_flat,
        "size": args.size,
        "splat_radius_px": options.splat_radius_px,
        "views": described,
    });
    let meta = args.out.join("views.json");
    std::fs::write(&meta, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", meta.display()))?;
    eprintln!(
        "rendered {} view(s) of {} px from {} points ({} non-finite, {} outside bounds dropped) -> {}",
        views.len(),
        args.size,
        cube.len(),
        dropped,
        cropped,
        args.out.display()
    );
    Ok(())
}

/// The built-in tabletop seen by the four RLBench-like cameras: writes what each camera saw and
/// the merged cloud (`scene.ply`), and returns the cloud.
fn demo_cloud(seed: u64, out: &Path) -> Result<PointCloud<World>> {
    let scene = TabletopScene::new(seed);
    let mut cloud = PointCloud::with_capacity(4 * DEMO_SENSOR_SIZE * DEMO_SENSOR_SIZE);
    for (name, cam) in rlbench_like_cameras(DEMO_SENSOR_SIZE)? {
        let frame = scene.render(name, &cam);
        write_png(
            &out.join(format!("sensor_{name}_rgb.png")),
            cam.width(),
            cam.height(),
            true,
            &frame.rgb,
        )?;
        cloud.extend(&cam.depth_to_points(&frame.depth, &frame.rgb)?);
    }
    write_ply(
        &out.join("scene.ply"),
        &cloud,
        PlyFormat::BinaryLittleEndian,
    )?;
    Ok(cloud)
}
