//! The MiniLM weight file, read with the `safetensors` crate (the format's reference
//! implementation, already built for burn's own safetensors support): it checks the header,
//! the offsets and the file length once at load; this wrapper decodes F32 tensors on request,
//! checking dtype and shape, and names the file and tensor in every error.

use std::path::{Path, PathBuf};

use safetensors::tensor::{Dtype, Metadata, SafeTensors as Reader};

use super::MiniLmError;

/// A whole safetensors file held in memory, with its header parsed and checked.
///
/// Tensors are decoded on request by [`SafeTensors::f32_tensor`], so names
/// that the model does not use (e.g. `embeddings.position_ids`, an I64
/// tensor) cost nothing and need not be F32.
#[derive(Debug)]
pub struct SafeTensors {
    path: PathBuf,
    metadata: Metadata,
    /// The whole file.
    bytes: Vec<u8>,
    /// Where the tensor data starts in `bytes` (after the length and the JSON header).
    data_start: usize,
}

impl SafeTensors {
    /// Reads and parses the file at `path`.
    pub fn read(path: &Path) -> Result<Self, MiniLmError> {
        let bytes = std::fs::read(path).map_err(|source| MiniLmError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, bytes)
    }

    /// Parses the bytes of a safetensors file; `path` only names it in errors.
    pub fn parse(path: &Path, bytes: Vec<u8>) -> Result<Self, MiniLmError> {
        let (header_len, metadata) =
            Reader::read_metadata(&bytes).map_err(|e| MiniLmError::SafeTensors {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            metadata,
            bytes,
            data_start: 8 + header_len,
        })
    }

    /// The file this was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The names of all tensors in the file, in no particular order.
    pub fn names(&self) -> impl Iterator<Item = String> {
        self.metadata.tensors().into_keys()
    }

    /// Whether the header lists a tensor called `name`.
    pub fn contains(&self, name: &str) -> bool {
        self.metadata.info(name).is_some()
    }

    /// The shape of tensor `name`, if the header lists it.
    pub fn shape(&self, name: &str) -> Option<&[usize]> {
        self.metadata.info(name).map(|i| i.shape.as_slice())
    }

    /// Decodes tensor `name`, checking that it is F32 and of shape `expected`.
    pub fn f32_tensor(&self, name: &str, expected: &[usize]) -> Result<Vec<f32>, MiniLmError> {
        let info = self
            .metadata
            .info(name)
            .ok_or_else(|| MiniLmError::MissingTensor {
                path: self.path.clone(),
                name: name.to_owned(),
            })?;
        if info.dtype != Dtype::F32 {
            return Err(MiniLmError::SafeTensors {
                path: self.path.clone(),
                reason: format!("tensor `{name}`: dtype is {:?}, expected F32", info.dtype),
            });
        }
        if info.shape != expected {
            return Err(MiniLmError::TensorShape {
                path: self.path.clone(),
                name: name.to_owned(),
                found: info.shape.clone(),
                expected: expected.to_vec(),
            });
        }
        // `read_metadata` checked that every tensor's bytes match its dtype and shape and
        // lie inside the file.
        let (start, end) = info.data_offsets;
        Ok(self.bytes[self.data_start + start..self.data_start + end]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Builds a safetensors file from `(name, dtype, shape, bytes)` records.
    fn build(tensors: &[(&str, &str, Vec<usize>, Vec<u8>)]) -> Vec<u8> {
        let mut header = serde_json::Map::new();
        header.insert("__metadata__".into(), serde_json::json!({"format": "pt"}));
        let mut data = Vec::new();
        for (name, dtype, shape, bytes) in tensors {
            let start = data.len();
            data.extend_from_slice(bytes);
            header.insert(
                (*name).into(),
                serde_json::json!({"dtype": dtype, "shape": shape, "data_offsets": [start, data.len()]}),
            );
        }
        let json = serde_json::to_vec(&header).expect("serialising a map cannot fail");
        let mut out = (json.len() as u64).to_le_bytes().to_vec();
        out.extend_from_slice(&json);
        out.extend_from_slice(&data);
        out
    }

    fn f32_bytes(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    #[test]
    fn reads_a_file_written_here() {
        let file = build(&[
            ("ids", "I64", vec![1, 2], vec![0; 16]),
            (
                "a.weight",
                "F32",
                vec![2, 3],
                f32_bytes(&[1.0, -2.0, 3.5, 0.0, 1e-3, 7.0]),
            ),
            ("a.bias", "F32", vec![2], f32_bytes(&[0.25, -0.5])),
        ]);
        let dir = std::env::temp_dir().join(format!("tvve-minilm-st-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("t.safetensors");
        std::fs::write(&path, file).expect("write temp file");
        let st = SafeTensors::read(&path).expect("valid file");
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(
            st.f32_tensor("a.weight", &[2, 3]).ok(),
            Some(vec![1.0, -2.0, 3.5, 0.0, 1e-3, 7.0])
        );
        assert_eq!(st.f32_tensor("a.bias", &[2]).ok(), Some(vec![0.25, -0.5]));
        assert_eq!(st.shape("ids"), Some(&[1usize, 2][..]));
        assert!(st.contains("ids") && !st.contains("__metadata__"));
    }

    #[test]
    fn errors_name_the_tensor() {
        let file = build(&[
            ("w", "F32", vec![2], f32_bytes(&[1.0, 2.0])),
            ("ids", "I64", vec![1], vec![0; 8]),
        ]);
        let st = SafeTensors::parse(Path::new("x.safetensors"), file).expect("valid header");
        let msg =
            |r: Result<Vec<f32>, MiniLmError>| r.err().map(|e| e.to_string()).unwrap_or_default();
        let missing = msg(st.f32_tensor("encoder.layer.3.attention.self.query.weight", &[2]));
        assert!(
            missing.contains("encoder.layer.3.attention.self.query.weight")
                && missing.contains("x.safetensors")
        );
        assert!(msg(st.f32_tensor("w", &[3])).contains("shape [2]"));
        assert!(msg(st.f32_tensor("ids", &[1])).contains("I64"));
    }

    #[test]
    fn rejects_truncated_and_foreign_files() {
        let p = Path::new("bad.safetensors");
        assert!(SafeTensors::parse(p, vec![1, 2, 3]).is_err());
        assert!(SafeTensors::parse(p, u64::MAX.to_le_bytes().to_vec()).is_err());
        let mut not_json = 4u64.to_le_bytes().to_vec();
        not_json.extend_from_slice(b"{{{{");
        assert!(matches!(
            SafeTensors::parse(p, not_json),
            Err(MiniLmError::SafeTensors { .. })
        ));
        // A tensor whose bytes do not match its shape, and a file cut short.
        let short = build(&[("short", "F32", vec![3], f32_bytes(&[1.0]))]);
        let e = SafeTensors::parse(p, short).err().map(|e| e.to_string());
        assert!(
            e.as_deref().is_some_and(|e| e.contains("bad.safetensors")),
            "{e:?}"
        );
        let mut cut = build(&[("w", "F32", vec![2], f32_bytes(&[1.0, 2.0]))]);
        cut.pop();
        assert!(SafeTensors::parse(p, cut).is_err());
        let mut bad_entry = 14u64.to_le_bytes().to_vec();
        bad_entry.extend_from_slice(br#"{"w": [1, 2]}"#);
        bad_entry.push(b' ');
        assert!(matches!(
            SafeTensors::parse(p, bad_entry),
            Err(MiniLmError::SafeTensors { .. })
        ));
    }
}
