//! tvve's hand-written CPU kernels as a burn backend extension: the ops a transformer step
//! spends its time in, each as one differentiable op with a kernel on burn's `flex` CPU backend,
//! a hand-written backward under autodiff, and a standard-op body that every other backend runs.
//!
//! Softmax: under burn's autodiff decorator a softmax is recorded as its five-op decomposition
//! (max, subtract, exp, sum, divide; `burn-backend`'s default `ActivationOps::softmax`), so every
//! attention layer makes several passes over its `[batch, heads, queries, keys]` scores forward
//! and more backward, with a scalar `expf` per element; `perf` put those element-wise passes,
//! the exponentials and the page faults of their buffers at about half of a `small` training
//! step. Here the forward is one kernel per softmax group ([`softmax_cpu`] on `flex`) and the
//! backward is the closed form `dx = y * (g - sum(g * y))` over the softmax axis, with `y` kept
//! from the forward, also one kernel. Inference (no autodiff) gets the same forward.
//!
//! Layer norm the same way ([`layer_norm`], [`LayerNorm`]): one kernel forward that keeps each
//! row's mean and inverse standard deviation, one kernel backward for the input, scale and
//! shift gradients ([`layer_norm_cpu`]); GELU ([`gelu`]), one pass each way with the exact
//! derivative ([`gelu_cpu`]); and `tanh` ([`tanh`], [`tanh_cpu`]).
//!
//! Attention ([`attention`]) and linear layers ([`linear`], [`Linear`]) are one op each too,
//! running their products as `gemm` calls on strided views of the operands into buffers that
//! are never zeroed ([`attention_cpu`], [`linear_cpu`]): no head-split copies, no extra passes
//! over the scores, no bias added afterwards. So are the MVT's convolutions ([`conv2d`]):
//! `im2col` + `gemm` per image on every thread ([`conv_cpu`]).
//!
//! A step runs on rayon's pool ([`on_compute_pool`]), so that the kernels' parallel loops start
//! from inside it.
//!
//! Inference may run the linear layers in bf16 ([`set_inference_precision`], [`linear_bf16`]:
//! AVX-512 BF16 dot products, f32 sums); training is always f32.
//!
//! The vectorised loops are compiled at every SIMD level and run at `tvve_simd`'s active one
//! (`TVVE_SIMD=portable|avx2|avx512` forces one; the matrix products are `gemm`'s, which
//! chooses its own instructions: AVX-512 where the CPU has avx512f).
//!
//! Here: the [`FusedOps`] trait and the tensor-level functions. Its implementations live beside
//! it: `flex` (the kernels), `autodiff` (the backward nodes), `decomposed` (the standard-op
//! bodies other backends run); `modules` has the burn-nn-compatible layers, `host` the host-side
//! tensor helpers.

#![warn(missing_docs)]

mod attention_cpu;
mod autodiff;
mod conv_cpu;
mod decomposed;
mod exp;
mod flex;
mod gelu_cpu;
mod gemm;
mod host;
mod layer_norm_cpu;
mod linear_bf16;
mod linear_cpu;
mod modules;
mod pool;
mod precision;
mod simd;
mod softmax_cpu;
mod tanh_cpu;

use burn::backend::ops::{ActivationOps, FloatTensorOps, ModuleOps};
use burn::backend::tensor::{BoolTensor, FloatTensor};
use burn::backend::{Backend, Dispatch, backend_extension};
use burn::nn::PaddingConfig2d;
use burn::nn::conv::Conv2d;
use burn::tensor::ops::ConvOptions;
use burn::tensor::{Bool, Tensor};

use decomposed::{
    decomposed_attention, decomposed_attention_backward, decomposed_conv2d_backward,
    decomposed_gelu_backward, decomposed_layer_norm, decomposed_layer_norm_backward,
    decomposed_linear_backward, decomposed_softmax_backward, decomposed_tanh_backward,
};
pub use host::{all_false, to_vec};
pub use modules::{LayerNorm, Linear};
pub use pool::on_compute_pool;
pub use precision::{InferencePrecision, PrecisionError, set_inference_precision};

