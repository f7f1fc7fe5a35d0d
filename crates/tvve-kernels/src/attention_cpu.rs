//! The CPU kernel behind [`super::attention`] on the `flex` backend: scaled dot-product
//! attention over heads, one rayon task per (sample, head), each running its products as
//! single-threaded `gemm` calls on strided views of the `[batch, tokens, heads * dk]`
//! projections. The decomposed form (as profiled with `perf`) copied each projection into
//! `[batch, heads, tokens, dk]` and back (`swap_dims`), wrote the `[batch, heads, s1, s2]`
//! scores three more times (the scale, the mask, the softmax), and paid burn-flex's zeroing
//! and re-aligning copy of every product's output. Here a head's scores are written once by
//! its product into a per-thread buffer, masked and normalised in place, and read by the next
//! product.
//!
//! Training does not keep the probabilities `P` (`[batch, heads, s1, s2]`: 47 MB per global
//! layer of `small` at batch 8, written to fresh pages and read back cold, which ran the
//! products that touch them at 35-53 GFLOP/s against 70-87 for the same shapes on warm
//! buffers). It keeps each score row's max and `1 / sum` and the backward recomputes `P`
//! bit for bit (one more `Q K^T` product per head), then takes the closed form per head
//! (`S = scale Q K^T`, `P = softmax(S)`, `O = P V`):
//! `dV = P^T dO`, `dP = dO V^T`, `dS = P (dP - rowsum(dP P))` (zero where masked),
//! `dQ = scale dS K`, `dK = scale dS^T Q`.

use std::cell::RefCell;

use rayon::prelude::*;

use super::MASKED_SCORE;
use super::gemm::{Product, SharedOut, Strided, filled, product, uninit};
use super::softmax_cpu::{
    rows_backward_in_place, rows_exp_in_place, rows_from_stats, rows_in_place,
};

/// A thread's score buffers, kept between calls (rayon's workers live as long as the
/// process): a fresh buffer per call cost page faults and cold cache lines. Each holds the
/// largest head's scores the thread has seen (`small`: 1.4 MB, `paper`: 2.5 MB).
#[derive(Default)]
struct Scratch {
    /// One head's scores, then probabilities.
    scores: Vec<f32>,
    /// One head's score gradients (backward).
    dscores: Vec<f32>,
    /// One head's `1 / sum` per query (inference).
    rows: Vec<f32>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Runs `f` with this thread's [`Scratch`], `scores` with at least `len` elements of
/// capacity, and `dscores` too if `backward` (their contents are not initialised: the products
/// write them).
fn with_scratch<R>(len: usize, backward: bool, f: impl FnOnce(&mut Scratch) -> R) -> R {
    SCRATCH.with_borrow_mut(|s| {
        s.scores.reserve(len);
        if backward {
            s.dscores.reserve(len);
        }
        f(s)
    })
}

/// The sizes of one attention call: `q: [batch, s1, heads * dk]`, `k, v: [batch, s2, heads * dk]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AttentionDims {
    /// Samples.
    pub batch: usize,
    /// Query tokens.
    pub s1: usize,
    /// Key (and value) tokens.
    pub s2: usize,
    /// Heads.
    pub heads: usize,
    /// Width of one head.
    pub dk: usize,
}

impl AttentionDims {
    fn d(&self) -> usize {
        self.heads * self.dk
    }

    fn scale(&self) -> f32 {
        1.0 / (self.dk as f32).sqrt()
    }

    /// Elements of one head's score matrix.
    fn scores(&self) -> usize {
        self.s1 * self.s2
    }

    /// Rows of query `i` masks in a mask of `rows` rows per sample (1: a key padding mask
    /// shared by every query, or `s1`).
    fn mask_row(&self, b: usize, i: usize, rows: usize) -> usize {
        (b * rows + if rows == 1 { 0 } else { i }) * self.s2
    }
}

/// Which (query, key) pairs to ignore: `[batch, rows, s2]` bytes, non-zero = masked, with
/// `rows` 1 (the same keys for every query) or `s1`.
#[derive(Debug, Clone, Copy)]
pub struct Mask<'a> {
    /// The flags.
    pub masked: &'a [u8],
    /// 1 or `s1`.
    pub rows: usize,
}

