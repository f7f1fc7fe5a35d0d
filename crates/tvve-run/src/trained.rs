//! A trained run folder as a policy loads it (`tvve eval`, `tvve serve`, `tvve viz`): the
//! `config.toml`, `vocabulary.json` and `tasks.json` that `tvve train` writes ([`crate::folder`]),
//! and the weights of the latest or best checkpoint ([`crate::checkpoint`]); plus the conversion
//! of a live observation (fused world cloud, gripper state, instruction, task) into the model's
//! inputs exactly as training built them.

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use tvve_geom::{PointCloud, World};
use tvve_model::ModelConfig;
use tvve_model::pipeline::{ActTrace, Action, Language, Observation, StepOptions, Tvve};
use tvve_model::text::Vocabulary;

use crate::checkpoint::{self, CheckpointChoice};
use crate::error::RunError;
use crate::export;
use crate::folder::read_run_files;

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
    /// The checkpoint folder the weights came from (an exported run: its own folder).
    pub checkpoint: PathBuf,
    /// The model (on an inference device, no autodiff).
    pub model: Tvve,
}

impl TrainedRun {
    /// Loads `dir`'s config, vocabulary, tasks and latest checkpoint on `device`.
    pub fn load(dir: &Path, device: &Device) -> Result<Self, RunError> {
        Self::load_checkpoint(dir, device, CheckpointChoice::Latest)
    }

    /// Loads `dir` with the weights of the chosen checkpoint.
    pub fn load_checkpoint(
        dir: &Path,
        device: &Device,
        choice: CheckpointChoice,
    ) -> Result<Self, RunError> {
        let missing = |what: &str| RunError::Data {
            path: dir.join(what).display().to_string(),
            message: "missing: is this a run folder written by `tvve train`?".into(),
        };
        if !dir.is_dir() {
            return Err(RunError::Data {
                path: dir.display().to_string(),
                message: "not a folder".into(),
            });
        }
        if !dir.join("config.toml").is_file() {
            return Err(missing("config.toml"));
        }
        let (config, vocabulary, tasks) = read_run_files(dir)?;
        if export::is_exported(dir) {
            return Self::load_exported(dir, device, choice, config, vocabulary, tasks);
        }
        let checkpoint = match choice {
            CheckpointChoice::Latest => {
                checkpoint::latest(dir)?.ok_or_else(|| missing("checkpoints/latest"))?
            }
            CheckpointChoice::Best => checkpoint::best(dir)?.ok_or_else(|| RunError::Data {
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

    /// An exported run ([`crate::export`]): its one set of weights, from `model.safetensors`.
    fn load_exported(
        dir: &Path,
        device: &Device,
        choice: CheckpointChoice,
        config: ModelConfig,
        vocabulary: Vocabulary,
        tasks: Vec<String>,
    ) -> Result<Self, RunError> {
        if choice == CheckpointChoice::Best {
            let info = export::read_export_info(dir)?;
            return Err(RunError::Option {
                option: "--checkpoint".into(),
                message: format!(
                    "`best`: {} is an exported run with one checkpoint ({} of {}); use latest",
                    dir.display(),
                    info.checkpoint,
                    info.source_run
                ),
            });
        }
        let path = dir.join(export::WEIGHTS_FILE);
        let bytes = std::fs::read(&path).map_err(|e| RunError::io(&path, e))?;
        let mut model = Tvve::new(&config, vocabulary.len(), device);
        checkpoint::load_model_bytes(&mut model, bytes, &path)?;
        Ok(TrainedRun {
            dir: dir.to_path_buf(),
            config,
            vocabulary,
            tasks,
            checkpoint: dir.to_path_buf(),
            model,
        })
    }

    /// The index of task `name`, or an error listing the run's tasks.
    pub fn task_index(&self, name: &str) -> Result<usize, RunError> {
        self.tasks
            .iter()
            .position(|t| t == name)
            .ok_or_else(|| RunError::Option {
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
    ) -> Result<Action, RunError> {
        Ok(self.model.act(&self.config, observation, options)?)
    }

    /// [`TrainedRun::act`] with what the policy saw (both stages' views and heatmaps).
    pub fn act_traced(
        &self,
        observation: &Observation,
        options: &StepOptions,
    ) -> Result<(Action, ActTrace), RunError> {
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
