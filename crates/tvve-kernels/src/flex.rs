//! The fused ops on burn's `flex` CPU backend: f32 tensors (made contiguous) go to the kernels
//! of [`super::softmax_cpu`], [`super::layer_norm_cpu`], [`super::gelu_cpu`],
//! [`super::tanh_cpu`], [`super::attention_cpu`], [`super::linear_cpu`] and
//! [`super::conv_cpu`]; shapes a kernel does not take fall back to the standard ops.

use burn::backend::flex::FlexTensor;
use burn::backend::ops::{ActivationOps, FloatTensorOps, ModuleOps};
use burn::backend::{Flex, TensorMetadata};
use burn::tensor::{BoolStore, DType, TensorData};

use super::attention_cpu::{self, AttentionDims, Mask};
use super::conv_cpu::{self, ConvDims};
use super::decomposed::{
    decomposed_attention, decomposed_attention_backward, decomposed_conv2d_backward,
    decomposed_gelu_backward, decomposed_layer_norm, decomposed_layer_norm_backward,
    decomposed_linear_backward, decomposed_softmax_backward, decomposed_tanh_backward,
};
use super::{
    FusedOps, InferencePrecision, conv_options, gelu_cpu, layer_norm_cpu, linear_bf16, linear_cpu,
    softmax_cpu, tanh_cpu,
};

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

/// A contiguous copy-free byte view of a one-byte boolean tensor.
fn contiguous_flags(t: FlexTensor) -> Option<(FlexTensor, std::ops::Range<usize>)> {
    if !matches!(t.dtype(), DType::Bool(BoolStore::Native | BoolStore::U8)) {
        return None;
    }
    let t = t.to_contiguous();
    let (start, end) = t.layout().contiguous_offsets()?;
    Some((t, start..end))
}

/// A kernel's output as a tensor.
fn tensor(values: Vec<f32>, shape: impl Into<burn::tensor::Shape>) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(values, shape.into()))
}

/// `kernel` over the values of an f32 tensor, shaped like it (none: not f32).
fn map_f32(x: &FlexTensor, kernel: impl Fn(&[f32]) -> Vec<f32>) -> Option<FlexTensor> {
    let (xc, range) = contiguous_f32(x.clone())?;
    Some(tensor(kernel(&xc.storage::<f32>()[range]), x.shape()))
}

/// `kernel` over the values of two f32 tensors of one shape, shaped like them (none: not f32,
/// or the shapes differ).
fn zip_f32(
    a: &FlexTensor,
    b: &FlexTensor,
    kernel: impl Fn(&[f32], &[f32]) -> Vec<f32>,
) -> Option<FlexTensor> {
    if a.shape() != b.shape() {
        return None;
    }
    let ((ac, ra), (bc, rb)) = (contiguous_f32(a.clone())?, contiguous_f32(b.clone())?);
    let values = kernel(&ac.storage::<f32>()[ra], &bc.storage::<f32>()[rb]);
    Some(tensor(values, a.shape()))
}

/// The kernel's view of an attention call, when the kernel takes it: f32 `[batch, s, d]`
/// operands with `d` a multiple of `heads`, no empty axis, and a one-byte mask of
/// `[batch, 1 or s1, s2]`.
struct AttentionCall {
    dims: AttentionDims,
    q: (FlexTensor, std::ops::Range<usize>),
    k: (FlexTensor, std::ops::Range<usize>),
    v: (FlexTensor, std::ops::Range<usize>),
    mask: Option<((FlexTensor, std::ops::Range<usize>), usize)>,
}

