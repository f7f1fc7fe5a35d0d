//! Fixtures for the model tests: observations of the renderer's procedural tabletop (generated
//! here, never third-party data), with targets on the box.

#![allow(dead_code)]

use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::{Device, Tensor};
use tvve_geom::{SceneBounds, WorldPoint};
use tvve_model::ModelConfig;
use tvve_model::pipeline::{ActionTarget, Language, Observation};
use tvve_model::text::Vocabulary;

pub const INSTRUCTIONS: [&str; 3] = [
    "pick up the red block",
    "open the top drawer",
    "push the maroon button",
];

pub fn bounds() -> SceneBounds {
    SceneBounds::from_flat([-0.3, -0.5, 0.6, 0.7, 0.5, 1.6]).unwrap()
}

pub fn vocabulary() -> Vocabulary {
    Vocabulary::from_instructions(INSTRUCTIONS)
}

/// `n` observations of seeded tabletop scenes, tasks cycling over 0..3, and targets above the
/// table with varied rotations, gripper and collision labels.
pub fn samples(config: &ModelConfig, n: usize) -> (Vec<Observation>, Vec<ActionTarget>) {
    let vocab = vocabulary();
    let mut obs = Vec::new();
    let mut targets = Vec::new();
    for i in 0..n {
        let cloud = tvve_render::scene::tabletop_cloud(100 + i as u64, 64).unwrap();
        let task = i % 3;
        let e = vocab.encode(INSTRUCTIONS[task], config.text.max_tokens);
        obs.push(Observation {
            cloud,
            proprio: vec![(i % 2) as f32, 0.04, 0.04],
            language: Language::Tokens {
                ids: e.ids,
                pad: e.pad,
            },
            task,
        });
        let f = i as f64;
        targets.push(ActionTarget {
            position: WorldPoint::new([0.05 * (f % 4.0), -0.1 + 0.07 * (f % 3.0), 0.80 + 0.02 * f]),
            rotation_bins: [(5 * i) % 72, 36, (70 + 3 * i) % 72],
            gripper_open: i % 2 == 0,
            ignore_collisions: i % 3 == 0,
        });
    }
    (obs, targets)
}

/// Names of float parameters whose gradient is missing or all zero.
pub fn parameters_without_gradient<M: Module>(
    module: &M,
    grads: &burn::tensor::Gradients,
) -> (usize, Vec<String>) {
    struct Check<'a> {
        grads: &'a burn::tensor::Gradients,
        path: Vec<String>,
        total: usize,
        missing: Vec<String>,
    }
    impl ModuleVisitor for Check<'_> {
        fn enter_module(&mut self, name: &str, _container: &str) {
            self.path.push(name.to_string());
        }
        fn exit_module(&mut self, _name: &str, _container: &str) {
            self.path.pop();
        }
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            self.total += 1;
            let ok = param
                .val()
                .grad(self.grads)
                .map(|g| g.abs().sum().into_scalar::<f32>() > 0.0)
                .unwrap_or(false);
            if !ok {
                self.missing.push(self.path.join("."));
            }
        }
    }
    let mut check = Check {
        grads,
        path: Vec::new(),
        total: 0,
        missing: Vec::new(),
    };
    module.visit(&mut check);
    (check.total, check.missing)
}

pub fn autodiff_device(seed: u64) -> Device {
    let device = Device::flex().autodiff();
    device.seed(seed);
    device
}
