//! The fused ops' standard-op bodies: what a backend without a kernel runs (the cubecl backend of
//! the `vulkan` feature, and `flex` on inputs its kernels do not take), and what the kernels'
//! tests hold them to.

use burn::backend::Backend;
use burn::backend::TensorMetadata;
use burn::backend::ops::ModuleOps;
use burn::backend::tensor::{BoolTensor, FloatTensor};

use super::{FusedOps, MASKED_SCORE};

/// [`super::FusedOps::fused_gelu_backward`] from the backend's standard ops.
pub(super) fn decomposed_gelu_backward<B: Backend>(
    x: FloatTensor<B>,
    g: FloatTensor<B>,
) -> FloatTensor<B> {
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

/// [`super::FusedOps::fused_layer_norm_with_stats`] from the backend's standard ops.
pub(super) fn decomposed_layer_norm<B: Backend>(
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

/// [`super::FusedOps::fused_layer_norm_backward`] from the backend's standard ops.
pub(super) fn decomposed_layer_norm_backward<B: Backend>(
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

/// `[batch, s, heads * dk]` -> `[batch, heads, s, dk]`.
fn split_heads<B: Backend>(x: FloatTensor<B>, heads: usize) -> FloatTensor<B> {
    let [b, s, d] = x.shape().dims();
    B::float_swap_dims(B::float_reshape(x, [b, s, heads, d / heads].into()), 1, 2)
}

/// `[batch, heads, s, dk]` -> `[batch, s, heads * dk]`.
fn merge_heads<B: Backend>(x: FloatTensor<B>) -> FloatTensor<B> {
    let [b, h, s, dk] = x.shape().dims();
    B::float_reshape(B::float_swap_dims(x, 1, 2), [b, s, h * dk].into())
}

/// A `[batch, 1 or s1, s2]` mask broadcast to the scores' `[batch, heads, s1, s2]`.
fn expand_mask<B: Backend>(mask: BoolTensor<B>, scores: &FloatTensor<B>) -> BoolTensor<B> {
    let shape = scores.shape();
    let [b, rows, s2] = mask.shape().dims();
    B::bool_expand(B::bool_reshape(mask, [b, 1, rows, s2].into()), shape)
}

/// [`FusedOps::fused_attention_for_backward`] from the backend's standard ops (burn-nn's
/// `MultiHeadAttention` without its projections).
pub(super) fn decomposed_attention<B: FusedOps>(
    q: FloatTensor<B>,
    k: FloatTensor<B>,
    v: FloatTensor<B>,
    mask: BoolTensor<B>,
    heads: usize,
) -> (FloatTensor<B>, FloatTensor<B>) {
    let dk = q.shape()[2] / heads;
    let (q, k, v) = (
        split_heads::<B>(q, heads),
        split_heads::<B>(k, heads),
        split_heads::<B>(v, heads),
    );
    let scores = B::float_mul_scalar(
        B::float_matmul(q, B::float_swap_dims(k, 2, 3)),
        (1.0 / (dk as f64).sqrt()).into(),
    );
    let mask = expand_mask::<B>(mask, &scores);
    let scores = B::float_mask_fill(scores, mask, f64::from(MASKED_SCORE).into());
    let p = B::fused_softmax(scores, 3);
    (merge_heads::<B>(B::float_matmul(p.clone(), v)), p)
}

/// [`FusedOps::fused_attention_backward`] from the backend's standard ops.
pub(super) fn decomposed_attention_backward<B: FusedOps>(
    [q, k, v]: [FloatTensor<B>; 3],
    p: FloatTensor<B>,
    mask: BoolTensor<B>,
    g: FloatTensor<B>,
    heads: usize,
) -> (FloatTensor<B>, FloatTensor<B>, FloatTensor<B>) {
    let dk = q.shape()[2] / heads;
    let split = |x| split_heads::<B>(x, heads);
    let (q, k, v, g) = (split(q), split(k), split(v), split(g));
    let dv = B::float_matmul(B::float_swap_dims(p.clone(), 2, 3), g.clone());
    let dp = B::float_matmul(g, B::float_swap_dims(v, 2, 3));
    let ds = B::fused_softmax_backward(p, dp, 3);
    let mask = expand_mask::<B>(mask, &ds);
    let ds = B::float_mask_fill(ds, mask, 0.0.into());
    let ds = B::float_mul_scalar(ds, (1.0 / (dk as f64).sqrt()).into());
    let dq = B::float_matmul(ds.clone(), k);
    let dkey = B::float_matmul(B::float_swap_dims(ds, 2, 3), q);
    (
        merge_heads::<B>(dq),
        merge_heads::<B>(dkey),
        merge_heads::<B>(dv),
    )
}

/// [`FusedOps::fused_linear_backward`] from the backend's own linear backward ops.
pub(super) fn decomposed_linear_backward<B: Backend>(
    x: FloatTensor<B>,
    w: FloatTensor<B>,
    g: FloatTensor<B>,
) -> (FloatTensor<B>, FloatTensor<B>, FloatTensor<B>) {
    (
        <B as ModuleOps<B>>::linear_x_backward(w, g.clone()),
        <B as ModuleOps<B>>::linear_weight_backward(x, g.clone()),
        <B as ModuleOps<B>>::linear_bias_backward(g),
    )
}

/// [`super::FusedOps::fused_conv2d_backward`] from the backend's own convolution backwards.
pub(super) fn decomposed_conv2d_backward<B: Backend>(
    x: FloatTensor<B>,
    weight: FloatTensor<B>,
    bias: FloatTensor<B>,
    g: FloatTensor<B>,
    options: burn::tensor::ops::ConvOptions<2>,
) -> (FloatTensor<B>, FloatTensor<B>, FloatTensor<B>) {
    let dx = B::conv2d_x_backward(x.clone(), weight.clone(), g.clone(), options.clone());
    let dweight = B::conv2d_weight_backward(x.clone(), weight, g.clone(), options);
    let dbias = B::conv2d_bias_backward(x, bias, g);
    (dx, dweight, dbias)
}

/// [`super::FusedOps::fused_tanh_backward`] from the backend's standard ops: `g (1 - y^2)`.
pub(super) fn decomposed_tanh_backward<B: Backend>(
    y: FloatTensor<B>,
    g: FloatTensor<B>,
) -> FloatTensor<B> {
    let y2 = B::float_mul(y.clone(), y);
    B::float_mul(g, B::float_neg(B::float_add_scalar(y2, (-1.0).into())))
}

/// [`super::FusedOps::fused_softmax_backward`] from the backend's standard ops:
/// `y (g - sum(g y))` along `dim`.
pub(super) fn decomposed_softmax_backward<B: Backend>(
    y: FloatTensor<B>,
    g: FloatTensor<B>,
    dim: usize,
) -> FloatTensor<B> {
    let dot = B::float_sum_dim(B::float_mul(g.clone(), y.clone()), dim);
    B::float_mul(B::float_sub(g, dot), y)
}
