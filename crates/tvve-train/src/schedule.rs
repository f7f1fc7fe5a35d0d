//! The learning-rate schedule: linear warm-up, then cosine decay to a hundredth of the peak.
//!
//! The rate is the peak **per optimizer step**, whatever the batch. RVT-2 / ARP / TAVP give a
//! rate per sample and multiply it by the batch (x GPUs); with LAMB, whose step moves each
//! tensor by `lr x ||w||` in proportion whatever the gradient's size, that made small-batch runs
//! crawl (1.25e-5 x 4 = 5e-5 per step moved a weight tensor by ~1 % in 250 steps), while RVT-2's
//! own runs take 1.25e-5 x 192 = 2.4e-3 per step. So the per-step rate is the one setting, and
//! LAMB's batch robustness lets it hold from batch 1 to 32 (docs/learning.md has the sweep).
//! Warm-up is a tenth of the run, at most the official 2000 steps, so a short run is mostly at
//! its peak rate and a long one warms up as the official runs do.

use std::f64::consts::PI;

/// Warm-up then cosine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LrSchedule {
    /// Peak learning rate per optimizer step.
    pub peak: f64,
    /// Warm-up steps.
    pub warmup: usize,
    /// Total steps of the run.
    pub total: usize,
}

/// Official warm-up length.
pub const OFFICIAL_WARMUP: usize = 2000;

/// Default peak rate per step of the supervised stage 1 (RVT-2's 1.25e-5 x 192).
pub const STAGE1_LR: f64 = 2.4e-3;
/// Default peak rate per step of stage 3 (the sweep: 2.4e-3 beat 6e-4 and 1.5e-4).
pub const STAGE3_LR: f64 = 2.4e-3;
/// Default rate per step of stage 2's PPO on MVEP (the sweep: 1.6e-3 beat 4e-4 and 1e-4; the
/// official 2e-6 per sample x 192 would be 3.8e-4).
pub const PPO_LR: f64 = 1.6e-3;

impl LrSchedule {
    /// The schedule for a run of `total` steps peaking at `peak` per step.
    pub fn new(peak: f64, total: usize) -> Self {
        LrSchedule {
            peak,
            warmup: OFFICIAL_WARMUP.min(total / 10),
            total: total.max(1),
        }
    }

    /// The learning rate at `step` (0-based).
    pub fn at(&self, step: usize) -> f64 {
        let floor = self.peak / 100.0;
        if step < self.warmup {
            return self.peak * (step + 1) as f64 / self.warmup as f64;
        }
        let span = (self.total - self.warmup).max(1) as f64;
        let t = ((step - self.warmup) as f64 / span).min(1.0);
        floor + 0.5 * (self.peak - floor) * (1.0 + (PI * t).cos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_run_warms_up_for_a_tenth_peaks_and_decays_to_a_hundredth() {
        let s = LrSchedule::new(2.4e-3, 400);
        assert_eq!(s.warmup, 40);
        assert!(s.at(0) < s.at(20) && s.at(20) < s.at(39));
        assert!((s.at(39) - s.peak).abs() < 1e-15);
        assert!((s.at(40) - s.peak).abs() < 1e-15);
        // Half-way through the cosine the rate is about half the peak.
        assert!((s.at(220) - (s.peak + s.peak / 100.0) / 2.0).abs() < 1e-12);
        assert!((s.at(400) - s.peak / 100.0).abs() < 1e-15);
        for step in 0..500 {
            assert!(s.at(step) > 0.0 && s.at(step) <= s.peak + 1e-15);
        }
        // A tiny run has no warm-up and still decays.
        let tiny = LrSchedule::new(1e-3, 5);
        assert_eq!(tiny.warmup, 0);
        assert!((tiny.at(0) - 1e-3).abs() < 1e-15 && tiny.at(4) < tiny.at(1));
    }

    #[test]
    fn long_run_warms_up_as_the_official_runs_and_ignores_the_batch() {
        let long = LrSchedule::new(2.4e-3, 100_000);
        assert_eq!(long.warmup, OFFICIAL_WARMUP);
        assert!((long.at(OFFICIAL_WARMUP) - 2.4e-3).abs() < 1e-15);
        // The same schedule whatever the batch: the rate is per step.
        assert_eq!(
            LrSchedule::new(STAGE1_LR, 1000),
            LrSchedule::new(2.4e-3, 1000)
        );
    }
}
