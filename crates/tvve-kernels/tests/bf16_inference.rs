//! The bf16 inference precision through the public API: `linear` on the CPU backend gives f32
//! results within bf16 rounding of the f32 path once `set_inference_precision(Bf16)` is set,
//! and the f32 path's exact values again after f32 is set back. One test in its own binary,
//! since the precision is process-wide.

use burn::tensor::{Device, Distribution, Tensor};
use tvve_kernels::{InferencePrecision, PrecisionError, linear, set_inference_precision, to_vec};

#[test]
fn bf16_linear_is_within_bf16_rounding_of_f32_and_switches_back() {
    let device = Device::flex();
    device.seed(3);
    let x: Tensor<3> = Tensor::random([2, 77, 96], Distribution::Normal(0.0, 1.0), &device);
    let w: Tensor<2> = Tensor::random([96, 40], Distribution::Normal(0.0, 0.1), &device);
    let b: Tensor<1> = Tensor::random([40], Distribution::Normal(0.0, 0.1), &device);
    let run = || to_vec(linear(x.clone(), w.clone(), Some(b.clone())));
    let f32_values = run();
    match set_inference_precision(InferencePrecision::Bf16) {
        Err(PrecisionError::Unsupported) => {
            eprintln!("skipped: this CPU lacks AVX-512 BF16");
            return;
        }
        other => other.expect("bf16 where the CPU has it"),
    }
    assert_eq!(InferencePrecision::active(), InferencePrecision::Bf16);
    let bf16_values = run();
    set_inference_precision(InferencePrecision::F32).unwrap();
    assert_eq!(run(), f32_values, "f32 again after switching back");
    // Each operand is rounded to 8 significant bits (relative error <= 2^-9); the sums of 96
    // products of size ~0.1 stay within a few hundredths, and differ from f32 somewhere.
    let worst = f32_values
        .iter()
        .zip(&bf16_values)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 0.03 && worst > 0.0, "largest difference {worst}");
}
