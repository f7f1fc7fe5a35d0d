//! The Multi-Viewpoint Exploration Policy (paper Section 3.3; layer sizes as the official
//! `MultiViewLookAtCameraPolicyPlus`): a point encoder over FPS points `(xyz, rgb)` of the
//! zoomed cloud, K Gaussian heads over the five look-at parameters, and a critic.
//!
//! **Squash after sampling.** A head outputs `(mu, log sigma)` of an unbounded pre-activation
//! `u`; a sample is `u = mu + sigma * eps` (reparameterisation), and only then is `u` squashed
//! into the paper's ranges (`theta = pi sigmoid(u)`, `phi = 2 pi sigmoid(u)`,
//! `r = r_min + (r_max - r_min) sigmoid(u)`, up angles likewise). That is the paper's Eq. order,
//! and it keeps every sampled camera valid. The official code squashes `mu` and samples around
//! it afterwards, so its samples leave the ranges (negative radii, theta > pi). Log-probabilities
//! are those of the Gaussian over `u`; the sigmoid's Jacobian depends only on `u`, so it cancels
//! in PPO's ratio `pi_new(u) / pi_old(u)` and is left out. The deterministic mode squashes `mu`.
//!
//! **Initialised at the fixed views.** The paper leaves the heads' initialisation open. Each view
//! head starts with small weights and a bias whose squash is (nearly) one of stage 1's cube views
//! ([`initial_views`]), so stage 2 explores *from* the views MVT-2 was trained on and stage 3
//! starts where stage 1 ended. With a default initialisation every head's mean squashes to
//! theta = pi/2, phi = pi (K near-identical side views): measured in docs/learning.md, that
//! start cost stage 3 most of stage 1's accuracy in short runs.

use std::f64::consts::PI;

use burn::module::{Module, Param};
use burn::nn::{GroupNorm, GroupNormConfig, Initializer, LinearConfig};

use crate::fused::Linear;
use burn::tensor::activation::{relu, sigmoid, softmax};
use burn::tensor::{Device, Tensor, TensorData};
use tvve_geom::{LookAtParams, SeededRng};

use crate::ModelConfig;
use crate::fused::{LayerNorm, gelu, tanh};
use crate::layers::{standard_normal, to_vec};

/// Parameters per view: theta, phi, r, theta_up, phi_up.
pub const VIEW_PARAMS: usize = 5;
/// Per-point input: xyz (zoomed cube frame) and rgb in [0, 1].
pub const POINT_FEATURES: usize = 6;
/// log sigma is clamped to this range (official code).
pub const LOG_STD_RANGE: (f64, f64) = (-20.0, 2.0);
/// Scale of the view heads' initial weights against the default (Kaiming) one: small enough
/// that the initial means stay within a few degrees of [`initial_views`] for any input.
pub const VIEW_HEAD_INIT_GAIN: f64 = 0.01;

/// The policy's distribution over K views, and the critic's value.
#[derive(Debug, Clone)]
pub struct MvepOutput {
    /// Means of the pre-squash parameters `[batch, K, 5]`.
    pub mean: Tensor<3>,
    /// Clamped log standard deviations `[batch, K, 5]`.
    pub log_std: Tensor<3>,
    /// Critic value `[batch]`.
    pub value: Tensor<1>,
}

/// The MVEP network.
#[derive(Module, Debug)]
pub struct Mvep {
    point_in: Linear,
    point_out: Linear,
    point_norm: GroupNorm,
    pool_in: Linear,
    pool_out: Linear,
    global: Linear,
    global_norm: LayerNorm,
    view_hidden: Vec<Linear>,
    view_out: Vec<Linear>,
    critic_hidden: Linear,
    critic_out: Linear,
    r_range: (f64, f64),
}

impl Mvep {
    /// The network for `config.mvep`.
    pub fn new(config: &ModelConfig, device: &Device) -> Self {
        let h = config.mvep.hidden;
        let k = config.mvep.views;
        Mvep {
            point_in: Linear::new(POINT_FEATURES, 64, device),
            point_out: Linear::new(64, 128, device),
            point_norm: GroupNormConfig::new(8, 128).init(device),
            pool_in: Linear::new(128, 128, device),
            pool_out: Linear::new(128, 1, device),
            global: Linear::new(128, h, device),
            global_norm: LayerNorm::new(h, device),
            view_hidden: (0..k).map(|_| Linear::new(h, h, device)).collect(),
            view_out: initial_views(k, (config.mvep.r_min, config.mvep.r_max))
                .iter()
                .map(|u| view_head(h, u, device))
                .collect(),
            critic_hidden: Linear::new(h, h, device),
            critic_out: Linear::new(h, 1, device),
            r_range: (config.mvep.r_min, config.mvep.r_max),
        }
    }

