//! The BERT encoder of MiniLM as plain burn tensors: embeddings, then
//! post-LayerNorm transformer layers with exact (erf) GELU.
//!
//! The model is frozen, so weights are plain `Tensor`s rather than burn
//! modules. PyTorch stores a Linear weight as `[out, in]`; it is transposed
//! once at load to `[in, out]` so the forward pass is `x · W + b` with no
//! per-call transpose, and the query, key and value projections are joined
//! into one `[hidden, 3·hidden]` matrix so that each layer starts with a
//! single matrix product.

use burn::tensor::activation::{gelu, softmax};
use burn::tensor::{Device, Int, Tensor, TensorData};

use super::MiniLmError;
use super::safetensors::SafeTensors;

/// Sizes of the encoder, read from the weight shapes (and `config.json`
/// for the two values that shapes do not tell).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BertConfig {
    /// Rows of the word embedding table.
    pub vocab_size: usize,
    /// Width of every token feature (384 for MiniLM-L6).
    pub hidden_size: usize,
    /// Attention heads per layer (12 for MiniLM-L6).
    pub num_heads: usize,
    /// Transformer layers (6 for MiniLM-L6).
    pub num_layers: usize,
    /// Width of the feed-forward block (1536 for MiniLM-L6).
    pub intermediate_size: usize,
    /// Rows of the position table: the longest input in tokens.
    pub max_positions: usize,
    /// LayerNorm epsilon (1e-12 for BERT).
    pub layer_norm_eps: f64,
}

/// A LayerNorm's scale and shift, each `[1, hidden]`.
#[derive(Debug, Clone)]
struct Norm {
    gamma: Tensor<2>,
    beta: Tensor<2>,
}

/// A Linear layer as `[in, out]` weight and `[1, out]` bias.
#[derive(Debug, Clone)]
struct Dense {
    weight: Tensor<2>,
    bias: Tensor<2>,
}

impl Dense {
    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        x.matmul(self.weight.clone()) + self.bias.clone()
    }
}

#[derive(Debug, Clone)]
struct Layer {
    qkv: Dense,
    attn_out: Dense,
    attn_norm: Norm,
    ff_in: Dense,
    ff_out: Dense,
    ff_norm: Norm,
}

/// The loaded encoder.
#[derive(Debug, Clone)]
pub struct Bert {
    config: BertConfig,
    device: Device,
    word: Tensor<2>,
    position: Tensor<2>,
    /// Row 0 of the token type table: every token is of type 0.
    token_type: Tensor<2>,
    embed_norm: Norm,
    layers: Vec<Layer>,
}

/// Reads tensors from one file onto one device, checking shapes.
struct Loader<'a> {
    st: &'a SafeTensors,
    device: &'a Device,
}

impl Loader<'_> {
    fn raw(&self, name: &str, shape: &[usize]) -> Result<Vec<f32>, MiniLmError> {
        self.st.f32_tensor(name, shape)
    }

    fn matrix(&self, name: &str, rows: usize, cols: usize) -> Result<Tensor<2>, MiniLmError> {
        let data = self.raw(name, &[rows, cols])?;
        Ok(Tensor::from_data(
            TensorData::new(data, [rows, cols]),
            self.device,
        ))
    }

    fn row(&self, name: &str, len: usize) -> Result<Tensor<2>, MiniLmError> {
        let data = self.raw(name, &[len])?;
        Ok(Tensor::from_data(
            TensorData::new(data, [1, len]),
            self.device,
        ))
    }

    fn norm(&self, prefix: &str, len: usize) -> Result<Norm, MiniLmError> {
        Ok(Norm {
            gamma: self.row(&format!("{prefix}.weight"), len)?,
            beta: self.row(&format!("{prefix}.bias"), len)?,
        })
    }

    /// Loads the PyTorch Linears `prefixes` (each `[out, in]`) side by side
    /// as one `[in, sum of outs]` layer.
    fn dense(&self, prefixes: &[&str], input: usize, output: usize) -> Result<Dense, MiniLmError> {
        let total = output * prefixes.len();
        let mut weight = vec![0.0f32; input * total];
        let mut bias = Vec::with_capacity(total);
        for (k, prefix) in prefixes.iter().enumerate() {
            let w = self.raw(&format!("{prefix}.weight"), &[output, input])?;
            for (o, row) in w.chunks_exact(input).enumerate() {
                for (i, &v) in row.iter().enumerate() {
                    weight[i * total + k * output + o] = v;
                }
            }
            bias.extend(self.raw(&format!("{prefix}.bias"), &[output])?);
        }
        Ok(Dense {
            weight: Tensor::from_data(TensorData::new(weight, [input, total]), self.device),
            bias: Tensor::from_data(TensorData::new(bias, [1, total]), self.device),
        })
    }
}

