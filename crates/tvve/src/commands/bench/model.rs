//! `tvve bench model`: forward latency of one full keyframe step (stage-1 render, MVT-1, heatmap
//! search, zoom, MVEP, stage-2 render, MVT-2, the autoregressive head) for the `small` and
//! `paper` presets on this machine's cores, with parameter counts and an analytic estimate of
//! multiply-accumulates. The input is the procedural tabletop seen by RLBench's four cameras at
//! 128^2 (about 65k points). Weights are freshly initialised: latency does not depend on them.

use std::time::Instant;

use anyhow::{Result, bail};
use burn::module::Module;
use clap::Args;
use serde_json::{Value, json};
use tvve_geom::SceneBounds;
use tvve_model::pipeline::{Language, Observation, StepOptions, Tvve};
use tvve_model::text::Vocabulary;
use tvve_model::{ModelConfig, cost::step_macs};
use tvve_render::scene::tabletop_cloud;

use crate::compute::ComputeDevice;

#[derive(Debug, Args)]
pub struct BenchModelArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Timed steps per preset (`paper` runs at most 3).
    #[arg(long, default_value_t = 10)]
    pub repeats: usize,
    /// Comma-separated presets or TOML files.
    #[arg(long, default_value = "small,paper")]
    pub configs: String,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
    #[command(flatten)]
    pub precision: crate::compute::PrecisionArg,
}

/// The budget of the `small` preset on 2 cores (DESIGN.md).
const SMALL_BUDGET_MS: f64 = 50.0;

pub fn run(args: &BenchModelArgs) -> Result<()> {
    if args.repeats == 0 {
        bail!("--repeats must be > 0");
    }
    args.precision.apply(&args.device)?;
    let cloud = tabletop_cloud(0, 128)?;
    eprintln!("bench model on {}", super::machine::summary());
    let instruction = "put the red block on the green target";
    let vocab = Vocabulary::from_instructions([instruction]);
    let mut results = serde_json::Map::new();
    for name in args
        .configs
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let config = ModelConfig::resolve(name)?;
        let device = args.device.burn_device()?;
        device.seed(0);
        let model = Tvve::new(&config, vocab.len(), &device);
        let e = vocab.encode(instruction, config.text.max_tokens);
        let obs = Observation {
            cloud: cloud.clone(),
            proprio: vec![1.0, 0.04, 0.04],
            language: Language::Tokens {
                ids: e.ids,
                pad: e.pad,
            },
            task: 0,
        };
        let options = StepOptions::inference(SceneBounds::RLBENCH);
        model.act(&config, &obs, &options)?; // warm-up: allocations, thread pools
        let repeats = if config.name == "paper" {
            args.repeats.min(3)
        } else {
            args.repeats
        };
        let mut total = Vec::with_capacity(repeats);
        let mut parts = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let t = Instant::now();
            let action = model.act(&config, &obs, &options)?;
            total.push(t.elapsed().as_secs_f64() * 1e3);
            parts.push(action.timings);
        }
        let macs = step_macs(&config);
        let ms = median(&mut total.clone());
        let part = |f: fn(&tvve_model::pipeline::StageTimings) -> f64| {
            median(&mut parts.iter().map(f).collect::<Vec<_>>())
        };
        let breakdown = json!({
            "stage1_render": part(|t| t.stage1_render),
            "mvt1": part(|t| t.mvt1),
            "mvep": part(|t| t.mvep),
            "stage2_render": part(|t| t.stage2_render),
            "mvt2_head": part(|t| t.mvt2_head),
            "search_in_mvt1_mvt2_head": part(|t| t.search),
        });
        eprintln!(
            "bench model {}: {ms:.1} ms per step (median of {repeats}; min {:.1}), {} parameters, {:.2} GMACs",
            config.name,
            total.iter().cloned().fold(f64::INFINITY, f64::min),
            model.num_params(),
            macs.total() as f64 / 1e9
        );
        eprintln!("  breakdown (ms): {breakdown}");
        let mut entry = json!({
            "ms_median": ms,
            "ms_all": total,
            "breakdown_ms": breakdown,
            "parameters": model.num_params(),
            "gmacs": macs.total() as f64 / 1e9,
            "gmacs_by_part": {
                "mvt1": macs.mvt1 as f64 / 1e9,
                "mvt2": macs.mvt2 as f64 / 1e9,
                "mvep": macs.mvep as f64 / 1e9,
                "head": macs.head as f64 / 1e9,
            },
            "image_size": config.image_size,
            "points_in": cloud.len(),
        });
        if config.name == "small" {
            entry["budget_ms"] = json!(SMALL_BUDGET_MS);
            entry["within_budget"] = Value::Bool(ms <= SMALL_BUDGET_MS);
        }
        results.insert(config.name.clone(), entry);
    }
    let doc = json!({
        "threads": rayon::current_num_threads(),
        "backend": match args.device.device {
            ComputeDevice::Cpu => "burn 0.22.1 flex (CPU)",
            ComputeDevice::Vulkan => "burn 0.22.1 wgpu (Vulkan)",
        },
        "device": args.device.name(),
        "precision": tvve_model::fused::InferencePrecision::active().name(),
        "machine": super::machine::machine(),
        "configs": results,
        "paper_reference": "0.436 s per step on an A800 GPU (paper)",
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    }
    Ok(())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}
