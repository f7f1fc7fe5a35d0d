//! TaskMoE (paper Section 3.2, Appendix B), as the paper describes it and with its output
//! feeding the trunk:
//!
//! 1. cross-modal attention, queries = visual tokens, keys/values = the instruction TOKENS, so
//!    different visual tokens attend differently (the official code broadcasts one instruction
//!    vector, so every token gets the same output and picks the same gate);
//! 2. FiLM: `gamma, beta = MLP([GAP(V'); t])`, `V_mod = gamma * V + beta` (gamma is predicted as
//!    `1 + delta`, so an untrained layer starts near identity);
//! 3. gates: `p_g = softmax(V_mod W_g) * softmax(A[task])`, top-1 gate per token, per-gate capacity;
//! 4. experts: `p_e = softmax(V_mod W_exp[g] + b_exp[g])` over a shared pool, top-k per token,
//!    per-expert capacity; overflow tokens take the residual path only;
//! 5. output `V + sum_j w_j E_j(V_mod)`, `w_j = p_g[g] * p_e[e_j] / sum_top-k p_e` (p_g
//!    renormalised over gates), so the gate head, the task-gate matrix and the expert heads all
//!    receive gradients from the task loss;
//! 6. auxiliary losses: gate/expert balance (`N * sum f * P`), minus the gate/expert entropies,
//!    and the semantic regulariser aligning rows of `softmax(A)` with instruction similarity.

mod aux;
mod routing;

pub use aux::{MoeAux, RoutingStats};
pub use routing::{Dispatch, capacity, route};

use burn::module::{Module, Param};
use burn::nn::{Embedding, EmbeddingConfig, Initializer};
use burn::tensor::activation::softmax;
use burn::tensor::{Bool, Device, IndexingUpdateOp, Int, Tensor, TensorData};

use crate::ModelConfig;
use crate::attention::Attention;
use crate::fused::Linear;
use crate::layers::{FeedForward, int_tensor, to_vec};

/// One TaskMoE layer of width `D`.
#[derive(Module, Debug)]
pub struct TaskMoe {
    cross_attention: Attention,
    task_embedding: Embedding,
    film: FeedForward,
    gate_head: Linear,
    /// The task-gate assignment matrix `A: [tasks, gates]`.
    pub task_gates: Param<Tensor<2>>,
    expert_weight: Param<Tensor<2>>,
    expert_bias: Param<Tensor<1>>,
    experts: Vec<FeedForward>,
    gates: usize,
    n_experts: usize,
    top_k: usize,
    capacity_factor: f64,
    min_capacity: usize,
    weights: [f64; 5],
}

impl TaskMoe {
    /// A layer with the config's sizes.
    pub fn new(config: &ModelConfig, device: &Device) -> Self {
        let m = &config.moe;
        let d = config.width;
        let small = Initializer::Normal {
            mean: 0.0,
            std: 0.02,
        };
        TaskMoe {
            cross_attention: Attention::new(d, config.heads, device),
            task_embedding: EmbeddingConfig::new(config.num_tasks, d).init(device),
            film: FeedForward::new(2 * d, d, 2 * d, device),
            gate_head: Linear::new(d, m.gates, device),
            task_gates: small.init([config.num_tasks, m.gates], device),
            expert_weight: Initializer::KaimingUniform {
                gain: 1.0 / 3f64.sqrt(),
                fan_out_only: false,
            }
            .init_with([d, m.gates * m.experts], Some(d), Some(m.experts), device),
            expert_bias: Initializer::Zeros.init([m.gates * m.experts], device),
            experts: (0..m.experts)
                .map(|_| FeedForward::new(d, m.expert_ff_mult * d, d, device))
                .collect(),
            gates: m.gates,
            n_experts: m.experts,
            top_k: m.top_k,
            capacity_factor: m.capacity_factor,
            min_capacity: m.min_capacity,
            weights: [
                m.gate_balance,
                m.expert_balance,
                m.gate_entropy,
                m.expert_entropy,
                m.semantic,
            ],
        }
    }

