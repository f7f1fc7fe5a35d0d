//! Instruction encoders. The default is a trainable embedding over a word vocabulary built from
//! the training instructions (no download, no pretrained weights); the option is frozen
//! MiniLM-L6 token features (384-d) from files the user points to ([`minilm`]), computed once
//! per instruction and cached.

pub mod minilm;

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

/// Width of MiniLM-L6's token features.
pub const MINILM_DIM: usize = 384;

/// Id of the padding token (masked in attention).
pub const PAD: usize = 0;
/// Id of words not seen in training.
pub const UNK: usize = 1;

/// A word-level vocabulary: `[PAD, UNK, words in sorted order]`. Deserialising checks that
/// form (a run's `vocabulary.json` is outside data, and [`Vocabulary::id`] relies on it).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "VocabularyFile")]
pub struct Vocabulary {
    words: Vec<String>,
}

/// The serialised form of a [`Vocabulary`], before its checks.
#[derive(Deserialize)]
struct VocabularyFile {
    words: Vec<String>,
}

impl TryFrom<VocabularyFile> for Vocabulary {
    type Error = String;

    fn try_from(file: VocabularyFile) -> Result<Self, String> {
        let [pad, unk, rest @ ..] = file.words.as_slice() else {
            return Err(format!(
                "{} words: a vocabulary starts with `<pad>` and `<unk>`",
                file.words.len()
            ));
        };
        if pad != "<pad>" || unk != "<unk>" {
            return Err(format!(
                "starts with `{pad}`, `{unk}` instead of `<pad>`, `<unk>`"
            ));
        }
        if let Some(i) = rest.windows(2).position(|w| w[0] >= w[1]) {
            return Err(format!(
                "words {} and {} (`{}`, `{}`) are not sorted without repeats",
                i + 2,
                i + 3,
                rest[i],
                rest[i + 1]
            ));
        }
        Ok(Vocabulary { words: file.words })
    }
}

/// An instruction as token ids with its padding mask, `max_tokens` long.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EncodedInstruction {
    /// Token ids (`PAD` after the last word).
    pub ids: Vec<i64>,
    /// True where the position is padding.
    pub pad: Vec<bool>,
}

/// Lower-cased alphanumeric words of `text` (punctuation separates words and is dropped).
pub fn words(text: &str) -> impl Iterator<Item = String> + '_ {
    text.split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
}

impl Vocabulary {
    /// The vocabulary of a set of instructions (deterministic: words sorted).
    pub fn from_instructions<'a>(instructions: impl IntoIterator<Item = &'a str>) -> Self {
        let set: BTreeSet<String> = instructions.into_iter().flat_map(words).collect();
        let mut all = vec!["<pad>".to_string(), "<unk>".to_string()];
        all.extend(set);
        Vocabulary { words: all }
    }

    /// Number of ids, PAD and UNK included.
    pub fn len(&self) -> usize {
        self.words.len()
    }

    /// Never true: PAD and UNK always exist.
    pub fn is_empty(&self) -> bool {
        self.words.is_empty()
    }

    /// The id of a (lower-case) word, UNK when unknown.
    pub fn id(&self, word: &str) -> usize {
        self.words[2..]
            .binary_search_by(|w| w.as_str().cmp(word))
            .map(|i| i + 2)
            .unwrap_or(UNK)
    }

    /// Ids of `text`, cut or padded to `max_tokens`. An instruction with no word still has one
    /// UNK token, so attention over it is never empty.
    pub fn encode(&self, text: &str, max_tokens: usize) -> EncodedInstruction {
        let mut ids: Vec<i64> = words(text)
            .map(|w| self.id(&w) as i64)
            .take(max_tokens)
            .collect();
        if ids.is_empty() {
            ids.push(UNK as i64);
        }
        let n = ids.len();
        ids.resize(max_tokens, PAD as i64);
        EncodedInstruction {
            ids,
            pad: (0..max_tokens).map(|i| i >= n).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vocabulary_is_sorted_and_unknown_words_map_to_unk() {
        let v = Vocabulary::from_instructions(["Stack the red block", "open the drawer."]);
        assert_eq!(v.len(), 2 + 6);
        let e = v.encode("open the BLUE drawer!", 6);
        assert_eq!(e.ids[0], v.id("open") as i64);
        assert_eq!(e.ids[2], UNK as i64);
        assert_eq!(e.pad, vec![false, false, false, false, true, true]);
        assert_eq!(v.encode("a b c d e f g h", 3).ids.len(), 3);
        assert_eq!(v.encode("", 4).ids, vec![UNK as i64, 0, 0, 0]);
    }

    /// A `vocabulary.json` of fewer than two words made `id` panic (`words[2..]`); an unsorted
    /// one silently mapped known words to UNK.
    #[test]
    fn a_malformed_vocabulary_file_is_refused() {
        let v = Vocabulary::from_instructions(["open the drawer"]);
        let json = serde_json::to_string(&v).unwrap();
        assert_eq!(serde_json::from_str::<Vocabulary>(&json).unwrap(), v);
        for (bad, says) in [
            (r#"{"words": ["<pad>"]}"#, "1 words"),
            (r#"{"words": ["<unk>", "<pad>"]}"#, "instead of"),
            (
                r#"{"words": ["<pad>", "<unk>", "the", "open"]}"#,
                "`the`, `open`",
            ),
            (r#"{"words": ["<pad>", "<unk>", "a", "a"]}"#, "not sorted"),
        ] {
            let e = serde_json::from_str::<Vocabulary>(bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
