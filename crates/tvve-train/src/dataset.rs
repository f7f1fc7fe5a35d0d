//! Training data: keyframe samples of a dataset folder (either RLBench layout), their tasks and
//! the word vocabulary of their instructions, task-uniform batches and the per-sample
//! conversion into model inputs with RVT-2's augmentation (SE(3): +-12.5 % translation, +-45
//! degrees yaw about the target; rgb noise). Every random choice is a function of (seed, step,
//! slot), so a resumed run draws exactly the batches an uninterrupted one would.

use std::path::Path;

use rayon::prelude::*;
use tvve_data::{Episode, SampleOptions, TrainingSample, discover_episodes, episode_samples};
use tvve_geom::rotation::quat_to_bins;
use tvve_geom::{Pose, Quaternion, SceneBounds, Se3Augmentation, SeededRng, WorldPoint};
use tvve_model::pipeline::{ActionTarget, Language, Observation};
use tvve_model::text::Vocabulary;
use tvve_model::{ModelConfig, TextEncoderKind};

use crate::TrainError;

/// RGB noise amplitude (ARP / TAVP `img_aug_2`).
pub const RGB_NOISE: f32 = 0.05;

/// Keyframe samples with their tasks and vocabulary.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// All samples.
    pub samples: Vec<TrainingSample>,
    /// Task names, sorted; a sample's task index is its position here.
    pub tasks: Vec<String>,
    /// Sample indices per task.
    pub by_task: Vec<Vec<usize>>,
    /// Words of every instruction.
    pub vocabulary: Vocabulary,
}

impl Dataset {
    /// Every keyframe sample below `dir`.
    pub fn load(dir: &Path) -> Result<Self, TrainError> {
        let data_err = |message: String| TrainError::Data {
            path: dir.display().to_string(),
            message,
        };
        if !dir.is_dir() {
            return Err(data_err("not a folder".into()));
        }
        let episodes = discover_episodes(dir)?;
        if episodes.is_empty() {
            return Err(data_err(
                "no episodes (expected TASK/variationV/episodes/episodeN or TASK/all_variations/episodes/episodeN)".into(),
            ));
        }
        let options = SampleOptions::default();
        let per_episode: Vec<Vec<TrainingSample>> = episodes
            .par_iter()
            .map(|e| episode_samples(&Episode::open(&e.dir)?, &e.task, &options))
            .collect::<Result<_, tvve_data::DataError>>()?;
        let samples: Vec<TrainingSample> = per_episode.into_iter().flatten().collect();
        if samples.is_empty() {
            return Err(data_err(format!(
                "{} episodes but no keyframes in any of them",
                episodes.len()
            )));
        }
        Self::from_samples(samples).map_err(|e| match e {
            TrainError::Data { message, .. } => data_err(message),
            other => other,
        })
    }

    /// A dataset of given samples.
    pub fn from_samples(samples: Vec<TrainingSample>) -> Result<Self, TrainError> {
        if samples.is_empty() {
            return Err(TrainError::Data {
                path: "<samples>".into(),
                message: "no samples".into(),
            });
        }
        let mut tasks: Vec<String> = samples.iter().map(|s| s.task.clone()).collect();
        tasks.sort();
        tasks.dedup();
        let mut by_task = vec![Vec::new(); tasks.len()];
        for (i, s) in samples.iter().enumerate() {
            by_task[tasks.binary_search(&s.task).expect("task listed")].push(i);
        }
        let vocabulary = Vocabulary::from_instructions(
            samples
                .iter()
                .flat_map(|s| s.instructions.iter().map(String::as_str)),
        );
        Ok(Dataset {
            samples,
            tasks,
            by_task,
            vocabulary,
        })
    }

    /// Checks the model config can take this data.
    pub fn check(&self, config: &ModelConfig) -> Result<(), TrainError> {
        if self.tasks.len() > config.num_tasks {
            return Err(TrainError::Option {
                option: "config num_tasks".into(),
                message: format!(
                    "{} < {} tasks in the data ({})",
                    config.num_tasks,
                    self.tasks.len(),
                    self.tasks.join(", ")
                ),
            });
        }
        if config.text.encoder != TextEncoderKind::Learned {
            return Err(TrainError::Option {
                option: "config text.encoder".into(),
                message: "training reads the learned word embedding; MiniLM features are not wired into training yet".into(),
            });
        }
        Ok(())
    }

    /// Task-uniform batch of sample indices for `step`: a task uniformly, then a sample of it.
    pub fn batch_indices(&self, batch: usize, seed: u64, step: usize) -> Vec<usize> {
        let mut rng = SeededRng::new(mix(seed, step as u64, 0));
        (0..batch)
            .map(|_| {
                let list = &self.by_task[rng.below(self.by_task.len())];
                list[rng.below(list.len())]
            })
            .collect()
    }

    /// Model inputs of sample `i` for a batch slot, augmented or not.
    pub fn example(
        &self,
        i: usize,
        config: &ModelConfig,
        bounds: &SceneBounds,
        augment: bool,
        seed: u64,
    ) -> Result<(Observation, ActionTarget), TrainError> {
        let s = &self.samples[i];
        let mut rng = SeededRng::new(seed);
        let text = if s.instructions.is_empty() {
            ""
        } else {
            &s.instructions[rng.below(s.instructions.len())]
        };
        let e = self.vocabulary.encode(text, config.text.max_tokens);
        let pose = Pose::from_position_xyzw(s.action.position, s.action.quaternion)
            .map_err(tvve_model::ModelError::from)?;
        let (mut cloud, pose) = if augment {
            let p = Se3Augmentation::default().sample(&pose, bounds, &mut rng);
            p.apply(&s.cloud, &pose)
        } else {
            (s.cloud.clone(), pose)
        };
        if augment {
            for c in cloud.rgb_mut() {
                for v in c.iter_mut() {
                    *v = (*v + rng.uniform(-1.0, 1.0) as f32 * RGB_NOISE).clamp(0.0, 1.0);
                }
            }
        }
        let t = pose.translation;
        let q: Quaternion = pose.rotation;
        let task = self.tasks.binary_search(&s.task).expect("task listed");
        Ok((
            Observation {
                cloud,
                proprio: s.proprio.to_vec(),
                language: Language::Tokens {
                    ids: e.ids,
                    pad: e.pad,
                },
                task,
            },
            ActionTarget {
                position: WorldPoint::new([t.x, t.y, t.z]),
                rotation_bins: quat_to_bins(q, true),
                gripper_open: s.action.gripper_open,
                ignore_collisions: s.action.ignore_collisions,
            },
        ))
    }

    /// A batch of model inputs for `step`.
    pub fn batch(
        &self,
        config: &ModelConfig,
        bounds: &SceneBounds,
        batch: usize,
        augment: bool,
        seed: u64,
        step: usize,
    ) -> Result<(Vec<Observation>, Vec<ActionTarget>), TrainError> {
        let picked = self.batch_indices(batch, seed, step);
        let pairs: Vec<(Observation, ActionTarget)> = picked
            .par_iter()
            .enumerate()
            .map(|(slot, &i)| {
                self.example(
                    i,
                    config,
                    bounds,
                    augment,
                    mix(seed, step as u64, slot as u64 + 1),
                )
            })
            .collect::<Result<_, _>>()?;
        Ok(pairs.into_iter().unzip())
    }
}

/// A seed for (seed, step, slot).
pub fn mix(seed: u64, step: u64, slot: u64) -> u64 {
    SeededRng::derive_seed(seed, step, slot)
}
