//! `tvve bench render`: the renderer against its peer, a vectorised NumPy z-buffer of the same
//! job ([`tvve_render::numpy_peer`]), measured in one invocation on one cloud. Also reports how the cost grows with the number of points and the cost of the
//! heatmap -> 3D search against the dense 224^3 grid.

use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use nalgebra::Vector3;
use serde_json::{Value, json};
use tvve_geom::{Camera, Cube, PointCloud, SceneBounds, SeededRng, Similarity, cube_cameras};
use tvve_render::numpy_peer::run_numpy_peer;
use tvve_render::scene::tabletop_cloud;
use tvve_render::{
    FeatureImages, RenderOptions, Renderer, gt_heatmaps, most_likely_point, most_likely_point_dense,
};

#[derive(Debug, Args)]
pub struct BenchRenderArgs {
    /// Print one JSON document on stdout (human output goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// Timed repetitions per measurement.
    #[arg(long, default_value_t = 50)]
    pub repeats: usize,
    /// View size in pixels.
    #[arg(long, default_value_t = 224)]
    pub size: usize,
    /// Python interpreter for the NumPy peer.
    #[arg(long, default_value = "python3")]
    pub python: String,
}

/// 4 cameras x 128^2, as RLBench's observation.
const SENSOR_SIZE: usize = 128;

pub fn run(args: &BenchRenderArgs) -> Result<()> {
    if args.repeats == 0 || args.size == 0 {
        bail!("--repeats and --size must be > 0");
    }
    let world = tabletop_cloud(0, SENSOR_SIZE)?;
    let cloud = Similarity::place_in_cube(&SceneBounds::RLBENCH).apply_cloud(&world);
    let cameras = cube_cameras(args.size)?;
    let options = RenderOptions::rvt2(args.size);
    let in_cube = cloud
        .xyz()
        .iter()
        .filter(|p| p.iter().all(|v| v.abs() <= 1.0))
        .count();
    eprintln!(
        "bench render: {} points ({in_cube} inside the cube), 3 views of {} px, {} repeats",
        cloud.len(),
        args.size,
        args.repeats
    );

    let one_core = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let (ms_median, rust_images) =
        one_core.install(|| time_render(&cloud, &cameras, options, args.repeats))?;
    let (all_cores_ms, _) = time_render(&cloud, &cameras, options, args.repeats)?;
    eprintln!(
        "  rust, 1 thread: {ms_median:.3} ms; {} threads: {all_cores_ms:.3} ms",
        rayon::current_num_threads()
    );

    let scaling = one_core.install(|| scaling(&cloud, &cameras, options, args.repeats))?;
    let heatmaps = heatmap_costs(args.size)?;

    let peer = run_peer(&args.python, &cloud, &cameras, args.repeats, &rust_images);
    let (numpy_ms, ratio, peer_info) = match peer {
        Ok((ms, info)) => {
            eprintln!(
                "  numpy peer: {ms:.3} ms -> rust is {:.1}x faster",
                ms / ms_median
            );
            (Some(ms), Some(ms / ms_median), info)
        }
        Err(err) => {
            eprintln!("  numpy peer not run: {err:#}");
            (None, None, json!({"error": format!("{err:#}")}))
        }
    };
    let report = json!({
        "points": cloud.len(),
        "points_in_cube": in_cube,
        "views": cameras.len(),
        "size": args.size,
        "repeats": args.repeats,
        "threads": 1,
        "ms_median": ms_median,
        "numpy_ms_median": numpy_ms,
        "ratio": ratio,
        "all_threads": rayon::current_num_threads(),
        "all_threads_ms_median": all_cores_ms,
        "scaling": scaling,
        "heatmap_to_point": heatmaps,
        "peer": peer_info,
        "machine": super::machine::machine(),
    });
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        eprintln!("{}", serde_json::to_string_pretty(&report)?);
    }
    Ok(())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median milliseconds of `render_into` (buffers reused, as in training), after warm-up.
