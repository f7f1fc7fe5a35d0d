//! Online reward normalisation (paper Stage 2; official `RunningMeanStd`): per component, a
//! running mean and variance merged batch by batch with the parallel Welford formula (start:
//! mean 0, variance 1, count 1e-4), and `(x - mean) / (sqrt(var) + 1e-8)` using the statistics
//! from *before* the batch is added, as the official code does.

use serde::{Deserialize, Serialize};

/// Running statistics of one reward component.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunningStats {
    /// Mean.
    pub mean: f64,
    /// Variance (population).
    pub var: f64,
    /// Effective count.
    pub count: f64,
}

impl Default for RunningStats {
    fn default() -> Self {
        RunningStats {
            mean: 0.0,
            var: 1.0,
            count: 1e-4,
        }
    }
}

impl RunningStats {
    /// Merges a batch (Chan et al.'s parallel update).
    pub fn update(&mut self, batch: &[f64]) {
        if batch.is_empty() {
            return;
        }
        let n = batch.len() as f64;
        let mean = batch.iter().sum::<f64>() / n;
        let var = batch.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let delta = mean - self.mean;
        let total = self.count + n;
        let m2 = self.var * self.count + var * n + delta * delta * self.count * n / total;
        self.mean += delta * n / total;
        self.var = m2 / total;
        self.count = total;
    }

    /// Normalises `batch` with the current statistics, then adds it to them.
    pub fn normalise_then_update(&mut self, batch: &[f64]) -> Vec<f64> {
        let sd = self.var.sqrt() + 1e-8;
        let out = batch.iter().map(|x| (x - self.mean) / sd).collect();
        self.update(batch);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_a_direct_mean_and_variance() {
        let mut s = RunningStats {
            mean: 0.0,
            var: 0.0,
            count: 0.0,
        };
        let mut rng = tvve_geom::SeededRng::new(4);
        let mut all = Vec::new();
        for _ in 0..20 {
            let batch: Vec<f64> = (0..7).map(|_| rng.uniform(-3.0, 5.0)).collect();
            all.extend_from_slice(&batch);
            s.update(&batch);
        }
        let n = all.len() as f64;
        let mean = all.iter().sum::<f64>() / n;
        let var = all.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        assert!((s.mean - mean).abs() < 1e-12);
        assert!((s.var - var).abs() < 1e-12);
        assert_eq!(s.count, n);
    }

    #[test]
    fn normalises_with_the_stats_before_the_update() {
        let mut s = RunningStats::default();
        let out = s.normalise_then_update(&[2.0, 4.0]);
        assert!((out[0] - 2.0).abs() < 1e-6 && (out[1] - 4.0).abs() < 1e-6);
        assert!((s.mean - 3.0).abs() < 1e-3);
    }
}