impl AttentionCall {
    fn new(
        q: &FlexTensor,
        k: &FlexTensor,
        v: &FlexTensor,
        mask: &FlexTensor,
        heads: usize,
    ) -> Option<Self> {
        let (qs, ks) = (q.shape(), k.shape());
        if qs.num_dims() != 3 || ks.num_dims() != 3 || v.shape() != ks {
            return None;
        }
        let ([batch, s1, d], [kb, s2, kd]) = (qs.dims(), ks.dims());
        if kb != batch || kd != d || heads == 0 || !d.is_multiple_of(heads) {
            return None;
        }
        if batch * s1 * s2 * d == 0 {
            return None;
        }
        let [mb, rows, ms2] = mask.shape().dims();
        if mb != batch || ms2 != s2 || !(rows == 1 || rows == s1) {
            return None;
        }
        let (flags, range) = contiguous_flags(mask.clone())?;
        // A mask that ignores nothing (the view-local blocks) skips the per-score test.
        let any = flags.storage::<u8>()[range.clone()].iter().any(|&f| f != 0);
        let mask = any.then_some(((flags, range), rows));
        Some(AttentionCall {
            dims: AttentionDims {
                batch,
                s1,
                s2,
                heads,
                dk: d / heads,
            },
            q: contiguous_f32(q.clone())?,
            k: contiguous_f32(k.clone())?,
            v: contiguous_f32(v.clone())?,
            mask,
        })
    }

    fn operands(&self) -> (&[f32], &[f32], &[f32]) {
        fn view((t, r): &(FlexTensor, std::ops::Range<usize>)) -> &[f32] {
            &t.storage::<f32>()[r.clone()]
        }
        (view(&self.q), view(&self.k), view(&self.v))
    }

    fn mask(&self) -> Option<Mask<'_>> {
        self.mask.as_ref().map(|((t, r), rows)| Mask {
            masked: &t.storage::<u8>()[r.clone()],
            rows: *rows,
        })
    }

    fn output_shape(&self) -> [usize; 3] {
        let d = &self.dims;
        [d.batch, d.s1, d.heads * d.dk]
    }

    /// The output (inference: the probabilities are not kept).
    fn output(&self) -> FlexTensor {
        let (out, _) = attention_cpu::forward(self.dims, self.operands(), self.mask(), false);
        tensor(out, self.output_shape())
    }

    /// The output and the score rows' statistics (training), `[batch * heads, s1, 2]`:
    /// each row's max and `1 / sum`.
    fn output_and_stats(&self) -> (FlexTensor, FlexTensor) {
        let (out, stats) = attention_cpu::forward(self.dims, self.operands(), self.mask(), true);
        let d = &self.dims;
        (
            tensor(out, self.output_shape()),
            tensor(stats, [d.batch * d.heads, d.s1, 2]),
        )
    }
}

/// `(d_in, d_out)` of a linear layer the kernel takes: a `[d_in, d_out]` weight, neither empty,
/// matching the last axis of `x`.
fn linear_dims(xs: &burn::tensor::Shape, ws: &burn::tensor::Shape) -> Option<(usize, usize)> {
    let fits = ws.num_dims() == 2
        && xs.num_dims() >= 1
        && xs[xs.num_dims() - 1] == ws[0]
        && ws[0] * ws[1] > 0;
    fits.then(|| (ws[0], ws[1]))
}

/// The output shape of a linear layer: `x`'s with the last axis `d_out` wide.
fn with_last(shape: &burn::tensor::Shape, d_out: usize) -> Vec<usize> {
    let mut dims = shape.to_vec();
    if let Some(last) = dims.last_mut() {
        *last = d_out;
    }
    dims
}

/// The kernel's sizes for `x: [batch, c_in, h, w]` and `weight: [c_out, c_in, kh, kw]`, if it
/// takes them (non-empty, matching channels, a kernel that fits the padded input).
fn conv_dims(
    x: &burn::tensor::Shape,
    w: &burn::tensor::Shape,
    stride: usize,
    pad: usize,
) -> Option<ConvDims> {
    let ([batch, c_in, h, wd], [c_out, c_w, kh, kw]) = (x.dims::<4>(), w.dims::<4>());
    let d = ConvDims {
        batch,
        c_in,
        h,
        w: wd,
        c_out,
        kh,
        kw,
        stride,
        pad,
    };
    let sizes = [batch, c_in, h, wd, c_out];
    (c_w == c_in && sizes.iter().all(|&n| n > 0) && d.output().is_some()).then_some(d)
}