    /// Routes `x: [batch, tokens, D]` given instruction tokens `[batch, L, D]` (padding
    /// `[batch, L]`, true = pad) and the task of each sample.
    pub fn forward(
        &self,
        x: Tensor<3>,
        instruction: Tensor<3>,
        instruction_pad: Tensor<2, Bool>,
        task: Tensor<1, Int>,
        task_ids: &[usize],
    ) -> (Tensor<3>, MoeAux) {
        let [b, s, d] = x.dims();
        let device = x.device();
        let (g_n, e_n, k) = (self.gates, self.n_experts, self.top_k);
        let attended = self.cross_attention.forward(
            x.clone(),
            instruction.clone(),
            Some(instruction_pad.clone()),
            None,
        );
        let task_emb = self.task_embedding.forward(task.clone().reshape([b, 1])); // [b, 1, d]
        let context = Tensor::cat(vec![attended.mean_dim(1), task_emb], 2); // [b, 1, 2d]
        let film = self.film.forward(context);
        let gamma = film.clone().slice([0..b, 0..1, 0..d]).add_scalar(1.0);
        let beta = film.slice([0..b, 0..1, d..2 * d]);
        let modulated = gamma * x.clone() + beta;

        // Stage 1: task-aware gates.
        let task_prior = softmax(self.task_gates.val().select(0, task), 1).reshape([b, 1, g_n]);
        let gate_raw = softmax(self.gate_head.forward(modulated.clone()), 2) * task_prior;
        let gate_probs = gate_raw.clone() / gate_raw.sum_dim(2); // renormalised over gates
        // Stage 2: per-gate expert heads over the shared pool.
        let expert_logits = modulated
            .clone()
            .matmul(self.expert_weight.val().unsqueeze::<3>())
            + self.expert_bias.val().reshape([1, 1, g_n * e_n]);
        let expert_probs = softmax(expert_logits.reshape([b, s, g_n, e_n]), 3);

        let tokens = b * s;
        let dispatch = route(
            &to_vec(gate_probs.clone()),
            &to_vec(expert_probs.clone()),
            b,
            s,
            g_n,
            e_n,
            k,
            self.capacity_factor,
            self.min_capacity,
        );

        // Differentiable combine weights of the chosen gate and experts.
        let gate_probs = gate_probs.reshape([tokens, g_n]);
        let expert_probs = expert_probs.reshape([tokens, g_n, e_n]);
        let gate_idx = int_tensor(
            dispatch.gate.iter().map(|&g| g as i64).collect(),
            [tokens, 1],
            &device,
        );
        let p_gate = gate_probs.clone().gather(1, gate_idx.clone()); // [T, 1]
        let p_expert_all = expert_probs
            .gather(1, gate_idx.reshape([tokens, 1, 1]).expand([tokens, 1, e_n]))
            .reshape([tokens, e_n]);
        let expert_idx = int_tensor(
            dispatch
                .experts
                .iter()
                .flat_map(|list| list.iter().map(|&e| e as i64))
                .collect(),
            [tokens, k],
            &device,
        );
        let p_top = p_expert_all.clone().gather(1, expert_idx);
        let combine = (p_gate * p_top.clone() / p_top.sum_dim(1)).reshape([tokens * k]);

        let flat_in = modulated.reshape([tokens, d]);
        let mut mixed = Tensor::<2>::zeros([tokens, d], &device);
        for (e, list) in dispatch.expert_tokens.iter().enumerate() {
            if list.is_empty() {
                continue;
            }
            let n = list.len();
            let rows = int_tensor(list.iter().map(|&(t, _)| t as i64).collect(), [n], &device);
            let slots = int_tensor(
                list.iter().map(|&(t, j)| (t * k + j) as i64).collect(),
                [n],
                &device,
            );
            let y = self.experts[e].forward(flat_in.clone().select(0, rows.clone()))
                * combine.clone().select(0, slots).reshape([n, 1]);
            mixed = mixed.select_assign(0, rows, y, IndexingUpdateOp::Add);
        }
        let out = x + mixed.reshape([b, s, d]);

        let aux = self.auxiliary(
            &dispatch,
            gate_probs,
            p_expert_all,
            instruction,
            instruction_pad,
            task_ids,
            s,
        );
        (out, aux)
    }

