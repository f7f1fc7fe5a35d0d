//! Softmax as one differentiable op (issue 15). Under burn's autodiff decorator a softmax is
//! recorded as its five-op decomposition (max, subtract, exp, sum, divide; `burn-backend`'s
//! default `ActivationOps::softmax`), so every attention layer makes several passes over its
//! `[batch, heads, queries, keys]` scores forward and more backward, with a scalar `expf` per
//! element; `perf` put those element-wise passes, the exponentials and the page faults of their
//! buffers at about half of a `small` training step. Here the forward is one kernel per
//! softmax group ([`softmax_cpu`] on `flex`) and the backward is the closed form
//! `dx = y * (g - sum(g * y))` over the softmax axis, with `y` kept from the forward, also one
//! kernel. Inference (no autodiff) gets the same forward.
//!
//! Layer norm the same way ([`layer_norm`], [`LayerNorm`]): one kernel forward that keeps each
//! row's mean and inverse standard deviation, one kernel backward for the input, scale and
//! shift gradients ([`layer_norm_cpu`]); and GELU ([`gelu`]), one pass each way with the exact
//! derivative ([`gelu_cpu`]).

mod gelu_cpu;
mod layer_norm_cpu;
mod simd;
mod softmax_cpu;

use burn::backend::autodiff::Autodiff;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind, unary};
use burn::backend::flex::FlexTensor;
use burn::backend::ops::{ActivationOps, FloatTensorOps, ModuleOps};
use burn::backend::tensor::FloatTensor;
use burn::backend::{Backend, Dispatch, Flex, TensorMetadata, backend_extension};
use burn::tensor::{DType, Tensor, TensorData};

/// Ops of this crate that a backend runs as one kernel (with a hand-written backward under
/// autodiff). The default bodies are the backend's own ops, so a backend without a fused
/// kernel still computes the same function: that is what the `vulkan` feature's cubecl
/// backend (`Cube`) runs, with the same hand-written backwards under autodiff.
#[backend_extension(Flex, Autodiff, Cube: cfg(feature = "vulkan"))]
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

    /// Layer norm over the last axis, `(x - mean) / sqrt(var + epsilon) * gamma + beta`.
    fn fused_layer_norm(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        beta: FloatTensor<Self>,
        epsilon: f64,
    ) -> FloatTensor<Self> {
        <Self as ModuleOps<Self>>::layer_norm(x, gamma, Some(beta), epsilon)
    }

    /// [`FusedOps::fused_layer_norm`] for training: the output and each row's `(mean, rstd)`
    /// (a `[rows * 2]` tensor), which the backward needs.
    fn fused_layer_norm_with_stats(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        beta: FloatTensor<Self>,
        epsilon: f64,
    ) -> (FloatTensor<Self>, FloatTensor<Self>) {
        decomposed_layer_norm::<Self>(x, gamma, beta, epsilon)
    }

    /// The gradients `(dx, dgamma, dbeta)` of a layer norm from its input `x`, scale `gamma`,
    /// the forward's `stats` and the output gradient `g` (see [`layer_norm_cpu`]).
    fn fused_layer_norm_backward(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        stats: FloatTensor<Self>,
        g: FloatTensor<Self>,
    ) -> (FloatTensor<Self>, FloatTensor<Self>, FloatTensor<Self>) {
        decomposed_layer_norm_backward::<Self>(x, gamma, stats, g)
    }

    /// GELU, `x Phi(x)` (the exact form, as burn's `gelu`).
    fn fused_gelu(x: FloatTensor<Self>) -> FloatTensor<Self> {
        <Self as ActivationOps<Self>>::gelu(x)
    }

    /// The input gradient of [`FusedOps::fused_gelu`]: `g (Phi(x) + x phi(x))`.
    fn fused_gelu_backward(x: FloatTensor<Self>, g: FloatTensor<Self>) -> FloatTensor<Self> {
        decomposed_gelu_backward::<Self>(x, g)
    }
}

/// [`FusedOps::fused_gelu_backward`] from the backend's standard ops.
fn decomposed_gelu_backward<B: Backend>(x: FloatTensor<B>, g: FloatTensor<B>) -> FloatTensor<B> {
    let cdf = B::float_div_scalar(
        B::float_add_scalar(
            B::float_erf(B::float_div_scalar(
                x.clone(),
                std::f64::consts::SQRT_2.into(),
            )),
            1.0.into(),
        ),
        2.0.into(),
    );
    let square = B::float_mul(x.clone(), x.clone());
    let pdf = B::float_mul_scalar(
        B::float_exp(B::float_mul_scalar(square, (-0.5).into())),
        (1.0 / (2.0 * std::f64::consts::PI).sqrt()).into(),
    );
    B::float_mul(g, B::float_add(cdf, B::float_mul(x, pdf)))
}

