//! `tvve bench train`: stage-1 training throughput (samples per second: forward, backward and a
//! LAMB step over a batch) of a preset on this machine's cores. Samples are the procedural
//! tabletop seen by RLBench's four cameras at 128^2 (about 65k points each) with varied targets.

use std::time::Instant;

use anyhow::{Result, bail};
use clap::Args;
use serde_json::json;
use tvve_data::{TargetAction, TrainingSample};
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_render::scene::tabletop_cloud;
use tvve_train::dataset::Dataset;
use tvve_train::train::{TrainOptions, train_supervised};

use super::profile;
use crate::commands::train::MicroBatchesArg;

#[derive(Debug, Args)]
pub struct BenchTrainArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Preset or TOML file.
    #[arg(long, default_value = "small")]
    pub config: String,
    /// Steps (the first is a warm-up, not timed).
    #[arg(long, default_value_t = 6)]
    pub steps: usize,
    /// Samples per step.
    #[arg(long, default_value_t = 8)]
    pub batch: usize,
    /// Also report where a step's time goes (data, forward with rendering, backward,
    /// optimiser), the analytic FLOPs, and a GEMM peak measured in the same run.
    #[arg(long)]
    pub profile: bool,
    #[command(flatten)]
    pub micro: MicroBatchesArg,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
}

pub fn run(args: &BenchTrainArgs) -> Result<()> {
    if args.steps < 2 || args.batch == 0 {
        bail!("--steps must be >= 2 (the first is a warm-up) and --batch > 0");
    }
    let config = ModelConfig::resolve(&args.config)?;
    eprintln!("bench train on {}", super::machine::summary());
    let tasks = ["open_drawer", "pick_and_lift", "push_buttons"];
    let samples = (0..8)
        .map(|i| {
            Ok(TrainingSample {
                task: tasks[i % 3].into(),
                variation: 0,
                instructions: vec![format!("{} please", tasks[i % 3].replace('_', " "))],
                frame: 0,
                keyframe: 1,
                step: 0,
                cloud: tabletop_cloud(i as u64, 128)?,
                proprio: [1.0, 0.04, 0.04],
                action: TargetAction {
                    position: [0.05 * i as f64, -0.1 + 0.03 * i as f64, 0.8],
                    quaternion: [0.0, 1.0, 0.0, 0.0],
                    gripper_open: i % 2 == 0,
                    ignore_collisions: false,
                },
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let data = Dataset::from_samples(samples)?;
    let device = args.device.burn_device()?.autodiff();
    device.seed(0);
    let model = Tvve::new(&config, data.vocabulary.len(), &device);
    let gemm_device = device.clone().without_autodiff();
    let run = std::env::temp_dir().join(format!("tvve-bench-train-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&run);
    let options = TrainOptions {
        checkpoint_every: usize::MAX,
        micro_batches: args.micro.micro_batches,
        ..TrainOptions::stage1(args.steps, args.batch)
    };
    let mut stamps = Vec::with_capacity(args.steps);
    let mut losses = Vec::with_capacity(args.steps);
    let mut parts = Vec::with_capacity(args.steps);
    let start = Instant::now();
    train_supervised(&run, &config, &data, model, &options, false, |r| {
        stamps.push(start.elapsed().as_secs_f64());
        losses.push(r.loss);
        parts.push(r.timing);
        eprintln!("  step {}/{}: loss {:.3}", r.done, r.total, r.loss);
    })?;
    let _ = std::fs::remove_dir_all(&run);
    // Step times after the warm-up step (the last includes the final checkpoint write).
    let times: Vec<f64> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
    let mut sorted = times.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let median = sorted[sorted.len() / 2];
    let sps = args.batch as f64 / median;
    eprintln!(
        "bench train {}: {:.2} s per step of {} in {} parts -> {sps:.2} samples/s ({} threads)",
        config.name,
        median,
        args.batch,
        args.micro.micro_batches,
        rayon::current_num_threads()
    );
    // The profile skips the warm-up step, like the step times.
    let profile = args.profile.then(|| {
        let gemm = profile::gemm_peak_gflops(&gemm_device, 5);
        let parts = profile::median_timing(&parts[1..]);
        let (doc, table) = profile::profile(&config, args.batch, median, parts, gemm);
        eprintln!("\n{table}");
        doc
    });
    if args.json {
        let mut doc = json!({
            "config": config.name,
            "batch": args.batch,
            "micro_batches": args.micro.micro_batches,
            "steps_timed": times.len(),
            "step_s_median": median,
            "step_s_all": times,
            "samples_per_s": sps,
            "threads": rayon::current_num_threads(),
            "device": args.device.name(),
            "machine": super::machine::machine(),
            "points_per_sample": data.samples[0].cloud.len(),
            "losses": losses,
        });
        if let Some(p) = profile {
            doc["profile"] = p;
        }
        println!("{}", serde_json::to_string_pretty(&doc)?);
    }
    Ok(())
}
