//! Training data: keyframe samples of a dataset folder (either RLBench layout), their tasks and
//! the word vocabulary of their instructions, the held-out validation split (whole episodes,
//! so whole seeds), task-uniform batches and the per-sample conversion into model inputs with
//! RVT-2's augmentation (SE(3): +-12.5 % translation, +-45 degrees yaw about the target; rgb
//! noise). Samples keep the points of the bounds plus [`AUGMENTATION_MARGIN`]; the model crops
//! to the bounds after the augmentation, as RVT-2 does, so augmented clouds have no empty wedges
//! at the edges. Every random choice is a function of (seed, step, slot), so a resumed run draws
//! exactly the batches an uninterrupted one would.

use std::path::Path;

use rayon::prelude::*;
use tvve_data::{
    AUGMENTATION_MARGIN, Episode, EpisodeRef, SampleOptions, TrainingSample, discover_episodes,
    episode_samples,
};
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
        let episodes = find_episodes(dir)?;
        Self::from_samples(read_samples(dir, &episodes)?).map_err(|e| relabel(dir, e))
    }

    /// The samples below `dir` split into training and validation by whole episodes: per task,
    /// the last `round(fraction x episodes)` episodes in folder order (at least one where a task
    /// has 5 or more, none where it has fewer) are held out. An episode is one seed of the
    /// simulator, so no validation scene is a training scene.
    pub fn load_split(
        dir: &Path,
        fraction: f64,
    ) -> Result<(Self, Vec<TrainingSample>), TrainError> {
        if !(0.0..1.0).contains(&fraction) {
            return Err(TrainError::Option {
                option: "--val-fraction".into(),
                message: format!("{fraction}: must be in [0, 1)"),
            });
        }
        let episodes = find_episodes(dir)?;
        let (train, val) = split_episodes(&episodes, fraction);
        let data = Self::from_samples(read_samples(dir, &train)?).map_err(|e| relabel(dir, e))?;
        let val = if val.is_empty() {
            Vec::new()
        } else {
            read_samples(dir, &val)?
        };
        Ok((data, val))
    }

    /// Checks that validation samples come from scenes no training sample shows: the first
    /// sample of every episode is fingerprinted (task and cloud), so a `--val` folder made
    /// with the training seeds is refused.
    pub fn check_disjoint(&self, val: &[TrainingSample]) -> Result<(), TrainError> {
        let train: std::collections::HashSet<u64> = self
            .samples
            .iter()
            .filter(|s| s.step == 0)
            .map(fingerprint)
            .collect();
        match val
            .iter()
            .find(|s| s.step == 0 && train.contains(&fingerprint(s)))
        {
            Some(s) => Err(TrainError::Option {
                option: "--val".into(),
                message: format!(
                    "a validation episode of task {} shows the same scene as a training episode \
                     (same seed?); generate validation demos with another --seed range",
                    s.task
                ),
            }),
            None => Ok(()),
        }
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
        self.inputs(&self.samples[i], config, bounds, augment, seed)
    }

    /// Model inputs of any sample (a validation one included), with this dataset's vocabulary
    /// and task indices.
    pub fn inputs(
        &self,
        s: &TrainingSample,
        config: &ModelConfig,
        bounds: &SceneBounds,
        augment: bool,
        seed: u64,
    ) -> Result<(Observation, ActionTarget), TrainError> {
        let task = self
            .tasks
            .binary_search(&s.task)
            .map_err(|_| TrainError::Option {
                option: "--val".into(),
                message: format!(
                    "task `{}` is not among the training tasks ({})",
                    s.task,
                    self.tasks.join(", ")
                ),
            })?;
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
        let proprio =
            config.proprioception(s.proprio[0] > 0.5, [s.proprio[1], s.proprio[2]], s.step);
        Ok((
            Observation {
                cloud,
                proprio,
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

fn find_episodes(dir: &Path) -> Result<Vec<EpisodeRef>, TrainError> {
    if !dir.is_dir() {
        return Err(data_error(dir, "not a folder".into()));
    }
    let episodes = discover_episodes(dir)?;
    if episodes.is_empty() {
        return Err(data_error(
            dir,
            "no episodes (expected TASK/variationV/episodes/episodeN or TASK/all_variations/episodes/episodeN)".into(),
        ));
    }
    Ok(episodes)
}

/// Keyframe samples of `episodes`, cropped to the RLBench bounds plus the augmentation margin.
fn read_samples(dir: &Path, episodes: &[EpisodeRef]) -> Result<Vec<TrainingSample>, TrainError> {
    let options = SampleOptions {
        bounds: SampleOptions::default()
            .bounds
            .expanded(AUGMENTATION_MARGIN),
        ..SampleOptions::default()
    };
    let per_episode: Vec<Vec<TrainingSample>> = episodes
        .par_iter()
        .map(|e| episode_samples(&Episode::open(&e.dir)?, &e.task, &options))
        .collect::<Result<_, tvve_data::DataError>>()?;
    let samples: Vec<TrainingSample> = per_episode.into_iter().flatten().collect();
    if samples.is_empty() {
        return Err(data_error(
            dir,
            format!(
                "{} episodes but no keyframes in any of them",
                episodes.len()
            ),
        ));
    }
    Ok(samples)
}

/// Per task (episodes in folder order), the last `round(fraction x n)` held out, at least one
/// where the task has 5 or more episodes and `fraction > 0`.
pub fn split_episodes(
    episodes: &[EpisodeRef],
    fraction: f64,
) -> (Vec<EpisodeRef>, Vec<EpisodeRef>) {
    let mut tasks: Vec<&str> = episodes.iter().map(|e| e.task.as_str()).collect();
    tasks.sort();
    tasks.dedup();
    let (mut train, mut val) = (Vec::new(), Vec::new());
    for task in tasks {
        let of_task: Vec<&EpisodeRef> = episodes.iter().filter(|e| e.task == task).collect();
        let n = of_task.len();
        let mut held = (fraction * n as f64).round() as usize;
        if fraction > 0.0 && n >= 5 {
            held = held.max(1);
        }
        let held = held.min(n.saturating_sub(1));
        train.extend(of_task[..n - held].iter().map(|e| (*e).clone()));
        val.extend(of_task[n - held..].iter().map(|e| (*e).clone()));
    }
    (train, val)
}

/// A hash of a sample's task and cloud (for the disjointness check).
fn fingerprint(s: &TrainingSample) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    s.task.hash(&mut h);
    s.cloud.len().hash(&mut h);
    // Every point: the first rows of a camera often see only the (identical) background.
    for p in s.cloud.xyz() {
        p.map(f32::to_bits).hash(&mut h);
    }
    h.finish()
}

fn data_error(dir: &Path, message: String) -> TrainError {
    TrainError::Data {
        path: dir.display().to_string(),
        message,
    }
}

fn relabel(dir: &Path, e: TrainError) -> TrainError {
    match e {
        TrainError::Data { message, .. } => data_error(dir, message),
        other => other,
    }
}

/// A seed for (seed, step, slot).
pub fn mix(seed: u64, step: u64, slot: u64) -> u64 {
    SeededRng::derive_seed(seed, step, slot)
}
