//! What a TaskMoE layer reports besides its output: the auxiliary loss (balance, entropy and
//! semantic terms of Appendix B) and routing statistics per task, which the training loop
//! writes to its metrics and the routing figure (task x expert usage) is drawn from.

use burn::tensor::{Device, Tensor};

/// Gate and expert usage counts per task, summed over tokens and layers.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RoutingStats {
    /// Number of tasks (rows).
    pub tasks: usize,
    /// Number of gates.
    pub gates: usize,
    /// Number of experts.
    pub experts: usize,
    /// `[task * gates + g]`: tokens whose top-1 gate was `g` (before capacity).
    pub gate_counts: Vec<u64>,
    /// `[task * experts + e]`: token slots processed by expert `e` (after capacity).
    pub expert_counts: Vec<u64>,
    /// Tokens routed.
    pub tokens: u64,
    /// Tokens over their gate's capacity (residual path only).
    pub dropped_at_gate: u64,
    /// Expert slots over the expert's capacity.
    pub dropped_at_expert: u64,
}

impl RoutingStats {
    /// Empty counts of the given shape.
    pub fn new(tasks: usize, gates: usize, experts: usize) -> Self {
        RoutingStats {
            tasks,
            gates,
            experts,
            gate_counts: vec![0; tasks * gates],
            expert_counts: vec![0; tasks * experts],
            ..Default::default()
        }
    }

    /// Adds `other` (same shape, or either empty).
    pub fn merge(mut self, other: &RoutingStats) -> Self {
        if self.gate_counts.is_empty() {
            return other.clone();
        }
        if other.gate_counts.is_empty() {
            return self;
        }
        assert_eq!(
            (self.tasks, self.gates, self.experts),
            (other.tasks, other.gates, other.experts),
            "routing stats of different shapes"
        );
        for (a, b) in self.gate_counts.iter_mut().zip(&other.gate_counts) {
            *a += b;
        }
        for (a, b) in self.expert_counts.iter_mut().zip(&other.expert_counts) {
            *a += b;
        }
        self.tokens += other.tokens;
        self.dropped_at_gate += other.dropped_at_gate;
        self.dropped_at_expert += other.dropped_at_expert;
        self
    }

    /// Fraction of `task`'s expert slots handled by each expert (sums to 1 when used).
    pub fn expert_usage(&self, task: usize) -> Vec<f64> {
        normalised(&self.expert_counts[task * self.experts..(task + 1) * self.experts])
    }

    /// Fraction of `task`'s tokens whose top-1 gate was each gate.
    pub fn gate_usage(&self, task: usize) -> Vec<f64> {
        normalised(&self.gate_counts[task * self.gates..(task + 1) * self.gates])
    }
}

fn normalised(counts: &[u64]) -> Vec<f64> {
    let total: u64 = counts.iter().sum();
    counts
        .iter()
        .map(|&c| {
            if total == 0 {
                0.0
            } else {
                c as f64 / total as f64
            }
        })
        .collect()
}

/// The auxiliary loss terms of one or more TaskMoE layers (each a `[1]` tensor, already
/// weighted by the config's lambdas and etas) and the routing statistics.
#[derive(Debug, Clone)]
pub struct MoeAux {
    /// `lambda_g * L_bal-gate`.
    pub gate_balance: Tensor<1>,
    /// `lambda_e * L_bal-exp`.
    pub expert_balance: Tensor<1>,
    /// `-eta_g H(p_g) - eta_e H(p_e)`.
    pub entropy: Tensor<1>,
    /// `lambda_sem * L_sem(A, I)`.
    pub semantic: Tensor<1>,
    /// Usage counts.
    pub stats: RoutingStats,
}

impl MoeAux {
    /// No TaskMoE: every term zero.
    pub fn zero(device: &Device) -> Self {
        let z = || Tensor::zeros([1], device);
        MoeAux {
            gate_balance: z(),
            expert_balance: z(),
            entropy: z(),
            semantic: z(),
            stats: RoutingStats::default(),
        }
    }

    /// Sum of two layers' terms.
    pub fn merge(self, other: MoeAux) -> Self {
        MoeAux {
            gate_balance: self.gate_balance + other.gate_balance,
            expert_balance: self.expert_balance + other.expert_balance,
            entropy: self.entropy + other.entropy,
            semantic: self.semantic + other.semantic,
            stats: self.stats.merge(&other.stats),
        }
    }

    /// The total auxiliary loss `[1]`.
    pub fn total(&self) -> Tensor<1> {
        self.gate_balance.clone()
            + self.expert_balance.clone()
            + self.entropy.clone()
            + self.semantic.clone()
    }
}
