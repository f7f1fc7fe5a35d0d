//! Stage-2 rewards (paper Stage 2, Appendix B "Pseudo-environment"): per sample,
//! r0 = reference loss - current loss for the fine heatmaps, rotation, gripper and collision
//! (the reference is the frozen stage-1 "shadow" model with fixed views); r1 = minus the mean
//! entropy of the fine heatmaps, computed once on probabilities (the official code applies
//! softmax twice, which makes it nearly constant); r2 = the mean over i != j of
//! (1 - cos) between camera positions (the official mean includes the diagonal zeros). Each
//! component is normalised online, combined with weights, and clipped to [-10, 10].

use serde::{Deserialize, Serialize};
use tvve_geom::LookAtParams;

use crate::normaliser::RunningStats;

/// Names of the reward components, in order.
pub const COMPONENTS: [&str; 6] = [
    "fine",
    "rotation",
    "gripper",
    "collision",
    "confidence",
    "diversity",
];

/// The official weights: 1.0 for each task term, 0.5 confidence, 0.3 diversity.
pub const OFFICIAL_WEIGHTS: [f64; 6] = [1.0, 1.0, 1.0, 1.0, 0.5, 0.3];

/// Reward clip.
pub const CLIP: f64 = 10.0;

/// `r2` of one sample's K views.
pub fn diversity(views: &[LookAtParams]) -> f64 {
    let k = views.len();
    if k < 2 {
        return 0.0;
    }
    let eyes: Vec<_> = views.iter().map(|v| v.eye()).collect();
    let mut sum = 0.0;
    for i in 0..k {
        for j in 0..k {
            if i != j {
                let cos = eyes[i].dot(&eyes[j]) / (eyes[i].norm() * eyes[j].norm()).max(1e-12);
                sum += 1.0 - cos;
            }
        }
    }
    sum / (k * (k - 1)) as f64
}

/// Online normalisation and weighting of the six components.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardModel {
    /// Running statistics per component.
    pub stats: [RunningStats; 6],
    /// Weights per component.
    pub weights: [f64; 6],
}

impl Default for RewardModel {
    fn default() -> Self {
        RewardModel {
            stats: [RunningStats::default(); 6],
            weights: OFFICIAL_WEIGHTS,
        }
    }
}

/// A batch's rewards: raw and normalised components (`[component][sample]`) and the totals.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchRewards {
    /// Raw components.
    pub raw: Vec<Vec<f64>>,
    /// Normalised components.
    pub normalised: Vec<Vec<f64>>,
    /// Weighted, clipped totals per sample.
    pub total: Vec<f64>,
}

impl RewardModel {
    /// Normalises `raw` (`[component][sample]`) with the statistics before this batch, updates
    /// them, and combines.
    pub fn rewards(&mut self, raw: Vec<Vec<f64>>) -> BatchRewards {
        assert_eq!(raw.len(), 6, "six reward components");
        let b = raw[0].len();
        let normalised: Vec<Vec<f64>> = raw
            .iter()
            .zip(self.stats.iter_mut())
            .map(|(r, s)| s.normalise_then_update(r))
            .collect();
        let total = (0..b)
            .map(|i| {
                (0..6)
                    .map(|c| self.weights[c] * normalised[c][i])
                    .sum::<f64>()
                    .clamp(-CLIP, CLIP)
            })
            .collect();
        BatchRewards {
            raw,
            normalised,
            total,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(theta: f64, phi: f64) -> LookAtParams {
        LookAtParams {
            theta,
            phi,
            r: 1.0,
            theta_up: 0.0,
            phi_up: 0.0,
        }
    }

    #[test]
    fn diversity_excludes_the_diagonal() {
        use std::f64::consts::FRAC_PI_2;
        // Two orthogonal eyes: 1 - cos = 1 for both ordered pairs.
        assert!((diversity(&[view(0.0, 0.0), view(FRAC_PI_2, 0.0)]) - 1.0).abs() < 1e-12);
        assert_eq!(diversity(&[view(0.3, 0.2), view(0.3, 0.2)]), 0.0);
        // Opposite eyes: 2.
        assert!(
            (diversity(&[view(0.0, 0.0), view(std::f64::consts::PI, 0.0)]) - 2.0).abs() < 1e-12
        );
    }

    #[test]
    fn totals_are_weighted_and_clipped() {
        let mut m = RewardModel::default();
        let r = m.rewards(vec![vec![100.0, 0.0]; 6]);
        assert_eq!(r.total[0], CLIP);
        assert!(r.total[1].abs() < 1e-6);
    }
}
