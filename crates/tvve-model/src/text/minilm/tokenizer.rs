//! The BERT WordPiece tokenizer, read from a HuggingFace `tokenizer.json`.
//!
//! It reproduces what the `tokenizers` library does for BERT models: added
//! (special) tokens written literally in the text are kept whole, the rest
//! goes through `BertNormalizer` and `BertPreTokenizer` (see `normalize.rs`),
//! then each word is cut greedily into the longest vocabulary pieces, later
//! pieces carrying the `##` prefix; a word with no full cut becomes `[UNK]`.
//! The result is wrapped in `[CLS]` ... `[SEP]` and never padded, because the
//! model runs one sentence at a time.

use std::collections::HashMap;
use std::path::Path;

use serde::Deserialize;

use super::MiniLmError;
use super::normalize::{NormalizerOptions, normalize, pre_tokenize};

/// The parts of `tokenizer.json` that a BERT WordPiece tokenizer uses.
#[derive(Deserialize)]
struct TokenizerJson {
    #[serde(default)]
    added_tokens: Vec<AddedTokenJson>,
    normalizer: Option<NormalizerJson>,
    model: ModelJson,
}

#[derive(Deserialize)]
struct AddedTokenJson {
    id: u32,
    content: String,
}

#[derive(Deserialize)]
struct NormalizerJson {
    #[serde(rename = "type")]
    kind: String,
    #[serde(default = "yes")]
    clean_text: bool,
    #[serde(default = "yes")]
    handle_chinese_chars: bool,
    /// `null` in uncased models: then it follows `lowercase`.
    #[serde(default)]
    strip_accents: Option<bool>,
    #[serde(default = "yes")]
    lowercase: bool,
}

#[derive(Deserialize)]
struct ModelJson {
    #[serde(rename = "type")]
    kind: String,
    vocab: HashMap<String, u32>,
    #[serde(default = "unk_token")]
    unk_token: String,
    #[serde(default = "continuing_prefix")]
    continuing_subword_prefix: String,
    #[serde(default = "max_word_chars")]
    max_input_chars_per_word: usize,
}

fn yes() -> bool {
    true
}
fn unk_token() -> String {
    "[UNK]".into()
}
fn continuing_prefix() -> String {
    "##".into()
}
fn max_word_chars() -> usize {
    100
}

/// A BERT WordPiece tokenizer.
#[derive(Debug, Clone)]
pub struct WordPieceTokenizer {
    vocab: HashMap<String, u32>,
    /// Added tokens, longest first so that the longest literal match wins.
    added: Vec<(String, u32)>,
    normalizer: NormalizerOptions,
    prefix: String,
    max_word_chars: usize,
    unk: u32,
    cls: u32,
    sep: u32,
}

impl WordPieceTokenizer {
    /// Reads a HuggingFace `tokenizer.json` whose model is `WordPiece`.
    pub fn from_file(path: &Path) -> Result<Self, MiniLmError> {
        let text = std::fs::read_to_string(path).map_err(|source| MiniLmError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json(path, &text)
    }

    /// Parses the text of a `tokenizer.json`; `path` only names it in errors.
    pub fn from_json(path: &Path, json: &str) -> Result<Self, MiniLmError> {
        let parsed: TokenizerJson =
            serde_json::from_str(json).map_err(|source| MiniLmError::Json {
                path: path.to_path_buf(),
                source,
            })?;
        let field = |field: &str, reason: String| MiniLmError::Field {
            path: path.to_path_buf(),
            field: field.to_owned(),
            reason,
        };
        if parsed.model.kind != "WordPiece" {
            return Err(field(
                "model.type",
                format!("is `{}`, expected `WordPiece`", parsed.model.kind),
            ));
        }
        let normalizer = match parsed.normalizer {
            None => NormalizerOptions {
                clean_text: false,
                handle_chinese_chars: false,
                strip_accents: false,
                lowercase: false,
            },
            Some(n) if n.kind == "BertNormalizer" => NormalizerOptions {
                clean_text: n.clean_text,
                handle_chinese_chars: n.handle_chinese_chars,
                strip_accents: n.strip_accents.unwrap_or(n.lowercase),
                lowercase: n.lowercase,
            },
            Some(n) => {
                return Err(field(
                    "normalizer.type",
                    format!("is `{}`, expected `BertNormalizer`", n.kind),
                ));
            }
        };
        let vocab = parsed.model.vocab;
        let id_of = |token: &str| {
            vocab
                .get(token)
                .copied()
                .ok_or_else(|| field("model.vocab", format!("has no token `{token}`")))
        };
        let (unk, cls, sep) = (
            id_of(&parsed.model.unk_token)?,
            id_of("[CLS]")?,
            id_of("[SEP]")?,
        );
        let mut added: Vec<(String, u32)> = parsed
            .added_tokens
            .into_iter()
            .filter(|t| !t.content.is_empty())
            .map(|t| (t.content, t.id))
            .collect();
        added.sort_by_key(|(content, _)| std::cmp::Reverse(content.len()));
        Ok(Self {
            vocab,
            added,
            normalizer,
            prefix: parsed.model.continuing_subword_prefix,
            max_word_chars: parsed.model.max_input_chars_per_word,
            unk,
            cls,
            sep,
        })
    }

    /// The largest token id, so that callers can check it against the
    /// embedding table.
    pub fn max_id(&self) -> u32 {
        let vocab_max = self.vocab.values().copied().max().unwrap_or(0);
        self.added
            .iter()
            .map(|&(_, id)| id)
            .fold(vocab_max, u32::max)
    }

    /// The id of `token` in the vocabulary, if it has one.
    pub fn token_id(&self, token: &str) -> Option<u32> {
        self.vocab.get(token).copied()
    }

    /// Tokenizes `text` into `[CLS]`, at most `max_tokens - 2` pieces, `[SEP]`.
    pub fn encode(&self, text: &str, max_tokens: usize) -> Vec<u32> {
        let mut ids = vec![self.cls];
        let mut rest = text;
        while !rest.is_empty() {
            let (before, special, after) = self.split_added(rest);
            self.encode_plain(before, &mut ids);
            ids.extend(special);
            rest = after;
        }
        ids.truncate(max_tokens.saturating_sub(1).max(1));
        ids.push(self.sep);
        ids
    }

    /// Splits `text` at the first added token: the text before it, its id
    /// (if one was found) and the text after it.
    fn split_added<'t>(&self, text: &'t str) -> (&'t str, Option<u32>, &'t str) {
        let mut best: Option<(usize, &str, u32)> = None;
        for (content, id) in &self.added {
            if let Some(pos) = text.find(content.as_str())
                && best.is_none_or(|(b, _, _)| pos < b)
            {
                best = Some((pos, content, *id));
            }
        }
        match best {
            Some((pos, content, id)) => (&text[..pos], Some(id), &text[pos + content.len()..]),
            None => (text, None, ""),
        }
    }

