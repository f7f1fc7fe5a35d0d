//! TaskMoE dispatch decisions, on the host: the top-1 gate per token, the top-k experts of that
//! gate, and the capacity limits at both stages (Appendix B). Pure functions over probability
//! arrays, so the invariants (at most k experts per token, no bucket over capacity) are tested
//! directly; the differentiable combine weights are gathered on the device from these indices.

/// Capacity of each of `buckets` buckets for `assignments` assignments:
/// `max(min_capacity, ceil(factor * assignments / buckets))`.
pub fn capacity(assignments: usize, buckets: usize, factor: f64, min_capacity: usize) -> usize {
    let fair = (factor * assignments as f64 / buckets as f64).ceil() as usize;
    fair.max(min_capacity)
}

/// The routing of a batch of sequences.
#[derive(Debug, Clone, PartialEq)]
pub struct Dispatch {
    /// The chosen (top-1) gate of every token, before capacity.
    pub gate: Vec<usize>,
    /// Whether the token fit in its gate's capacity (false: it takes the residual path only).
    pub gate_kept: Vec<bool>,
    /// The top-k experts of every token under its gate, best first, before capacity.
    pub experts: Vec<Vec<usize>>,
    /// Per expert: the `(token, slot)` pairs it processes, after both capacities.
    pub expert_tokens: Vec<Vec<(usize, usize)>>,
}

impl Dispatch {
    /// Tokens that reach at least one expert.
    pub fn routed_tokens(&self) -> usize {
        let mut reached = vec![false; self.gate.len()];
        for list in &self.expert_tokens {
            for &(t, _) in list {
                reached[t] = true;
            }
        }
        reached.iter().filter(|r| **r).count()
    }
}

/// Routes `tokens = sequences * seq_len` tokens. `gate_probs`: `[tokens, gates]`;
/// `expert_probs`: `[tokens, gates, experts]` (the expert distribution of every gate; only the
/// chosen gate's row is read). Capacities hold per sequence, tokens claim them in sequence order.
#[allow(clippy::too_many_arguments)]
pub fn route(
    gate_probs: &[f32],
    expert_probs: &[f32],
    sequences: usize,
    seq_len: usize,
    gates: usize,
    experts: usize,
    top_k: usize,
    capacity_factor: f64,
    min_capacity: usize,
) -> Dispatch {
    let tokens = sequences * seq_len;
    assert_eq!(gate_probs.len(), tokens * gates, "gate_probs shape");
    assert_eq!(
        expert_probs.len(),
        tokens * gates * experts,
        "expert_probs shape"
    );
    let gate_cap = capacity(seq_len, gates, capacity_factor, min_capacity);
    let expert_cap = capacity(seq_len * top_k, experts, capacity_factor, min_capacity);
    let mut out = Dispatch {
        gate: Vec::with_capacity(tokens),
        gate_kept: Vec::with_capacity(tokens),
        experts: Vec::with_capacity(tokens),
        expert_tokens: vec![Vec::new(); experts],
    };
    for s in 0..sequences {
        let mut gate_load = vec![0usize; gates];
        let mut expert_load = vec![0usize; experts];
        for t in s * seq_len..(s + 1) * seq_len {
            let g = argmax(&gate_probs[t * gates..(t + 1) * gates]);
            let row = &expert_probs[(t * gates + g) * experts..(t * gates + g + 1) * experts];
            let chosen = top_indices(row, top_k);
            let kept = gate_load[g] < gate_cap;
            if kept {
                gate_load[g] += 1;
                for (slot, &e) in chosen.iter().enumerate() {
                    if expert_load[e] < expert_cap {
                        expert_load[e] += 1;
                        out.expert_tokens[e].push((t, slot));
                    }
                }
            }
            out.gate.push(g);
            out.gate_kept.push(kept);
            out.experts.push(chosen);
        }
    }
    out
}

/// Index of the largest value (the first on ties, NaN never wins).
fn argmax(v: &[f32]) -> usize {
    top_indices(v, 1)[0]
}

/// The `k` largest values' indices, best first (ties by lower index).
fn top_indices(v: &[f32], k: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| {
        let (x, y) = (v[a], v[b]);
        y.partial_cmp(&x)
            .unwrap_or_else(|| x.is_nan().cmp(&y.is_nan()))
            .then(a.cmp(&b))
    });
    idx.truncate(k);
    idx
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn capacity_formula() {
        assert_eq!(capacity(588, 4, 1.25, 4), 184);
        assert_eq!(capacity(10, 8, 1.25, 4), 4);
    }

    #[test]
    fn top_indices_orders_and_breaks_ties_low() {
        assert_eq!(top_indices(&[0.1, 0.5, 0.5, 0.2], 2), vec![1, 2]);
        assert_eq!(top_indices(&[f32::NAN, 0.3, 0.1], 1), vec![1]);
    }

    proptest! {
        #[test]
        fn every_token_at_most_k_experts_and_capacities_hold(
            seed in 0u64..1000, seq_len in 1usize..40, sequences in 1usize..3,
            gates in 1usize..4, experts in 2usize..6, k in 1usize..3,
        ) {
            let k = k.min(experts);
            let tokens = seq_len * sequences;
            let mut rng = tvve_geom::SeededRng::new(seed);
            let gp: Vec<f32> = (0..tokens * gates).map(|_| rng.next_f64() as f32).collect();
            let ep: Vec<f32> = (0..tokens * gates * experts).map(|_| rng.next_f64() as f32).collect();
            let d = route(&gp, &ep, sequences, seq_len, gates, experts, k, 1.0, 1);
            let gate_cap = capacity(seq_len, gates, 1.0, 1);
            let expert_cap = capacity(seq_len * k, experts, 1.0, 1);
            let mut per_token = vec![0usize; tokens];
            for list in &d.expert_tokens {
                for s in 0..sequences {
                    let n = list.iter().filter(|(t, _)| t / seq_len == s).count();
                    prop_assert!(n <= expert_cap);
                }
                for &(t, slot) in list {
                    per_token[t] += 1;
                    prop_assert!(d.gate_kept[t]);
                    prop_assert!(slot < k);
                }
            }
            prop_assert!(per_token.iter().all(|&n| n <= k));
            for s in 0..sequences {
                for g in 0..gates {
                    let n = (s * seq_len..(s + 1) * seq_len)
                        .filter(|&t| d.gate[t] == g && d.gate_kept[t]).count();
                    prop_assert!(n <= gate_cap);
                }
            }
            // The top-1 gate really is the largest probability.
            for t in 0..tokens {
                let row = &gp[t * gates..(t + 1) * gates];
                prop_assert!(row.iter().all(|&p| p <= row[d.gate[t]]));
            }
        }
    }
}
