//! The CPU kernel behind [`super::Linear`] on the `flex` backend: `y = x W + b` with the bias
//! written first and the product accumulated onto it, so no output is zeroed, copied or added
//! to afterwards (burn's linear: a zeroed product buffer, its re-aligned copy, then a broadcast
//! add); and the backward's three gradients, the products reading `W^T` and `x^T` as strided
//! views instead of transposed copies.
//!
//! Large products run as one rayon task per block of rows, each writing its bias rows and
//! running a single-threaded `gemm` on them, so the bias pass is threaded too (it was the
//! main thread's alone, ~1 % of a training step in `perf`) and the threads meet once per
//! product instead of inside `gemm`. The weight gradient `x^T g` (a short, wide output summed
//! over every row) is split over the rows instead, one partial sum per task, added in order.
//! Blocks have a fixed size for a given shape, so the result does not depend on the number of
//! threads.

use rayon::prelude::*;

use super::gemm::{Product, SharedOut, Strided, filled, product, uninit};
use super::simd::{add_into, sum_in_order};

/// Products of at least this many multiply-adds are threaded (burn-flex's threshold for the
/// same choice).
const PARALLEL_MACS: usize = 192 * 192 * 192;

/// Multiply-adds a block aims at. Fewer, larger blocks pack the shared operand fewer times:
/// alone on this machine's two cores, a `small` layer's `4704 x 128 x 128` product ran at 178
/// GFLOP/s in 19 row blocks and 186-188 in 2-8; `x^T g` for its weight (`128 x 128 x 4704`)
/// at 115 threaded inside `gemm` and 157 as two row halves.
const BLOCK_MACS: usize = 1 << 24;

/// How many blocks a product of `macs` multiply-adds is split into: a multiple of `multiple`
/// (so that two or four threads get equal shares), one when it is small.
fn block_count(macs: usize, multiple: usize) -> usize {
    if macs < PARALLEL_MACS {
        1
    } else {
        macs.div_ceil(BLOCK_MACS).next_multiple_of(multiple)
    }
}

/// Rows per task for a product of `rows x k` by `k x n`: a multiple of 16, at least 64.
fn block_rows(rows: usize, k: usize, n: usize) -> usize {
    let blocks = block_count(rows.saturating_mul(k).saturating_mul(n), 4);
    rows.div_ceil(blocks).max(64).next_multiple_of(16)
}

/// `dst[rows x n] = bias + a[rows x k] b[k x n]` (`bias` one row of `n`, repeated; none: no
/// bias) with `a` row-major (row stride `k`), split into row blocks over rayon's threads when
/// the product is large, each block writing its bias rows first. `b` makes the right operand
/// (a closure over its slice, since the raw view is not shared across threads).
///
/// # Safety
/// `dst` must be valid for writes of `rows x n` elements (it need not be initialised), `a`
/// hold `rows x k` elements and `b` be a valid `k x n` operand.
unsafe fn row_blocked(
    (rows, n, k): (usize, usize, usize),
    dst: *mut f32,
    a: &[f32],
    b: impl Fn() -> Strided + Sync,
    bias: Option<&[f32]>,
) {
    let macs = rows.saturating_mul(n).saturating_mul(k);
    let per = block_rows(rows, k, n);
    // SAFETY (of the closure's body): rows `r0..r1` of `dst` are valid for writes, and `bias`
    // (when given) is written into each of them before the product accumulates onto it.
    let block = |d: *mut f32, r0: usize, r1: usize, parallel: bool| unsafe {
        if let Some(bias) = bias {
            for r in 0..r1 - r0 {
                std::ptr::copy_nonoverlapping(bias.as_ptr(), d.add(r * n), n);
            }
        }
        let how = Product {
            scale: 1.0,
            accumulate: bias.is_some(),
            parallel,
        };
        product((r1 - r0, n, k), d, n, Strided::rows(a, r0 * k, k), b(), how);
    };
    if macs < PARALLEL_MACS || rows <= per {
        // One block: `gemm` may still thread it across its columns.
        block(dst, 0, rows, macs >= PARALLEL_MACS);
        return;
    }
    let out = SharedOut(dst);
    (0..rows.div_ceil(per)).into_par_iter().for_each(|i| {
        let (r0, r1) = (i * per, ((i + 1) * per).min(rows));
        // Block `i` owns rows `r0..r1` of the destination.
        block(out.at(r0 * n), r0, r1, false);
    });
}

