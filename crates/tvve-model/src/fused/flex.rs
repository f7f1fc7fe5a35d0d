//! The fused ops on burn's `flex` CPU backend: contiguous f32 tensors go to the kernels of
//! [`super::softmax_cpu`], [`super::layer_norm_cpu`] and [`super::gelu_cpu`]; anything else
//! falls back to the standard ops.

use burn::backend::flex::FlexTensor;
use burn::backend::ops::{ActivationOps, FloatTensorOps};
use burn::backend::{Flex, TensorMetadata};
use burn::tensor::{DType, TensorData};

use super::decomposed::{
    decomposed_gelu_backward, decomposed_layer_norm, decomposed_layer_norm_backward,
};
use super::{FusedOps, gelu_cpu, layer_norm_cpu, softmax_cpu};

/// `[outer, len, inner]` around axis `dim` of `shape`.
fn around_axis(shape: &[usize], dim: usize) -> (usize, usize) {
    (shape[dim], shape[dim + 1..].iter().product())
}

/// A contiguous f32 copy-free view, if the tensor is f32 (making it contiguous first).
pub(super) fn contiguous_f32(t: FlexTensor) -> Option<(FlexTensor, std::ops::Range<usize>)> {
    if t.dtype() != DType::F32 {
        return None;
    }
    let t = t.to_contiguous();
    let (start, end) = t.layout().contiguous_offsets()?;
    Some((t, start..end))
}

impl FusedOps for Flex {
    fn fused_softmax(x: FlexTensor, dim: usize) -> FlexTensor {
        let shape = x.shape();
        let Some((x, range)) = contiguous_f32(x.clone()) else {
            return <Self as ActivationOps<Self>>::softmax(x, dim);
        };
        let (len, inner) = around_axis(&shape, dim);
        let y = softmax_cpu::forward(&x.storage::<f32>()[range], len, inner);
        FlexTensor::from_data(TensorData::new(y, shape))
    }

    fn fused_softmax_backward(y: FlexTensor, g: FlexTensor, dim: usize) -> FlexTensor {
        let shape = y.shape();
        match (contiguous_f32(y.clone()), contiguous_f32(g.clone())) {
            (Some((y, ry)), Some((g, rg))) if g.shape() == shape => {
                let (len, inner) = around_axis(&shape, dim);
                let dx = softmax_cpu::backward(
                    &y.storage::<f32>()[ry],
                    &g.storage::<f32>()[rg],
                    len,
                    inner,
                );
                FlexTensor::from_data(TensorData::new(dx, shape))
            }
            _ => {
                let dot = Self::float_sum_dim(Self::float_mul(g.clone(), y.clone()), dim);
                Self::float_mul(Self::float_sub(g, dot), y)
            }
        }
    }

    fn fused_layer_norm(
        x: FlexTensor,
        gamma: FlexTensor,
        beta: FlexTensor,
        epsilon: f64,
    ) -> FlexTensor {
        Self::fused_layer_norm_with_stats(x, gamma, beta, epsilon).0
    }

    fn fused_layer_norm_with_stats(
        x: FlexTensor,
        gamma: FlexTensor,
        beta: FlexTensor,
        epsilon: f64,
    ) -> (FlexTensor, FlexTensor) {
        let shape = x.shape();
        match (
            contiguous_f32(x.clone()),
            contiguous_f32(gamma.clone()),
            contiguous_f32(beta.clone()),
        ) {
            (Some((x, rx)), Some((gamma, rg)), Some((beta, rb))) => {
                let (y, stats) = layer_norm_cpu::forward(
                    &x.storage::<f32>()[rx],
                    &gamma.storage::<f32>()[rg],
                    &beta.storage::<f32>()[rb],
                    epsilon as f32,
                );
                let rows = stats.len() / 2;
                (
                    FlexTensor::from_data(TensorData::new(y, shape)),
                    FlexTensor::from_data(TensorData::new(stats, [2 * rows])),
                )
            }
            _ => decomposed_layer_norm::<Self>(x, gamma, beta, epsilon),
        }
    }

    fn fused_layer_norm_backward(
        x: FlexTensor,
        gamma: FlexTensor,
        stats: FlexTensor,
        g: FlexTensor,
    ) -> (FlexTensor, FlexTensor, FlexTensor) {
        let shape = x.shape();
        let d = gamma.shape().num_elements();
        match (
            contiguous_f32(x.clone()),
            contiguous_f32(gamma.clone()),
            contiguous_f32(stats.clone()),
            contiguous_f32(g.clone()),
        ) {
            (Some((x, rx)), Some((gamma, rgm)), Some((stats, rs)), Some((g, rg))) => {
                let (dx, dgamma, dbeta) = layer_norm_cpu::backward(
                    &x.storage::<f32>()[rx],
                    &g.storage::<f32>()[rg],
                    &gamma.storage::<f32>()[rgm],
                    &stats.storage::<f32>()[rs],
                );
                (
                    FlexTensor::from_data(TensorData::new(dx, shape)),
                    FlexTensor::from_data(TensorData::new(dgamma, [d])),
                    FlexTensor::from_data(TensorData::new(dbeta, [d])),
                )
            }
            _ => decomposed_layer_norm_backward::<Self>(x, gamma, stats, g),
        }
    }

    fn fused_gelu(x: FlexTensor) -> FlexTensor {
        let shape = x.shape();
        match contiguous_f32(x.clone()) {
            Some((x, range)) => {
                let y = gelu_cpu::forward(&x.storage::<f32>()[range]);
                FlexTensor::from_data(TensorData::new(y, shape))
            }
            None => <Self as ActivationOps<Self>>::gelu(x),
        }
    }

    fn fused_gelu_backward(x: FlexTensor, g: FlexTensor) -> FlexTensor {
        let shape = x.shape();
        match (contiguous_f32(x.clone()), contiguous_f32(g.clone())) {
            (Some((x, rx)), Some((g, rg))) if g.shape() == shape => {
                let dx = gelu_cpu::backward(&x.storage::<f32>()[rx], &g.storage::<f32>()[rg]);
                FlexTensor::from_data(TensorData::new(dx, shape))
            }
            _ => decomposed_gelu_backward::<Self>(x, g),
        }
    }
}
