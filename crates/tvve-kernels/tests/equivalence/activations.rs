//! Softmax, layer norm, GELU and `tanh` as fused ops, held to burn's standard ops and to
//! burn-nn's modules, forward and backward (under autodiff), and without autodiff.

use burn::tensor::{Device, Distribution, Tensor, activation};
use tvve_kernels::{LayerNorm, gelu, softmax, tanh, to_vec};

fn close(a: &[f32], b: &[f32], tol: f32) {
    super::assert_close(a, b, tol, "element");
}

/// Forward and gradient agree with burn's decomposed softmax, on every axis.
#[test]
fn fused_softmax_matches_the_decomposed_one_and_its_gradient() {
    if !super::at_level() {
        return;
    }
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
    if !super::at_level() {
        return;
    }
    let device = Device::flex();
    let x: Tensor<2> = Tensor::random([6, 7], Distribution::Normal(0.0, 3.0), &device);
    let sums = to_vec(softmax(x, 1).sum_dim(1));
    close(&sums, &[1.0; 6], 1e-6);
}

/// The fused layer norm and its three gradients agree with burn-nn's `LayerNorm` (the
/// decomposed ops) with the same weights, on a 3-D input.
#[test]
fn fused_layer_norm_matches_burn_nn_and_its_gradients() {
    if !super::at_level() {
        return;
    }
    let device = Device::flex().autodiff();
    device.seed(11);
    let d = 24;
    let gamma: Tensor<1> = Tensor::random([d], Distribution::Uniform(0.5, 1.5), &device);
    let beta: Tensor<1> = Tensor::random([d], Distribution::Uniform(-0.5, 0.5), &device);
    let mut theirs = burn::nn::LayerNormConfig::new(d).init(&device);
    theirs.gamma = burn::module::Param::from_tensor(gamma.clone());
    theirs.beta = Some(burn::module::Param::from_tensor(beta.clone()));
    let ours = LayerNorm {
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
    if !super::at_level() {
        return;
    }
    let device = Device::flex();
    let norm = LayerNorm::new(16, &device);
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
    if !super::at_level() {
        return;
    }
    let device = Device::flex().autodiff();
    device.seed(5);
    let x: Tensor<3> = Tensor::random([2, 9, 13], Distribution::Normal(0.0, 2.0), &device);
    let w: Tensor<3> = Tensor::random([2, 9, 13], Distribution::Default, &device);
    close(
        &to_vec(gelu(x.clone())),
        &to_vec(activation::gelu(x.clone())),
        2e-6,
    );
    let xa = x.clone().require_grad();
    let grads = (gelu(xa.clone()) * w.clone()).sum().backward();
    // g (Phi(x) + x phi(x)), the exact derivative, from burn's own erf and exp.
    let cdf = (x.clone().div_scalar(std::f32::consts::SQRT_2).erf() + 1.0).div_scalar(2.0);
    let pdf = (x.clone().powi_scalar(2) * -0.5).exp() / (2.0 * std::f32::consts::PI).sqrt();
    let want = to_vec(w * (cdf + x * pdf));
    close(&to_vec(xa.grad(&grads).unwrap()), &want, 1e-6);
}

/// The fused `tanh` and its gradient equal burn's `tanh` under autodiff.
#[test]
fn fused_tanh_matches_burn_and_its_gradient() {
    if !super::at_level() {
        return;
    }
    let device = Device::flex().autodiff();
    device.seed(6);
    let x: Tensor<3> = Tensor::random([2, 9, 13], Distribution::Normal(0.0, 1.5), &device);
    let w: Tensor<3> = Tensor::random([2, 9, 13], Distribution::Default, &device);
    let (xa, xb) = (x.clone().require_grad(), x.require_grad());
    let (ya, yb) = (tanh(xa.clone()), activation::tanh(xb.clone()));
    close(&to_vec(ya.clone()), &to_vec(yb.clone()), 1e-6);
    let ga = (ya * w.clone()).sum().backward();
    let gb = (yb * w).sum().backward();
    close(
        &to_vec(xa.grad(&ga).unwrap()),
        &to_vec(xb.grad(&gb).unwrap()),
        1e-6,
    );
}
