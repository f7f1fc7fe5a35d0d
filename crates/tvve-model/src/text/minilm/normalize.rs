//! The character-level steps of HuggingFace's `BertNormalizer` and
//! `BertPreTokenizer`: text cleaning, CJK padding, accent stripping,
//! lowercasing and the punctuation test.
//!
//! They are kept apart from the WordPiece search so that each rule can be
//! checked against the reference behaviour on its own. The character data
//! they need, which the standard library lacks, lives in `unicode_tables.rs`
//! and `decompositions.rs`; both were measured on the `tokenizers` library
//! itself, so that characters whose Unicode category changed since its
//! tables were made are treated as it treats them.

use std::collections::HashMap;
use std::sync::OnceLock;

use super::decompositions::DECOMPOSED;
use super::unicode_tables::{MARKS, PUNCTUATION, REMOVED};

/// Which normaliser steps run; the fields of `BertNormalizer` in `tokenizer.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NormalizerOptions {
    /// Drop control and format characters, turn every whitespace into a space.
    pub clean_text: bool,
    /// Put spaces around CJK ideographs so that each becomes a word.
    pub handle_chinese_chars: bool,
    /// Decompose (NFD) and drop nonspacing marks: "café" becomes "cafe".
    pub strip_accents: bool,
    /// Full Unicode lowercasing, after accent stripping as in the reference.
    pub lowercase: bool,
}

impl Default for NormalizerOptions {
    /// The uncased BERT settings that all-MiniLM-L6-v2 uses.
    fn default() -> Self {
        Self {
            clean_text: true,
            handle_chinese_chars: true,
            strip_accents: true,
            lowercase: true,
        }
    }
}

fn in_ranges(table: &[(u32, u32)], c: char) -> bool {
    let cp = c as u32;
    table
        .binary_search_by(|&(lo, hi)| {
            if hi < cp {
                std::cmp::Ordering::Less
            } else if lo > cp {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        })
        .is_ok()
}

/// BERT's punctuation: all ASCII symbols (so `$`, `+`, `^` count) or a
/// Unicode punctuation category.
pub fn is_punctuation(c: char) -> bool {
    c.is_ascii_punctuation() || in_ranges(PUNCTUATION, c)
}

/// The ideograph blocks that BERT treats as one word per character.
fn is_cjk(c: char) -> bool {
    matches!(c as u32,
        0x4E00..=0x9FFF
        | 0x3400..=0x4DBF
        | 0x20000..=0x2A6DF
        | 0x2A700..=0x2B73F
        | 0x2B740..=0x2B81F
        | 0x2B920..=0x2CEAF
        | 0xF900..=0xFAFF
        | 0x2F800..=0x2FA1F)
}

/// Characters that text cleaning removes: NUL, the replacement character,
/// and the "other" categories (controls, formats, private use, unassigned)
/// except tab, newline and carriage return.
fn is_removed(c: char) -> bool {
    if c.is_ascii() {
        c.is_ascii_control() && !matches!(c, '\t' | '\n' | '\r')
    } else {
        in_ranges(REMOVED, c)
    }
}

/// Composed character -> what NFD plus mark removal leaves of it, decoded
/// once from the `composed>part.part` hex records of [`DECOMPOSED`].
fn decomposition_map() -> &'static HashMap<char, String> {
    static MAP: OnceLock<HashMap<char, String>> = OnceLock::new();
    let hex_char = |h: &str| u32::from_str_radix(h, 16).ok().and_then(char::from_u32);
    MAP.get_or_init(|| {
        DECOMPOSED
            .split(' ')
            .filter_map(|record| {
                let (composed, parts) = record.split_once('>')?;
                let parts: Option<String> = parts.split('.').map(hex_char).collect();
                Some((hex_char(composed)?, parts?))
            })
            .collect()
    })
}

