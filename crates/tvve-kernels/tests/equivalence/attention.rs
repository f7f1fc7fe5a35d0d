//! Fused attention held to burn-nn's attention on split heads (burn's own ops and autodiff):
//! the output and the three input gradients, for every kind of mask the model passes, at the
//! model's small shapes, at sequence lengths that are not multiples of the kernels' blocks
//! (eight lanes, 256-element exponential chunks) and at a large shape (8 heads of 64 over 1024
//! tokens) where the kernels split their work over threads.

use burn::tensor::{Bool, Device, Distribution, Tensor, TensorData, activation};
use tvve_kernels::{MASKED_SCORE, attention, to_vec};

/// burn-nn's attention on split heads with burn's own ops and autodiff: what the fused op
/// replaced, and the reference it is held to.
fn reference(
    q: Tensor<3>,
    k: Tensor<3>,
    v: Tensor<3>,
    mask: Option<Tensor<3, Bool>>,
    heads: usize,
) -> Tensor<3> {
    let [b, s1, d] = q.dims();
    let s2 = k.dims()[1];
    let dk = d / heads;
    let split = |t: Tensor<3>, s| t.reshape([b, s, heads, dk]).swap_dims(1, 2);
    let mut scores = split(q, s1)
        .matmul(split(k, s2).transpose())
        .div_scalar((dk as f32).sqrt());
    if let Some(mask) = mask {
        let rows = mask.dims()[1];
        scores = scores.mask_fill(
            mask.reshape([b, 1, rows, s2]).expand([b, heads, s1, s2]),
            MASKED_SCORE,
        );
    }
    activation::softmax(scores, 3)
        .matmul(split(v, s2))
        .swap_dims(1, 2)
        .reshape([b, s1, d])
}

/// The kinds of mask the model passes.
#[derive(Debug, Clone, Copy)]
enum MaskKind {
    /// No key ignored.
    Unmasked,
    /// Key padding `[b, 1, s2]`: image `i` ignores its last `i + 1` keys, but never the first.
    KeyPadding,
    /// Per (query, key) pair `[b, s1, s2]`: a causal-like band, and query 1 sees no key at all.
    Pairs,
}

impl MaskKind {
    const ALL: [MaskKind; 3] = [MaskKind::Unmasked, MaskKind::KeyPadding, MaskKind::Pairs];

    fn build(self, b: usize, s1: usize, s2: usize, device: &Device) -> Option<Tensor<3, Bool>> {
        let (values, rows): (Vec<bool>, usize) = match self {
            MaskKind::Unmasked => return None,
            MaskKind::KeyPadding => (
                (0..b * s2)
                    .map(|i| {
                        let (image, key) = (i / s2, i % s2);
                        key > 0 && key + image + 1 >= s2
                    })
                    .collect(),
                1,
            ),
            MaskKind::Pairs => (
                (0..b * s1 * s2)
                    .map(|i| {
                        let (query, key) = ((i / s2) % s1, i % s2);
                        query == 1 || key > query + 1
                    })
                    .collect(),
                s1,
            ),
        };
        Some(Tensor::from_data(
            TensorData::new(values, [b, rows, s2]),
            device,
        ))
    }
}

/// One attention shape: `batch` images, `s1` queries over `s2` keys, `heads` heads of `dk`.
#[derive(Debug, Clone, Copy)]
struct Shape {
    batch: usize,
    s1: usize,
    s2: usize,
    heads: usize,
    dk: usize,
}

impl Shape {
    fn new(batch: usize, s1: usize, s2: usize, heads: usize, dk: usize) -> Shape {
        Shape {
            batch,
            s1,
            s2,
            heads,
            dk,
        }
    }
}

/// Runs the fused op and the reference on the same random inputs with `mask`, and holds the
/// output and `dq`, `dk`, `dv` (of a random weighting of the output) to within `tol`.
fn check(shape: Shape, mask: MaskKind, tol: f32, device: &Device) {
    let Shape {
        batch: b,
        s1,
        s2,
        heads,
        dk,
    } = shape;
    let d = heads * dk;
    let what = format!("{shape:?} {mask:?}");
    let mask = mask.build(b, s1, s2, device);
    let q: Tensor<3> = Tensor::random([b, s1, d], Distribution::Normal(0.0, 1.5), device);
    let k: Tensor<3> = Tensor::random([b, s2, d], Distribution::Normal(0.0, 1.5), device);
    let v: Tensor<3> = Tensor::random([b, s2, d], Distribution::Default, device);
    let w: Tensor<3> = Tensor::random([b, s1, d], Distribution::Default, device);
    let ours = [q.clone(), k.clone(), v.clone()].map(Tensor::require_grad);
    let theirs = [q, k, v].map(Tensor::require_grad);
    let [qa, ka, va] = ours.clone();
    let [qb, kb, vb] = theirs.clone();
    let a = attention(qa, ka, va, mask.clone(), heads);
    let r = reference(qb, kb, vb, mask, heads);
    super::assert_close(&to_vec(a.clone()), &to_vec(r.clone()), tol, &what);
    let ga = (a * w.clone()).sum().backward();
    let gr = (r * w).sum().backward();
    for (i, (x, y)) in ours.iter().zip(&theirs).enumerate() {
        let (gx, gy) = (x.grad(&ga).unwrap(), y.grad(&gr).unwrap());
        let name = format!("{what} {}", ["dq", "dk", "dv"][i]);
        super::assert_close(&to_vec(gx), &to_vec(gy), tol, &name);
    }
}

/// [`check`] at the binary's level for every shape and mask, on an autodiff device seeded with
/// `seed`.
fn check_all(seed: u64, shapes: &[Shape], masks: &[MaskKind], tol: f32) {
    if !super::at_level() {
        return;
    }
    let device = Device::flex().autodiff();
    device.seed(seed);
    for &shape in shapes {
        for &mask in masks {
            check(shape, mask, tol, &device);
        }
    }
}

/// Output and the three input gradients agree with the decomposed form, for every mask.
#[test]
fn fused_attention_matches_the_decomposed_form_and_its_gradients() {
    check_all(5, &[Shape::new(2, 6, 9, 3, 4)], &MaskKind::ALL, 1e-5);
}

/// Sequence lengths of 1, 7, 33 and 257 (one past a block of the kernels, or short of one) for
/// queries and keys, head widths of 5 (no whole vector) and 16, every mask.
#[test]
fn fused_attention_matches_at_lengths_off_the_kernel_blocks() {
    let lengths = [
        (1, 1),
        (1, 257),
        (7, 33),
        (33, 7),
        (257, 1),
        (33, 257),
        (257, 33),
    ];
    let shapes: Vec<Shape> = (lengths.iter().enumerate())
        .map(|(i, &(s1, s2))| Shape::new(2, s1, s2, 2, if i % 2 == 0 { 5 } else { 16 }))
        .collect();
    check_all(7, &shapes, &MaskKind::ALL, 1e-5);
}

/// 8 heads of 64 over 1024 queries and keys, with and without key padding: well above the
/// model's shapes, with products large enough for `gemm`'s cache blocking and long sums.
#[test]
fn fused_attention_matches_at_a_large_shape() {
    let shape = Shape::new(1, 1024, 1024, 8, 64);
    check_all(
        9,
        &[shape],
        &[MaskKind::Unmasked, MaskKind::KeyPadding],
        1e-4,
    );
}
