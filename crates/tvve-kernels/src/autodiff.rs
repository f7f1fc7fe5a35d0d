//! The fused ops under burn's autodiff decorator: each records one node whose backward is the
//! closed form (softmax `y (g - sum(g y))`, layer norm's three gradients, GELU's exact
//! derivative), computed by the inner backend's own fused op.

use burn::backend::autodiff::Autodiff;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind, unary};
use burn::backend::tensor::{BoolTensor, FloatTensor};

use super::FusedOps;

/// Hands each tracked parent (`ops.parents`) its gradient, in order (a macro: burn does not
/// export the parents' node type).
macro_rules! register {
    ($grads:expr, $parents:expr, $gradients:expr) => {
        for (node, grad) in $parents.into_iter().zip($gradients) {
            if let Some(node) = node {
                $grads.register::<B>(node.id, grad);
            }
        }
    };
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

    fn fused_attention(
        q: FloatTensor<Self>,
        k: FloatTensor<Self>,
        v: FloatTensor<Self>,
        mask: BoolTensor<Self>,
        heads: usize,
    ) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct AttentionOp;

        /// The inputs, what the forward kept for the backward, the mask and the number of heads.
        type AttentionState<B> = ([FloatTensor<B>; 3], FloatTensor<B>, BoolTensor<B>, usize);

        impl<B: FusedOps> Backward<B, 3> for AttentionOp {
            type State = AttentionState<B>;

            fn backward(
                self,
                ops: Ops<Self::State, 3>,
                grads: &mut Gradients,
                _checkpointer: &mut Checkpointer,
            ) {
                let g = grads.consume::<B>(&ops.node);
                let ([q, k, v], p, mask, heads) = ops.state;
                let (dq, dk, dv) = B::fused_attention_backward(q, k, v, p, mask, g, heads);
                register!(grads, ops.parents, [dq, dk, dv]);
            }
        }

        let nodes = [q.node(), k.node(), v.node()];
        let (q, k, v) = (q.into_primitive(), k.into_primitive(), v.into_primitive());
        match AttentionOp.prepare::<C>(nodes).compute_bound().stateful() {
            OpsKind::Tracked(prep) => {
                let (out, p) = B::fused_attention_for_backward(
                    q.clone(),
                    k.clone(),
                    v.clone(),
                    mask.clone(),
                    heads,
                );
                prep.finish(([q, k, v], p, mask, heads), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::fused_attention(q, k, v, mask, heads)),
        }
    }

    fn fused_linear(
        x: FloatTensor<Self>,
        w: FloatTensor<Self>,
        b: FloatTensor<Self>,
    ) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct LinearOp;

        impl<B: FusedOps> Backward<B, 3> for LinearOp {
            /// The input and the weight.
            type State = (FloatTensor<B>, FloatTensor<B>);

            fn backward(
                self,
                ops: Ops<Self::State, 3>,
                grads: &mut Gradients,
                _checkpointer: &mut Checkpointer,
            ) {
                let g = grads.consume::<B>(&ops.node);
                let (x, w) = ops.state;
                let (dx, dw, db) = B::fused_linear_backward(x, w, g);
                register!(grads, ops.parents, [dx, dw, db]);
            }
        }

        let nodes = [x.node(), w.node(), b.node()];
        let (x, w, b) = (x.into_primitive(), w.into_primitive(), b.into_primitive());
        match LinearOp.prepare::<C>(nodes).compute_bound().stateful() {
            OpsKind::Tracked(prep) => {
                let y = B::fused_linear(x.clone(), w.clone(), b);
                prep.finish((x, w), y)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::fused_linear(x, w, b)),
        }
    }

    fn fused_conv2d(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        stride: usize,
        padding: usize,
    ) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct ConvOp;

        /// The input, weight and bias, the stride and the padding.
        type ConvState<B> = ([FloatTensor<B>; 3], (usize, usize));

        impl<B: FusedOps> Backward<B, 3> for ConvOp {
            type State = ConvState<B>;

            fn backward(
                self,
                ops: Ops<Self::State, 3>,
                grads: &mut Gradients,
                _checkpointer: &mut Checkpointer,
            ) {
                // An untracked input (rendered images) needs no gradient: skip `W^T g`.
                let need_dx = ops.parents[0].is_some();
                let g = grads.consume::<B>(&ops.node);
                let ([x, w, b], (stride, padding)) = ops.state;
                let (dx, dw, db) = B::fused_conv2d_backward(x, w, b, g, stride, padding, need_dx);
                register!(grads, ops.parents, [dx, dw, db]);
            }
        }

        let nodes = [x.node(), weight.node(), bias.node()];
        let (x, w, b) = (
            x.into_primitive(),
            weight.into_primitive(),
            bias.into_primitive(),
        );
        match ConvOp.prepare::<C>(nodes).compute_bound().stateful() {
            OpsKind::Tracked(prep) => {
                let y = B::fused_conv2d(x.clone(), w.clone(), b.clone(), stride, padding);
                prep.finish(([x, w, b], (stride, padding)), y)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::fused_conv2d(x, w, b, stride, padding)),
        }
    }

    fn fused_tanh(x: FloatTensor<Self>) -> FloatTensor<Self> {
        let guard = x.node();
        let y = B::fused_tanh(x.into_primitive());
        match Elementwise(B::fused_tanh_backward)
            .prepare::<C>([guard])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => prep.finish(y.clone(), y),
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
                register!(grads, [node_x, node_gamma, node_beta], [dx, dgamma, dbeta]);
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
        let guard = x.node();
        let x = x.into_primitive();
        match Elementwise(B::fused_gelu_backward)
            .prepare::<C>([guard])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let y = B::fused_gelu(x.clone());
                prep.finish(x, y)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::fused_gelu(x)),
        }
    }
}

/// The node of an element-wise op (GELU, `tanh`) whose gradient is `backward(kept, g)`, with
/// `kept` the tensor the forward kept: GELU its input, `tanh` its output.
struct Elementwise<B: FusedOps>(fn(FloatTensor<B>, FloatTensor<B>) -> FloatTensor<B>);

impl<B: FusedOps> std::fmt::Debug for Elementwise<B> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Elementwise")
    }
}

impl<B: FusedOps> Backward<B, 1> for Elementwise<B> {
    /// The input or output the gradient is computed from.
    type State = FloatTensor<B>;

    fn backward(self, ops: Ops<Self::State, 1>, grads: &mut Gradients, _: &mut Checkpointer) {
        let (kept, backward) = (ops.state, self.0);
        unary::<B, _>(ops.parents, ops.node, grads, |g| backward(kept, g));
    }
}
