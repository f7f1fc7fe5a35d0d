//! Model configuration: the `small` and `paper` presets and TOML files users copy and edit.
//!
//! Every section rejects unknown keys, so a typo in a hand-edited file is an error that names
//! the key instead of a silently ignored setting; [`ModelConfig::validate`] checks the values.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::ModelError;

mod validate;

/// The whole model: both MVTs, TaskMoE, MVEP, the action head, the text encoder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// A label for reports.
    pub name: String,
    /// Side of every rendered view in pixels (stage 1 and stage 2).
    pub image_size: usize,
    /// Side of a square patch (the patchify convolution's kernel and stride).
    pub patch_size: usize,
    /// Channels after the patchify convolution (RVT-2: 64); the proprio embedding has as many.
    pub patch_channels: usize,
    /// Width of the attention trunk (RVT-2: 512).
    pub width: usize,
    /// Attention layers: the first half attend within each view, the second half across all
    /// views and the language tokens (RVT-2: 8).
    pub depth: usize,
    /// Attention heads (width must divide by it).
    pub heads: usize,
    /// Feed-forward expansion of the trunk blocks.
    pub ff_mult: usize,
    /// Channels of the feature maps the heatmap decoder and the action head read (RVT-2: 128).
    pub feature_channels: usize,
    /// Length of the proprioception vector: [gripper open, left finger, right finger] as ARP
    /// (3), plus the episode time step when `proprio_time` is on (4).
    pub proprio_dim: usize,
    /// Append PerAct / RVT-2's time step `(1 - t / 24) * 2 - 1` (t = keyframe index of the
    /// observation, the policy step in evaluation) to the proprioception. ARP and TAVP drop it;
    /// it tells apart the steps of a task whose scenes look alike. Needs `proprio_dim = 4`.
    #[serde(default)]
    pub proprio_time: bool,
    /// Number of tasks the task embedding and the task-gate matrix have rows for.
    pub num_tasks: usize,
    /// Stage-2 zoom factor around the stage-1 point (RVT-2: 4).
    pub zoom: f64,
    /// Training noise on the zoom centre, cube units (RVT-2: 0.1 = +-5 cm).
    pub zoom_noise: f64,
    /// Resolution of the voxel lattice heatmaps are searched on (RVT-2: 224).
    pub search_grid: usize,
    /// TaskMoE (Appendix B).
    pub moe: MoeConfig,
    /// The Multi-Viewpoint Exploration Policy.
    pub mvep: MvepConfig,
    /// The action head.
    pub head: HeadConfig,
    /// The instruction encoder.
    pub text: TextConfig,
}

/// TaskMoE settings (Appendix B; defaults of the official code where the paper is silent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoeConfig {
    /// Off: the ablation "without TaskMoE" (the trunk is the plain MVT).
    pub enabled: bool,
    /// TaskMoE layers inserted between the per-view and the joint halves of each MVT.
    pub layers: usize,
    /// Size of the shared expert pool N_E.
    pub experts: usize,
    /// Number of latent gates N_G (fewer than tasks).
    pub gates: usize,
    /// Experts per token (k).
    pub top_k: usize,
    /// Capacity = max(min_capacity, ceil(capacity_factor * tokens * slots / buckets)).
    pub capacity_factor: f64,
    /// Smallest capacity of a gate or expert.
    pub min_capacity: usize,
    /// Hidden expansion of each expert's feed-forward network.
    pub expert_ff_mult: usize,
    /// lambda_g: gate balance loss weight.
    pub gate_balance: f64,
    /// lambda_e: expert balance loss weight.
    pub expert_balance: f64,
    /// eta_g: weight of the (subtracted) gate entropy.
    pub gate_entropy: f64,
    /// eta_e: weight of the (subtracted) expert entropy.
    pub expert_entropy: f64,
    /// lambda_sem: weight of the semantic regulariser on the task-gate matrix.
    pub semantic: f64,
}

/// MVEP settings (paper Section 3.3, Appendix C).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MvepConfig {
    /// Number of virtual views K.
    pub views: usize,
    /// Points sampled by FPS from the zoomed cloud (2048).
    pub points: usize,
    /// Embedding width of the global feature and the heads (512).
    pub hidden: usize,
    /// Radial range of the camera centre in zoomed cube units.
    pub r_min: f64,
    /// See `r_min`.
    pub r_max: f64,
}

/// Which action head predicts stage-2 points, rotation, gripper and collision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadKind {
    /// ARP's autoregressive policy with chunk-causal attention (the paper's choice).
    Autoregressive,
    /// RVT-2's MLP rotation head over pooled features.
    Rvt2,
}

/// Action-head settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadConfig {
    /// Autoregressive (default) or RVT-2 style.
    pub kind: HeadKind,
    /// Width of the head's token stream (ARP: 128).
    pub width: usize,
    /// Self-attention layers of the autoregressive head.
    pub layers: usize,
    /// Heads of the autoregressive head.
    pub heads: usize,
    /// Rotation bins per axis (72 x 5 degrees).
    pub rotation_bins: usize,
    /// Teacher forcing feeds the rotation tokens their true bin shifted by an offset in
    /// `-n..=n` (probabilities 0.1 / 0.2 / 0.4 / 0.2 / 0.1 for n = 2, ARP's table made
    /// symmetric; RVT-2's `rot_x_y_aug` is +-2 bins), so greedy decoding meets inputs it saw in
    /// training. 0 turns it off.
    #[serde(default = "default_teacher_noise_bins")]
    pub teacher_noise_bins: usize,
}

