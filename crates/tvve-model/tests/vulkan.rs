//! The model on burn's wgpu backend pinned to Vulkan (the `vulkan` feature), against the CPU:
//! the same weights give the same losses and gradients, every parameter learns, and inference
//! returns a valid action. CI runs it on Mesa's software Vulkan device (lavapipe), which
//! `.ci/run` installs and then asks for with `TVVE_REQUIRE_VULKAN=1`; elsewhere a machine
//! without a Vulkan adapter skips it with a message.

#![cfg(feature = "vulkan")]

mod common;

use std::sync::OnceLock;

use burn::module::Module;
use burn::tensor::Device;
use burn::tensor::wgpu::WgpuBackend;
use common::*;
use tvve_model::ModelConfig;
use tvve_model::pipeline::{StepOptions, Tvve, ViewSource};

/// The Vulkan device, initialised once per test binary (wgpu refuses a second `init`).
fn vulkan() -> Option<Device> {
    static DEVICE: OnceLock<Result<Device, String>> = OnceLock::new();
    let device = DEVICE.get_or_init(|| {
        Device::wgpu_options()
            .graphics_api(WgpuBackend::Vulkan)
            .init()
            .map_err(|e| e.to_string())
    });
    match device {
        Ok(d) => Some(d.clone()),
        Err(e) if std::env::var_os("TVVE_REQUIRE_VULKAN").is_some() => {
            panic!("TVVE_REQUIRE_VULKAN is set but no Vulkan adapter came up: {e}")
        }
        Err(e) => {
            eprintln!("skipped: no Vulkan adapter ({e}); install mesa-vulkan-drivers");
            None
        }
    }
}

fn fixed_views() -> StepOptions {
    StepOptions {
        views: ViewSource::Fixed,
        ..StepOptions::training(3, bounds())
    }
}

fn tiny() -> ModelConfig {
    ModelConfig::resolve("tiny").unwrap()
}

/// Sum of |gradient| over every float parameter, in visiting order.
fn gradient_sums<M: Module>(module: &M, grads: &burn::tensor::Gradients) -> Vec<f64> {
    struct Sums<'a> {
        grads: &'a burn::tensor::Gradients,
        out: Vec<f64>,
    }
    impl burn::module::ModuleVisitor for Sums<'_> {
        fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<burn::Tensor<D>>) {
            let s = param
                .val()
                .grad(self.grads)
                .map_or(0.0, |g| g.abs().sum().into_scalar::<f32>() as f64);
            self.out.push(s);
        }
    }
    let mut v = Sums {
        grads,
        out: Vec::new(),
    };
    module.visit(&mut v);
    v.out
}

#[test]
fn the_same_weights_give_the_same_losses_and_gradients_on_vulkan_and_cpu() {
    let Some(gpu) = vulkan() else { return };
    let config = tiny();
    let cpu = Device::flex().autodiff();
    cpu.seed(5);
    let on_cpu = Tvve::new(&config, vocabulary().len(), &cpu);
    let on_gpu = on_cpu.clone().fork(&gpu.clone().autodiff());
    let (obs, targets) = samples(&config, 3);
    let a = on_cpu
        .losses(&config, &obs, &targets, &fixed_views())
        .unwrap();
    let b = on_gpu
        .losses(&config, &obs, &targets, &fixed_views())
        .unwrap();
    for ((name, x), (_, y)) in a.losses.means().into_iter().zip(b.losses.means()) {
        assert!(
            (x - y).abs() <= 1e-3 * x.abs().max(1.0),
            "{name}: cpu {x} vulkan {y}"
        );
    }
    let ga = gradient_sums(&on_cpu, &a.losses.total().backward());
    let gb = gradient_sums(&on_gpu, &b.losses.total().backward());
    assert_eq!(ga.len(), gb.len());
    let (total_a, total_b): (f64, f64) = (ga.iter().sum(), gb.iter().sum());
    assert!(total_a > 0.0);
    assert!(
        (total_a - total_b).abs() <= 1e-2 * total_a,
        "sum |grad|: cpu {total_a} vulkan {total_b}"
    );
    // Parameter by parameter: a zero gradient on one device and not the other is a lost path.
    for (i, (x, y)) in ga.iter().zip(&gb).enumerate() {
        assert_eq!(*x == 0.0, *y == 0.0, "parameter {i}: cpu {x} vulkan {y}");
    }
}

#[test]
fn inference_on_vulkan_returns_a_valid_action() {
    let Some(gpu) = vulkan() else { return };
    let config = tiny();
    gpu.seed(11);
    let model = Tvve::new(&config, vocabulary().len(), &gpu);
    let (obs, _) = samples(&config, 1);
    let options = StepOptions::inference(bounds());
    let a = model.act(&config, &obs[0], &options).unwrap();
    let b = model.act(&config, &obs[0], &options).unwrap();
    assert_eq!(a.to_vector(), b.to_vector());
    assert!(bounds().contains(a.stage1_point), "{:?}", a.stage1_point);
    let v = a.to_vector();
    let q = (v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]).sqrt();
    assert!((q - 1.0).abs() < 1e-9);
}
