//! Losses of the paper's Eq. (L_s1): soft-label cross-entropy on the coarse and fine heatmaps,
//! cross-entropy on the three rotation bins, the gripper and the collision flag. Every function
//! returns one value per sample (`[batch]`), because stage 2's reward compares them per sample.

use burn::tensor::activation::log_softmax;
use burn::tensor::{Int, Tensor};

/// Soft-label cross-entropy of heatmap logits `[batch, views, H, W]` against target
/// distributions `[batch, views, H * W]`, averaged over the views where the target is visible
/// (`visible: [batch, views]`, 1 or 0). A sample with no visible view contributes 0: its target
/// is masked, never asserted (the official code asserts and crashes on off-image targets).
pub fn heatmap_cross_entropy(
    logits: Tensor<4>,
    target: Tensor<3>,
    visible: Tensor<2>,
) -> Tensor<1> {
    let [b, v, h, w] = logits.dims();
    let logp = log_softmax(logits.reshape([b, v, h * w]), 2);
    let per_view = (target * logp).sum_dim(2).reshape([b, v]).neg() * visible.clone();
    let count = visible.sum_dim(1).reshape([b]).clamp_min(1.0);
    per_view.sum_dim(1).reshape([b]) / count
}

/// The smallest value [`heatmap_cross_entropy`] can reach: the entropy of the (soft) targets,
/// averaged over visible views, `[batch]`. Cross-entropy minus this is the KL divergence, the
/// part training can remove.
pub fn heatmap_target_entropy(target: Tensor<3>, visible: Tensor<2>) -> Tensor<1> {
    let [b, v, _] = target.dims();
    let logt = target.clone().clamp_min(1e-30).log();
    let per_view = (target * logt).sum_dim(2).reshape([b, v]).neg() * visible.clone();
    let count = visible.sum_dim(1).reshape([b]).clamp_min(1.0);
    per_view.sum_dim(1).reshape([b]) / count
}

/// Cross-entropy of `logits: [batch, classes]` against `labels: [batch]`.
pub fn class_cross_entropy(logits: Tensor<2>, labels: Tensor<1, Int>) -> Tensor<1> {
    let [b, _] = logits.dims();
    let logp = log_softmax(logits, 1);
    logp.gather(1, labels.reshape([b, 1])).reshape([b]).neg()
}

/// Sum of the cross-entropies of the three rotation axes: `[batch, 3, bins]` vs `[batch, 3]`.
pub fn rotation_cross_entropy(logits: Tensor<3>, bins: Tensor<2, Int>) -> Tensor<1> {
    let [b, axes, _] = logits.dims();
    let logp = log_softmax(logits, 2);
    logp.gather(2, bins.reshape([b, axes, 1]))
        .reshape([b, axes])
        .sum_dim(1)
        .reshape([b])
        .neg()
}

/// Entropy of each heatmap's softmax, averaged over views: `[batch]`. Computed once on
/// probabilities (the official reward applies softmax to probabilities again, which makes it
/// nearly constant at ln(H W)).
pub fn heatmap_entropy(logits: Tensor<4>) -> Tensor<1> {
    let [b, v, h, w] = logits.dims();
    let logp = log_softmax(logits.reshape([b, v, h * w]), 2);
    let p = logp.clone().exp();
    (p * logp)
        .sum_dim(2)
        .reshape([b, v])
        .mean_dim(1)
        .reshape([b])
        .neg()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::to_vec;
    use burn::tensor::{Device, TensorData};

    #[test]
    fn uniform_logits_give_log_n_and_masked_views_are_ignored() {
        let device = Device::flex();
        let logits = Tensor::<4>::zeros([1, 2, 2, 2], &device);
        let mut t = vec![0.0f32; 8];
        t[0] = 1.0;
        t[4] = 1.0;
        let target = Tensor::<3>::from_data(TensorData::new(t, [1, 2, 4]), &device);
        let both = Tensor::<2>::from_floats([[1.0, 1.0]], &device);
        let ce = to_vec(heatmap_cross_entropy(logits.clone(), target.clone(), both));
        assert!((ce[0] - 4f32.ln()).abs() < 1e-5);
        let none = Tensor::<2>::zeros([1, 2], &device);
        assert_eq!(
            to_vec(heatmap_cross_entropy(logits.clone(), target, none)),
            vec![0.0]
        );
        assert!((to_vec(heatmap_entropy(logits))[0] - 4f32.ln()).abs() < 1e-5);
    }

    #[test]
    fn class_losses_match_hand_values() {
        let device = Device::flex();
        let logits = Tensor::<2>::from_floats([[0.0, 0.0], [10.0, -10.0]], &device);
        let labels = Tensor::<1, Int>::from_ints([1, 0], &device);
        let ce = to_vec(class_cross_entropy(logits, labels));
        assert!((ce[0] - 2f32.ln()).abs() < 1e-5 && ce[1] < 1e-6);
        let rot = Tensor::<3>::zeros([1, 3, 72], &device);
        let bins = Tensor::<2, Int>::from_ints([[0, 5, 71]], &device);
        assert!((to_vec(rotation_cross_entropy(rot, bins))[0] - 3.0 * 72f32.ln()).abs() < 1e-4);
    }
}