fn default_teacher_noise_bins() -> usize {
    2
}

/// Instruction encoder choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TextEncoderKind {
    /// A trainable embedding over a word vocabulary built from the training instructions.
    Learned,
    /// Frozen MiniLM-L6 token features (384-d), from files the user points to.
    Minilm,
}

/// Text settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextConfig {
    /// Learned (default) or MiniLM.
    pub encoder: TextEncoderKind,
    /// Instruction tokens kept (longer instructions are cut, shorter ones padded and masked).
    pub max_tokens: usize,
    /// Width of the learned word embedding (MiniLM: fixed 384).
    pub embedding_dim: usize,
}

impl ModelConfig {
    /// A model for tests and smoke runs (seconds per step in an unoptimised build): the
    /// `small` architecture at 32^2 views, width 32, 2 layers, 4 experts.
    pub fn tiny() -> Self {
        let mut c = Self::small();
        c.name = "tiny".into();
        c.image_size = 32;
        c.search_grid = 32;
        c.patch_channels = 8;
        c.width = 32;
        c.depth = 2;
        c.heads = 2;
        c.feature_channels = 16;
        c.moe.experts = 4;
        c.moe.gates = 2;
        c.mvep.points = 64;
        c.mvep.hidden = 32;
        c.head.width = 16;
        c.head.layers = 1;
        c.head.heads = 2;
        c.text.embedding_dim = 16;
        c
    }

    /// The configuration that trains on a CPU: 112^2 views, patch 8, width 128, 4 layers.
    pub fn small() -> Self {
        ModelConfig {
            name: "small".into(),
            image_size: 112,
            patch_size: 8,
            patch_channels: 32,
            width: 128,
            depth: 4,
            heads: 4,
            ff_mult: 2,
            feature_channels: 64,
            proprio_dim: 3,
            proprio_time: false,
            num_tasks: 18,
            zoom: 4.0,
            zoom_noise: 0.1,
            search_grid: 112,
            moe: MoeConfig {
                enabled: true,
                layers: 1,
                experts: 8,
                gates: 4,
                top_k: 2,
                capacity_factor: 1.25,
                min_capacity: 4,
                expert_ff_mult: 2,
                gate_balance: 1e-2,
                expert_balance: 1e-2,
                gate_entropy: 1e-2,
                expert_entropy: 1e-2,
                semantic: 1e-4,
            },
            mvep: MvepConfig {
                views: 3,
                points: 1024,
                hidden: 256,
                r_min: 0.75,
                r_max: 1.3,
            },
            head: HeadConfig {
                kind: HeadKind::Autoregressive,
                width: 64,
                layers: 2,
                heads: 4,
                rotation_bins: 72,
                teacher_noise_bins: 2,
            },
            text: TextConfig {
                encoder: TextEncoderKind::Learned,
                max_tokens: 16,
                embedding_dim: 64,
            },
        }
    }

    /// The `small` architecture at 64^2 views (8 x 8 patches per view): a training step about
    /// 5x cheaper than `small` on a CPU, 15.6 mm per stage-1 pixel and 3.9 mm per stage-2 pixel
    /// of RLBench's 1 m bounds. The quickstart's config (docs/learning.md).
    pub fn quick() -> Self {
        ModelConfig {
            name: "quick".into(),
            image_size: 64,
            search_grid: 64,
            ..Self::small()
        }
    }

    /// The paper's size: 224^2 views, patch 14, width 512, 8 layers, 8 heads, N_E 16, N_G 8.
    pub fn paper() -> Self {
        ModelConfig {
            name: "paper".into(),
            image_size: 224,
            patch_size: 14,
            patch_channels: 64,
            width: 512,
            depth: 8,
            heads: 8,
            ff_mult: 4,
            feature_channels: 128,
            search_grid: 224,
            moe: MoeConfig {
                experts: 16,
                gates: 8,
                expert_ff_mult: 4,
                ..Self::small().moe
            },
            mvep: MvepConfig {
                points: 2048,
                hidden: 512,
                ..Self::small().mvep
            },
            head: HeadConfig {
                width: 128,
                layers: 4,
                heads: 8,
                ..Self::small().head
            },
            text: TextConfig {
                embedding_dim: 128,
                max_tokens: 24,
                ..Self::small().text
            },
            ..Self::small()
        }
    }

    /// A preset by name (`tiny` for smoke runs, `quick`, `small`, `paper`) or a TOML file.
    pub fn resolve(name_or_path: &str) -> Result<Self, ModelError> {
        match name_or_path {
            "tiny" => Ok(Self::tiny()),
            "small" => Ok(Self::small()),
            "quick" => Ok(Self::quick()),
            "paper" => Ok(Self::paper()),
            path => Self::from_toml_file(Path::new(path)),
        }
    }