/// Sets the masked pairs of sample `b`'s `[s1, s2]` block to `value`. A key padding mask (one
/// row per sample) is turned into the list of its masked keys first, so each row costs only
/// its few padded keys; a per-pair mask is applied with a branch-free select.
fn fill_masked(dims: &AttentionDims, b: usize, block: &mut [f32], mask: Option<Mask>, value: f32) {
    let Some(mask) = mask else { return };
    let s2 = dims.s2;
    if mask.rows == 1 {
        let flags = &mask.masked[dims.mask_row(b, 0, 1)..][..s2];
        let masked: Vec<usize> = (0..s2).filter(|&j| flags[j] != 0).collect();
        for row in block.chunks_exact_mut(s2) {
            for &j in &masked {
                row[j] = value;
            }
        }
        return;
    }
    for (i, row) in block.chunks_exact_mut(s2).enumerate() {
        let flags = &mask.masked[dims.mask_row(b, i, mask.rows)..][..s2];
        for (x, &f) in row.iter_mut().zip(flags) {
            *x = if f != 0 { value } else { *x };
        }
    }
}

/// One head's masked scores `scale Q K^T` (masked pairs at [`MASKED_SCORE`]), written to `p`
/// (`s1 * s2` elements, may be uninitialised before).
///
/// # Safety
/// `q`, `k` are `[batch, s, d]` buffers of `dims`; `p` is valid for `s1 * s2` writes and no
/// other thread touches it.
unsafe fn head_scores<'p>(
    dims: &AttentionDims,
    (b, h): (usize, usize),
    (q, k): (&[f32], &[f32]),
    mask: Option<Mask>,
    p: *mut f32,
) -> &'p mut [f32] {
    let (d, dk, s1, s2) = (dims.d(), dims.dk, dims.s1, dims.s2);
    let qh = Strided::rows(q, b * s1 * d + h * dk, d);
    let kt = Strided::transposed(k, b * s2 * d + h * dk, d);
    // SAFETY: the operands lie inside `q` and `k` (the callers check their sizes); `p` has
    // `s1 * s2` elements, all written by the product before the slice is made.
    let scores = unsafe {
        product((s1, s2, dk), p, s2, qh, kt, Product::scaled(dims.scale()));
        std::slice::from_raw_parts_mut(p, dims.scores())
    };
    fill_masked(dims, b, scores, mask, MASKED_SCORE);
    scores
}

fn check_inputs(dims: &AttentionDims, q: &[f32], k: &[f32], v: &[f32], mask: Option<Mask>) {
    let d = dims.d();
    assert_eq!(q.len(), dims.batch * dims.s1 * d, "attention: query size");
    assert_eq!(k.len(), dims.batch * dims.s2 * d, "attention: key size");
    assert_eq!(v.len(), k.len(), "attention: value size");
    if let Some(m) = mask {
        assert!(m.rows == 1 || m.rows == dims.s1, "attention: mask rows");
        assert_eq!(
            m.masked.len(),
            dims.batch * m.rows * dims.s2,
            "attention: mask size"
        );
    }
}

/// Floats of [`forward`]'s row statistics per head: a max and `1 / sum` per query.
const STATS_PER_ROW: usize = 2;

/// The attention output `[batch, s1, heads * dk]`, and with `keep_stats` the max and
/// `1 / sum` of every score row, `[batch, heads, s1, 2]`, that [`backward`] needs (empty
/// without).
pub fn forward(
    dims: AttentionDims,
    (q, k, v): (&[f32], &[f32], &[f32]),
    mask: Option<Mask>,
    keep_stats: bool,
) -> (Vec<f32>, Vec<f32>) {
    check_inputs(&dims, q, k, v, mask);
    let (d, dk, s1, s2) = (dims.d(), dims.dk, dims.s1, dims.s2);
    let out_len = dims.batch * s1 * d;
    let mut out = uninit(out_len);
    let out_ptr = SharedOut(out.as_mut_ptr());
    let head_stats = s1 * STATS_PER_ROW;
    let stats_len = dims.batch * dims.heads * head_stats;
    let mut stats = uninit(if keep_stats { stats_len } else { 0 });
    let stats_ptr = SharedOut(stats.as_mut_ptr());
    // Training normalises `P` and keeps the row statistics. Inference leaves the exponentials
    // unnormalised and scales the head's `dk`-wide output rows by `1 / sum` afterwards, one
    // pass over `s1 * dk` values instead of `s1 * s2`.
    let task = |t: usize| {
        with_scratch(dims.scores(), false, |scratch| {
            let (b, h) = (t / dims.heads, t % dims.heads);
            let at = b * s1 * d + h * dk;
            // SAFETY: the scratch holds one score block, this thread's own; the inputs were
            // size-checked above. Task `t` then writes (and rescales) only head `h`'s columns
            // of sample `b`'s rows of `out`, and only its own block of `stats`.
            unsafe {
                let p = scratch.scores.as_mut_ptr();
                let scores = head_scores(&dims, (b, h), (q, k), mask, p);
                let inv = if keep_stats {
                    let rows =
                        std::slice::from_raw_parts_mut(stats_ptr.at(t * head_stats), head_stats);
                    rows_in_place(scores, s2, rows);
                    None
                } else {
                    scratch.rows.resize(s1, 0.0);
                    rows_exp_in_place(scores, s2, &mut scratch.rows);
                    Some(&scratch.rows)
                };
                product(
                    (s1, dk, s2),
                    out_ptr.at(at),
                    d,
                    Strided::rows(scores, 0, s2),
                    Strided::rows(v, b * s2 * d + h * dk, d),
                    Product::scaled(1.0),
                );
                for (i, &w) in inv.into_iter().flatten().enumerate() {
                    let row = std::slice::from_raw_parts_mut(out_ptr.at(at + i * d), dk);
                    for o in row {
                        *o *= w;
                    }
                }
            }
        })
    };
    (0..dims.batch * dims.heads).into_par_iter().for_each(task);
    // SAFETY: the tasks covered every (sample, head): all of `out`, and all of `stats` if
    // kept (otherwise it stays empty).
    unsafe {
        let stats_len = if keep_stats { stats_len } else { 0 };
        (filled(out, out_len), filled(stats, stats_len))
    }
}

