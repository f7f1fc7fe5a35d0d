//! The CPU kernel behind [`super::Linear`] on the `flex` backend: `y = x W + b` as one `gemm`
//! over all rows, the bias written first and accumulated onto, so no output is zeroed, copied
//! or added to afterwards (burn's linear: a zeroed product buffer, its re-aligned copy, then a
//! broadcast add); and the backward's three gradients, the products reading `W^T` and `x^T`
//! as strided views instead of transposed copies.

use super::gemm::{Product, Strided, filled, product, uninit};

/// Products of at least this many multiply-adds are split over rayon's threads (burn-flex's
/// threshold for the same choice).
const PARALLEL_MACS: usize = 192 * 192 * 192;

/// One product of `m x k` by `k x n`, threaded when it is large.
fn how(m: usize, n: usize, k: usize, accumulate: bool) -> Product {
    Product {
        scale: 1.0,
        accumulate,
        parallel: m.saturating_mul(n).saturating_mul(k) >= PARALLEL_MACS,
    }
}

/// `x W + b` for `x: [rows, d_in]`, `W: [d_in, d_out]` (row-major) and `b: [d_out]`.
pub fn forward(x: &[f32], w: &[f32], b: &[f32], d_in: usize, d_out: usize) -> Vec<f32> {
    assert!(d_in > 0 && d_out > 0, "linear: empty feature axis");
    assert_eq!(x.len() % d_in, 0, "linear: input size");
    assert_eq!(w.len(), d_in * d_out, "linear: weight size");
    assert_eq!(b.len(), d_out, "linear: bias size");
    let rows = x.len() / d_in;
    let mut out = Vec::with_capacity(rows * d_out);
    for _ in 0..rows {
        out.extend_from_slice(b);
    }
    if rows == 0 {
        return out;
    }
    // SAFETY: `x` is `[rows, d_in]`, `w` `[d_in, d_out]`, and `out` is `[rows, d_out]`, every
    // row holding the bias, which the product accumulates onto.
    unsafe {
        product(
            (rows, d_out, d_in),
            out.as_mut_ptr(),
            d_out,
            Strided::rows(x, 0, d_in),
            Strided::rows(w, 0, d_out),
            how(rows, d_out, d_in, true),
        );
    }
    out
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
    let mut db = vec![0.0f32; d_out];
    for row in g.chunks_exact(d_out) {
        for (a, &v) in db.iter_mut().zip(row) {
            *a += v;
        }
    }
    if rows == 0 {
        return (Vec::new(), vec![0.0; d_in * d_out], db);
    }
    let (mut dx, mut dw) = (uninit(rows * d_in), uninit(d_in * d_out));
    // SAFETY: `g` is `[rows, d_out]`, `W^T` is read from `w` as `[d_out, d_in]`, `x^T` from `x`
    // as `[d_in, rows]`; each product writes every element of its destination.
    unsafe {
        product(
            (rows, d_in, d_out),
            dx.as_mut_ptr(),
            d_in,
            Strided::rows(g, 0, d_out),
            Strided::transposed(w, 0, d_out),
            how(rows, d_in, d_out, false),
        );
        product(
            (d_in, d_out, rows),
            dw.as_mut_ptr(),
            d_out,
            Strided::transposed(x, 0, d_in),
            Strided::rows(g, 0, d_out),
            how(d_in, d_out, rows, false),
        );
        (filled(dx, rows * d_in), filled(dw, d_in * d_out), db)
    }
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
    use crate::layers::to_vec;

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
