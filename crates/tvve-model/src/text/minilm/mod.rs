//! An optional pretrained sentence encoder: MiniLM-L6 (the
//! `all-MiniLM-L6-v2` sentence-transformers model, a 6-layer, 384-wide BERT).
//!
//! The weights are never downloaded: the user points to a directory holding
//! `model.safetensors` and `tokenizer.json` (an optional `config.json` beside
//! them is read for the head count and LayerNorm epsilon). The files are read
//! by the libraries that define them, the encoder is ours in burn tensors:
//!
//! - `tokenizer.rs`: HuggingFace's `tokenizers` crate on `tokenizer.json`
//!   (pure Rust: its C regex and C++ suffix-array features are off), set up
//!   for one unpadded sentence;
//! - `safetensors.rs`: the weight file, through the `safetensors` crate;
//! - `bert.rs`: the encoder itself.
//!
//! [`MiniLm::token_features`] gives the last hidden state per token (used
//! downstream as language tokens); [`MiniLm::sentence_embedding`] gives what
//! sentence-transformers returns: the mean over tokens, L2-normalised.

mod bert;
mod safetensors;
mod tokenizer;

use std::path::{Path, PathBuf};

use burn::tensor::{Device, Tensor};
use serde::Deserialize;

pub use bert::BertConfig;
pub use safetensors::SafeTensors;
pub use tokenizer::WordPieceTokenizer;

/// The weight file that [`MiniLm::load`] looks for.
pub const MODEL_FILE: &str = "model.safetensors";
/// The tokenizer file that [`MiniLm::load`] looks for.
pub const TOKENIZER_FILE: &str = "tokenizer.json";
/// The optional model configuration beside the weights.
pub const CONFIG_FILE: &str = "config.json";
/// The longest input in tokens, `[CLS]` and `[SEP]` included; longer text is
/// cut. 256 is the `max_seq_length` that sentence-transformers uses for
/// all-MiniLM-L6-v2 (the model was trained on at most 128).
pub const DEFAULT_MAX_TOKENS: usize = 256;

/// Why a MiniLM model could not be loaded or run. Every load error names
/// the file, and the field or tensor where it applies, so that a wrong or
/// truncated download can be told from a wrong folder.
#[derive(Debug, thiserror::Error)]
pub enum MiniLmError {
    /// A file could not be read (missing, unreadable).
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system reported.
        source: std::io::Error,
    },
    /// `tokenizer.json`, `config.json` or a safetensors header is not the JSON expected.
    #[error("bad JSON in {}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// Where and why parsing stopped.
        source: serde_json::Error,
    },
    /// A JSON file parses but a field has a value this encoder cannot use.
    #[error("{}: field `{field}` {reason}", path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// The field's name.
        field: String,
        /// What is wrong with its value.
        reason: String,
    },
    /// The tokenizer refused its settings or an input.
    #[error("tokenizer {}: {reason}", path.display())]
    Tokenizer {
        /// The tokenizer file.
        path: PathBuf,
        /// The tokenizer's message.
        reason: String,
    },
    /// The weight file is truncated or inconsistent.
    #[error("bad safetensors file {}: {reason}", path.display())]
    SafeTensors {
        /// The weight file.
        path: PathBuf,
        /// What is inconsistent.
        reason: String,
    },
    /// A weight the encoder needs is not in the file.
    #[error("missing tensor `{name}` in {}", path.display())]
    MissingTensor {
        /// The weight file.
        path: PathBuf,
        /// The tensor's name.
        name: String,
    },
    /// A weight has the wrong shape for the sizes read from the file.
    #[error("tensor `{name}` in {} has shape {found:?}, expected {expected:?}", path.display())]
    TensorShape {
        /// The weight file.
        path: PathBuf,
        /// The tensor's name.
        name: String,
        /// Its shape in the file.
        found: Vec<usize>,
        /// The shape the encoder needs.
        expected: Vec<usize>,
    },
    /// The tokenizer and the weights come from different models.
    #[error("tokenizer {} has token id {id}, beyond the {vocab_size} rows of the word embeddings", path.display())]
    VocabMismatch {
        /// The tokenizer file.
        path: PathBuf,
        /// The token id without an embedding row.
        id: u32,
        /// Rows of the word embeddings.
        vocab_size: usize,
    },
    /// Token ids given to [`MiniLm::forward_ids`] out of range or too many.
    #[error("invalid input: {0}")]
    Input(String),
    /// The backend failed to hand the result back to the host.
    #[error("reading the result back from the device failed: {0}")]
    Backend(String),
}

