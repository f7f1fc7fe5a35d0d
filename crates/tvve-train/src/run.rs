//! A trained run folder as a policy loads it (`tvve eval`, `tvve serve`, `tvve viz`): the
//! `config.toml`, `vocabulary.json` and `tasks.json` that `tvve train` writes, and the weights of
//! the latest checkpoint; plus the conversion of a live observation (fused world cloud, gripper
//! state, instruction, task) into the model's inputs exactly as training built them.

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use tvve_geom::{PointCloud, World};
use tvve_model::ModelConfig;
use tvve_model::pipeline::{ActTrace, Action, Language, Observation, StepOptions, Tvve};
use tvve_model::text::Vocabulary;

use crate::{TrainError, checkpoint};

/// Which checkpoint of a run to load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CheckpointChoice {
    /// The newest (`checkpoints/latest`).
    #[default]
    Latest,
    /// The best by held-out validation (`checkpoints/best`).
    Best,
}

impl std::str::FromStr for CheckpointChoice {
    type Err = TrainError;

    fn from_str(s: &str) -> Result<Self, TrainError> {
        match s {
            "latest" => Ok(CheckpointChoice::Latest),
            "best" => Ok(CheckpointChoice::Best),
            other => Err(TrainError::Option {
                option: "--checkpoint".into(),
                message: format!("`{other}`: expected latest or best"),
            }),
        }
    }
}

/// A run ready to act.
pub struct TrainedRun {
    /// The run folder.
    pub dir: PathBuf,
    /// The model config it was trained with.
    pub config: ModelConfig,
    /// The word vocabulary of its training instructions.
    pub vocabulary: Vocabulary,
    /// Task names; a task's index is its position here.
    pub tasks: Vec<String>,
    /// The checkpoint folder the weights came from.
    pub checkpoint: PathBuf,
    /// The model (on an inference device, no autodiff).
    pub model: Tvve,
}

impl TrainedRun {
    /// Loads `dir`'s config, vocabulary, tasks and latest checkpoint on `device`.
    pub fn load(dir: &Path, device: &Device) -> Result<Self, TrainError> {
        Self::load_checkpoint(dir, device, CheckpointChoice::Latest)
    }

    /// Loads `dir` with the weights of the chosen checkpoint.
    pub fn load_checkpoint(
        dir: &Path,
        device: &Device,
        choice: CheckpointChoice,
    ) -> Result<Self, TrainError> {
        let missing = |what: &str| TrainError::Data {
            path: dir.join(what).display().to_string(),
            message: "missing: is this a run folder written by `tvve train`?".into(),
        };
        if !dir.is_dir() {
            return Err(TrainError::Data {
                path: dir.display().to_string(),
                message: "not a folder".into(),
            });
        }
        if !dir.join("config.toml").is_file() {
            return Err(missing("config.toml"));
        }
        let (config, vocabulary, tasks) = read_run_files(dir)?;
        let checkpoint = match choice {
            CheckpointChoice::Latest => {
                checkpoint::latest(dir)?.ok_or_else(|| missing("checkpoints/latest"))?
            }
            CheckpointChoice::Best => checkpoint::best(dir)?.ok_or_else(|| TrainError::Data {
                path: dir.join("checkpoints/best").display().to_string(),
                message: "missing: the run was trained without validation (--val-fraction 0)"
                    .into(),
            })?,
        };
        let model = Tvve::new(&config, vocabulary.len(), device);
        let model = checkpoint::load_weights(model, &checkpoint)?;
        Ok(TrainedRun {
            dir: dir.to_path_buf(),
            config,
            vocabulary,
            tasks,
            checkpoint,
            model,
        })
    }

    /// The index of task `name`, or an error listing the run's tasks.
    pub fn task_index(&self, name: &str) -> Result<usize, TrainError> {
        self.tasks
            .iter()
            .position(|t| t == name)
            .ok_or_else(|| TrainError::Option {
                option: "task".into(),
                message: format!(
                    "`{name}` is not a task of run {} (it has {})",
                    self.dir.display(),
                    self.tasks.join(", ")
                ),
            })
    }

