//! Host-side tensor helpers shared by the kernels' tensor-level functions, their tests and the
//! model: reading a tensor back, and the empty mask that stands for "no key is ignored".

use burn::tensor::{Bool, Device, Tensor};

/// Host copy of a float tensor (row-major).
pub fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.try_into_vec_as::<f32>()
        .expect("float tensor data converts to f32")
}

/// A boolean tensor of `shape` that is false everywhere (no padding).
pub fn all_false<const D: usize>(shape: [usize; D], device: &Device) -> Tensor<D, Bool> {
    Tensor::from_data(
        burn::tensor::TensorData::new(vec![false; shape.iter().product()], shape),
        device,
    )
}