/// The score given to masked (query, key) pairs before the softmax (burn-nn's `min_float`).
pub const MASKED_SCORE: f32 = -1.0e4;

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
        decomposed_softmax_backward::<Self>(y, g, dim)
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

    /// `tanh`, element-wise.
    fn fused_tanh(x: FloatTensor<Self>) -> FloatTensor<Self> {
        <Self as FloatTensorOps<Self>>::float_tanh(x)
    }

    /// The input gradient of [`FusedOps::fused_tanh`] from its output `y`: `g (1 - y^2)`.
    fn fused_tanh_backward(y: FloatTensor<Self>, g: FloatTensor<Self>) -> FloatTensor<Self> {
        decomposed_tanh_backward::<Self>(y, g)
    }

    /// Scaled dot-product attention of `heads` heads: queries `q: [batch, s1, d]` over keys and
    /// values `k, v: [batch, s2, d]`, each `d = heads * dk` wide with head `h` in columns
    /// `h dk .. (h + 1) dk` (a linear projection's output, unsplit). `mask: [batch, 1 or s1,
    /// s2]`, true = the pair is ignored (its score set to [`MASKED_SCORE`]); always given,
    /// because burn's extension macro passes only float tensors through an `Option`. Returns
    /// `softmax(q k^T / sqrt(dk)) v` with the heads merged back, `[batch, s1, d]`.
    fn fused_attention(
        q: FloatTensor<Self>,
        k: FloatTensor<Self>,
        v: FloatTensor<Self>,
        mask: BoolTensor<Self>,
        heads: usize,
    ) -> FloatTensor<Self> {
        decomposed_attention::<Self>(q, k, v, mask, heads).0
    }

    /// [`FusedOps::fused_attention`] for training: the output and what the backward needs.
    /// Here the probabilities `[batch, heads, s1, s2]`; a backend may keep less (the `flex`
    /// kernel keeps each score row's max and `1 / sum` and recomputes them).
    fn fused_attention_for_backward(
        q: FloatTensor<Self>,
        k: FloatTensor<Self>,
        v: FloatTensor<Self>,
        mask: BoolTensor<Self>,
        heads: usize,
    ) -> (FloatTensor<Self>, FloatTensor<Self>) {
        decomposed_attention::<Self>(q, k, v, mask, heads)
    }

    /// The gradients `(dq, dk, dv)` of an attention from its inputs, what the forward kept
    /// (`saved`, from [`FusedOps::fused_attention_for_backward`]) and the output gradient `g`.
    fn fused_attention_backward(
        q: FloatTensor<Self>,
        k: FloatTensor<Self>,
        v: FloatTensor<Self>,
        saved: FloatTensor<Self>,
        mask: BoolTensor<Self>,
        g: FloatTensor<Self>,
        heads: usize,
    ) -> (FloatTensor<Self>, FloatTensor<Self>, FloatTensor<Self>) {
        decomposed_attention_backward::<Self>([q, k, v], saved, mask, g, heads)
    }

    /// `x w + b` over the last axis of `x: [..., d_in]`, with `w: [d_in, d_out]` and
    /// `b: [d_out]` (burn's `linear`; the bias is not optional because burn's extension macro
    /// passes `Option`s of tensors through unconverted).
    fn fused_linear(
        x: FloatTensor<Self>,
        w: FloatTensor<Self>,
        b: FloatTensor<Self>,
    ) -> FloatTensor<Self> {
        <Self as ModuleOps<Self>>::linear(x, w, Some(b))
    }

    /// The gradients `(dx, dw, db)` of [`FusedOps::fused_linear`] from its input, its weight
    /// and the output gradient `g`.
    fn fused_linear_backward(
        x: FloatTensor<Self>,
        w: FloatTensor<Self>,
        g: FloatTensor<Self>,
    ) -> (FloatTensor<Self>, FloatTensor<Self>, FloatTensor<Self>) {
        decomposed_linear_backward::<Self>(x, w, g)
    }

    /// A 2-D convolution of `x: [batch, c_in, h, w]` with `weight: [c_out, c_in, kh, kw]` and
    /// `bias: [c_out]`: one group, no dilation, `stride` and zero `padding` on both axes.
    fn fused_conv2d(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        stride: usize,
        padding: usize,
    ) -> FloatTensor<Self> {
        <Self as ModuleOps<Self>>::conv2d(x, weight, Some(bias), conv_options(stride, padding))
    }

    /// The gradients `(dx, dweight, dbias)` of [`FusedOps::fused_conv2d`] for the output
    /// gradient `g`. Without `need_dx` the first may be left empty (the input of a first
    /// layer, rendered images, needs no gradient).
    fn fused_conv2d_backward(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        g: FloatTensor<Self>,
        stride: usize,
        padding: usize,
        need_dx: bool,
    ) -> (FloatTensor<Self>, FloatTensor<Self>, FloatTensor<Self>) {
        let _ = need_dx;
        decomposed_conv2d_backward::<Self>(x, weight, bias, g, conv_options(stride, padding))
    }
}

/// burn's options for [`FusedOps::fused_conv2d`]'s convolutions.
fn conv_options(stride: usize, padding: usize) -> ConvOptions<2> {
    ConvOptions::new([stride; 2], [padding; 2], [1, 1], 1)
}

/// burn's cubecl backend (wgpu on Vulkan here) runs the standard-op bodies.
#[cfg(feature = "vulkan")]
impl FusedOps for burn::backend::Cube {}

/// GELU as one op with its exact derivative (see the module comment).
pub fn gelu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    Tensor::from_dispatch(<Dispatch as FusedOps>::fused_gelu(x.into_dispatch()))
}

/// `tanh` as one op with the backward `g (1 - y^2)` (see [`tanh_cpu`]).
pub fn tanh<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    Tensor::from_dispatch(<Dispatch as FusedOps>::fused_tanh(x.into_dispatch()))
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

