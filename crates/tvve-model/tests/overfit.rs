//! The small model can fit 8 fixed samples: the removable part of the total loss (total minus
//! the entropy of the soft heatmap targets, i.e. heatmap KL + the other terms) falls by at least
//! 90 % within a bounded number of Adam steps (fixed views, no zoom noise, identical inputs at
//! every step). The raw soft-label cross-entropy cannot fall by 90 %: its floor, about 3.3 nats
//! per map for sigma = 1.5 px, is a fifth of the initial loss. Views are 56^2 instead of 112^2
//! to keep the test within CI's time; the architecture is the `small` preset's.

mod common;

use burn::optim::{AdamConfig, GradientsParams};
use common::*;
use tvve_model::ModelConfig;
use tvve_model::pipeline::{StepOptions, Tvve};

const MAX_STEPS: usize = 150;

#[test]
fn small_model_overfits_eight_samples() {
    let mut config = ModelConfig::small();
    config.image_size = 56;
    config.search_grid = 56;
    let device = autodiff_device(3);
    let mut model = Tvve::new(&config, vocabulary().len(), &device);
    let mut optim = AdamConfig::new().init();
    let (obs, targets) = samples(&config, 8);
    let options = StepOptions {
        zoom_noise: false,
        ..StepOptions::training(0, bounds())
    };
    let mut first = None;
    let mut history = Vec::new();
    let start = std::time::Instant::now();
    for step in 0..MAX_STEPS {
        let out = model.losses(&config, &obs, &targets, &options).unwrap();
        let total = out.losses.total();
        let value = out.losses.excess().into_scalar::<f32>() as f64;
        let initial = *first.get_or_insert(value);
        history.push(value);
        if value <= 0.1 * initial {
            eprintln!(
                "loss {initial:.3} -> {value:.3} after {step} steps ({:.1} s)",
                start.elapsed().as_secs_f64()
            );
            return;
        }
        let grads = GradientsParams::from_grads(total.backward(), &model);
        model = optim.step(1e-3, model, grads);
    }
    panic!("loss did not fall by 90 % in {MAX_STEPS} steps: {history:?}");
}
