//! ARP's autoregressive action policy (anchors note section 3), sized by `config.head`.
//!
//! One token per chunk, in this order:
//! `[stage-1 point, stage-2 point, K local features, K max-pools, rot-x, rot-y, rot-z, gripper,
//! collision]`. Each position's input is its type embedding plus the value it conditions on:
//! the stage-1 point (zoom centre, given), the prompt features, and for rot-y, rot-z, gripper and
//! collision the previous discrete token's value (teacher-forced in training, the greedy choice
//! at inference). Attention is causal over positions, so every prediction sees exactly the
//! tokens before it. The stage-2 point token's output modulates the MVT-2 feature maps
//! (ARP's `upsample_from_2d_attn`: elementwise product, then the convex upsampler).
//! Deliberate difference from ARP: gripper and collision may attend to the rotation tokens (ARP
//! blocks that direction); with one token per chunk the factorisation stays a valid
//! autoregressive one either way.

use burn::module::{Module, Param};
use burn::nn::{Embedding, EmbeddingConfig, Initializer, LayerNorm, LayerNormConfig};
use burn::tensor::{Bool, Device, Tensor, TensorData};

use super::{DiscreteLogits, Teacher, argmax_rows};
use crate::ModelConfig;
use crate::fused::Linear;
use crate::layers::{TransformerBlock, int_tensor};
use crate::mvt::Mvt;

/// The autoregressive head.
#[derive(Module, Debug)]
pub struct ArHead {
    type_embedding: Param<Tensor<2>>,
    stage1_value: Linear,
    prompt_value: Linear,
    rotation_value: Vec<Embedding>,
    blocks: Vec<TransformerBlock>,
    norm: LayerNorm,
    point_query: Linear,
    rotation_out: Vec<Linear>,
    gripper_out: Linear,
    collision_out: Linear,
    prompts: usize,
}

impl ArHead {
    /// A head for `config.mvep.views` stage-2 views.
    pub fn new(config: &ModelConfig, device: &Device) -> Self {
        let w = config.head.width;
        let bins = config.head.rotation_bins;
        let prompts = 2 * config.mvep.views;
        let positions = 2 + prompts + 5;
        ArHead {
            type_embedding: Initializer::Normal {
                mean: 0.0,
                std: 0.02,
            }
            .init([positions, w], device),
            stage1_value: Linear::new(3, w, device),
            prompt_value: Linear::new(config.feature_channels, w, device),
            // rot-x, rot-y, rot-z values (inputs of the next token) and the gripper value.
            rotation_value: [bins, bins, bins, 2]
                .into_iter()
                .map(|n| EmbeddingConfig::new(n, w).init(device))
                .collect(),
            blocks: (0..config.head.layers)
                .map(|_| TransformerBlock::new(w, config.head.heads, 4, device))
                .collect(),
            norm: LayerNormConfig::new(w).init(device),
            point_query: Linear::new(w, config.feature_channels, device),
            rotation_out: (0..3).map(|_| Linear::new(w, bins, device)).collect(),
            gripper_out: Linear::new(w, 2, device),
            collision_out: Linear::new(w, 2, device),
            prompts,
        }
    }

    /// Runs the token stream; `tokens: [batch, n, w]` are the first `n` positions' inputs.
    fn run(&self, tokens: Tensor<3>) -> Tensor<3> {
        let [b, n, _] = tokens.dims();
        let types = self.type_embedding.val().narrow(0, 0, n).unsqueeze::<3>();
        let mut x = tokens + types;
        let mask = causal_mask(b, n, &x.device());
        for block in &self.blocks {
            x = block.forward(x, None, Some(mask.clone()));
        }
        self.norm.forward(x)
    }

