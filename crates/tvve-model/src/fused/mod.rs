//! Softmax as one differentiable op (issue 15). Under burn's autodiff decorator a softmax is
//! recorded as its five-op decomposition (max, subtract, exp, sum, divide; `burn-backend`'s
//! default `ActivationOps::softmax`), so every attention layer makes several passes over its
//! `[batch, heads, queries, keys]` scores forward and more backward, with a scalar `expf` per
//! element; `perf` put those element-wise passes, the exponentials and the page faults of their
//! buffers at about half of a `small` training step. Here the forward is one kernel per
//! softmax group ([`softmax_cpu`] on `flex`) and the backward is the closed form
//! `dx = y * (g - sum(g * y))` over the softmax axis, with `y` kept from the forward, also one
//! kernel. Inference (no autodiff) gets the same forward.

mod softmax_cpu;

use burn::backend::autodiff::Autodiff;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind, unary};
use burn::backend::flex::FlexTensor;
use burn::backend::ops::{ActivationOps, FloatTensorOps};
use burn::backend::tensor::FloatTensor;
use burn::backend::{Backend, Dispatch, Flex, TensorMetadata, backend_extension};
use burn::tensor::{DType, Tensor, TensorData};

/// Ops of this crate that a backend runs as one kernel (with a hand-written backward under
/// autodiff). The default bodies are the backend's own ops, so a backend without a fused
/// kernel still computes the same function.
#[backend_extension(Flex, Autodiff)]
pub trait FusedOps: Backend {
    /// Softmax along `dim`.
    fn fused_softmax(x: FloatTensor<Self>, dim: usize) -> FloatTensor<Self> {
        <Self as ActivationOps<Self>>::softmax(x, dim)
    }

    /// The input gradient of [`FusedOps::fused_softmax`] from its output `y` and the output's
    /// gradient `g`: `y * (g - sum(g * y))` along `dim`.
    fn fused_softmax_backward(
        y: FloatTensor<Self>,
        g: FloatTensor<Self>,
        dim: usize,
    ) -> FloatTensor<Self> {
        let dot = Self::float_sum_dim(Self::float_mul(g.clone(), y.clone()), dim);
        Self::float_mul(Self::float_sub(g, dot), y)
    }
}

/// `[outer, len, inner]` around axis `dim` of `shape`.
fn around_axis(shape: &[usize], dim: usize) -> (usize, usize) {
    (shape[dim], shape[dim + 1..].iter().product())
}

/// A contiguous f32 copy-free view, if the tensor is f32 (making it contiguous first).
fn contiguous_f32(t: FlexTensor) -> Option<(FlexTensor, std::ops::Range<usize>)> {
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
}

impl<B: FusedOps, C: CheckpointStrategy> FusedOps for Autodiff<B, C> {
    fn fused_softmax(x: FloatTensor<Self>, dim: usize) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct Softmax;

        impl<B: FusedOps> Backward<B, 1> for Softmax {
            /// The forward's output and the softmax axis.
            type State = (FloatTensor<B>, usize);

            fn backward(
                self,
                ops: Ops<Self::State, 1>,
                grads: &mut Gradients,
                _checkpointer: &mut Checkpointer,
            ) {
                let (y, dim) = ops.state;
                unary::<B, _>(ops.parents, ops.node, grads, |g| {
                    B::fused_softmax_backward(y, g, dim)
                });
            }
        }

        let guard = x.node();
        let y = B::fused_softmax(x.into_primitive(), dim);
        match Softmax.prepare::<C>([guard]).compute_bound().stateful() {
            OpsKind::Tracked(prep) => prep.finish((y.clone(), dim), y),
            OpsKind::UnTracked(prep) => prep.finish(y),
        }
    }
}

/// `softmax(x)` along `dim`, as one op (see the module comment).
pub fn softmax<const D: usize>(x: Tensor<D>, dim: usize) -> Tensor<D> {
    Tensor::from_dispatch(<Dispatch as FusedOps>::fused_softmax(
        x.into_dispatch(),
        dim,
    ))
}

#[cfg(test)]
mod tests {
    use burn::tensor::{Device, Distribution, Tensor, activation};

    use super::softmax;
    use crate::layers::to_vec;

    fn close(a: &[f32], b: &[f32], tol: f32) {
        assert_eq!(a.len(), b.len());
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= tol, "element {i}: {x} vs {y}");
        }
    }

    /// Forward and gradient agree with burn's decomposed softmax, on every axis.
    #[test]
    fn fused_softmax_matches_the_decomposed_one_and_its_gradient() {
        let device = Device::flex().autodiff();
        device.seed(3);
        for dim in 0..3 {
            let x: Tensor<3> = Tensor::random([3, 4, 5], Distribution::Normal(0.0, 2.0), &device);
            let w: Tensor<3> = Tensor::random([3, 4, 5], Distribution::Default, &device);
            let a = x.clone().require_grad();
            let b = x.require_grad();
            let ya = softmax(a.clone(), dim);
            let yb = activation::softmax(b.clone(), dim);
            close(&to_vec(ya.clone()), &to_vec(yb.clone()), 1e-6);
            let ga = (ya * w.clone()).sum().backward();
            let gb = (yb * w).sum().backward();
            let (ga, gb) = (a.grad(&ga).unwrap(), b.grad(&gb).unwrap());
            close(&to_vec(ga), &to_vec(gb), 1e-6);
        }
    }

    /// Without autodiff the op runs too (inference), and rows sum to one.
    #[test]
    fn fused_softmax_without_autodiff_normalises_rows() {
        let device = Device::flex();
        let x: Tensor<2> = Tensor::random([6, 7], Distribution::Normal(0.0, 3.0), &device);
        let sums = to_vec(softmax(x, 1).sum_dim(1));
        close(&sums, &[1.0; 6], 1e-6);
    }
}