/// Scaled dot-product attention of `heads` heads over unsplit projections (see
/// [`FusedOps::fused_attention`]), as one op: `q: [batch, s1, d]`, `k, v: [batch, s2, d]`,
/// `mask: [batch, 1 or s1, s2]` (true = ignored; none = no key is ignored).
pub fn attention(
    q: Tensor<3>,
    k: Tensor<3>,
    v: Tensor<3>,
    mask: Option<Tensor<3, Bool>>,
    heads: usize,
) -> Tensor<3> {
    let [b, _, _] = q.dims();
    let s2 = k.dims()[1];
    let mask = mask.unwrap_or_else(|| all_false([b, 1, s2], &q.device()));
    Tensor::from_dispatch(<Dispatch as FusedOps>::fused_attention(
        q.into_dispatch(),
        k.into_dispatch(),
        v.into_dispatch(),
        mask.into_dispatch(),
        heads,
    ))
}

/// `x w (+ b)` over the last axis of `x`, as one op with a bias (see
/// [`FusedOps::fused_linear`]), burn's `linear` without one.
pub fn linear<const D: usize>(x: Tensor<D>, w: Tensor<2>, b: Option<Tensor<1>>) -> Tensor<D> {
    match b {
        Some(b) => Tensor::from_dispatch(<Dispatch as FusedOps>::fused_linear(
            x.into_dispatch(),
            w.into_dispatch(),
            b.into_dispatch(),
        )),
        None => burn::tensor::module::linear(x, w, None),
    }
}

/// burn-nn's `Conv2d::forward` as one op ([`FusedOps::fused_conv2d`]) where the layer fits it
/// (one group, no dilation, equal strides, the same explicit padding on every side or none, a
/// bias); any other layer runs burn-nn's own forward.
pub fn conv2d(layer: &Conv2d, x: Tensor<4>) -> Tensor<4> {
    let padding = match layer.padding {
        PaddingConfig2d::Valid => Some(0),
        PaddingConfig2d::Explicit(a, b, c, d) if [b, c, d] == [a; 3] => Some(a),
        _ => None,
    };
    let plain = layer.groups == 1 && layer.dilation == [1, 1] && layer.stride[0] == layer.stride[1];
    match (&layer.bias, padding) {
        (Some(bias), Some(padding)) if plain => {
            Tensor::from_dispatch(<Dispatch as FusedOps>::fused_conv2d(
                x.into_dispatch(),
                layer.weight.val().into_dispatch(),
                bias.val().into_dispatch(),
                layer.stride[0],
                padding,
            ))
        }
        _ => layer.forward(x),
    }
}

/// `softmax(x)` along `dim`, as one op (see the module comment).
pub fn softmax<const D: usize>(x: Tensor<D>, dim: usize) -> Tensor<D> {
    Tensor::from_dispatch(<Dispatch as FusedOps>::fused_softmax(
        x.into_dispatch(),
        dim,
    ))
}

/// Asserts that `a` and `b` agree element by element within `tol` (relative above 1 in
/// magnitude), naming `what` and the first element that does not.
#[cfg(test)]
pub(crate) fn assert_close(a: &[f32], b: &[f32], tol: f32, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: sizes");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * y.abs().max(1.0),
            "{what}[{i}]: {x} vs {y}"
        );
    }
}

#[cfg(test)]
mod tests {
    fn close(a: &[f32], b: &[f32], tol: f32) {
        super::assert_close(a, b, tol, "element");
    }

    /// The standard-op fallbacks (other backends, non-f32 tensors) compute what the kernels
    /// compute: layer norm's output, statistics and three gradients, and GELU's and `tanh`'s
    /// gradients.
    #[test]
    fn decomposed_fallbacks_match_the_kernels() {
        use burn::backend::Flex;
        use burn::backend::flex::FlexTensor;
        use burn::tensor::TensorData;

        use super::FusedOps;
        use super::flex::contiguous_f32;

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
        let (yb, sb) = super::decomposed::decomposed_layer_norm::<Flex>(x3(), gm(), bt(), 1e-5);
        close(&host(ya), &host(yb), 1e-5);
        close(&host(sa.clone()), &host(sb), 1e-5);
        let a = <Flex as FusedOps>::fused_layer_norm_backward(x3(), gm(), sa.clone(), gr());
        let b = super::decomposed::decomposed_layer_norm_backward::<Flex>(x3(), gm(), sa, gr());
        close(&host(a.0), &host(b.0), 1e-5);
        close(&host(a.1), &host(b.1), 1e-5);
        close(&host(a.2), &host(b.2), 1e-5);
        let da = <Flex as FusedOps>::fused_gelu_backward(x3(), gr());
        let db = super::decomposed::decomposed_gelu_backward::<Flex>(x3(), gr());
        close(&host(da), &host(db), 1e-6);
        let y = || t(x.iter().map(|v| v.tanh()).collect(), vec![2, 3, 10]);
        let ta = <Flex as FusedOps>::fused_tanh_backward(y(), gr());
        let tb = super::decomposed::decomposed_tanh_backward::<Flex>(y(), gr());
        close(&host(ta), &host(tb), 1e-6);
    }
}