/// Appends `c` with its accents removed: its canonical decomposition
/// without the nonspacing marks (Hangul syllables decompose to jamo).
fn push_stripped(c: char, out: &mut String) {
    const S_BASE: u32 = 0xAC00;
    const S_COUNT: u32 = 11172;
    const T_COUNT: u32 = 28;
    const N_COUNT: u32 = 21 * T_COUNT;
    let cp = c as u32;
    if (S_BASE..S_BASE + S_COUNT).contains(&cp) {
        let s = cp - S_BASE;
        let jamo = [
            0x1100 + s / N_COUNT,
            0x1161 + (s % N_COUNT) / T_COUNT,
            0x11A7 + s % T_COUNT,
        ];
        let len = if s.is_multiple_of(T_COUNT) { 2 } else { 3 };
        out.extend(jamo[..len].iter().filter_map(|&j| char::from_u32(j)));
    } else if let Some(parts) = decomposition_map().get(&c) {
        out.push_str(parts);
    } else if !in_ranges(MARKS, c) {
        out.push(c);
    }
}

/// Runs the enabled normaliser steps over `text`, in the reference order.
pub fn normalize(text: &str, opts: NormalizerOptions) -> String {
    let mut cleaned = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if opts.clean_text {
            if is_removed(c) {
                continue;
            }
            if c.is_whitespace() {
                cleaned.push(' ');
                continue;
            }
        }
        if opts.handle_chinese_chars && is_cjk(c) {
            cleaned.push(' ');
            cleaned.push(c);
            cleaned.push(' ');
        } else {
            cleaned.push(c);
        }
    }
    let stripped = if opts.strip_accents {
        let mut s = String::with_capacity(cleaned.len());
        cleaned.chars().for_each(|c| push_stripped(c, &mut s));
        s
    } else {
        cleaned
    };
    if opts.lowercase {
        stripped.chars().flat_map(char::to_lowercase).collect()
    } else {
        stripped
    }
}

/// Splits normalised text into words: on whitespace (dropped), then each
/// punctuation character becomes a word of its own.
pub fn pre_tokenize(text: &str) -> Vec<&str> {
    let mut words = Vec::new();
    for chunk in text.split(char::is_whitespace).filter(|w| !w.is_empty()) {
        let mut start = 0;
        for (i, c) in chunk.char_indices() {
            if is_punctuation(c) {
                if start < i {
                    words.push(&chunk[start..i]);
                }
                let end = i + c.len_utf8();
                words.push(&chunk[i..end]);
                start = end;
            }
        }
        if start < chunk.len() {
            words.push(&chunk[start..]);
        }
    }
    words
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_accents_then_lowercases() {
        let o = NormalizerOptions::default();
        assert_eq!(
            normalize("Café Ünïcödé ŞİR Ωmega ñ", o),
            "cafe unicode sir ωmega n"
        );
        // A bare combining mark disappears; letters without a decomposition stay.
        assert_eq!(normalize("e\u{301}tude Straße Ærø", o), "etude straße ærø");
        assert_eq!(normalize("한", o), "\u{1112}\u{1161}\u{11ab}");
        let keep = NormalizerOptions {
            strip_accents: false,
            ..o
        };
        assert_eq!(normalize("Café", keep), "café");
    }

    #[test]
    fn cleans_and_pads() {
        let o = NormalizerOptions::default();
        assert_eq!(normalize("a\tb\u{0}c\u{200b}d\u{fffd}\ne", o), "a bcd e");
        assert_eq!(normalize("ab中文", o), "ab 中  文 ");
    }

    #[test]
    fn splits_punctuation_off() {
        assert_eq!(
            pre_tokenize("stack 2 blocks, then... don't!  ¿qué?"),
            [
                "stack", "2", "blocks", ",", "then", ".", ".", ".", "don", "'", "t", "!", "¿",
                "qué", "?"
            ]
        );
        assert!(is_punctuation('$') && is_punctuation('«') && is_punctuation('—'));
        assert!(!is_punctuation('a') && !is_punctuation('中'));
    }
}