/// `x W + b` for `x: [rows, d_in]`, `W: [d_in, d_out]` (row-major) and `b: [d_out]`.
pub fn forward(x: &[f32], w: &[f32], b: &[f32], d_in: usize, d_out: usize) -> Vec<f32> {
    assert!(d_in > 0 && d_out > 0, "linear: empty feature axis");
    assert_eq!(x.len() % d_in, 0, "linear: input size");
    assert_eq!(w.len(), d_in * d_out, "linear: weight size");
    assert_eq!(b.len(), d_out, "linear: bias size");
    let rows = x.len() / d_in;
    let mut out = uninit(rows * d_out);
    if rows == 0 {
        return out;
    }
    // SAFETY: `x` is `[rows, d_in]`, `w` `[d_in, d_out]`, and `out` has room for
    // `[rows, d_out]`, every element of which the bias and the product write.
    unsafe {
        row_blocked(
            (rows, d_out, d_in),
            out.as_mut_ptr(),
            x,
            || Strided::rows(w, 0, d_out),
            Some(b),
        );
        filled(out, rows * d_out)
    }
}

/// Column sums of `g: [rows, n]` (the bias gradient), threaded over fixed row blocks and
/// summed in block order, so the result does not depend on the number of threads.
fn column_sums(g: &[f32], n: usize) -> Vec<f32> {
    const BLOCK_ELEMS: usize = 1 << 16;
    let per = (BLOCK_ELEMS / n).max(1) * n;
    let partials: Vec<Vec<f32>> = g
        .par_chunks(per)
        .map(|block| {
            let mut s = vec![0.0f32; n];
            for row in block.chunks_exact(n) {
                add_into(&mut s, row);
            }
            s
        })
        .collect();
    sum_in_order(partials, n)
}

/// The gradients `(dx, dW, db)` of [`forward`] from its input `x`, weight `w` and the output
/// gradient `g: [rows, d_out]`.
pub fn backward(
    x: &[f32],
    w: &[f32],
    g: &[f32],
    d_in: usize,
    d_out: usize,
) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    assert!(d_in > 0 && d_out > 0, "linear backward: empty feature axis");
    assert_eq!(w.len(), d_in * d_out, "linear backward: weight size");
    let rows = x.len() / d_in;
    assert_eq!(x.len(), rows * d_in, "linear backward: input size");
    assert_eq!(g.len(), rows * d_out, "linear backward: gradient size");
    let db = column_sums(g, d_out);
    if rows == 0 {
        return (Vec::new(), vec![0.0; d_in * d_out], db);
    }
    let mut dx = uninit(rows * d_in);
    // SAFETY: `g` is `[rows, d_out]` and `W^T` is read from `w` as `[d_out, d_in]`; the
    // product writes every element of `dx`.
    let dx = unsafe {
        row_blocked(
            (rows, d_in, d_out),
            dx.as_mut_ptr(),
            g,
            || Strided::transposed(w, 0, d_out),
            None,
        );
        filled(dx, rows * d_in)
    };
    (dx, weight_gradient(x, g, rows, d_in, d_out), db)
}

/// `x^T g: [d_in, d_out]` for `x: [rows, d_in]` and `g: [rows, d_out]`, as partial sums over
/// fixed blocks of rows (one single-threaded `gemm` each) added in block order.
fn weight_gradient(x: &[f32], g: &[f32], rows: usize, d_in: usize, d_out: usize) -> Vec<f32> {
    let len = d_in * d_out;
    let blocks = block_count(rows.saturating_mul(len), 2).min(rows.div_ceil(64));
    let per = rows.div_ceil(blocks);
    let partials: Vec<Vec<f32>> = (0..rows.div_ceil(per))
        .into_par_iter()
        .map(|i| {
            let (r0, r1) = (i * per, ((i + 1) * per).min(rows));
            let mut part = uninit(len);
            // SAFETY: rows `r0..r1` of `x` (read as `[d_in, r1 - r0]`) and of `g`
            // (`[r1 - r0, d_out]`) are in bounds; the product writes all of `part`.
            unsafe {
                product(
                    (d_in, d_out, r1 - r0),
                    part.as_mut_ptr(),
                    d_out,
                    Strided::transposed(x, r0 * d_in, d_in),
                    Strided::rows(g, r0 * d_out, d_out),
                    Product::scaled(1.0),
                );
                filled(part, len)
            }
        })
        .collect();
    sum_in_order(partials, len)
}

#[cfg(test)]
mod tests {
    use burn::backend::Flex;
    use burn::backend::flex::FlexTensor;
    use burn::nn::LinearConfig;
    use burn::tensor::{Device, Distribution, Tensor, TensorData};

    use super::super::assert_close as close;
    use super::super::decomposed::decomposed_linear_backward;
    use super::super::{FusedOps, Linear};
    use crate::to_vec;