    #[allow(clippy::too_many_arguments)]
    fn auxiliary(
        &self,
        dispatch: &Dispatch,
        gate_probs: Tensor<2>,
        expert_probs: Tensor<2>,
        instruction: Tensor<3>,
        instruction_pad: Tensor<2, Bool>,
        task_ids: &[usize],
        seq_len: usize,
    ) -> MoeAux {
        let device = gate_probs.device();
        let [tokens, g_n] = gate_probs.dims();
        let e_n = self.n_experts;
        let [w_gb, w_eb, w_ge, w_ee, w_sem] = self.weights;
        // Balance: N * sum_i f_i P_i, f from the hard choices, P the mean probabilities.
        let mut f_gate = vec![0f32; g_n];
        for &g in &dispatch.gate {
            f_gate[g] += 1.0 / tokens as f32;
        }
        let mut f_expert = vec![0f32; e_n];
        for list in &dispatch.experts {
            for &e in list {
                f_expert[e] += 1.0 / (tokens * list.len()) as f32;
            }
        }
        let balance = |probs: Tensor<2>, f: Vec<f32>, n: usize| {
            let f = Tensor::<1>::from_data(TensorData::new(f, [n]), &device);
            (probs.mean_dim(0).reshape([n]) * f)
                .sum()
                .mul_scalar(n as f64)
        };
        let gate_balance = balance(gate_probs.clone(), f_gate, g_n).mul_scalar(w_gb);
        let expert_balance = balance(expert_probs.clone(), f_expert, e_n).mul_scalar(w_eb);
        let entropy = mean_entropy(gate_probs).mul_scalar(-w_ge)
            + mean_entropy(expert_probs).mul_scalar(-w_ee);
        let semantic = self
            .semantic_loss(instruction, instruction_pad, task_ids)
            .mul_scalar(w_sem);

        let tasks = self.task_gates.dims()[0];
        let mut stats = RoutingStats::new(tasks, g_n, e_n);
        stats.tokens = tokens as u64;
        for (t, &g) in dispatch.gate.iter().enumerate() {
            let task = task_ids[t / seq_len];
            stats.gate_counts[task * g_n + g] += 1;
            if !dispatch.gate_kept[t] {
                stats.dropped_at_gate += 1;
            }
        }
        let mut processed = 0u64;
        for (e, list) in dispatch.expert_tokens.iter().enumerate() {
            for &(t, _) in list {
                stats.expert_counts[task_ids[t / seq_len] * e_n + e] += 1;
                processed += 1;
            }
        }
        let kept_slots: u64 = dispatch
            .gate_kept
            .iter()
            .zip(&dispatch.experts)
            .filter(|(kept, _)| **kept)
            .map(|(_, l)| l.len() as u64)
            .sum();
        stats.dropped_at_expert = kept_slots - processed;
        MoeAux {
            gate_balance,
            expert_balance,
            entropy,
            semantic,
            stats,
        }
    }

    /// `L_sem`: mean squared difference between the cosine similarities of `softmax(A)` rows
    /// and of the tasks' mean instruction embeddings, over pairs of distinct tasks in the batch
    /// (zero with one task). Instruction embeddings are targets: detached.
    fn semantic_loss(
        &self,
        instruction: Tensor<3>,
        instruction_pad: Tensor<2, Bool>,
        task_ids: &[usize],
    ) -> Tensor<1> {
        let device = instruction.device();
        let mut distinct: Vec<usize> = task_ids.to_vec();
        distinct.sort_unstable();
        distinct.dedup();
        let n = distinct.len();
        if n < 2 {
            return Tensor::zeros([1], &device);
        }
        let [b, l, d] = instruction.dims();
        let keep = instruction_pad.bool_not().float().reshape([b, l, 1]);
        let count = keep.clone().sum_dim(1).clamp_min(1.0);
        let sentence = ((instruction.detach() * keep).sum_dim(1) / count).reshape([b, d]);
        // Mean sentence embedding per distinct task: a [n, b] averaging matrix.
        let mut avg = vec![0f32; n * b];
        for (i, &task) in distinct.iter().enumerate() {
            let members: Vec<usize> = (0..b).filter(|&j| task_ids[j] == task).collect();
            for &j in &members {
                avg[i * b + j] = 1.0 / members.len() as f32;
            }
        }
        let avg = Tensor::<2>::from_data(TensorData::new(avg, [n, b]), &device);
        let task_text = avg.matmul(sentence);
        let rows = int_tensor(distinct.iter().map(|&t| t as i64).collect(), [n], &device);
        let task_gate = softmax(self.task_gates.val().select(0, rows), 1);
        let sim_text = cosine_matrix(task_text);
        let sim_gate = cosine_matrix(task_gate);
        let off_diagonal = Tensor::<2>::eye(n, &device).neg().add_scalar(1.0);
        let diff: Tensor<2> = (sim_gate - sim_text) * off_diagonal;
        diff.powi_scalar(2).sum().div_scalar((n * (n - 1)) as f64)
    }
}

/// Mean over rows of the entropy of each row (rows are distributions).
fn mean_entropy(p: Tensor<2>) -> Tensor<1> {
    let logp = p.clone().clamp_min(1e-9).log();
    (p * logp).sum_dim(1).mean().neg()
}

/// Cosine similarity between all rows.
fn cosine_matrix(x: Tensor<2>) -> Tensor<2> {
    let norm = x.clone().powi_scalar(2).sum_dim(1).sqrt().clamp_min(1e-8);
    let unit = x / norm;
    unit.clone().matmul(unit.transpose())
}