/// [`FusedOps::fused_layer_norm_with_stats`] from the backend's standard ops.
fn decomposed_layer_norm<B: Backend>(
    x: FloatTensor<B>,
    gamma: FloatTensor<B>,
    beta: FloatTensor<B>,
    epsilon: f64,
) -> (FloatTensor<B>, FloatTensor<B>) {
    let (rows, d) = rows_of(&x.shape());
    let x2 = B::float_reshape(x.clone(), [rows, d].into());
    let mean = B::float_mean_dim(x2.clone(), 1);
    let centred = B::float_sub(x2, mean.clone());
    let var = B::float_mean_dim(B::float_mul(centred.clone(), centred), 1);
    let std = B::float_sqrt(B::float_add_scalar(var, epsilon.into()));
    let rstd = B::float_recip(std);
    let stats = B::float_reshape(B::float_cat(vec![mean, rstd], 1), [2 * rows].into());
    let y = <B as ModuleOps<B>>::layer_norm(x, gamma, Some(beta), epsilon);
    (y, stats)
}

/// [`FusedOps::fused_layer_norm_backward`] from the backend's standard ops.
fn decomposed_layer_norm_backward<B: Backend>(
    x: FloatTensor<B>,
    gamma: FloatTensor<B>,
    stats: FloatTensor<B>,
    g: FloatTensor<B>,
) -> (FloatTensor<B>, FloatTensor<B>, FloatTensor<B>) {
    let shape = x.shape();
    let (rows, d) = rows_of(&shape);
    let x = B::float_reshape(x, [rows, d].into());
    let g = B::float_reshape(g, [rows, d].into());
    let stats = B::float_reshape(stats, [rows, 2].into());
    let mean = B::float_slice(stats.clone(), &[(0..rows).into(), (0..1).into()]);
    let rstd = B::float_slice(stats, &[(0..rows).into(), (1..2).into()]);
    let xhat = B::float_mul(B::float_sub(x, mean), rstd.clone());
    let gamma_row = B::float_reshape(gamma, [1, d].into());
    let h = B::float_mul(g.clone(), gamma_row);
    let a = B::float_mean_dim(h.clone(), 1);
    let b = B::float_mean_dim(B::float_mul(h.clone(), xhat.clone()), 1);
    let dx = B::float_mul(
        rstd,
        B::float_sub(B::float_sub(h, a), B::float_mul(xhat.clone(), b)),
    );
    let dgamma = B::float_sum_dim(B::float_mul(g.clone(), xhat), 0);
    let dbeta = B::float_sum_dim(g, 0);
    (
        B::float_reshape(dx, shape),
        B::float_reshape(dgamma, [d].into()),
        B::float_reshape(dbeta, [d].into()),
    )
}

/// `(rows, d)` of a tensor normalised over its last axis.
fn rows_of(shape: &burn::tensor::Shape) -> (usize, usize) {
    let d = shape[shape.num_dims() - 1];
    (shape.num_elements() / d.max(1), d)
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

/// burn's cubecl backend (wgpu on Vulkan here) runs the standard-op bodies.
#[cfg(feature = "vulkan")]
impl FusedOps for burn::backend::Cube {}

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

    fn fused_layer_norm(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        beta: FloatTensor<Self>,
        epsilon: f64,
    ) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct LayerNormOp;

        impl<B: FusedOps> Backward<B, 3> for LayerNormOp {
            /// The input, the scale and the forward's per-row `(mean, rstd)`.
            type State = (FloatTensor<B>, FloatTensor<B>, FloatTensor<B>);

            fn backward(
                self,
                ops: Ops<Self::State, 3>,
                grads: &mut Gradients,
                _checkpointer: &mut Checkpointer,
            ) {
                let [node_x, node_gamma, node_beta] = ops.parents;
                let g = grads.consume::<B>(&ops.node);
                let (x, gamma, stats) = ops.state;
                let (dx, dgamma, dbeta) = B::fused_layer_norm_backward(x, gamma, stats, g);
                for (node, grad) in [(node_x, dx), (node_gamma, dgamma), (node_beta, dbeta)] {
                    if let Some(node) = node {
                        grads.register::<B>(node.id, grad);
                    }
                }
            }
        }

        let nodes = [x.node(), gamma.node(), beta.node()];
        let (x, gamma, beta) = (
            x.into_primitive(),
            gamma.into_primitive(),
            beta.into_primitive(),
        );
        match LayerNormOp.prepare::<C>(nodes).compute_bound().stateful() {
            OpsKind::Tracked(prep) => {
                let (y, stats) =
                    B::fused_layer_norm_with_stats(x.clone(), gamma.clone(), beta, epsilon);
                prep.finish((x, gamma, stats), y)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::fused_layer_norm(x, gamma, beta, epsilon)),
        }
    }

    fn fused_gelu(x: FloatTensor<Self>) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct Gelu;

        impl<B: FusedOps> Backward<B, 1> for Gelu {
            /// The input.
            type State = FloatTensor<B>;

            fn backward(
                self,
                ops: Ops<Self::State, 1>,
                grads: &mut Gradients,
                _checkpointer: &mut Checkpointer,
            ) {
                let x = ops.state;
                unary::<B, _>(ops.parents, ops.node, grads, |g| {
                    B::fused_gelu_backward(x, g)
                });
            }
        }

        let guard = x.node();
        let x = x.into_primitive();
        match Gelu.prepare::<C>([guard]).compute_bound().stateful() {
            OpsKind::Tracked(prep) => {
                let y = B::fused_gelu(x.clone());
                prep.finish(x, y)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::fused_gelu(x)),
        }
    }
}