fn time_render(
    cloud: &PointCloud<Cube>,
    cams: &[Camera],
    options: RenderOptions,
    repeats: usize,
) -> Result<(f64, FeatureImages)> {
    let mut renderer = Renderer::new(options);
    let mut out = FeatureImages::default();
    for _ in 0..3 {
        renderer.render_into(cloud, cams, &mut out)?;
    }
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let t = Instant::now();
        renderer.render_into(cloud, cams, &mut out)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok((median(times), out))
}

/// One-core cost at 1/4, 1, 4 and 16 times the points (subsampled, or jittered copies).
fn scaling(
    cloud: &PointCloud<Cube>,
    cams: &[Camera],
    options: RenderOptions,
    repeats: usize,
) -> Result<Value> {
    let quarter: Vec<usize> = (0..cloud.len()).step_by(4).collect();
    let mut rows = Vec::new();
    for factor in [0.25f64, 1.0, 4.0, 16.0] {
        let c = if factor < 1.0 {
            cloud.select(&quarter)
        } else {
            replicate(cloud, factor as usize)
        };
        let (ms, _) = time_render(
            &c,
            cams,
            options,
            repeats.div_ceil(factor.max(1.0) as usize).max(5),
        )?;
        rows.push(
            json!({"points": c.len(), "ms_median": ms, "ns_per_point": ms * 1e6 / c.len() as f64}),
        );
    }
    Ok(Value::Array(rows))
}

fn replicate(cloud: &PointCloud<Cube>, copies: usize) -> PointCloud<Cube> {
    let mut rng = SeededRng::new(17);
    let mut out = PointCloud::with_capacity(cloud.len() * copies);
    for _ in 0..copies {
        for (p, c) in cloud.xyz().iter().zip(cloud.rgb()) {
            out.push(p.map(|v| v + rng.uniform(-0.004, 0.004) as f32), *c);
        }
    }
    out
}

/// Branch-and-bound search vs the dense grid on GT-like heatmaps (3 cube views).
fn heatmap_costs(size: usize) -> Result<Value> {
    let cams = cube_cameras(size)?;
    let maps: Vec<Vec<f32>> = gt_heatmaps(Vector3::new(0.21, -0.37, 0.48), &cams, 3.0)?
        .into_iter()
        .map(|m| {
            m.map()
                .map(<[f32]>::to_vec)
                .unwrap_or_else(|| vec![0.0; size * size])
        })
        .collect();
    let refs: Vec<&[f32]> = maps.iter().map(Vec::as_slice).collect();
    let mut times = Vec::new();
    let mut fast = None;
    for _ in 0..10 {
        let t = Instant::now();
        fast = Some(most_likely_point(&refs, &cams, size)?);
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let t = Instant::now();
    let dense = most_likely_point_dense(&refs, &cams, size)?;
    let dense_ms = t.elapsed().as_secs_f64() * 1e3;
    let fast = fast.context("no search ran")?;
    let search_ms = median(times);
    eprintln!(
        "  heatmaps -> 3D: search {search_ms:.3} ms ({} cells), dense {size}^3 grid {dense_ms:.1} ms",
        fast.evaluated
    );
    Ok(json!({
        "grid": size,
        "search_ms_median": search_ms,
        "search_cells": fast.evaluated,
        "dense_ms": dense_ms,
        "same_voxel": fast.voxel == dense.voxel,
    }))
}

/// Runs the NumPy peer on the same cloud and cameras; returns its median and a parity summary.
fn run_peer(
    python: &str,
    cloud: &PointCloud<Cube>,
    cams: &[Camera],
    repeats: usize,
    rust: &FeatureImages,
) -> Result<(f64, Value)> {
    let peer = run_numpy_peer(python, cloud, cams, repeats, 3)?;
    let ours = rust.data();
    let differing = ours
        .iter()
        .zip(&peer.images)
        .filter(|(a, b)| (*a - *b).abs() > 1e-5)
        .count();
    let parity = json!({
        "numpy": peer.numpy_version,
        "values_compared": ours.len().min(peer.images.len()),
        "values_differing": differing + ours.len().abs_diff(peer.images.len()),
    });
    Ok((peer.ms_median, parity))
}