/// The size `dim` of tensor `name`, which must exist and be a matrix.
fn matrix_dim(st: &SafeTensors, name: &str, dim: usize) -> Result<usize, MiniLmError> {
    match st.shape(name) {
        Some(&[rows, cols]) => Ok([rows, cols][dim]),
        Some(other) => Err(MiniLmError::SafeTensors {
            path: st.path().to_path_buf(),
            reason: format!("tensor `{name}` has shape {other:?}, expected a matrix"),
        }),
        None => Err(MiniLmError::MissingTensor {
            path: st.path().to_path_buf(),
            name: name.to_owned(),
        }),
    }
}

impl BertConfig {
    /// Reads the sizes from the tensor shapes of `st`; `num_heads` and
    /// `layer_norm_eps` cannot be seen there and are passed in. The layer
    /// count is `num_layers` if given (from `config.json`), else one more
    /// than the highest `encoder.layer.N` in the file, so that a missing
    /// tensor of any layer is reported rather than shortening the model.
    pub fn from_weights(
        st: &SafeTensors,
        num_heads: usize,
        layer_norm_eps: f64,
        num_layers: Option<usize>,
    ) -> Result<Self, MiniLmError> {
        let word = "embeddings.word_embeddings.weight";
        let highest_layer = st
            .names()
            .filter_map(|n| {
                n.strip_prefix("encoder.layer.")?
                    .split('.')
                    .next()?
                    .parse()
                    .ok()
            })
            .max();
        let num_layers = num_layers.unwrap_or(highest_layer.map_or(0, |l: usize| l + 1));
        let config = Self {
            vocab_size: matrix_dim(st, word, 0)?,
            hidden_size: matrix_dim(st, word, 1)?,
            num_heads,
            num_layers,
            intermediate_size: matrix_dim(st, "encoder.layer.0.intermediate.dense.weight", 0)?,
            max_positions: matrix_dim(st, "embeddings.position_embeddings.weight", 0)?,
            layer_norm_eps,
        };
        let bad = |reason: String| MiniLmError::SafeTensors {
            path: st.path().to_path_buf(),
            reason,
        };
        let h = config.hidden_size;
        if h == 0 || num_heads == 0 || !h.is_multiple_of(num_heads) {
            return Err(bad(format!(
                "hidden size {h} does not split into {num_heads} heads"
            )));
        }
        if config.max_positions < 2 {
            return Err(bad(
                "fewer than 2 position embeddings: no room for [CLS] and [SEP]".into(),
            ));
        }
        if matrix_dim(st, "embeddings.token_type_embeddings.weight", 0)? == 0 {
            return Err(bad(
                "`embeddings.token_type_embeddings.weight` has no rows".into()
            ));
        }
        Ok(config)
    }
}