/// GELU as one op with its exact derivative (see the module comment).
pub fn gelu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    Tensor::from_dispatch(<Dispatch as FusedOps>::fused_gelu(x.into_dispatch()))
}

/// Layer norm of `x` over its last axis with scale `gamma` and shift `beta` (`[d]` each), as
/// one op (see the module comment).
pub fn layer_norm<const D: usize>(
    x: Tensor<D>,
    gamma: Tensor<1>,
    beta: Tensor<1>,
    epsilon: f64,
) -> Tensor<D> {
    Tensor::from_dispatch(<Dispatch as FusedOps>::fused_layer_norm(
        x.into_dispatch(),
        gamma.into_dispatch(),
        beta.into_dispatch(),
        epsilon,
    ))
}

/// burn-nn's `LayerNorm` (the same parameters, initialisation and record, so checkpoints load
/// either way) computed by [`layer_norm`].
#[derive(burn::module::Module, Debug)]
pub struct LayerNorm {
    /// The scale, initialised to ones.
    pub gamma: burn::module::Param<Tensor<1>>,
    /// The shift, initialised to zeros (always present, as burn-nn's default).
    pub beta: Option<burn::module::Param<Tensor<1>>>,
    /// Added to the variance.
    pub epsilon: f64,
}

impl LayerNorm {
    /// A layer norm over `d` features with burn-nn's defaults (`epsilon = 1e-5`).
    pub fn new(d: usize, device: &burn::tensor::Device) -> Self {
        let config = burn::nn::LayerNormConfig::new(d);
        let nn = config.init(device);
        LayerNorm {
            gamma: nn.gamma,
            beta: nn.beta,
            epsilon: config.epsilon,
        }
    }

