//! Building blocks shared by the MVT, TaskMoE and the action head: a GELU feed-forward network
//! and a pre-norm transformer block (RVT-2's `PreNorm` attention + feed-forward, dropout off so
//! that a seed fixes a training run).

use burn::module::Module;
use burn::tensor::{Bool, Device, Tensor};

use crate::attention::Attention;
use crate::fused::{LayerNorm, Linear, gelu};

/// `Linear -> GELU -> Linear`.
#[derive(Module, Debug)]
pub struct FeedForward {
    fc1: Linear,
    fc2: Linear,
}

impl FeedForward {
    /// `d -> hidden -> out`.
    pub fn new(d: usize, hidden: usize, out: usize, device: &Device) -> Self {
        FeedForward {
            fc1: Linear::new(d, hidden, device),
            fc2: Linear::new(hidden, out, device),
        }
    }

    /// Applies the network to the last axis.
    pub fn forward<const D: usize>(&self, x: Tensor<D>) -> Tensor<D> {
        self.fc2.forward(gelu(self.fc1.forward(x)))
    }
}

/// `x + Attn(LN(x))`, then `x + FF(LN(x))`.
#[derive(Module, Debug)]
pub struct TransformerBlock {
    norm_attn: LayerNorm,
    attn: Attention,
    norm_ff: LayerNorm,
    ff: FeedForward,
}

impl TransformerBlock {
    /// A block of width `d` with `heads` heads and an `ff_mult * d` hidden layer.
    pub fn new(d: usize, heads: usize, ff_mult: usize, device: &Device) -> Self {
        TransformerBlock {
            norm_attn: LayerNorm::new(d, device),
            attn: Attention::new(d, heads, device),
            norm_ff: LayerNorm::new(d, device),
            ff: FeedForward::new(d, ff_mult * d, d, device),
        }
    }

    /// Self-attention over `x: [batch, tokens, d]`. `pad: [batch, tokens]` marks keys to ignore;
    /// `mask: [batch, tokens, tokens]` marks (query, key) pairs to ignore (true = masked).
    pub fn forward(
        &self,
        x: Tensor<3>,
        pad: Option<Tensor<2, Bool>>,
        mask: Option<Tensor<3, Bool>>,
    ) -> Tensor<3> {
        let h = self.norm_attn.forward(x.clone());
        let x = x + self.attn.forward(h.clone(), h, pad, mask);
        let h = self.norm_ff.forward(x.clone());
        x + self.ff.forward(h)
    }
}

/// `[n, d]` rows of a float tensor built from host data.
pub fn tensor_2d(values: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(burn::tensor::TensorData::new(values, [rows, cols]), device)
}

pub use tvve_kernels::{all_false, to_vec};

/// An integer tensor of `shape` from host values.
pub fn int_tensor<const D: usize>(
    values: Vec<i64>,
    shape: [usize; D],
    device: &Device,
) -> Tensor<D, burn::tensor::Int> {
    Tensor::from_data(burn::tensor::TensorData::new(values, shape), device)
}

/// A standard normal draw (Box-Muller) from the project's seeded generator.
pub fn standard_normal(rng: &mut tvve_geom::SeededRng) -> f64 {
    let u1 = rng.next_f64().max(f64::MIN_POSITIVE);
    let u2 = rng.next_f64();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
