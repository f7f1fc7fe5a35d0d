//! The Multi-View Transformer (RVT-2 `MVT` single stage), with TaskMoE between its halves.
//!
//! 10-channel views `[batch, views, 10, H, W]` -> patchify convolution (GroupNorm(4),
//! LeakyReLU 0.02) -> proprio embedding concatenated to every patch -> learned positional
//! encoding -> width `D`; language tokens projected to `D`. The first half of the layers attend
//! within each view, then the TaskMoE layers (whose output feeds the trunk, unlike the official
//! code which overwrites it), then the second half attends across all views and the language
//! tokens. A projection gives `feature_channels` patch feature maps per view, and the convex
//! upsampler one heatmap logit map per view.

mod sample;
mod upsample;

pub use sample::{max_pool, sample_at_pixels};
pub use upsample::ConvexUpsample;

use burn::module::{Module, Param};
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Initializer};
use burn::tensor::activation::leaky_relu;
use burn::tensor::{Bool, Device, Int, Tensor};

use crate::ModelConfig;
use crate::fused::Linear;
use crate::layers::TransformerBlock;
use crate::taskmoe::{MoeAux, TaskMoe};

/// What one MVT pass needs.
#[derive(Debug, Clone)]
pub struct MvtInput {
    /// Rendered views `[batch, views, 10, H, W]`.
    pub images: Tensor<5>,
    /// Proprioception `[batch, proprio_dim]`.
    pub proprio: Tensor<2>,
    /// Language features `[batch, tokens, language_dim]`.
    pub language: Tensor<3>,
    /// Padding of the language tokens `[batch, tokens]` (true = padding).
    pub language_pad: Tensor<2, Bool>,
    /// Task index per sample `[batch]`.
    pub task: Tensor<1, Int>,
    /// The same task indices on the host (routing statistics).
    pub task_ids: Vec<usize>,
}

/// What one MVT pass returns.
#[derive(Debug, Clone)]
pub struct MvtOutput {
    /// Patch feature maps `[batch, views, feature_channels, h, w]`.
    pub features: Tensor<5>,
    /// Heatmap logits `[batch, views, H, W]` from the plain decoder.
    pub heatmaps: Tensor<4>,
    /// TaskMoE auxiliary losses and routing statistics (zero when TaskMoE is off).
    pub moe: MoeAux,
}

/// One Multi-View Transformer over a fixed number of views.
#[derive(Module, Debug)]
pub struct Mvt {
    patchify: Conv2d,
    patch_norm: GroupNorm,
    proprio: Linear,
    position: Param<Tensor<3>>,
    input_proj: Linear,
    language_proj: Linear,
    view_blocks: Vec<TransformerBlock>,
    moe: Vec<TaskMoe>,
    joint_blocks: Vec<TransformerBlock>,
    output_proj: Linear,
    decoder: ConvexUpsample,
    views: usize,
    patch: usize,
}

impl Mvt {
    /// An MVT over `views` views of `config.image_size` pixels.
    pub fn new(config: &ModelConfig, views: usize, device: &Device) -> Self {
        let pc = config.patch_channels;
        let d = config.width;
        let tokens = views * config.patches_per_side().pow(2);
        let half = config.depth / 2;
        let block = || TransformerBlock::new(d, config.heads, config.ff_mult, device);
        let moe_layers = if config.moe.enabled {
            config.moe.layers
        } else {
            0
        };
        Mvt {
            patchify: Conv2dConfig::new(
                [tvve_render::FEATURE_CHANNELS, pc],
                [config.patch_size; 2],
            )
            .with_stride([config.patch_size; 2])
            .init(device),
            patch_norm: GroupNormConfig::new(4, pc).init(device),
            proprio: Linear::new(config.proprio_dim, pc, device),
            position: Initializer::Normal {
                mean: 0.0,
                std: 0.02,
            }
            .init([1, tokens, 2 * pc], device),
            input_proj: Linear::new(2 * pc, d, device),
            language_proj: Linear::new(config.language_dim(), d, device),
            view_blocks: (0..half).map(|_| block()).collect(),
            moe: (0..moe_layers)
                .map(|_| TaskMoe::new(config, device))
                .collect(),
            joint_blocks: (0..half).map(|_| block()).collect(),
            output_proj: Linear::new(d, config.feature_channels, device),
            decoder: ConvexUpsample::new(config.feature_channels, config.patch_size, device),
            views,
            patch: config.patch_size,
        }
    }

    /// Views this MVT was built for.
    pub fn views(&self) -> usize {
        self.views
    }

    /// Features and plain-decoder heatmaps.
    pub fn forward(&self, input: MvtInput) -> MvtOutput {
        let (features, moe) = self.encode(input);
        let heatmaps = self.decode(features.clone());
        MvtOutput {
            features,
            heatmaps,
            moe,
        }
    }

    /// Feature maps `[batch, views, c, h, w]` and the TaskMoE terms, without decoding (the
    /// autoregressive head decodes modulated features itself).
    pub fn encode(&self, input: MvtInput) -> (Tensor<5>, MoeAux) {
        let [b, v, _, hh, ww] = input.images.dims();
        assert_eq!(v, self.views, "MVT built for {} views, got {v}", self.views);
        let (h, w) = (hh / self.patch, ww / self.patch);
        let np = h * w;
        let patches =
            crate::fused::conv2d(&self.patchify, input.images.reshape([b * v, 10, hh, ww]));
        let patches = leaky_relu(self.patch_norm.forward(patches), 0.02);
        let pc = patches.dims()[1];
        let patches = patches
            .reshape([b * v, pc, np])
            .swap_dims(1, 2)
            .reshape([b, v * np, pc]);
        let proprio = self
            .proprio
            .forward(input.proprio)
            .reshape([b, 1, pc])
            .expand([b, v * np, pc]);
        let x = Tensor::cat(vec![patches, proprio], 2) + self.position.val();
        let mut x = self.input_proj.forward(x);
        let d = x.dims()[2];
        let language = self.language_proj.forward(input.language);
        let l = language.dims()[1];

        for block in &self.view_blocks {
            x = block
                .forward(x.reshape([b * v, np, d]), None, None)
                .reshape([b, v * np, d]);
        }
        let mut moe = MoeAux::zero(&x.device());
        for layer in &self.moe {
            let (y, aux) = layer.forward(
                x,
                language.clone(),
                input.language_pad.clone(),
                input.task.clone(),
                &input.task_ids,
            );
            x = y;
            moe = moe.merge(aux);
        }
        let pad = Tensor::cat(
            vec![
                input.language_pad,
                crate::layers::all_false([b, v * np], &x.device()),
            ],
            1,
        );
        let mut joint = Tensor::cat(vec![language, x], 1);
        for block in &self.joint_blocks {
            joint = block.forward(joint, Some(pad.clone()), None);
        }
        let x = joint.slice([0..b, l..l + v * np, 0..d]);
        let c = self.output_proj.weight.dims()[1];
        let features = self
            .output_proj
            .forward(x)
            .reshape([b, v, h, w, c])
            .permute([0, 1, 4, 2, 3]);
        (features, moe)
    }

    /// Heatmap logits `[batch, views, H, W]` from feature maps `[batch, views, c, h, w]` (the
    /// plain ones, or ones the action head modulated).
    pub fn decode(&self, features: Tensor<5>) -> Tensor<4> {
        let [b, v, c, h, w] = features.dims();
        self.decoder
            .forward(features.reshape([b * v, c, h, w]))
            .reshape([b, v, h * self.patch, w * self.patch])
    }
}