/// The fields of `config.json` that the weight shapes do not tell.
#[derive(Deserialize)]
struct ConfigJson {
    #[serde(default = "default_heads")]
    num_attention_heads: usize,
    #[serde(default = "default_eps")]
    layer_norm_eps: f64,
    #[serde(default = "default_act")]
    hidden_act: String,
    /// Checked against the weights when present.
    #[serde(default)]
    num_hidden_layers: Option<usize>,
}

impl Default for ConfigJson {
    /// MiniLM-L6's values, for a model directory without `config.json`.
    fn default() -> Self {
        Self {
            num_attention_heads: default_heads(),
            layer_norm_eps: default_eps(),
            hidden_act: default_act(),
            num_hidden_layers: None,
        }
    }
}

fn default_heads() -> usize {
    12
}
fn default_eps() -> f64 {
    1e-12
}
fn default_act() -> String {
    "gelu".into()
}

/// A loaded MiniLM encoder: tokenizer plus BERT, ready to embed sentences.
#[derive(Debug, Clone)]
pub struct MiniLm {
    tokenizer: WordPieceTokenizer,
    bert: bert::Bert,
}

impl MiniLm {
    /// Loads `model.safetensors` and `tokenizer.json` from `dir` onto the
    /// pure-Rust CPU device.
    pub fn load(dir: impl AsRef<Path>) -> Result<Self, MiniLmError> {
        Self::load_on(dir, &Device::flex())
    }

    /// As [`MiniLm::load`], onto `device`.
    pub fn load_on(dir: impl AsRef<Path>, device: &Device) -> Result<Self, MiniLmError> {
        let dir = dir.as_ref();
        Self::load_files(&dir.join(MODEL_FILE), &dir.join(TOKENIZER_FILE), device)
    }

    /// Loads from the two files wherever they are; `config.json` is read
    /// if it sits beside the weights, otherwise MiniLM-L6's values apply.
    pub fn load_files(
        model_file: &Path,
        tokenizer_file: &Path,
        device: &Device,
    ) -> Result<Self, MiniLmError> {
        let mut tokenizer = WordPieceTokenizer::from_file(tokenizer_file, DEFAULT_MAX_TOKENS)?;
        let config_path = model_file.with_file_name(CONFIG_FILE);
        let config: ConfigJson = match std::fs::read_to_string(&config_path) {
            Ok(text) => serde_json::from_str(&text).map_err(|source| MiniLmError::Json {
                path: config_path.clone(),
                source,
            })?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => ConfigJson::default(),
            Err(source) => {
                return Err(MiniLmError::Io {
                    path: config_path,
                    source,
                });
            }
        };
        if config.hidden_act != "gelu" {
            return Err(MiniLmError::Field {
                path: config_path,
                field: "hidden_act".into(),
                reason: format!(
                    "is `{}`; only the exact `gelu` is implemented",
                    config.hidden_act
                ),
            });
        }
        let st = SafeTensors::read(model_file)?;
        let bert_config = BertConfig::from_weights(
            &st,
            config.num_attention_heads,
            config.layer_norm_eps,
            config.num_hidden_layers,
        )?;
        let max_id = tokenizer.max_id();
        if max_id as usize >= bert_config.vocab_size {
            return Err(MiniLmError::VocabMismatch {
                path: tokenizer_file.to_path_buf(),
                id: max_id,
                vocab_size: bert_config.vocab_size,
            });
        }
        let bert = bert::Bert::load(&st, bert_config, device)?;
        tokenizer.set_max_tokens(DEFAULT_MAX_TOKENS.min(bert_config.max_positions))?;
        Ok(Self { tokenizer, bert })
    }

