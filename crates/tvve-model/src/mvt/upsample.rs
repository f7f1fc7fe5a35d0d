//! RVT-2's convex upsampling (`ConvexUpSample`): each output pixel is a softmax-weighted
//! combination of the 3x3 coarse neighbours of its patch, so a 14x14 (or 16x16) grid of patch
//! features becomes a full-resolution logit map without a transposed convolution's checkerboard
//! and with memory linear in the output size.

use burn::module::Module;
use burn::nn::PaddingConfig2d;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::tensor::activation::relu;
use burn::tensor::ops::PadMode;
use burn::tensor::{Device, Tensor};

use crate::fused::{conv2d, softmax};

/// RVT-2's mask scale: logits of the combination weights are multiplied by it, so training
/// starts close to bilinear-like averaging.
const MASK_SCALE: f64 = 0.1;

/// Patch features `[n, c, h, w]` -> one logit map `[n, h * ratio, w * ratio]`.
#[derive(Module, Debug)]
pub struct ConvexUpsample {
    value_in: Conv2d,
    value_out: Conv2d,
    mask_in: Conv2d,
    mask_out: Conv2d,
    ratio: usize,
}

impl ConvexUpsample {
    /// An upsampler from `channels` features by `ratio` (the patch size).
    pub fn new(channels: usize, ratio: usize, device: &Device) -> Self {
        let conv3 = |i: usize, o: usize| {
            Conv2dConfig::new([i, o], [3, 3])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(device)
        };
        ConvexUpsample {
            value_in: conv3(channels, channels),
            value_out: conv3(channels, 1),
            mask_in: conv3(channels, channels),
            mask_out: Conv2dConfig::new([channels, 9 * ratio * ratio], [1, 1]).init(device),
            ratio,
        }
    }

    /// The logit maps.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<3> {
        let [n, _, h, w] = x.dims();
        let r = self.ratio;
        let value = conv2d(&self.value_out, relu(conv2d(&self.value_in, x.clone())));
        let mask = conv2d(&self.mask_out, relu(conv2d(&self.mask_in, x)));
        let mask = softmax(mask.mul_scalar(MASK_SCALE).reshape([n, 9, r * r, h * w]), 1);
        let neighbours = neighbourhood_3x3(value).reshape([n, 9, 1, h * w]);
        let fine = (mask * neighbours).sum_dim(1); // [n, 1, r*r, h*w]
        fine.reshape([n, r, r, h, w])
            .permute([0, 3, 1, 4, 2])
            .reshape([n, h * r, w * r])
    }
}

/// `[n, 1, h, w]` -> `[n, 9, h, w]`: the 3x3 neighbours of every cell (zero outside), in
/// row-major kernel order.
fn neighbourhood_3x3(x: Tensor<4>) -> Tensor<4> {
    let [n, _, h, w] = x.dims();
    let padded = x.pad((1, 1, 1, 1), PadMode::Constant(0.0));
    let shifted: Vec<Tensor<4>> = (0..3)
        .flat_map(|dy| (0..3).map(move |dx| (dy, dx)))
        .map(|(dy, dx)| padded.clone().slice([0..n, 0..1, dy..dy + h, dx..dx + w]))
        .collect();
    Tensor::cat(shifted, 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{tensor_2d, to_vec};

    #[test]
    fn neighbourhood_reads_shifted_cells_with_zero_border() {
        let device = Device::flex();
        let x = tensor_2d((1..=9).map(|v| v as f32).collect(), 3, 3, &device).reshape([1, 1, 3, 3]);
        let n = to_vec(neighbourhood_3x3(x));
        // Kernel slot 0 (dy = -1, dx = -1) at cell (1, 1) reads cell (0, 0) = 1; slot 8 reads 9.
        assert_eq!(n[4], 1.0);
        assert_eq!(n[8 * 9 + 4], 9.0);
        // Slot 0 at cell (0, 0) is outside: 0.
        assert_eq!(n[0], 0.0);
    }

    #[test]
    fn output_has_full_resolution() {
        let device = Device::flex();
        let up = ConvexUpsample::new(8, 4, &device);
        let out = up.forward(Tensor::zeros([2, 8, 3, 5], &device));
        assert_eq!(out.dims(), [2, 12, 20]);
    }
}
