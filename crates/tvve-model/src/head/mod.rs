//! Action heads over the stage-2 MVT's feature maps: stage-2 heatmaps, three rotation bins,
//! gripper open and ignore-collisions.
//!
//! - [`ArHead`]: ARP's autoregressive policy (the paper's choice), chunk-causal over
//!   `[stage-1 point, stage-2 point, 2K prompt features, rot-x, rot-y, rot-z, gripper, collision]`,
//!   teacher-forced in training, greedy at inference.
//! - [`Rvt2Head`]: RVT-2's rotation MLPs over pooled and local features (a config alternative).
//!
//! Both read "prompt" features at the stage-2 pixel of every view: the ground-truth pixel in
//! training, the predicted one at inference (RVT-2 / ARP behaviour).

mod autoregressive;
mod rvt2;

pub use autoregressive::ArHead;
pub use rvt2::Rvt2Head;

use burn::module::Module;
use burn::tensor::{Device, Int, Tensor};

use crate::mvt::{Mvt, max_pool, sample_at_pixels};
use crate::{HeadKind, ModelConfig};

/// Teacher-forced values of the discrete tokens.
#[derive(Debug, Clone)]
pub struct Teacher {
    /// Rotation bins `[batch, 3]`.
    pub rotation: Tensor<2, Int>,
    /// Gripper open (1) / closed (0) `[batch]`.
    pub gripper: Tensor<1, Int>,
}

/// Logits of the discrete outputs.
#[derive(Debug, Clone)]
pub struct DiscreteLogits {
    /// `[batch, 3, bins]`.
    pub rotation: Tensor<3>,
    /// `[batch, 2]` (index 1 = open).
    pub gripper: Tensor<2>,
    /// `[batch, 2]` (index 1 = ignore collisions).
    pub collision: Tensor<2>,
}

/// The configured head.
#[derive(Module, Debug)]
pub struct ActionHead {
    autoregressive: Option<ArHead>,
    rvt2: Option<Rvt2Head>,
    patch: usize,
}

impl ActionHead {
    /// The head `config.head.kind` names.
    pub fn new(config: &ModelConfig, device: &Device) -> Self {
        let (autoregressive, rvt2) = match config.head.kind {
            HeadKind::Autoregressive => (Some(ArHead::new(config, device)), None),
            HeadKind::Rvt2 => (None, Some(Rvt2Head::new(config, device))),
        };
        ActionHead {
            autoregressive,
            rvt2,
            patch: config.patch_size,
        }
    }

    /// Stage-2 heatmap logits `[batch, K, H, W]`. `stage1_point: [batch, 3]` is the zoom centre
    /// in the stage-1 cube frame.
    pub fn stage2_heatmaps(
        &self,
        mvt: &Mvt,
        features: Tensor<5>,
        stage1_point: Tensor<2>,
    ) -> Tensor<4> {
        match (&self.autoregressive, &self.rvt2) {
            (Some(ar), _) => ar.stage2_heatmaps(mvt, features, stage1_point),
            _ => mvt.decode(features),
        }
    }

    /// Rotation, gripper and collision logits given the stage-2 pixel of every view
    /// (`pixels[batch * K + view] = (u, v)`). With a teacher, one teacher-forced pass; without,
    /// greedy decoding (each token fed back as the next one's input).
    pub fn discrete(
        &self,
        features: Tensor<5>,
        stage1_point: Tensor<2>,
        pixels: &[(f64, f64)],
        teacher: Option<&Teacher>,
    ) -> DiscreteLogits {
        let prompts = prompt_features(features, pixels, self.patch);
        match (&self.autoregressive, &self.rvt2) {
            (Some(ar), _) => ar.discrete(prompts, stage1_point, teacher),
            (_, Some(rvt2)) => rvt2.discrete(prompts, teacher),
            _ => unreachable!("ActionHead always holds one head"),
        }
    }
}

/// `[batch, 2K, c]`: local features at the stage-2 pixel of each view, then each view's max-pool.
pub fn prompt_features(features: Tensor<5>, pixels: &[(f64, f64)], patch: usize) -> Tensor<3> {
    let [b, k, c, h, w] = features.dims();
    let flat = features.reshape([b * k, c, h, w]);
    let local = sample_at_pixels(flat.clone(), pixels, patch).reshape([b, k, c]);
    let pooled = max_pool(flat).reshape([b, k, c]);
    Tensor::cat(vec![local, pooled], 1)
}

/// Greedy choice of each row: `[batch, n]` -> host indices.
pub(crate) fn argmax_rows(logits: Tensor<2>) -> Vec<i64> {
    logits
        .argmax(1)
        .try_into_vec_as::<i64>()
        .expect("argmax indices convert to i64")
}
