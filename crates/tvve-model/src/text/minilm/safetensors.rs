//! A minimal reader of the safetensors format, enough for the F32 weights of a
//! frozen BERT.
//!
//! The format is an 8-byte little-endian header length, a JSON header mapping
//! each tensor name to `{dtype, shape, data_offsets}` (offsets relative to the
//! end of the header), then the raw little-endian tensor bytes. Writing this
//! here (about a hundred lines) spares the crate a dependency; every field is
//! checked, so a truncated or foreign file gives an error naming the file and
//! the tensor instead of a panic.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::MiniLmError;

/// Headers larger than this are rejected before allocating: a real header
/// of a BERT is tens of kilobytes, so a huge length means a foreign file.
const MAX_HEADER_BYTES: u64 = 100 << 20;

/// One entry of the JSON header.
#[derive(Debug, Deserialize)]
struct Entry {
    dtype: String,
    shape: Vec<usize>,
    data_offsets: [usize; 2],
}

/// A whole safetensors file held in memory, with its header parsed.
///
/// Tensors are decoded on request by [`SafeTensors::f32_tensor`], so names
/// that the model does not use (e.g. `embeddings.position_ids`, an I64
/// tensor) cost nothing and need not be F32.
#[derive(Debug)]
pub struct SafeTensors {
    path: PathBuf,
    entries: HashMap<String, Entry>,
    /// The bytes after the header: what `data_offsets` index into.
    data: Vec<u8>,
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
    pub fn parse(path: &Path, mut bytes: Vec<u8>) -> Result<Self, MiniLmError> {
        let bad = |reason: String| MiniLmError::SafeTensors {
            path: path.to_path_buf(),
            reason,
        };
        let len_bytes: [u8; 8] =
            bytes
                .get(..8)
                .and_then(|b| b.try_into().ok())
                .ok_or_else(|| {
                    bad(format!(
                        "file is {} bytes, shorter than the 8-byte header length",
                        bytes.len()
                    ))
                })?;
        let header_len = u64::from_le_bytes(len_bytes);
        let available = bytes.len() as u64 - 8;
        if header_len > available || header_len > MAX_HEADER_BYTES {
            return Err(bad(format!(
                "header length {header_len} exceeds the {available} bytes after it"
            )));
        }
        // Both bounds were checked above, so the cast is lossless.
        let header_end = 8 + header_len as usize;
        let header: HashMap<String, serde_json::Value> =
            serde_json::from_slice(&bytes[8..header_end]).map_err(|source| MiniLmError::Json {
                path: path.to_path_buf(),
                source,
            })?;
        let mut entries = HashMap::with_capacity(header.len());
        for (name, value) in header {
            if name == "__metadata__" {
                continue;
            }
            let entry: Entry = serde_json::from_value(value)
                .map_err(|e| bad(format!("header entry `{name}`: {e}")))?;
            entries.insert(name, entry);
        }
        // Drop the header in place so that offsets index from zero.
        bytes.drain(..header_end);
        Ok(Self {
            path: path.to_path_buf(),
            entries,
            data: bytes,
        })
    }

    /// The file this was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The names of all tensors in the file, in no particular order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.keys().map(String::as_str)
    }

    /// Whether the header lists a tensor called `name`.
    pub fn contains(&self, name: &str) -> bool {
        self.entries.contains_key(name)
    }

    /// The shape of tensor `name`, if the header lists it.
    pub fn shape(&self, name: &str) -> Option<&[usize]> {
        self.entries.get(name).map(|e| e.shape.as_slice())
    }

    /// Decodes tensor `name`, checking that it is F32 and of shape `expected`.
    pub fn f32_tensor(&self, name: &str, expected: &[usize]) -> Result<Vec<f32>, MiniLmError> {
        let entry = self
            .entries
            .get(name)
            .ok_or_else(|| MiniLmError::MissingTensor {
                path: self.path.clone(),
                name: name.to_owned(),
            })?;
        if entry.dtype != "F32" {
            return Err(self.bad_tensor(name, format!("dtype is {}, expected F32", entry.dtype)));
        }
        if entry.shape != expected {
            return Err(MiniLmError::TensorShape {
                path: self.path.clone(),
                name: name.to_owned(),
                found: entry.shape.clone(),
                expected: expected.to_vec(),
            });
        }
        let [start, end] = entry.data_offsets;
        let count: usize = expected.iter().product();
        let range_ok = start <= end && end <= self.data.len();
        if !range_ok || end - start != count * 4 {
            return Err(self.bad_tensor(
                name,
                format!(
                    "data_offsets [{start}, {end}] do not hold {count} F32 values within the {} data bytes",
                    self.data.len()
                ),
            ));
        }
        Ok(self.data[start..end]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    fn bad_tensor(&self, name: &str, reason: String) -> MiniLmError {
        MiniLmError::SafeTensors {
            path: self.path.clone(),
            reason: format!("tensor `{name}`: {reason}"),
        }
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
            ("short", "F32", vec![3], f32_bytes(&[1.0])),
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
        assert!(msg(st.f32_tensor("short", &[3])).contains("data_offsets"));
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
            Err(MiniLmError::Json { .. })
        ));
        let mut bad_entry = 14u64.to_le_bytes().to_vec();
        bad_entry.extend_from_slice(br#"{"w": [1, 2]}"#);
        bad_entry.push(b' ');
        assert!(matches!(
            SafeTensors::parse(p, bad_entry),
            Err(MiniLmError::SafeTensors { .. })
        ));
    }
}
