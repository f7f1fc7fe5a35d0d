//! Multi-head attention: burn-nn's `MultiHeadAttention` (same parameters, initialisation, draw
//! order and masking with -1e4, dropout off), with the scaled dot-product part as the one fused
//! op of [`crate::fused::attention`], so that neither training nor inference splits the heads
//! into copies or writes the scores more than once. Records keep the field names
//! `query`, `key`, `value`, `output`, so checkpoints of either load into it.

use burn::module::Module;
use burn::nn::{Initializer, LinearConfig};
use burn::tensor::{Bool, Device, Tensor};

use crate::fused::{Linear, attention};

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
            query: Linear::from_config(&linear, device),
            key: Linear::from_config(&linear, device),
            value: Linear::from_config(&linear, device),
            output: Linear::from_config(&linear, device),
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
        let [b, s1, _] = x.dims();
        let s2 = context.dims()[1];
        let mask = match (pad, mask) {
            (None, None) => None,
            (Some(pad), None) => Some(pad.reshape([b, 1, s2])),
            (None, Some(mask)) => Some(mask),
            (Some(pad), Some(mask)) => {
                Some(mask.bool_or(pad.reshape([b, 1, s2]).expand([b, s1, s2])))
            }
        };
        let attended = attention(
            self.query.forward(x),
            self.key.forward(context.clone()),
            self.value.forward(context),
            mask,
            self.heads,
        );
        self.output.forward(attended)
    }
}

#[cfg(test)]
mod tests {
    use burn::nn::attention::{MhaInput, MultiHeadAttentionConfig};
    use burn::tensor::{Device, Distribution, Tensor};

    use super::Attention;
    use crate::fused::to_vec;

    /// With burn-nn's weights it computes burn-nn's attention, masks included.
    #[test]
    fn matches_burn_nn_multi_head_attention() {
        let device = Device::flex();
        device.seed(11);
        let theirs = MultiHeadAttentionConfig::new(16, 4)
            .with_dropout(0.0)
            .init(&device);
        let ours = Attention {
            query: theirs.query.clone().into(),
            key: theirs.key.clone().into(),
            value: theirs.value.clone().into(),
            output: theirs.output.clone().into(),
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
