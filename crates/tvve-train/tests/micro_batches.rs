//! A batch in parts (`TrainOptions::micro_batches`): the parts' gradients average to the whole
//! batch's where the loss is a per-sample mean, every parameter still receives one, and they do
//! not depend on the thread count that runs the parts.

mod common;

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;
use common::{dataset, fresh, tiny};
use tvve_geom::SceneBounds;
use tvve_model::pipeline::{StepOptions, Tvve, ViewSource};
use tvve_train::train::{Pass, batch_pass};

/// Each parameter's gradient, in the model's visiting order (`None`: no gradient).
fn gradients(model: &Tvve, grads: &GradientsParams) -> Vec<Option<Vec<f32>>> {
    struct Collect<'a>(&'a GradientsParams, Vec<Option<Vec<f32>>>);
    impl ModuleVisitor for Collect<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let g = self.0.get::<D>(param.id).map(|g| {
                g.try_to_vec_as::<f32>()
                    .expect("gradients read back as f32")
            });
            self.1.push(g);
        }
    }
    let mut c = Collect(grads, Vec::new());
    model.visit(&mut c);
    c.1
}

/// Stage-1 options without the per-sample noise, so that the parts see what the batch sees.
fn noiseless() -> StepOptions {
    StepOptions {
        views: ViewSource::Fixed,
        sample_views: false,
        zoom_noise: false,
        seed: 7,
        bounds: SceneBounds::RLBENCH,
        teacher_noise: false,
    }
}

fn pass(model: &Tvve, config: &tvve_model::ModelConfig, parts: usize) -> Pass {
    let data = dataset();
    let (obs, targets) = data
        .batch(config, &SceneBounds::RLBENCH, 4, false, 0, 0)
        .unwrap();
    batch_pass(model, config, (&obs, &targets), &noiseless(), parts).unwrap()
}

/// Without TaskMoE (whose balance terms are batch statistics, per part by design) the loss is a
/// per-sample mean, so two parts weighted by size give the whole batch's loss and gradients up
/// to rounding.
#[test]
fn parts_average_to_the_whole_batch() {
    let mut config = tiny();
    config.moe.enabled = false;
    let model = fresh(&config, &dataset());
    let (whole, split) = (pass(&model, &config, 1), pass(&model, &config, 2));
    assert!(
        (whole.loss - split.loss).abs() <= 1e-5 * whole.loss.abs(),
        "{} vs {}",
        whole.loss,
        split.loss
    );
    let (a, b) = (
        gradients(&model, &whole.grads),
        gradients(&model, &split.grads),
    );
    assert_eq!(a.len(), b.len());
    let max_abs = |g: &[f32]| g.iter().fold(0f32, |m, x| m.max(x.abs()));
    let overall = a.iter().flatten().map(|g| max_abs(g)).fold(0f32, f32::max);
    let mut compared = 0;
    for (i, (ga, gb)) in a.iter().zip(&b).enumerate() {
        let (ga, gb) = match (ga, gb) {
            (Some(ga), Some(gb)) => (ga, gb),
            // Parameters stage 1 does not use (MVEP, and here TaskMoE's): none either way.
            (None, None) => continue,
            _ => panic!("parameter {i}: a gradient in one form only"),
        };
        let scale = max_abs(ga);
        assert!(scale > 0.0, "parameter {i}: zero gradient");
        // Relative to the parameter's largest gradient, and to the model's for gradients that
        // are rounding noise themselves (a few parameters' are ~1e-11).
        let tolerance = 1e-4 * scale + 1e-6 * overall;
        compared += 1;
        for (x, y) in ga.iter().zip(gb) {
            assert!(
                (x - y).abs() <= tolerance,
                "parameter {i}: {x} vs {y} (scale {scale}, overall {overall})"
            );
        }
    }
    assert!(
        compared > a.len() / 2,
        "{compared} of {} parameters",
        a.len()
    );
}

/// With TaskMoE, the parts run on one thread or two give bit-identical results.
#[test]
fn parts_do_not_depend_on_the_thread_count() {
    let config = tiny();
    assert!(config.moe.enabled);
    let model = fresh(&config, &dataset());
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let p = pool.install(|| pass(&model, &config, 2));
        let bits = |g: Vec<Option<Vec<f32>>>| -> Vec<Option<Vec<u32>>> {
            g.into_iter()
                .map(|g| g.map(|g| g.iter().map(|x| x.to_bits()).collect()))
                .collect()
        };
        (p.loss.to_bits(), bits(gradients(&model, &p.grads)))
    };
    assert_eq!(on(1), on(2));
}