    /// Number of views K.
    pub fn views(&self) -> usize {
        self.view_out.len()
    }

    /// Distribution and value for `points: [batch, N, 6]`.
    pub fn forward(&self, points: Tensor<3>) -> MvepOutput {
        let [b, _, _] = points.dims();
        let f = self.point_out.forward(relu(self.point_in.forward(points))); // [b, n, 128]
        // GroupNorm over (points, channels of a group), channels second as burn expects.
        let f = self.point_norm.forward(f.swap_dims(1, 2)).swap_dims(1, 2);
        let score = self.pool_out.forward(tanh(self.pool_in.forward(f.clone()))); // [b, n, 1]
        let attention = softmax(score, 1);
        let pooled = (f * attention).sum_dim(1).reshape([b, 128]);
        let g = gelu(self.global_norm.forward(self.global.forward(pooled)));
        let heads: Vec<Tensor<3>> = self
            .view_hidden
            .iter()
            .zip(&self.view_out)
            .map(|(hid, out)| {
                out.forward(gelu(hid.forward(g.clone())))
                    .reshape([b, 1, 10])
            })
            .collect();
        let heads = Tensor::cat(heads, 1); // [b, K, 10]
        let k = heads.dims()[1];
        let mean = heads.clone().slice([0..b, 0..k, 0..VIEW_PARAMS]);
        let log_std = heads
            .slice([0..b, 0..k, VIEW_PARAMS..2 * VIEW_PARAMS])
            .clamp(LOG_STD_RANGE.0, LOG_STD_RANGE.1);
        let value = self
            .critic_out
            .forward(relu(self.critic_hidden.forward(g)))
            .reshape([b]);
        MvepOutput {
            mean,
            log_std,
            value,
        }
    }

    /// The radial range `(r_min, r_max)`.
    pub fn r_range(&self) -> (f64, f64) {
        self.r_range
    }
}

impl MvepOutput {
    /// Draws pre-squash samples `u = mu + sigma * eps` (host values `[batch][K][5]`).
    pub fn sample(&self, rng: &mut SeededRng) -> Vec<[f32; VIEW_PARAMS]> {
        let mean = to_vec(self.mean.clone());
        let log_std = to_vec(self.log_std.clone());
        mean.chunks(VIEW_PARAMS)
            .zip(log_std.chunks(VIEW_PARAMS))
            .map(|(m, s)| {
                std::array::from_fn(|i| {
                    (m[i] as f64 + (s[i] as f64).exp() * standard_normal(rng)) as f32
                })
            })
            .collect()
    }

    /// The deterministic mode: the means (pre-squash), `[batch * K]`.
    pub fn mode(&self) -> Vec<[f32; VIEW_PARAMS]> {
        to_vec(self.mean.clone())
            .chunks(VIEW_PARAMS)
            .map(|m| std::array::from_fn(|i| m[i]))
            .collect()
    }

    /// `log pi(u)` summed over views and parameters: `[batch]`. `u` as from [`Self::sample`].
    pub fn log_prob(&self, u: &[[f32; VIEW_PARAMS]]) -> Tensor<1> {
        let [b, k, _] = self.mean.dims();
        assert_eq!(u.len(), b * k, "one sample per view");
        let device = self.mean.device();
        let u = Tensor::<3>::from_data(
            TensorData::new(
                u.iter().flatten().copied().collect::<Vec<f32>>(),
                [b, k, VIEW_PARAMS],
            ),
            &device,
        );
        let z = (u - self.mean.clone()) / self.log_std.clone().exp();
        let per = z.powi_scalar(2).mul_scalar(-0.5) - self.log_std.clone() - 0.5 * (2.0 * PI).ln();
        per.sum_dim(2).sum_dim(1).reshape([b])
    }

    /// Entropy of the Gaussian, summed over views and parameters: `[batch]`.
    pub fn entropy(&self) -> Tensor<1> {
        let [b, _, _] = self.mean.dims();
        (self.log_std.clone() + 0.5 * (1.0 + (2.0 * PI).ln()))
            .sum_dim(2)
            .sum_dim(1)
            .reshape([b])
    }
}

/// One view head `h -> (mu, log sigma)`: near-zero weights, `mu`'s bias at `u0`, log sigma 0.
fn view_head(h: usize, u0: &[f32; VIEW_PARAMS], device: &Device) -> Linear {
    let config =
        LinearConfig::new(h, 2 * VIEW_PARAMS).with_initializer(Initializer::KaimingUniform {
            gain: VIEW_HEAD_INIT_GAIN / 3f64.sqrt(),
            fan_out_only: false,
        });
    let mut head = Linear::from_config(&config, device);
    let mut bias = [0.0f32; 2 * VIEW_PARAMS];
    bias[..VIEW_PARAMS].copy_from_slice(u0);
    head.bias = Some(Param::from_tensor(Tensor::<1>::from_floats(bias, device)));
    head
}