/// The gradients `(dq, dk, dv)` of [`forward`] from its inputs, its row statistics `stats`
/// and the output gradient `g` (`[batch, s1, heads * dk]`).
pub fn backward(
    dims: AttentionDims,
    (q, k, v): (&[f32], &[f32], &[f32]),
    stats: &[f32],
    mask: Option<Mask>,
    g: &[f32],
) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    check_inputs(&dims, q, k, v, mask);
    assert_eq!(g.len(), q.len(), "attention backward: gradient size");
    let head_stats = dims.s1 * STATS_PER_ROW;
    assert_eq!(
        stats.len(),
        dims.batch * dims.heads * head_stats,
        "attention backward: row statistics size"
    );
    let (d, dk, s1, s2) = (dims.d(), dims.dk, dims.s1, dims.s2);
    let (mut dq, mut dkey, mut dv) = (uninit(q.len()), uninit(k.len()), uninit(v.len()));
    let ptrs = (
        SharedOut(dq.as_mut_ptr()),
        SharedOut(dkey.as_mut_ptr()),
        SharedOut(dv.as_mut_ptr()),
    );
    let task = |t: usize| {
        with_scratch(dims.scores(), true, |scratch| {
            let (b, h) = (t / dims.heads, t % dims.heads);
            let (dq_ptr, dk_ptr, dv_ptr) = ptrs;
            let (at1, at2) = (b * s1 * d + h * dk, b * s2 * d + h * dk);
            let row_stats = &stats[t * head_stats..][..head_stats];
            // SAFETY: each destination block is head `h`'s columns of sample `b`'s rows,
            // written by this task only; the scratch buffers hold one score block each, this
            // thread's own, filled by their products before use.
            unsafe {
                let p = scratch.scores.as_mut_ptr();
                let ph = head_scores(&dims, (b, h), (q, k), mask, p);
                rows_from_stats(ph, s2, row_stats);
                let ph = &*ph;
                product(
                    (s2, dk, s1),
                    dv_ptr.at(at2),
                    d,
                    Strided::transposed(ph, 0, s2),
                    Strided::rows(g, at1, d),
                    Product::scaled(1.0),
                );
                let ds = scratch.dscores.as_mut_ptr();
                let gv = (Strided::rows(g, at1, d), Strided::transposed(v, at2, d));
                product((s1, s2, dk), ds, s2, gv.0, gv.1, Product::scaled(1.0));
                let dscores = std::slice::from_raw_parts_mut(ds, dims.scores());
                rows_backward_in_place(ph, dscores, s2);
                fill_masked(&dims, b, dscores, mask, 0.0);
                let dscores = &*dscores;
                product(
                    (s1, dk, s2),
                    dq_ptr.at(at1),
                    d,
                    Strided::rows(dscores, 0, s2),
                    Strided::rows(k, at2, d),
                    Product::scaled(dims.scale()),
                );
                product(
                    (s2, dk, s1),
                    dk_ptr.at(at2),
                    d,
                    Strided::transposed(dscores, 0, s2),
                    Strided::rows(q, at1, d),
                    Product::scaled(dims.scale()),
                );
            }
        })
    };
    (0..dims.batch * dims.heads).into_par_iter().for_each(task);
    // SAFETY: the tasks covered every (sample, head), so every element of each gradient.
    unsafe {
        (
            filled(dq, q.len()),
            filled(dkey, k.len()),
            filled(dv, v.len()),
        )
    }
}

