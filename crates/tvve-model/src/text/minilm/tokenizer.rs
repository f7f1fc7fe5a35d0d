//! The MiniLM tokenizer: HuggingFace's own `tokenizers` crate reading the model's
//! `tokenizer.json` (BERT uncased: `BertNormalizer`, `BertPreTokenizer`, greedy WordPiece, a
//! post-processor that wraps the pieces in `[CLS]` ... `[SEP]`), so the ids are those of the
//! Python library by construction. This file only fixes the settings the encoder relies on:
//! the file's padding is switched off (the model runs one sentence at a time, unpadded) and its
//! truncation is replaced by ours (`max_tokens`, special tokens included, cut at the right).

use std::path::{Path, PathBuf};

use tokenizers::models::ModelWrapper;
use tokenizers::{Tokenizer, TruncationDirection, TruncationParams, TruncationStrategy};

use super::MiniLmError;

/// A BERT WordPiece tokenizer set up for one unpadded sentence of at most `max_tokens` ids.
#[derive(Debug, Clone)]
pub struct WordPieceTokenizer {
    inner: Tokenizer,
    path: PathBuf,
    max_tokens: usize,
}

impl WordPieceTokenizer {
    /// Reads a HuggingFace `tokenizer.json` whose model is `WordPiece`.
    pub fn from_file(path: &Path, max_tokens: usize) -> Result<Self, MiniLmError> {
        let text = std::fs::read_to_string(path).map_err(|source| MiniLmError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json(path, &text, max_tokens)
    }

    /// Parses the text of a `tokenizer.json`; `path` only names it in errors.
    pub fn from_json(path: &Path, json: &str, max_tokens: usize) -> Result<Self, MiniLmError> {
        let inner: Tokenizer = serde_json::from_str(json).map_err(|source| MiniLmError::Json {
            path: path.to_path_buf(),
            source,
        })?;
        let field = |field: &str, reason: &str| MiniLmError::Field {
            path: path.to_path_buf(),
            field: field.to_owned(),
            reason: reason.to_owned(),
        };
        if !matches!(inner.get_model(), ModelWrapper::WordPiece(_)) {
            return Err(field("model.type", "is not `WordPiece`, as BERT needs"));
        }
        if inner.get_post_processor().is_none() {
            return Err(field(
                "post_processor",
                "is missing: BERT needs `[CLS]` ... `[SEP]` around each sentence",
            ));
        }
        let mut tokenizer = Self {
            inner,
            path: path.to_path_buf(),
            max_tokens: 0,
        };
        tokenizer.inner.with_padding(None);
        tokenizer.set_max_tokens(max_tokens)?;
        Ok(tokenizer)
    }

    /// Sets the longest output in ids, special tokens included (at least 2).
    pub fn set_max_tokens(&mut self, max_tokens: usize) -> Result<(), MiniLmError> {
        let max_tokens = max_tokens.max(2);
        let params = TruncationParams {
            max_length: max_tokens,
            strategy: TruncationStrategy::LongestFirst,
            stride: 0,
            direction: TruncationDirection::Right,
        };
        if let Err(e) = self.inner.with_truncation(Some(params)) {
            return Err(self.error(format!("truncation to {max_tokens} tokens: {e}")));
        }
        self.max_tokens = max_tokens;
        Ok(())
    }

    /// The longest output in ids.
    pub fn max_tokens(&self) -> usize {
        self.max_tokens
    }

    /// The largest token id, so that callers can check it against the embedding table.
    pub fn max_id(&self) -> u32 {
        self.inner
            .get_vocab(true)
            .values()
            .copied()
            .max()
            .unwrap_or(0)
    }

    /// The id of `token` in the vocabulary (added tokens included), if it has one.
    pub fn token_id(&self, token: &str) -> Option<u32> {
        self.inner.token_to_id(token)
    }

    /// Tokenizes `text` into `[CLS]`, at most `max_tokens - 2` pieces, `[SEP]`.
    pub fn encode(&self, text: &str) -> Result<Vec<u32>, MiniLmError> {
        let encoding = self
            .inner
            .encode(text, true)
            .map_err(|e| self.error(format!("encoding {text:?}: {e}")))?;
        Ok(encoding.get_ids().to_vec())
    }

    fn error(&self, reason: String) -> MiniLmError {
        MiniLmError::Tokenizer {
            path: self.path.clone(),
            reason,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const VOCAB: &[&str] = &[
        "[PAD]", "[UNK]", "[CLS]", "[SEP]", "[MASK]", "put", "the", "cafe", "in", "un", "##sc",
        "##rew", "light", "##bu", "##lb", "##b", "!", ",", "2", "a", "##a",
    ];

    /// A `tokenizer.json` as all-MiniLM-L6-v2's, with a small vocabulary and the file's own
    /// padding and truncation (which must not apply).
    fn json(post_processor: bool) -> String {
        let vocab: serde_json::Map<String, serde_json::Value> = VOCAB
            .iter()
            .enumerate()
            .map(|(i, t)| ((*t).to_owned(), i.into()))
            .collect();
        let mut json = serde_json::json!({
            "version": "1.0",
            "truncation": {"max_length": 3, "strategy": "LongestFirst", "stride": 0},
            "padding": {"strategy": {"Fixed": 128}, "direction": "Right", "pad_to_multiple_of": null,
                "pad_id": 0, "pad_type_id": 0, "pad_token": "[PAD]"},
            "added_tokens": [{"id": 4, "content": "[MASK]", "special": true, "single_word": false,
                "lstrip": false, "rstrip": false, "normalized": false}],
            "normalizer": {"type": "BertNormalizer", "clean_text": true,
                "handle_chinese_chars": true, "strip_accents": null, "lowercase": true},
            "pre_tokenizer": {"type": "BertPreTokenizer"},
            "post_processor": {"type": "BertProcessing", "sep": ["[SEP]", 3], "cls": ["[CLS]", 2]},
            "model": {"type": "WordPiece", "unk_token": "[UNK]", "continuing_subword_prefix": "##",
                "max_input_chars_per_word": 100, "vocab": vocab}
        });
        if !post_processor {
            json.as_object_mut().unwrap().remove("post_processor");
        }
        json.to_string()
    }

    fn tokenizer(max_tokens: usize) -> WordPieceTokenizer {
        WordPieceTokenizer::from_json(Path::new("t.json"), &json(true), max_tokens)
            .expect("valid tokenizer")
    }

    fn tokens(text: &str) -> Vec<&'static str> {
        tokenizer(256)
            .encode(text)
            .expect("encodes")
            .into_iter()
            .map(|id| VOCAB[id as usize])
            .collect()
    }

    #[test]
    fn pieces_punctuation_and_accents() {
        assert_eq!(
            tokens("Put the CAFÉ in!"),
            ["[CLS]", "put", "the", "cafe", "in", "!", "[SEP]"]
        );
        assert_eq!(
            tokens("unscrew 2 lightbulb,lightbulbb"),
            [
                "[CLS]", "un", "##sc", "##rew", "2", "light", "##bu", "##lb", ",", "light", "##bu",
                "##lb", "##b", "[SEP]"
            ]
        );
    }

    #[test]
    fn unknown_words_become_one_unk() {
        // "unscrewx" has no full cut: the whole word is [UNK], not "un ##sc ##rew [UNK]".
        assert_eq!(
            tokens("unscrewx the zzz"),
            ["[CLS]", "[UNK]", "the", "[UNK]", "[SEP]"]
        );
        let long = "a".repeat(101);
        assert_eq!(tokens(&long), ["[CLS]", "[UNK]", "[SEP]"]);
        assert_eq!(tokens(&long[..100]).len(), 102);
    }

    #[test]
    fn special_tokens_truncation_and_no_padding() {
        assert_eq!(
            tokens("put[MASK] the"),
            ["[CLS]", "put", "[MASK]", "the", "[SEP]"]
        );
        assert_eq!(tokens(""), ["[CLS]", "[SEP]"]);
        let mut t = tokenizer(4);
        assert_eq!(t.encode("put the cafe in").ok(), Some(vec![2, 5, 6, 3]));
        t.set_max_tokens(0).expect("clamped to 2");
        assert_eq!(t.max_tokens(), 2);
        assert_eq!(t.encode("put the cafe in").ok(), Some(vec![2, 3]));
        assert_eq!(t.max_id(), 20);
        assert_eq!(t.token_id("##lb"), Some(14));
    }

    #[test]
    fn bad_files_name_the_field() {
        let p = Path::new("tok.json");
        let err = |json: &str| {
            WordPieceTokenizer::from_json(p, json, 256)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        // serde names the first missing field it meets (`vocab`, or another required one).
        let no_vocab = err(r#"{"model": {"type": "WordPiece"}}"#);
        assert!(
            no_vocab.contains("tok.json") && no_vocab.contains("missing field"),
            "{no_vocab}"
        );
        let wordlevel =
            err(r#"{"model": {"type": "WordLevel", "vocab": {"[UNK]": 0}, "unk_token": "[UNK]"}}"#);
        assert!(wordlevel.contains("model.type"), "{wordlevel}");
        let bare = err(&json(false));
        assert!(bare.contains("post_processor"), "{bare}");
        assert!(err("not json").contains("bad JSON in tok.json"));
    }
}