    fn head_tokens(&self, stage1_point: Tensor<2>) -> Tensor<3> {
        let [b, _] = stage1_point.dims();
        let s1 = self
            .stage1_value
            .forward(stage1_point)
            .unsqueeze_dim::<3>(1);
        let w = s1.dims()[2];
        let s2 = Tensor::zeros([b, 1, w], &s1.device());
        Tensor::cat(vec![s1, s2], 1)
    }

    /// Stage-2 heatmap logits from the stage-2 point token.
    pub fn stage2_heatmaps(
        &self,
        mvt: &Mvt,
        features: Tensor<5>,
        stage1_point: Tensor<2>,
    ) -> Tensor<4> {
        let out = self.run(self.head_tokens(stage1_point));
        let [b, _, w] = out.dims();
        let query = self
            .point_query
            .forward(out.slice([0..b, 1..2, 0..w]).reshape([b, w]));
        let c = query.dims()[1];
        mvt.decode(features * query.reshape([b, 1, c, 1, 1]))
    }

    /// Rotation, gripper and collision logits from the prompt features `[batch, 2K, c]`.
    pub fn discrete(
        &self,
        prompts: Tensor<3>,
        stage1_point: Tensor<2>,
        teacher: Option<&Teacher>,
    ) -> DiscreteLogits {
        let [b, p, _] = prompts.dims();
        assert_eq!(p, self.prompts, "prompt count");
        let device = prompts.device();
        let context = Tensor::cat(
            vec![
                self.head_tokens(stage1_point),
                self.prompt_value.forward(prompts),
            ],
            1,
        );
        let w = context.dims()[2];
        let first = 2 + p; // position of rot-x
        match teacher {
            Some(t) => {
                // Values fed to rot-y, rot-z, gripper, collision: x, y, z bins and the gripper.
                let values = [0, 1, 2].map(|axis| {
                    t.rotation
                        .clone()
                        .slice([0..b, axis..axis + 1])
                        .reshape([b, 1])
                });
                let grip = t.gripper.clone().reshape([b, 1]);
                let mut tokens = vec![context, Tensor::zeros([b, 1, w], &device)];
                for (i, v) in values.into_iter().chain([grip]).enumerate() {
                    tokens.push(self.rotation_value[i].forward(v));
                }
                let out = self.run(Tensor::cat(tokens, 1));
                self.logits(out, first)
            }
            None => {
                let mut tokens = vec![context, Tensor::zeros([b, 1, w], &device)];
                for i in 0..4 {
                    let out = self.run(Tensor::cat(tokens.clone(), 1));
                    let logits = self.output_at(out, first + i, i);
                    let choice = int_tensor(argmax_rows(logits), [b, 1], &device);
                    tokens.push(self.rotation_value[i].forward(choice));
                }
                let out = self.run(Tensor::cat(tokens, 1));
                self.logits(out, first)
            }
        }
    }

    fn output_at(&self, out: Tensor<3>, position: usize, which: usize) -> Tensor<2> {
        let [b, _, w] = out.dims();
        let h = out
            .slice([0..b, position..position + 1, 0..w])
            .reshape([b, w]);
        match which {
            0..=2 => self.rotation_out[which].forward(h),
            3 => self.gripper_out.forward(h),
            _ => self.collision_out.forward(h),
        }
    }

    fn logits(&self, out: Tensor<3>, first: usize) -> DiscreteLogits {
        let rotation = Tensor::stack::<3>(
            (0..3)
                .map(|i| self.output_at(out.clone(), first + i, i))
                .collect(),
            1,
        );
        DiscreteLogits {
            rotation,
            gripper: self.output_at(out.clone(), first + 3, 3),
            collision: self.output_at(out, first + 4, 4),
        }
    }
}

/// `[batch, n, n]`, true where the key comes after the query.
fn causal_mask(b: usize, n: usize, device: &Device) -> Tensor<3, Bool> {
    let values: Vec<bool> = (0..b * n * n).map(|i| (i % n) > (i / n) % n).collect();
    Tensor::from_data(TensorData::new(values, [b, n, n]), device)
}