#[cfg(test)]
mod tests {
    use burn::backend::Flex;
    use burn::backend::TensorMetadata;
    use burn::backend::flex::FlexTensor;
    use burn::tensor::{Bool, Device, Tensor, TensorData};

    use super::super::FusedOps;
    use super::super::assert_close as close;
    use super::super::decomposed::{decomposed_attention, decomposed_attention_backward};

    /// Masks of each kind the model passes: none, key padding `[b, 1, s2]`, and per pair
    /// `[b, s1, s2]` with one query that may see no key at all.
    fn masks(b: usize, s1: usize, s2: usize, device: &Device) -> Vec<Option<Tensor<3, Bool>>> {
        let pad: Vec<bool> = (0..b * s2).map(|i| i % s2 >= s2 - 2 + i / s2).collect();
        let pairs: Vec<bool> = (0..b * s1 * s2)
            .map(|i| {
                let (row, col) = ((i / s2) % s1, i % s2);
                row == 1 || col > row + 1
            })
            .collect();
        vec![
            None,
            Some(Tensor::from_data(TensorData::new(pad, [b, 1, s2]), device)),
            Some(Tensor::from_data(
                TensorData::new(pairs, [b, s1, s2]),
                device,
            )),
        ]
    }

    fn flex(values: Vec<f32>, shape: [usize; 3]) -> FlexTensor {
        FlexTensor::from_data(TensorData::new(values, shape))
    }

    fn values(t: FlexTensor) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().unwrap()
    }

    /// The standard-op bodies (what the Vulkan backend runs) agree with the kernel: the
    /// forward (training and inference paths) and the backward, both from the kernel's row
    /// statistics and from the decomposed form's probabilities.
    #[test]
    fn the_decomposed_bodies_match_the_kernel() {
        let mut rng = tvve_geom::SeededRng::new(9);
        let (b, s1, s2, heads, d) = (2, 5, 7, 2, 8);
        let mut draw =
            |n: usize| -> Vec<f32> { (0..n).map(|_| rng.uniform(-2.0, 2.0) as f32).collect() };
        let (q, k, v, g) = (
            draw(b * s1 * d),
            draw(b * s2 * d),
            draw(b * s2 * d),
            draw(b * s1 * d),
        );
        for mask in masks(b, s1, s2, &Device::flex()) {
            let mask = mask.unwrap_or_else(|| crate::all_false([b, 1, s2], &Device::flex()));
            let mask = FlexTensor::from_data(mask.into_data());
            let inputs = || {
                (
                    flex(q.clone(), [b, s1, d]),
                    flex(k.clone(), [b, s2, d]),
                    flex(v.clone(), [b, s2, d]),
                )
            };
            let (qt, kt, vt) = inputs();
            let (out_k, stats) =
                <Flex as FusedOps>::fused_attention_for_backward(qt, kt, vt, mask.clone(), heads);
            assert_eq!(stats.shape().dims::<3>(), [b * heads, s1, 2]);
            let (qt, kt, vt) = inputs();
            let (out_d, p_d) = decomposed_attention::<Flex>(qt, kt, vt, mask.clone(), heads);
            let (qt, kt, vt) = inputs();
            // The inference path (no statistics kept) normalises the output rows instead.
            let out_i = <Flex as FusedOps>::fused_attention(qt, kt, vt, mask.clone(), heads);
            let out_d = values(out_d);
            close(&values(out_k), &out_d, 1e-5, "output");
            close(&values(out_i), &out_d, 1e-5, "inference output");
            let gt = flex(g.clone(), [b, s1, d]);
            let (qt, kt, vt) = inputs();
            let standard = decomposed_attention_backward::<Flex>(
                [qt, kt, vt],
                p_d.clone(),
                mask.clone(),
                gt.clone(),
                heads,
            );
            let standard = [standard.0, standard.1, standard.2].map(values);
            for (saved, what) in [(stats, "statistics"), (p_d, "probabilities")] {
                let (qt, kt, vt) = inputs();
                let ours = <Flex as FusedOps>::fused_attention_backward(
                    qt,
                    kt,
                    vt,
                    saved,
                    mask.clone(),
                    gt.clone(),
                    heads,
                );
                let ours = [ours.0, ours.1, ours.2].map(values);
                for (i, name) in ["dq", "dk", "dv"].iter().enumerate() {
                    close(&ours[i], &standard[i], 1e-5, &format!("{name} from {what}"));
                }
            }
        }
    }
}