impl Bert {
    /// Loads every weight named by `config` from `st` onto `device`.
    pub fn load(
        st: &SafeTensors,
        config: BertConfig,
        device: &Device,
    ) -> Result<Self, MiniLmError> {
        let ld = Loader { st, device };
        let h = config.hidden_size;
        let layers = (0..config.num_layers)
            .map(|l| {
                let p = format!("encoder.layer.{l}");
                let (q, k, v) = (
                    format!("{p}.attention.self.query"),
                    format!("{p}.attention.self.key"),
                    format!("{p}.attention.self.value"),
                );
                Ok(Layer {
                    qkv: ld.dense(&[&q, &k, &v], h, h)?,
                    attn_out: ld.dense(&[&format!("{p}.attention.output.dense")], h, h)?,
                    attn_norm: ld.norm(&format!("{p}.attention.output.LayerNorm"), h)?,
                    ff_in: ld.dense(
                        &[&format!("{p}.intermediate.dense")],
                        h,
                        config.intermediate_size,
                    )?,
                    ff_out: ld.dense(
                        &[&format!("{p}.output.dense")],
                        config.intermediate_size,
                        h,
                    )?,
                    ff_norm: ld.norm(&format!("{p}.output.LayerNorm"), h)?,
                })
            })
            .collect::<Result<Vec<_>, MiniLmError>>()?;
        let token_types = matrix_dim(st, "embeddings.token_type_embeddings.weight", 0)?;
        let token_type = ld
            .matrix("embeddings.token_type_embeddings.weight", token_types, h)?
            .slice([0..1, 0..h]);
        Ok(Self {
            config,
            device: device.clone(),
            word: ld.matrix("embeddings.word_embeddings.weight", config.vocab_size, h)?,
            position: ld.matrix(
                "embeddings.position_embeddings.weight",
                config.max_positions,
                h,
            )?,
            token_type,
            embed_norm: ld.norm("embeddings.LayerNorm", h)?,
            layers,
        })
    }

    /// The configuration the weights were loaded with (sizes, position limit).
    pub fn config(&self) -> &BertConfig {
        &self.config
    }

    /// The last hidden state `[ids.len(), hidden]`. The caller checks that
    /// the ids are below `vocab_size` and at most `max_positions` long.
    pub fn forward(&self, ids: &[u32]) -> Tensor<2> {
        let n = ids.len();
        let h = self.config.hidden_size;
        let ids: Vec<i64> = ids.iter().map(|&id| i64::from(id)).collect();
        let ids = Tensor::<1, Int>::from_data(TensorData::new(ids, [n]), &self.device);
        let x = self.word.clone().select(0, ids)
            + self.position.clone().slice([0..n, 0..h])
            + self.token_type.clone();
        let mut x = self.layer_norm(x, &self.embed_norm);
        for layer in &self.layers {
            x = self.layer(x, layer);
        }
        x
    }

    fn layer(&self, x: Tensor<2>, layer: &Layer) -> Tensor<2> {
        let [n, h] = x.dims();
        let heads = self.config.num_heads;
        let dh = h / heads;
        let qkv = layer.qkv.forward(x.clone());
        // [n, h] -> [heads, n, dh] for the `k`-th of query, key, value.
        let split = |k: usize| {
            qkv.clone()
                .slice([0..n, k * h..(k + 1) * h])
                .reshape([n, heads, dh])
                .swap_dims(0, 1)
        };
        let q = split(0) * (1.0 / (dh as f64).sqrt());
        let scores = q.matmul(split(1).swap_dims(1, 2));
        let context = softmax(scores, 2)
            .matmul(split(2))
            .swap_dims(0, 1)
            .reshape([n, h]);
        let x = self.layer_norm(x + layer.attn_out.forward(context), &layer.attn_norm);
        let ff = layer.ff_out.forward(gelu(layer.ff_in.forward(x.clone())));
        self.layer_norm(x + ff, &layer.ff_norm)
    }

    /// LayerNorm over the last axis with the biased variance, as PyTorch.
    fn layer_norm(&self, x: Tensor<2>, norm: &Norm) -> Tensor<2> {
        let (var, mean) = x.clone().var_mean_bias(1);
        let scaled = (x - mean) / (var + self.config.layer_norm_eps).sqrt();
        scaled * norm.gamma.clone() + norm.beta.clone()
    }
}