impl FusedOps for Flex {
    fn fused_linear(x: FlexTensor, w: FlexTensor, b: FlexTensor) -> FlexTensor {
        let xs = x.shape();
        if let Some((d_in, d_out)) = linear_dims(&xs, &w.shape())
            && b.shape().num_elements() == d_out
            && let (Some((xc, rx)), Some((wc, rw)), Some((bc, rb))) = (
                contiguous_f32(x.clone()),
                contiguous_f32(w.clone()),
                contiguous_f32(b.clone()),
            )
        {
            let rows = xs.num_elements() / d_in;
            let forward = match InferencePrecision::active() {
                InferencePrecision::Bf16 if rows >= linear_bf16::MIN_ROWS => linear_bf16::forward,
                _ => linear_cpu::forward,
            };
            let y = forward(
                &xc.storage::<f32>()[rx],
                &wc.storage::<f32>()[rw],
                &bc.storage::<f32>()[rb],
                d_in,
                d_out,
            );
            return tensor(y, with_last(&xs, d_out));
        }
        <Self as ModuleOps<Self>>::linear(x, w, Some(b))
    }

    fn fused_linear_backward(
        x: FlexTensor,
        w: FlexTensor,
        g: FlexTensor,
    ) -> (FlexTensor, FlexTensor, FlexTensor) {
        let (xs, ws) = (x.shape(), w.shape());
        if let Some((d_in, d_out)) = linear_dims(&xs, &ws)
            && g.shape().to_vec() == with_last(&xs, d_out)
            && let (Some((xc, rx)), Some((wc, rw)), Some((gc, rg))) = (
                contiguous_f32(x.clone()),
                contiguous_f32(w.clone()),
                contiguous_f32(g.clone()),
            )
        {
            let (dx, dw, db) = linear_cpu::backward(
                &xc.storage::<f32>()[rx],
                &wc.storage::<f32>()[rw],
                &gc.storage::<f32>()[rg],
                d_in,
                d_out,
            );
            return (tensor(dx, xs), tensor(dw, ws), tensor(db, [d_out]));
        }
        decomposed_linear_backward::<Self>(x, w, g)
    }

    fn fused_conv2d(
        x: FlexTensor,
        w: FlexTensor,
        b: FlexTensor,
        stride: usize,
        padding: usize,
    ) -> FlexTensor {
        if let Some(d) = conv_dims(&x.shape(), &w.shape(), stride, padding)
            && b.shape().num_elements() == d.c_out
            && let (Some((xc, rx)), Some((wc, rw)), Some((bc, rb))) = (
                contiguous_f32(x.clone()),
                contiguous_f32(w.clone()),
                contiguous_f32(b.clone()),
            )
            && let Some((ho, wo)) = d.output()
        {
            let y = conv_cpu::forward(
                &d,
                &xc.storage::<f32>()[rx],
                &wc.storage::<f32>()[rw],
                &bc.storage::<f32>()[rb],
            );
            return tensor(y, [d.batch, d.c_out, ho, wo]);
        }
        <Self as ModuleOps<Self>>::conv2d(x, w, Some(b), conv_options(stride, padding))
    }

    fn fused_conv2d_backward(
        x: FlexTensor,
        w: FlexTensor,
        b: FlexTensor,
        g: FlexTensor,
        stride: usize,
        padding: usize,
        need_dx: bool,
    ) -> (FlexTensor, FlexTensor, FlexTensor) {
        let (xs, ws) = (x.shape(), w.shape());
        if let Some(d) = conv_dims(&xs, &ws, stride, padding)
            && let Some((ho, wo)) = d.output()
            && g.shape().to_vec() == [d.batch, d.c_out, ho, wo]
            && let (Some((xc, rx)), Some((wc, rw)), Some((gc, rg))) = (
                contiguous_f32(x.clone()),
                contiguous_f32(w.clone()),
                contiguous_f32(g.clone()),
            )
        {
            let (dx, dw, db) = conv_cpu::backward(
                &d,
                &xc.storage::<f32>()[rx],
                &wc.storage::<f32>()[rw],
                &gc.storage::<f32>()[rg],
                need_dx,
            );
            let dx_shape = if need_dx { xs } else { [0].into() };
            return (tensor(dx, dx_shape), tensor(dw, ws), tensor(db, [d.c_out]));
        }
        decomposed_conv2d_backward::<Self>(x, w, b, g, conv_options(stride, padding))
    }

    fn fused_attention(
        q: FlexTensor,
        k: FlexTensor,
        v: FlexTensor,
        mask: FlexTensor,
        heads: usize,
    ) -> FlexTensor {
        match AttentionCall::new(&q, &k, &v, &mask, heads) {
            Some(call) => call.output(),
            None => decomposed_attention::<Self>(q, k, v, mask, heads).0,
        }
    }