    /// Output and the input, weight and bias gradients agree with burn-nn's `Linear` on 2-D
    /// and 3-D inputs, small and above the threading threshold.
    #[test]
    fn fused_linear_matches_burn_nn_and_its_gradients() {
        let device = Device::flex().autodiff();
        for (shape, d_out) in [
            (vec![7, 5], 3),
            (vec![2, 3, 5], 4),
            (vec![4, 300, 192], 160),
        ] {
            device.seed(21);
            let theirs = LinearConfig::new(shape[shape.len() - 1], d_out).init(&device);
            let ours = Linear::from(theirs.clone());
            let n: usize = shape.iter().product();
            let x: Vec<f32> = (0..n)
                .map(|i| ((i * 37 % 101) as f32 - 50.0) / 25.0)
                .collect();
            let input = || {
                Tensor::<3>::from_data(
                    TensorData::new(
                        x.clone(),
                        [1, n / shape[shape.len() - 1], shape[shape.len() - 1]],
                    ),
                    &device,
                )
                .require_grad()
            };
            let (xa, xb) = (input(), input());
            let ya = ours.forward(xa.clone());
            let yb = theirs.forward(xb.clone());
            close(&to_vec(ya.clone()), &to_vec(yb.clone()), 1e-5, "output");
            let w: Tensor<3> = Tensor::random(ya.dims(), Distribution::Default, &device);
            let ga = (ya * w.clone()).sum().backward();
            let gb = (yb * w).sum().backward();
            close(
                &to_vec(xa.grad(&ga).unwrap()),
                &to_vec(xb.grad(&gb).unwrap()),
                1e-5,
                "dx",
            );
            let dw = (
                ours.weight.grad(&ga).unwrap(),
                theirs.weight.grad(&gb).unwrap(),
            );
            close(&to_vec(dw.0), &to_vec(dw.1), 1e-4, "dw");
            let bias = |l: &Option<burn::module::Param<Tensor<1>>>, g| {
                l.as_ref().unwrap().grad(g).unwrap()
            };
            close(
                &to_vec(bias(&ours.bias, &ga)),
                &to_vec(bias(&theirs.bias, &gb)),
                1e-4,
                "db",
            );
        }
    }

    /// Forward and backward are bit-identical on one, two and three threads: the blocks, and
    /// the order the weight gradient's partial sums are added in, depend only on the shape.
    /// (`gemm` sums `k` in equal chunks itself, so partial sums over blocks that fall on its
    /// chunk boundaries round like one product: 1700 rows avoid that for 2 and 3 blocks.)
    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let mut rng = tvve_geom::SeededRng::new(9);
        let (rows, d_in, d_out) = (1700, 96, 160);
        let mut draw =
            |n: usize| -> Vec<f32> { (0..n).map(|_| rng.uniform(-1.0, 1.0) as f32).collect() };
        let (x, w, b, g) = (
            draw(rows * d_in),
            draw(d_in * d_out),
            draw(d_out),
            draw(rows * d_out),
        );
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                (
                    super::forward(&x, &w, &b, d_in, d_out),
                    super::backward(&x, &w, &g, d_in, d_out),
                )
            })
        };
        let one = run(1);
        for threads in [2, 3] {
            let other = run(threads);
            assert_eq!(one.0, other.0, "y, {threads} threads");
            assert_eq!(one.1.0, other.1.0, "dx, {threads} threads");
            assert_eq!(one.1.1, other.1.1, "dW, {threads} threads");
            assert_eq!(one.1.2, other.1.2, "db, {threads} threads");
        }
    }

    /// The standard-op backward (what the Vulkan backend runs) agrees with the kernel.
    #[test]
    fn the_decomposed_backward_matches_the_kernel() {
        let mut rng = tvve_geom::SeededRng::new(4);
        let mut draw =
            |n: usize| -> Vec<f32> { (0..n).map(|_| rng.uniform(-1.0, 1.0) as f32).collect() };
        let (x, w, g) = (draw(2 * 6 * 5), draw(5 * 3), draw(2 * 6 * 3));
        let t = |v: &Vec<f32>, shape: Vec<usize>| {
            FlexTensor::from_data(TensorData::new(v.clone(), shape))
        };
        let args = || {
            (
                t(&x, vec![2, 6, 5]),
                t(&w, vec![5, 3]),
                t(&g, vec![2, 6, 3]),
            )
        };
        let (a, b, c) = args();
        let kernel = <Flex as FusedOps>::fused_linear_backward(a, b, c);
        let (a, b, c) = args();
        let standard = decomposed_linear_backward::<Flex>(a, b, c);
        let v = |t: FlexTensor| t.into_data().try_to_vec::<f32>().unwrap();
        close(&v(kernel.0), &v(standard.0), 1e-5, "dx");
        close(&v(kernel.1), &v(standard.1), 1e-5, "dw");
        close(&v(kernel.2), &v(standard.2), 1e-5, "db");
    }
}