/// The pre-squash parameters whose squash is (nearly) stage 1's cube views, in RVT-2's order
/// top, front, right ([`tvve_geom::CubeView`]), repeated with the eye turned by 2 pi / K about z
/// for views beyond the third. Angles the squash reaches only in the limit (theta = 0 for the
/// top eye, phi = 0 for the front eye, theta_up = 0 for "up = +z") are taken 2 % of their range
/// inside it: the cameras then differ from the cube ones by a few degrees. The radius is the
/// cube view's eye distance (1 for top and front, 0.5 for right) brought into the squash's range.
pub fn initial_views(k: usize, r_range: (f64, f64)) -> Vec<[f32; VIEW_PARAMS]> {
    let logit = |s: f64| (s / (1.0 - s)).ln() as f32;
    let edge = 0.02;
    let r = ((1.0 - r_range.0) / (r_range.1 - r_range.0)).clamp(edge, 1.0 - edge);
    (0..k)
        .map(|i| {
            let turn = (i / 3) as f64 / (k.div_ceil(3)) as f64;
            // (theta, phi, r, theta_up, phi_up) as fractions of their ranges.
            let fractions = match i % 3 {
                0 => [edge, 0.5, r, 0.5, 0.25 + turn],
                1 => [0.5, edge + turn, r, edge, 0.5],
                _ => [0.5, 0.25 + turn, edge, edge, 0.5],
            };
            fractions.map(|f| logit(f.rem_euclid(1.0).clamp(edge, 1.0 - edge)))
        })
        .collect()
}

/// Squashes pre-activations into camera parameters (paper Eq. for theta, phi, r, up angles).
pub fn squash(u: &[f32; VIEW_PARAMS], r_range: (f64, f64)) -> LookAtParams {
    let s = |x: f32| 1.0 / (1.0 + (-(x as f64)).exp());
    LookAtParams {
        theta: PI * s(u[0]),
        phi: 2.0 * PI * s(u[1]),
        r: r_range.0 + (r_range.1 - r_range.0) * s(u[2]),
        theta_up: PI * s(u[3]),
        phi_up: 2.0 * PI * s(u[4]),
    }
}

/// The same squash on the device, `[.., 5]` -> `[.., 5]` (for statistics and plots).
pub fn squash_tensor(u: Tensor<3>, r_range: (f64, f64)) -> Tensor<3> {
    let device = u.device();
    let scale = Tensor::<1>::from_floats(
        [PI, 2.0 * PI, r_range.1 - r_range.0, PI, 2.0 * PI].map(|v| v as f32),
        &device,
    )
    .reshape([1, 1, VIEW_PARAMS]);
    let offset = Tensor::<1>::from_floats([0.0, 0.0, r_range.0 as f32, 0.0, 0.0], &device)
        .reshape([1, 1, VIEW_PARAMS]);
    sigmoid(u) * scale + offset
}

/// Uniformly random views in the MVEP ranges (the "random views" ablation).
pub fn random_views(k: usize, r_range: (f64, f64), rng: &mut SeededRng) -> Vec<LookAtParams> {
    (0..k)
        .map(|_| LookAtParams {
            theta: rng.uniform(0.0, PI),
            phi: rng.uniform(0.0, 2.0 * PI),
            r: rng.uniform(r_range.0, r_range.1),
            theta_up: rng.uniform(0.0, PI),
            phi_up: rng.uniform(0.0, 2.0 * PI),
        })
        .collect()
}

/// PPO's clipped objective for one-step episodes (to minimise): `-min(ratio A, clip(ratio) A)
/// + value_coef (V - R)^2 - entropy_coef H`, averaged over the batch.
#[allow(clippy::too_many_arguments)]
pub fn ppo_loss(
    new_log_prob: Tensor<1>,
    old_log_prob: Tensor<1>,
    advantage: Tensor<1>,
    value: Tensor<1>,
    returns: Tensor<1>,
    entropy: Tensor<1>,
    clip: f64,
    value_coef: f64,
    entropy_coef: f64,
) -> Tensor<1> {
    let ratio = (new_log_prob - old_log_prob.detach()).exp();
    let advantage = advantage.detach();
    let unclipped = ratio.clone() * advantage.clone();
    let clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * advantage;
    let policy = unclipped.min_pair(clipped).mean().neg();
    let value_loss = (value - returns.detach()).powi_scalar(2).mean();
    policy + value_loss.mul_scalar(value_coef) - entropy.mean().mul_scalar(entropy_coef)
}
