//! Multi-head attention: burn-nn's `MultiHeadAttention` (same parameters, initialisation, draw
//! order and masking with -1e4, dropout off), with the fused softmax of [`crate::fused`] so that
//! training does not record the softmax as five ops over every score (issue 15). Records keep
//! the field names `query`, `key`, `value`, `output`, so checkpoints of either load into it.

use burn::module::Module;
use burn::nn::{Initializer, Linear, LinearConfig};
use burn::tensor::{Bool, Device, Tensor};

use crate::fused::softmax;

/// The score given to masked (query, key) pairs before the softmax (burn-nn's `min_float`).
const MASKED_SCORE: f32 = -1.0e4;

/// Attention of `heads` heads over width `d`.
#[derive(Module, Debug)]
pub struct Attention {
    query: Linear,
    key: Linear,
    value: Linear,
    output: Linear,
    heads: usize,
}

impl Attention {
    /// Four `d x d` projections, initialised as burn-nn's (Kaiming uniform, gain 1/sqrt(3)).
    pub fn new(d: usize, heads: usize, device: &Device) -> Self {
        assert!(
            heads > 0 && d.is_multiple_of(heads),
            "width {d} is not a multiple of {heads} heads"
        );
        let linear = LinearConfig::new(d, d).with_initializer(Initializer::KaimingUniform {
            gain: 1.0 / 3f64.sqrt(),
            fan_out_only: false,
        });
        Attention {
            query: linear.init(device),
            key: linear.init(device),
            value: linear.init(device),
            output: linear.init(device),
            heads,
        }
    }

    /// Queries `x: [batch, s1, d]` attend over `context: [batch, s2, d]`. `pad: [batch, s2]`
    /// marks keys to ignore; `mask: [batch, s1, s2]` marks pairs to ignore (true = masked).
    pub fn forward(
        &self,
        x: Tensor<3>,
        context: Tensor<3>,
        pad: Option<Tensor<2, Bool>>,
        mask: Option<Tensor<3, Bool>>,
    ) -> Tensor<3> {
        let [b, s1, d] = x.dims();
        let s2 = context.dims()[1];
        let (h, dk) = (self.heads, d / self.heads);
        let split = |t: Tensor<3>, linear: &Linear, s: usize| {
            linear.forward(t).reshape([b, s, h, dk]).swap_dims(1, 2)
        };
        let q = split(x, &self.query, s1);
        let k = split(context.clone(), &self.key, s2);
        let v = split(context, &self.value, s2);
        let mut scores = q.matmul(k.transpose()).div_scalar((dk as f32).sqrt());
        if let Some(pad) = pad {
            scores = scores.mask_fill(pad.reshape([b, 1, 1, s2]), MASKED_SCORE);
        }
        if let Some(mask) = mask {
            scores = scores.mask_fill(mask.reshape([b, 1, s1, s2]), MASKED_SCORE);
        }
        let attended = softmax(scores, 3)
            .matmul(v)
            .swap_dims(1, 2)
            .reshape([b, s1, d]);
        self.output.forward(attended)
    }
}

#[cfg(test)]
mod tests {
    use burn::nn::attention::{MhaInput, MultiHeadAttentionConfig};
    use burn::tensor::{Device, Distribution, Tensor};

    use super::Attention;
    use crate::layers::to_vec;

    /// With burn-nn's weights it computes burn-nn's attention, masks included.
    #[test]
    fn matches_burn_nn_multi_head_attention() {
        let device = Device::flex();
        device.seed(11);
        let theirs = MultiHeadAttentionConfig::new(16, 4)
            .with_dropout(0.0)
            .init(&device);
        let ours = Attention {
            query: theirs.query.clone(),
            key: theirs.key.clone(),
            value: theirs.value.clone(),
            output: theirs.output.clone(),
            heads: 4,
        };
        let x: Tensor<3> = Tensor::random([2, 5, 16], Distribution::Default, &device);
        let c: Tensor<3> = Tensor::random([2, 3, 16], Distribution::Default, &device);
        let pad = Tensor::<2, burn::tensor::Bool>::from_data([[false, false, true]; 2], &device);
        let a = ours.forward(x.clone(), c.clone(), Some(pad.clone()), None);
        let b = theirs
            .forward(MhaInput::new(x, c.clone(), c).mask_pad(pad))
            .context;
        for (p, q) in to_vec(a).iter().zip(to_vec(b)) {
            assert!((p - q).abs() < 1e-5, "{p} vs {q}");
        }
    }
}
