//! Modules over the fused ops with burn-nn's parameters, initialisation and record field names,
//! so checkpoints written with either load into the other.

use burn::module::{Module, Param};
use burn::nn::LinearConfig;
use burn::tensor::{Device, Tensor};

/// burn-nn's `LayerNorm` (the same parameters, initialisation and record, so checkpoints load
/// either way) computed by [`super::layer_norm`].
#[derive(Module, Debug)]
pub struct LayerNorm {
    /// The scale, initialised to ones.
    pub gamma: Param<Tensor<1>>,
    /// The shift, initialised to zeros (always present, as burn-nn's default).
    pub beta: Option<Param<Tensor<1>>>,
    /// Added to the variance.
    pub epsilon: f64,
}

impl LayerNorm {
    /// A layer norm over `d` features with burn-nn's defaults (`epsilon = 1e-5`).
    pub fn new(d: usize, device: &Device) -> Self {
        let config = burn::nn::LayerNormConfig::new(d);
        let nn = config.init(device);
        LayerNorm {
            gamma: nn.gamma,
            beta: nn.beta,
            epsilon: config.epsilon,
        }
    }

    /// Normalises the last axis of `x`.
    pub fn forward<const D: usize>(&self, x: Tensor<D>) -> Tensor<D> {
        let gamma = self.gamma.val();
        let beta = match &self.beta {
            Some(b) => b.val(),
            None => gamma.zeros_like(),
        };
        super::layer_norm(x, gamma, beta, self.epsilon)
    }
}

/// burn-nn's `Linear` computed by [`super::linear`]: `weight: [d_in, d_out]`, `bias: [d_out]`.
#[derive(Module, Debug)]
pub struct Linear {
    /// The weight, `[d_in, d_out]`.
    pub weight: Param<Tensor<2>>,
    /// The bias, `[d_out]` (present unless the config turned it off).
    pub bias: Option<Param<Tensor<1>>>,
}

impl Linear {
    /// The layer burn-nn's `config` would build, with the same random draws.
    pub fn from_config(config: &LinearConfig, device: &Device) -> Self {
        config.init(device).into()
    }

    /// `d_in -> d_out` with burn-nn's default initialisation.
    pub fn new(d_in: usize, d_out: usize, device: &Device) -> Self {
        Self::from_config(&LinearConfig::new(d_in, d_out), device)
    }

    /// Applies the layer to the last axis of `x`.
    pub fn forward<const D: usize>(&self, x: Tensor<D>) -> Tensor<D> {
        super::linear(x, self.weight.val(), self.bias.as_ref().map(Param::val))
    }
}

impl From<burn::nn::Linear> for Linear {
    fn from(nn: burn::nn::Linear) -> Self {
        Linear {
            weight: nn.weight,
            bias: nn.bias,
        }
    }
}
