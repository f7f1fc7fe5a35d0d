//! The learning-rate schedule of RVT-2 / ARP / TAVP: linear warm-up, then cosine decay to lr/100.
//! The learning rate is given per sample and multiplied by the batch size (the official scripts
//! multiply by batch size x GPUs). Warm-up is 2000 steps in the official runs; for short runs it
//! scales down to a tenth of the run so that a 100-step run is not all warm-up.

use std::f64::consts::PI;

/// Warm-up then cosine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LrSchedule {
    /// Peak learning rate (per-sample rate x batch size).
    pub peak: f64,
    /// Warm-up steps.
    pub warmup: usize,
    /// Total steps of the run.
    pub total: usize,
}

/// Official warm-up length.
pub const OFFICIAL_WARMUP: usize = 2000;

impl LrSchedule {
    /// The schedule for a run of `total` steps at `lr_per_sample * batch`.
    pub fn new(lr_per_sample: f64, batch: usize, total: usize) -> Self {
        LrSchedule {
            peak: lr_per_sample * batch as f64,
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
    fn warms_up_peaks_and_decays_to_a_hundredth() {
        let s = LrSchedule::new(1.25e-5, 32, 1000);
        assert_eq!(s.warmup, 100);
        assert!((s.peak - 4e-4).abs() < 1e-12);
        assert!(s.at(0) < s.at(50) && s.at(50) < s.at(99));
        assert!((s.at(99) - s.peak).abs() < 1e-12);
        assert!((s.at(100) - s.peak).abs() < 1e-12);
        assert!((s.at(1000) - s.peak / 100.0).abs() < 1e-12);
        let long = LrSchedule::new(1e-5, 1, 100_000);
        assert_eq!(long.warmup, OFFICIAL_WARMUP);
        for step in 0..1200 {
            assert!(s.at(step) > 0.0 && s.at(step) <= s.peak + 1e-15);
        }
    }
}