    /// The folder under `root` that holds both files: `root` itself or one
    /// of its immediate subfolders (as an unpacked archive often nests them).
    pub fn locate(root: impl AsRef<Path>) -> Option<PathBuf> {
        let root = root.as_ref();
        let holds = |d: &Path| d.join(MODEL_FILE).is_file() && d.join(TOKENIZER_FILE).is_file();
        if holds(root) {
            return Some(root.to_path_buf());
        }
        let mut subdirs: Vec<PathBuf> = std::fs::read_dir(root)
            .ok()?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_dir())
            .collect();
        subdirs.sort();
        subdirs.into_iter().find(|d| holds(d))
    }

    /// Sets the longest input in tokens, `[CLS]` and `[SEP]` included
    /// (kept between 2 and the number of position embeddings).
    pub fn with_max_tokens(mut self, max_tokens: usize) -> Result<Self, MiniLmError> {
        let max_tokens = max_tokens.clamp(2, self.bert.config().max_positions);
        self.tokenizer.set_max_tokens(max_tokens)?;
        Ok(self)
    }

    /// The sizes of the loaded encoder.
    pub fn config(&self) -> &BertConfig {
        self.bert.config()
    }

    /// Width of the token features and sentence embeddings (384).
    pub fn hidden_size(&self) -> usize {
        self.bert.config().hidden_size
    }

    /// The tokenizer, for callers that only need ids.
    pub fn tokenizer(&self) -> &WordPieceTokenizer {
        &self.tokenizer
    }

    /// The token ids of `sentence`: `[CLS]`, pieces, `[SEP]`, no padding.
    pub fn tokenize(&self, sentence: &str) -> Result<Vec<u32>, MiniLmError> {
        self.tokenizer.encode(sentence)
    }

    /// The last hidden state of the ids, `[ids.len(), hidden]` on the
    /// model's device. Ids must be below the vocabulary size, and at most
    /// as many as there are position embeddings.
    pub fn forward_ids(&self, ids: &[u32]) -> Result<Tensor<2>, MiniLmError> {
        let cfg = self.bert.config();
        if ids.is_empty() || ids.len() > cfg.max_positions {
            return Err(MiniLmError::Input(format!(
                "{} token ids; expected 1 to {}",
                ids.len(),
                cfg.max_positions
            )));
        }
        if let Some(&bad) = ids.iter().find(|&&id| id as usize >= cfg.vocab_size) {
            return Err(MiniLmError::Input(format!(
                "token id {bad} >= vocabulary size {}",
                cfg.vocab_size
            )));
        }
        Ok(self.bert.forward(ids))
    }

    /// The ids of `sentence` and its per-token features, row-major
    /// `[ids.len() * hidden_size()]`.
    pub fn token_features(&self, sentence: &str) -> Result<(Vec<u32>, Vec<f32>), MiniLmError> {
        let ids = self.tokenize(sentence)?;
        let features = read_back(self.forward_ids(&ids)?)?;
        Ok((ids, features))
    }

    /// The mean of the token features over all tokens (`[CLS]` and `[SEP]`
    /// included, as sentence-transformers' mean pooling with a full mask).
    pub fn mean_pooled(&self, sentence: &str) -> Result<Vec<f32>, MiniLmError> {
        let ids = self.tokenize(sentence)?;
        read_back(self.forward_ids(&ids)?.mean_dim(0))
    }

    /// The sentence embedding: the mean-pooled vector divided by its L2
    /// norm, which is what `SentenceTransformer.encode` returns for this
    /// model (its last module is a normaliser).
    pub fn sentence_embedding(&self, sentence: &str) -> Result<Vec<f32>, MiniLmError> {
        let mut v = self.mean_pooled(sentence)?;
        let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-12);
        v.iter_mut().for_each(|x| *x /= norm);
        Ok(v)
    }
}

fn read_back<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>, MiniLmError> {
    t.try_into_data()
        .map_err(|e| MiniLmError::Backend(format!("{e:?}")))?
        .try_into_vec::<f32>()
        .map_err(|e| MiniLmError::Backend(format!("{e:?}")))
}

#[cfg(test)]
mod tests {
    /// The model can be shared by threads (e.g. a rayon data loader).
    #[test]
    fn model_is_send_and_sync() {
        fn shared<T: Send + Sync>() {}
        shared::<super::MiniLm>();
    }
}