    /// The model's inputs for a fused world cloud (cropping is the pipeline's), the gripper state,
    /// an instruction of task `task` and the policy step (0 for the first action of an episode;
    /// the time input of configs with `proprio_time`).
    pub fn observation(
        &self,
        cloud: PointCloud<World>,
        gripper: GripperState,
        instruction: &str,
        task: usize,
        step: usize,
    ) -> Observation {
        let e = self
            .vocabulary
            .encode(instruction, self.config.text.max_tokens);
        Observation {
            cloud,
            proprio: self.config.proprioception(
                gripper.open,
                gripper.fingers.map(|f| f as f32),
                step,
            ),
            language: Language::Tokens {
                ids: e.ids,
                pad: e.pad,
            },
            task,
        }
    }

    /// One greedy step of the policy.
    pub fn act(
        &self,
        observation: &Observation,
        options: &StepOptions,
    ) -> Result<Action, TrainError> {
        Ok(self.model.act(&self.config, observation, options)?)
    }

    /// [`TrainedRun::act`] with what the policy saw (both stages' views and heatmaps).
    pub fn act_traced(
        &self,
        observation: &Observation,
        options: &StepOptions,
    ) -> Result<(Action, ActTrace), TrainError> {
        Ok(self.model.act_traced(&self.config, observation, options)?)
    }
}

/// The gripper's state as the proprioception of ARP / TAVP sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperState {
    /// Whether the gripper is open.
    pub open: bool,
    /// The two finger joint positions (m); Panda: 0.04 each when fully open.
    pub fingers: [f64; 2],
}

/// Writes the files that make `dir` a run folder [`TrainedRun::load`] can read: the config,
/// the vocabulary and the task list (the checkpoints come from training).
pub fn write_run_files(
    dir: &Path,
    config: &ModelConfig,
    vocabulary: &Vocabulary,
    tasks: &[String],
) -> Result<(), TrainError> {
    std::fs::create_dir_all(dir).map_err(|e| TrainError::io(dir, e))?;
    let json = |v: serde_json::Result<String>| v.expect("plain data serialises").into_bytes();
    checkpoint::write_atomic(&dir.join("config.toml"), config.to_toml().as_bytes())?;
    checkpoint::write_atomic(
        &dir.join("vocabulary.json"),
        &json(serde_json::to_string_pretty(vocabulary)),
    )?;
    checkpoint::write_atomic(
        &dir.join("tasks.json"),
        &json(serde_json::to_string_pretty(tasks)),
    )
}

/// The config, vocabulary and task list of run folder `dir` (what [`write_run_files`] wrote),
/// checked against each other: the tasks are distinct, non-empty and no more than the config's
/// `num_tasks` (a task's index selects a row of the model's task embedding).
pub fn read_run_files(dir: &Path) -> Result<(ModelConfig, Vocabulary, Vec<String>), TrainError> {
    let config_path = dir.join("config.toml");
    let config = ModelConfig::from_toml_file(&config_path)?;
    let vocabulary: Vocabulary = read_json(&dir.join("vocabulary.json"))?;
    let path = dir.join("tasks.json");
    let tasks: Vec<String> = read_json(&path)?;
    let bad = |message: String| TrainError::Data {
        path: path.display().to_string(),
        message,
    };
    if tasks.is_empty() || tasks.len() > config.num_tasks {
        return Err(bad(format!(
            "{} tasks, but {} has room for 1..={} (num_tasks)",
            tasks.len(),
            config_path.display(),
            config.num_tasks
        )));
    }
    let mut seen = std::collections::BTreeSet::new();
    for (i, t) in tasks.iter().enumerate() {
        if t.trim().is_empty() || !seen.insert(t) {
            return Err(bad(format!("task {i} `{t}` is empty or repeated")));
        }
    }
    Ok((config, vocabulary, tasks))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, TrainError> {
    let bytes = std::fs::read(path).map_err(|e| TrainError::io(path, e))?;
    serde_json::from_slice(&bytes).map_err(|e| TrainError::Data {
        path: path.display().to_string(),
        message: format!("not valid JSON for this file: {e}"),
    })
}