    /// Normalises the last axis of `x`.
    pub fn forward<const D: usize>(&self, x: Tensor<D>) -> Tensor<D> {
        let gamma = self.gamma.val();
        let beta = match &self.beta {
            Some(b) => b.val(),
            None => gamma.zeros_like(),
        };
        layer_norm(x, gamma, beta, self.epsilon)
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

    /// The fused layer norm and its three gradients agree with burn-nn's `LayerNorm` (the
    /// decomposed ops) with the same weights, on a 3-D input.
    #[test]
    fn fused_layer_norm_matches_burn_nn_and_its_gradients() {
        let device = Device::flex().autodiff();
        device.seed(11);
        let d = 24;
        let gamma: Tensor<1> = Tensor::random([d], Distribution::Uniform(0.5, 1.5), &device);
        let beta: Tensor<1> = Tensor::random([d], Distribution::Uniform(-0.5, 0.5), &device);
        let mut theirs = burn::nn::LayerNormConfig::new(d).init(&device);
        theirs.gamma = burn::module::Param::from_tensor(gamma.clone());
        theirs.beta = Some(burn::module::Param::from_tensor(beta.clone()));
        let ours = super::LayerNorm {
            gamma: burn::module::Param::from_tensor(gamma),
            beta: Some(burn::module::Param::from_tensor(beta)),
            epsilon: 1e-5,
        };
        let x: Tensor<3> = Tensor::random([3, 7, d], Distribution::Normal(1.0, 2.0), &device);
        let w: Tensor<3> = Tensor::random([3, 7, d], Distribution::Default, &device);
        let (xa, xb) = (x.clone().require_grad(), x.require_grad());
        let (ya, yb) = (ours.forward(xa.clone()), theirs.forward(xb.clone()));
        close(&to_vec(ya.clone()), &to_vec(yb.clone()), 1e-5);
        let ga = (ya * w.clone()).sum().backward();
        let gb = (yb * w).sum().backward();
        close(
            &to_vec(xa.grad(&ga).unwrap()),
            &to_vec(xb.grad(&gb).unwrap()),
            1e-4,
        );
        let pa = [ours.gamma.val(), ours.beta.clone().unwrap().val()];
        let pb = [theirs.gamma.val(), theirs.beta.clone().unwrap().val()];
        for (a, b) in pa.into_iter().zip(pb) {
            close(
                &to_vec(a.grad(&ga).unwrap()),
                &to_vec(b.grad(&gb).unwrap()),
                1e-4,
            );
        }
    }

    /// Without autodiff (inference) the fused forward gives zero-mean, unit-variance rows.
    #[test]
    fn fused_layer_norm_without_autodiff_normalises_rows() {
        let device = Device::flex();
        let norm = super::LayerNorm::new(16, &device);
        let x: Tensor<2> = Tensor::random([5, 16], Distribution::Normal(3.0, 2.0), &device);
        let y = norm.forward(x);
        let rows = to_vec(y);
        for r in rows.chunks(16) {
            let mean = r.iter().sum::<f32>() / 16.0;
            let var = r.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / 16.0;
            assert!(
                mean.abs() < 1e-5 && (var - 1.0).abs() < 1e-3,
                "{mean} {var}"
            );
        }
    }

    /// The fused GELU equals burn's exact GELU forward, and autodiff hands the output gradient
    /// to the kernel's exact derivative (burn's own backward is the tanh approximation's).
    #[test]
    fn fused_gelu_matches_burn_forward_and_uses_the_exact_derivative() {
        let device = Device::flex().autodiff();
        device.seed(5);
        let x: Tensor<3> = Tensor::random([2, 9, 13], Distribution::Normal(0.0, 2.0), &device);
        let w: Tensor<3> = Tensor::random([2, 9, 13], Distribution::Default, &device);
        close(
            &to_vec(super::gelu(x.clone())),
            &to_vec(activation::gelu(x.clone())),
            2e-6,
        );
        let xa = x.clone().require_grad();
        let grads = (super::gelu(xa.clone()) * w.clone()).sum().backward();
        let want = super::gelu_cpu::backward(&to_vec(x), &to_vec(w));
        close(&to_vec(xa.grad(&grads).unwrap()), &want, 1e-6);
    }

    /// The standard-op fallbacks (other backends, non-f32 tensors) compute what the kernels
    /// compute: layer norm's output, statistics and three gradients, and GELU's gradient.
    #[test]
    fn decomposed_fallbacks_match_the_kernels() {
        use burn::backend::Flex;
        use burn::backend::flex::FlexTensor;
        use burn::tensor::TensorData;

        use super::{FusedOps, contiguous_f32};

        let host = |t: FlexTensor| {
            let (t, range) = contiguous_f32(t).unwrap();
            t.storage::<f32>()[range].to_vec()
        };
        let mut rng = tvve_geom::SeededRng::new(9);
        let mut draw = |n: usize, lo: f64, hi: f64| -> Vec<f32> {
            (0..n).map(|_| rng.uniform(lo, hi) as f32).collect()
        };
        let t = |v: Vec<f32>, shape: Vec<usize>| FlexTensor::from_data(TensorData::new(v, shape));
        let (x, g) = (draw(6 * 10, -2.0, 3.0), draw(6 * 10, -1.0, 1.0));
        let (gamma, beta) = (draw(10, 0.5, 1.5), draw(10, -0.5, 0.5));
        let x3 = || t(x.clone(), vec![2, 3, 10]);
        let (gm, bt, gr) = (
            || t(gamma.clone(), vec![10]),
            || t(beta.clone(), vec![10]),
            || t(g.clone(), vec![2, 3, 10]),
        );
        let (ya, sa) = <Flex as FusedOps>::fused_layer_norm_with_stats(x3(), gm(), bt(), 1e-5);
        let (yb, sb) = super::decomposed_layer_norm::<Flex>(x3(), gm(), bt(), 1e-5);
        close(&host(ya), &host(yb), 1e-5);
        close(&host(sa.clone()), &host(sb), 1e-5);
        let a = <Flex as FusedOps>::fused_layer_norm_backward(x3(), gm(), sa.clone(), gr());
        let b = super::decomposed_layer_norm_backward::<Flex>(x3(), gm(), sa, gr());
        close(&host(a.0), &host(b.0), 1e-5);
        close(&host(a.1), &host(b.1), 1e-5);
        close(&host(a.2), &host(b.2), 1e-5);
        let da = <Flex as FusedOps>::fused_gelu_backward(x3(), gr());
        let db = super::decomposed_gelu_backward::<Flex>(x3(), gr());
        close(&host(da), &host(db), 1e-6);
    }
}