    fn fused_attention_for_backward(
        q: FlexTensor,
        k: FlexTensor,
        v: FlexTensor,
        mask: FlexTensor,
        heads: usize,
    ) -> (FlexTensor, FlexTensor) {
        match AttentionCall::new(&q, &k, &v, &mask, heads) {
            Some(call) => call.output_and_stats(),
            None => decomposed_attention::<Self>(q, k, v, mask, heads),
        }
    }

    /// Takes the kernel's row statistics (rank 3, see [`AttentionCall::output_and_stats`]) or
    /// the decomposed form's probabilities (rank 4).
    fn fused_attention_backward(
        q: FlexTensor,
        k: FlexTensor,
        v: FlexTensor,
        saved: FlexTensor,
        mask: FlexTensor,
        g: FlexTensor,
        heads: usize,
    ) -> (FlexTensor, FlexTensor, FlexTensor) {
        let has_stats = saved.shape().num_dims() == 3;
        let call = AttentionCall::new(&q, &k, &v, &mask, heads);
        let shapes_match = g.shape() == q.shape();
        match (
            call,
            contiguous_f32(saved.clone()),
            contiguous_f32(g.clone()),
        ) {
            (Some(call), Some((st, rs)), Some((g, rg))) if shapes_match && has_stats => {
                let (dq, dk, dv) = attention_cpu::backward(
                    call.dims,
                    call.operands(),
                    &st.storage::<f32>()[rs],
                    call.mask(),
                    &g.storage::<f32>()[rg],
                );
                (
                    tensor(dq, q.shape()),
                    tensor(dk, k.shape()),
                    tensor(dv, v.shape()),
                )
            }
            _ => {
                // The kernel's statistics without the kernel (not reachable for inputs its
                // forward took): the probabilities again from the decomposed form.
                let p = if has_stats {
                    decomposed_attention::<Self>(
                        q.clone(),
                        k.clone(),
                        v.clone(),
                        mask.clone(),
                        heads,
                    )
                    .1
                } else {
                    saved
                };
                decomposed_attention_backward::<Self>([q, k, v], p, mask, g, heads)
            }
        }
    }

    fn fused_softmax(x: FlexTensor, dim: usize) -> FlexTensor {
        let (len, inner) = around_axis(&x.shape(), dim);
        map_f32(&x, |v| softmax_cpu::forward(v, len, inner))
            .unwrap_or_else(|| <Self as ActivationOps<Self>>::softmax(x, dim))
    }

    fn fused_softmax_backward(y: FlexTensor, g: FlexTensor, dim: usize) -> FlexTensor {
        let (len, inner) = around_axis(&y.shape(), dim);
        zip_f32(&y, &g, |y, g| softmax_cpu::backward(y, g, len, inner))
            .unwrap_or_else(|| decomposed_softmax_backward::<Self>(y, g, dim))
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
                (tensor(y, shape), tensor(stats, [2 * rows]))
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
                (tensor(dx, shape), tensor(dgamma, [d]), tensor(dbeta, [d]))
            }
            _ => decomposed_layer_norm_backward::<Self>(x, gamma, stats, g),
        }
    }

    fn fused_tanh(x: FlexTensor) -> FlexTensor {
        map_f32(&x, tanh_cpu::forward)
            .unwrap_or_else(|| <Self as FloatTensorOps<Self>>::float_tanh(x))
    }

    fn fused_tanh_backward(y: FlexTensor, g: FlexTensor) -> FlexTensor {
        zip_f32(&y, &g, tanh_cpu::backward)
            .unwrap_or_else(|| decomposed_tanh_backward::<Self>(y, g))
    }

    fn fused_gelu(x: FlexTensor) -> FlexTensor {
        map_f32(&x, gelu_cpu::forward).unwrap_or_else(|| <Self as ActivationOps<Self>>::gelu(x))
    }

    fn fused_gelu_backward(x: FlexTensor, g: FlexTensor) -> FlexTensor {
        zip_f32(&x, &g, gelu_cpu::backward)
            .unwrap_or_else(|| decomposed_gelu_backward::<Self>(x, g))
    }
}
