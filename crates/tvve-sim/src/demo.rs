//! Demonstrations: the task's scripted expert played in a recording environment, written in
//! RLBench's format through `tvve-data`.

use tvve_data::{CameraFrame, Demo, EpisodeRecord, RgbImage};

use crate::SimError;
use crate::env::{Env, EnvOptions};
use crate::task::Task;

/// The result of playing the expert once.
pub struct ExpertRun {
    /// The recorded episode (images only if the options render).
    pub record: EpisodeRecord,
    /// Whether the expert solved the task.
    pub success: bool,
    /// The frames at which each expert keyframe action finished.
    pub keyframe_ends: Vec<usize>,
}

/// Plays `task`'s expert for `seed` and `variation`, recording every control step.
pub fn record_expert(
    task: Box<dyn Task>,
    seed: u64,
    variation: usize,
    options: EnvOptions,
) -> Result<ExpertRun, SimError> {
    let descriptions = task.instructions(variation);
    let mut env = Env::new(task, seed, variation, options)?;
    env.set_recording(true);
    let actions = env.task().expert(&env.world);
    let mut keyframe_ends = Vec::new();
    let mut frames = Vec::new();
    let mut success = false;
    for a in &actions {
        success = env.step(a)?;
        frames.extend(env.take_frames());
        keyframe_ends.push(frames.len() - 1);
    }
    let mut cameras: Vec<(String, Vec<CameraFrame>)> = Vec::new();
    if let Some(first) = frames.first() {
        for (k, (name, _)) in first.images.iter().enumerate() {
            let per_frame = frames
                .iter()
                .map(|f| {
                    let img = &f.images[k].1;
                    CameraFrame {
                        rgb: RgbImage {
                            width: img.width,
                            height: img.height,
                            data: img.rgb.clone(),
                        },
                        depth: img.depth.clone(),
                        mask: Some(img.mask.clone()),
                    }
                })
                .collect();
            cameras.push((name.to_string(), per_frame));
        }
    }
    let record = EpisodeRecord {
        demo: Demo {
            observations: frames.into_iter().map(|f| f.observation).collect(),
            random_seed: tvve_data::pickle::Value::None,
            variation_number: Some(variation as i64),
            extra: Vec::new(),
        },
        cameras,
        descriptions,
        variation: variation as i64,
    };
    Ok(ExpertRun {
        record,
        success,
        keyframe_ends,
    })
}