    fn encode_plain(&self, text: &str, ids: &mut Vec<u32>) {
        let normalized = normalize(text, self.normalizer);
        for word in pre_tokenize(&normalized) {
            self.word_pieces(word, ids);
        }
    }

    /// Greedy longest-match-first WordPiece of one word.
    fn word_pieces(&self, word: &str, ids: &mut Vec<u32>) {
        if word.chars().count() > self.max_word_chars {
            ids.push(self.unk);
            return;
        }
        let first = ids.len();
        let mut candidate = String::with_capacity(word.len() + self.prefix.len());
        let mut start = 0;
        while start < word.len() {
            let mut found = None;
            // Char boundaries after `start`, longest piece first.
            let ends = word[start..]
                .char_indices()
                .map(|(i, c)| start + i + c.len_utf8());
            for end in ends.collect::<Vec<_>>().into_iter().rev() {
                candidate.clear();
                if start > 0 {
                    candidate.push_str(&self.prefix);
                }
                candidate.push_str(&word[start..end]);
                if let Some(&id) = self.vocab.get(&candidate) {
                    found = Some((id, end));
                    break;
                }
            }
            match found {
                Some((id, end)) => {
                    ids.push(id);
                    start = end;
                }
                None => {
                    ids.truncate(first);
                    ids.push(self.unk);
                    return;
                }
            }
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

    fn tokenizer() -> WordPieceTokenizer {
        let vocab: serde_json::Map<String, serde_json::Value> = VOCAB
            .iter()
            .enumerate()
            .map(|(i, t)| ((*t).to_owned(), i.into()))
            .collect();
        let json = serde_json::json!({
            "added_tokens": [{"id": 4, "content": "[MASK]", "special": true}],
            "normalizer": {"type": "BertNormalizer", "clean_text": true,
                "handle_chinese_chars": true, "strip_accents": null, "lowercase": true},
            "pre_tokenizer": {"type": "BertPreTokenizer"},
            "model": {"type": "WordPiece", "unk_token": "[UNK]", "continuing_subword_prefix": "##",
                "max_input_chars_per_word": 100, "vocab": vocab}
        });
        WordPieceTokenizer::from_json(Path::new("t.json"), &json.to_string())
            .expect("valid tokenizer")
    }

    fn tokens(text: &str) -> Vec<&'static str> {
        tokenizer()
            .encode(text, 256)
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
    fn special_tokens_truncation_and_empty() {
        assert_eq!(
            tokens("put[MASK] the"),
            ["[CLS]", "put", "[MASK]", "the", "[SEP]"]
        );
        assert_eq!(tokens(""), ["[CLS]", "[SEP]"]);
        let t = tokenizer();
        assert_eq!(t.encode("put the cafe in", 4), [2, 5, 6, 3]);
        assert_eq!(t.max_id(), 20);
    }

    #[test]
    fn bad_files_name_the_field() {
        let p = Path::new("tok.json");
        let err = |json: &str| {
            WordPieceTokenizer::from_json(p, json)
                .err()
                .map(|e| e.to_string())
        };
        let no_vocab = err(r#"{"model": {"type": "WordPiece"}}"#).unwrap_or_default();
        assert!(
            no_vocab.contains("tok.json") && no_vocab.contains("vocab"),
            "{no_vocab}"
        );
        let bpe = err(r#"{"model": {"type": "BPE", "vocab": {}}}"#).unwrap_or_default();
        assert!(bpe.contains("model.type"), "{bpe}");
        let no_cls =
            err(r#"{"model": {"type": "WordPiece", "vocab": {"[UNK]": 0}}}"#).unwrap_or_default();
        assert!(no_cls.contains("[CLS]"), "{no_cls}");
        assert!(err("not json").is_some());
    }
}
