//! `tvve render`: a cloud from an episode frame, a PLY file or the built-in tabletop -> cropped, normalised into
//! the cube -> rendered into the requested views -> PNGs and a `views.json` describing them.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde_json::json;
use tvve_geom::{PlyFormat, PointCloud, Projection, Similarity, World, read_ply, write_ply};
use tvve_render::scene::{TabletopScene, rlbench_like_cameras};
use tvve_render::{RenderOptions, Renderer};

use crate::cli::{ProjectionArg, RenderArgs};
use crate::png_out::{view_depth, write_png};
use crate::view_spec::{parse_bounds, parse_views};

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
