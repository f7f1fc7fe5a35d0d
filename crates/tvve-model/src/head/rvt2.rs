//! RVT-2's rotation head (`rot_ver` 1): features = [local features at the stage-2 pixel, per-view
//! max-pools] of every view, normalised, then an MLP for rot-x; rot-y's MLP also gets an
//! embedding of x, rot-z's of x and y (teacher-forced in training, greedy at inference);
//! gripper and collision from one MLP with 4 outputs. LayerNorm replaces RVT-2's BatchNorm1d so
//! that a batch of one behaves like a batch of many.

use burn::module::Module;
use burn::nn::{Embedding, EmbeddingConfig, LayerNorm, LayerNormConfig};
use burn::tensor::{Device, Tensor};

use super::{DiscreteLogits, Teacher, argmax_rows};
use crate::ModelConfig;
use crate::layers::{FeedForward, int_tensor};

/// The MLP head.
#[derive(Module, Debug)]
pub struct Rvt2Head {
    norm: LayerNorm,
    rotation: Vec<FeedForward>,
    previous: Vec<Embedding>,
    gripper_collision: FeedForward,
}

impl Rvt2Head {
    /// A head over `2K * feature_channels` features.
    pub fn new(config: &ModelConfig, device: &Device) -> Self {
        let f = 2 * config.mvep.views * config.feature_channels;
        let hidden = 2 * config.head.width;
        let bins = config.head.rotation_bins;
        Rvt2Head {
            norm: LayerNormConfig::new(f).init(device),
            rotation: (0..3)
                .map(|_| FeedForward::new(f, hidden, bins, device))
                .collect(),
            previous: (0..2)
                .map(|_| EmbeddingConfig::new(bins, f).init(device))
                .collect(),
            gripper_collision: FeedForward::new(f, hidden, 4, device),
        }
    }

    /// Logits from the prompt features `[batch, 2K, c]`.
    pub fn discrete(&self, prompts: Tensor<3>, teacher: Option<&Teacher>) -> DiscreteLogits {
        let [b, p, c] = prompts.dims();
        let device = prompts.device();
        let f = self.norm.forward(prompts.reshape([b, p * c]));
        let mut input = f.clone();
        let mut rotation = Vec::with_capacity(3);
        for axis in 0..3 {
            let logits = self.rotation[axis].forward(input.clone());
            if axis < 2 {
                let value = match teacher {
                    Some(t) => t.rotation.clone().slice([0..b, axis..axis + 1]),
                    None => int_tensor(argmax_rows(logits.clone()), [b, 1], &device),
                };
                input = input + self.previous[axis].forward(value).reshape([b, p * c]);
            }
            rotation.push(logits);
        }
        let gc = self.gripper_collision.forward(f);
        DiscreteLogits {
            rotation: Tensor::stack(rotation, 1),
            gripper: gc.clone().slice([0..b, 0..2]),
            collision: gc.slice([0..b, 2..4]),
        }
    }
}
