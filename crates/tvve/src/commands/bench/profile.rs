//! `tvve bench train --profile`: where one training step's time goes, against what the machine
//! can do. A step is split into its parts (as `metrics.jsonl` records them); its work is the
//! analytic multiply-accumulates of the model (`tvve_model::cost`, forward x 3 for forward plus
//! backward), and the machine's GEMM peak is a large f32 matrix product on the same backend,
//! timed in the same run, so the fraction compares like with like on a shared machine.

use std::time::Instant;

use burn::tensor::{Device, Distribution, Tensor};
use serde_json::{Value, json};
use tvve_model::ModelConfig;
use tvve_model::cost::step_macs;
use tvve_train::train::StepTiming;

/// Side of the square matrices of the GEMM peak (large enough to reach the kernel's peak,
/// small enough to take well under a second per product on 2 cores).
const GEMM_SIDE: usize = 1024;

/// GFLOP/s of the best of `repeats` `GEMM_SIDE`^3 f32 products on `device` (the first
/// product is a warm-up: on a GPU it compiles the kernel).
pub fn gemm_peak_gflops(device: &Device, repeats: usize) -> f64 {
    let a: Tensor<2> = Tensor::random([GEMM_SIDE, GEMM_SIDE], Distribution::Default, device);
    let b: Tensor<2> = Tensor::random([GEMM_SIDE, GEMM_SIDE], Distribution::Default, device);
    let flops = 2.0 * (GEMM_SIDE as f64).powi(3);
    let mut best = f64::INFINITY;
    for round in 0..=repeats.max(1) {
        let t = Instant::now();
        let c = a.clone().matmul(b.clone());
        // Reading one value waits for the product on any backend.
        let _ = c.slice([0..1, 0..1]).into_scalar::<f32>();
        if round > 0 {
            best = best.min(t.elapsed().as_secs_f64());
        }
    }
    flops / best / 1e9
}

/// The median of each part over the timed steps.
pub fn median_timing(steps: &[StepTiming]) -> StepTiming {
    let median = |f: fn(&StepTiming) -> f64| {
        let mut v: Vec<f64> = steps.iter().map(f).collect();
        v.sort_by(|a, b| a.total_cmp(b));
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    StepTiming {
        data: median(|t| t.data),
        forward: median(|t| t.forward),
        backward: median(|t| t.backward),
        optimizer: median(|t| t.optimizer),
    }
}

/// The profile's JSON and its printed table.
pub fn profile(
    config: &ModelConfig,
    batch: usize,
    step_s: f64,
    parts: StepTiming,
    gemm_gflops: f64,
) -> (Value, String) {
    let forward_macs = step_macs(config).total() as f64 * batch as f64;
    // Backward costs about twice the forward's products (input and weight gradients).
    let train_gflop = 3.0 * 2.0 * forward_macs / 1e9;
    let achieved = train_gflop / step_s;
    let share = |s: f64| 100.0 * s / step_s;
    let mut table = format!("{:<11} {:>9} {:>7}\n", "part", "seconds", "share");
    for (name, s) in [
        ("data", parts.data),
        ("forward", parts.forward),
        ("backward", parts.backward),
        ("optimizer", parts.optimizer),
    ] {
        table += &format!("{name:<11} {s:>9.3} {:>6.1}%\n", share(s));
    }
    table += &format!(
        "work {train_gflop:.1} GFLOP per step (analytic) -> {achieved:.1} GFLOP/s = {:.1}% of \
         the {gemm_gflops:.1} GFLOP/s GEMM peak measured now\n",
        100.0 * achieved / gemm_gflops
    );
    let doc = json!({
        "parts_s": parts,
        "train_gflop_per_step": train_gflop,
        "achieved_gflops": achieved,
        "gemm_peak_gflops": gemm_gflops,
        "fraction_of_peak": achieved / gemm_gflops,
    });
    (doc, table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_timing_takes_each_part_alone() {
        let t = |d, f| StepTiming {
            data: d,
            forward: f,
            backward: 1.0,
            optimizer: 0.5,
        };
        let m = median_timing(&[t(3.0, 1.0), t(1.0, 3.0), t(2.0, 2.0)]);
        assert_eq!((m.data, m.forward, m.backward), (2.0, 2.0, 1.0));
    }

    #[test]
    fn the_profile_states_work_against_the_peak() {
        let config = ModelConfig::tiny();
        let parts = StepTiming {
            data: 0.1,
            forward: 0.4,
            backward: 0.4,
            optimizer: 0.1,
        };
        let (doc, table) = profile(&config, 2, 1.0, parts, 100.0);
        let work = doc["train_gflop_per_step"].as_f64().unwrap();
        let expected = 6.0 * 2.0 * step_macs(&config).total() as f64 / 1e9;
        assert!((work - expected).abs() < 1e-9 * expected.max(1.0));
        assert!((doc["fraction_of_peak"].as_f64().unwrap() - work / 100.0).abs() < 1e-12);
        assert!(table.contains("backward"), "{table}");
    }
}