    /// The proprioception vector of an observation: `[gripper_open, finger 0, finger 1]`, and
    /// with `proprio_time` the time step of `step` (the observation's keyframe index).
    pub fn proprioception(&self, gripper_open: bool, fingers: [f32; 2], step: usize) -> Vec<f32> {
        let mut v = vec![gripper_open as u8 as f32, fingers[0], fingers[1]];
        if self.proprio_time {
            v.push(time_step_feature(step));
        }
        v
    }

    /// Reads and validates a TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ModelError> {
        let bytes = std::fs::read(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ModelError::Config {
            source_name: path.display().to_string(),
            message: format!(
                "not UTF-8 text (byte {} is not valid UTF-8)",
                e.utf8_error().valid_up_to()
            ),
        })?;
        Self::from_toml_str(&text).map_err(|e| match e {
            ModelError::Config { message, .. } => ModelError::Config {
                source_name: path.display().to_string(),
                message,
            },
            other => other,
        })
    }

    /// Parses and validates TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ModelError> {
        let config: ModelConfig = toml::from_str(text).map_err(|e| ModelError::Config {
            source_name: "<toml>".into(),
            message: e.to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// The TOML text of this configuration.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a ModelConfig always serialises")
    }

    /// Patches along one side of a view.
    pub fn patches_per_side(&self) -> usize {
        self.image_size / self.patch_size
    }

    /// Width of the language features entering the MVT.
    pub fn language_dim(&self) -> usize {
        match self.text.encoder {
            TextEncoderKind::Learned => self.text.embedding_dim,
            TextEncoderKind::Minilm => crate::text::MINILM_DIM,
        }
    }
}

/// PerAct / RVT-2's episode length for the time feature (`peract_utils` episode_length 25).
pub const TIME_STEP_EPISODE_LENGTH: usize = 25;

/// RVT-2's time feature `(1 - t / (L - 1)) * 2 - 1`: 1 at the first step, -1 at step 24.
pub fn time_step_feature(step: usize) -> f32 {
    ((1.0 - step as f64 / (TIME_STEP_EPISODE_LENGTH - 1) as f64) * 2.0 - 1.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_round_trip_through_toml() {
        for c in [
            ModelConfig::quick(),
            ModelConfig::small(),
            ModelConfig::paper(),
        ] {
            c.validate().unwrap();
            assert_eq!(ModelConfig::from_toml_str(&c.to_toml()).unwrap(), c);
        }
    }

    #[test]
    fn unknown_key_is_named() {
        let text = ModelConfig::small()
            .to_toml()
            .replace("zoom = 4.0", "zoom = 4.0\nzooom = 3");
        let err = ModelConfig::from_toml_str(&text).unwrap_err().to_string();
        assert!(err.contains("zooom"), "{err}");
    }

    #[test]
    fn bad_relation_names_the_field() {
        let mut c = ModelConfig::small();
        c.image_size = 100;
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("image_size = 100"), "{err}");
    }

    #[test]
    fn time_step_feature_follows_rvt2_and_needs_a_fourth_proprio_slot() {
        assert_eq!(time_step_feature(0), 1.0);
        assert!((time_step_feature(12) - 0.0).abs() < 1e-6);
        assert_eq!(time_step_feature(24), -1.0);
        let mut c = ModelConfig::small();
        assert_eq!(
            c.proprioception(true, [0.04, 0.03], 5),
            vec![1.0, 0.04, 0.03]
        );
        c.proprio_time = true;
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("proprio_dim = 3"), "{err}");
        c.proprio_dim = 4;
        c.validate().unwrap();
        let v = c.proprioception(false, [0.0, 0.0], 6);
        assert_eq!(v.len(), 4);
        assert!((v[3] - 0.5).abs() < 1e-6);
        // Configs written before the option existed still load (defaults: off, 2 bins).
        let old = ModelConfig::small()
            .to_toml()
            .replace("proprio_time = false\n", "")
            .replace("teacher_noise_bins = 2\n", "");
        assert_eq!(
            ModelConfig::from_toml_str(&old).unwrap(),
            ModelConfig::small()
        );
    }

    #[test]
    fn shipped_toml_files_match_the_presets() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
        for (file, preset) in [
            ("quick.toml", ModelConfig::quick()),
            ("small.toml", ModelConfig::small()),
            ("paper.toml", ModelConfig::paper()),
        ] {
            // `TVVE_WRITE_CONFIGS=1 cargo test -p tvve-model shipped` regenerates the files.
            if std::env::var_os("TVVE_WRITE_CONFIGS").is_some() {
                let header = format!(
                    "# The `{}` preset of tvve-model. Copy, edit and pass with --config FILE.toml;\n\
                     # unknown keys are rejected. Field meanings: crates/tvve-model/src/config.rs\n\n",
                    preset.name
                );
                std::fs::write(dir.join(file), header + &preset.to_toml()).unwrap();
            }
            assert_eq!(
                ModelConfig::from_toml_file(&dir.join(file)).unwrap(),
                preset,
                "{file}"
            );
        }
    }
}
