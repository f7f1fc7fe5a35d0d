#!/usr/bin/env python3
"""Independent numpy reference for the MiniLM-L6 text encoder (all-MiniLM-L6-v2).

Regenerates the reference vectors stored in `crates/tvve-model/tests/minilm.rs`.
It needs numpy only: the safetensors file, the WordPiece tokenizer and the
6-layer BERT are all written out here in float64, separately from the Rust
code, so that the Rust test compares two implementations rather than one.

Usage:
    python3 minilm_reference.py MODEL_DIR ["sentence" ...]
    python3 minilm_reference.py --rust-tables crates/tvve-model/src/text/minilm

MODEL_DIR holds `model.safetensors` and `tokenizer.json`. For each sentence it
prints the token ids, the L2 norm of the raw mean-pooled vector and the
normalised 384-d embedding, formatted as Rust constants.

`--rust-tables DIR` instead writes the character tables of the Rust
tokenizer (`unicode_tables.rs`, `decompositions.rs` in DIR), measured on the
HuggingFace `tokenizers` package, which that mode alone needs.
"""

import json
import math
import struct
import sys
import unicodedata

import numpy as np

DEFAULT_SENTENCES = [
    "put the sugar in the cupboard",
    "Stack 2 blocks, then unscrew the lightbulb!",
]


def load_safetensors(path):
    """Reads every F32 tensor of a safetensors file into float64 arrays."""
    with open(path, "rb") as f:
        blob = f.read()
    (header_len,) = struct.unpack("<Q", blob[:8])
    header = json.loads(blob[8 : 8 + header_len])
    data = blob[8 + header_len :]
    tensors = {}
    for name, info in header.items():
        if name == "__metadata__" or info["dtype"] != "F32":
            continue
        start, end = info["data_offsets"]
        arr = np.frombuffer(data[start:end], dtype="<f4").astype(np.float64)
        tensors[name] = arr.reshape(info["shape"])
    return tensors


def is_punct(ch):
    cp = ord(ch)
    if 33 <= cp <= 47 or 58 <= cp <= 64 or 91 <= cp <= 96 or 123 <= cp <= 126:
        return True
    return unicodedata.category(ch).startswith("P")


def is_cjk(cp):
    return (
        0x4E00 <= cp <= 0x9FFF
        or 0x3400 <= cp <= 0x4DBF
        or 0x20000 <= cp <= 0x2A6DF
        or 0x2A700 <= cp <= 0x2B73F
        or 0x2B740 <= cp <= 0x2B81F
        or 0x2B920 <= cp <= 0x2CEAF
        or 0xF900 <= cp <= 0xFAFF
        or 0x2F800 <= cp <= 0x2FA1F
    )


def normalize(text):
    """BertNormalizer: clean text, pad CJK, strip accents, lowercase."""
    out = []
    for ch in text:
        cp = ord(ch)
        if ch in "\t\n\r" or ch.isspace():
            out.append(" ")
        elif cp == 0 or cp == 0xFFFD or unicodedata.category(ch).startswith("C"):
            continue
        elif is_cjk(cp):
            out.append(" " + ch + " ")
        else:
            out.append(ch)
    text = unicodedata.normalize("NFD", "".join(out))
    text = "".join(c for c in text if unicodedata.category(c) != "Mn")
    return text.lower()


def tokenize(text, vocab, max_len=256):
    words = []
    for chunk in normalize(text).split():
        cur = ""
        for ch in chunk:
            if is_punct(ch):
                if cur:
                    words.append(cur)
                    cur = ""
                words.append(ch)
            else:
                cur += ch
        if cur:
            words.append(cur)
    ids = []
    for word in words:
        if len(word) > 100:
            ids.append(vocab["[UNK]"])
            continue
        pieces, start = [], 0
        while start < len(word):
            end = len(word)
            found = None
            while end > start:
                piece = word[start:end] if start == 0 else "##" + word[start:end]
                if piece in vocab:
                    found = vocab[piece]
                    break
                end -= 1
            if found is None:
                pieces = [vocab["[UNK]"]]
                break
            pieces.append(found)
            start = end
        ids.extend(pieces)
    ids = ids[: max_len - 2]
    return [vocab["[CLS]"]] + ids + [vocab["[SEP]"]]


def layer_norm(x, g, b, eps=1e-12):
    mu = x.mean(-1, keepdims=True)
    var = ((x - mu) ** 2).mean(-1, keepdims=True)
    return (x - mu) / np.sqrt(var + eps) * g + b


_erf = np.vectorize(math.erf)


def bert(ids, w, heads=12):
    n = len(ids)
    x = (
        w["embeddings.word_embeddings.weight"][ids]
        + w["embeddings.position_embeddings.weight"][:n]
        + w["embeddings.token_type_embeddings.weight"][0]
    )
    x = layer_norm(x, w["embeddings.LayerNorm.weight"], w["embeddings.LayerNorm.bias"])
    hidden = x.shape[1]
    dh = hidden // heads
    layer = 0
    while f"encoder.layer.{layer}.attention.self.query.weight" in w:
        p = f"encoder.layer.{layer}."

        def lin(name, inp):
            return inp @ w[p + name + ".weight"].T + w[p + name + ".bias"]

        q = lin("attention.self.query", x).reshape(n, heads, dh).transpose(1, 0, 2)
        k = lin("attention.self.key", x).reshape(n, heads, dh).transpose(1, 0, 2)
        v = lin("attention.self.value", x).reshape(n, heads, dh).transpose(1, 0, 2)
        s = q @ k.transpose(0, 2, 1) / math.sqrt(dh)
        s = np.exp(s - s.max(-1, keepdims=True))
        s /= s.sum(-1, keepdims=True)
        ctx = (s @ v).transpose(1, 0, 2).reshape(n, hidden)
        x = layer_norm(
            x + lin("attention.output.dense", ctx),
            w[p + "attention.output.LayerNorm.weight"],
            w[p + "attention.output.LayerNorm.bias"],
        )
        h = lin("intermediate.dense", x)
        h = 0.5 * h * (1.0 + _erf(h / math.sqrt(2.0)))
        x = layer_norm(
            x + lin("output.dense", h),
            w[p + "output.LayerNorm.weight"],
            w[p + "output.LayerNorm.bias"],
        )
        layer += 1
    return x


def _ranges(codepoints):
    """Sorted code points -> inclusive (first, last) runs."""
    out = []
    for cp in sorted(codepoints):
        if out and out[-1][1] == cp - 1:
            out[-1][1] = cp
        else:
            out.append([cp, cp])
    return out


def _rust_ranges(name, doc, codepoints):
    lines = [f"/// {doc}", "#[rustfmt::skip]", f"pub(super) const {name}: &[(u32, u32)] = &["]
    ranges = _ranges(codepoints)
    for i in range(0, len(ranges), 5):
        lines.append("    " + " ".join(f"(0x{a:X}, 0x{b:X})," for a, b in ranges[i : i + 5]))
    return lines + ["];"]


def _hangul(cp):
    s = cp - 0xAC00
    jamo = [0x1100 + s // 588, 0x1161 + (s % 588) // 28]
    if s % 28:
        jamo.append(0x11A7 + s % 28)
    return "".join(map(chr, jamo))


def write_rust_tables(out_dir):
    """Writes the tokenizer's character tables as measured on HuggingFace
    `tokenizers` (`pip install tokenizers`), whose Unicode data is older than
    Python's or Rust's: matching it, not the current standard, is the point."""
    from tokenizers import normalizers, pre_tokenizers

    def bert_normalizer(**step):
        opts = dict(clean_text=False, handle_chinese_chars=False, strip_accents=False, lowercase=False)
        opts.update(step)
        return normalizers.BertNormalizer(**opts)

    pre = pre_tokenizers.BertPreTokenizer()
    clean = bert_normalizer(clean_text=True)
    strip = bert_normalizer(strip_accents=True)
    lower = bert_normalizer(lowercase=True)
    cjk = bert_normalizer(handle_chinese_chars=True)
    punct, removed, marks, decomposed = [], [], [], []
    for cp in range(0x110000):
        if 0xD800 <= cp <= 0xDFFF:
            continue
        ch = chr(cp)
        words = len(pre.pre_tokenize_str("a" + ch + "a"))
        if words == 3 and cp > 0x7F:
            punct.append(cp)
        # The Rust side relies on these agreeing with the Rust standard library.
        assert (words == 3) == is_punct(ch) or cp > 0x7F, hex(cp)
        assert (words == 2) == (ch.isspace() and cp not in range(0x1C, 0x20)), hex(cp)
        assert (cjk.normalize_str(ch) != ch) == is_cjk(cp), hex(cp)
        assert lower.normalize_str(ch) == ch.lower() or cp > 0x1FFFF or unicodedata.category(ch) == "Cn", hex(cp)
        if clean.normalize_str(ch) == "" and cp > 0x7F:
            removed.append(cp)
        stripped = strip.normalize_str(ch)
        if stripped == "":
            marks.append(cp)
        elif 0xAC00 <= cp <= 0xD7A3:
            assert stripped == _hangul(cp), hex(cp)
        elif stripped != ch:
            decomposed.append(f"{cp:x}>" + ".".join(f"{ord(c):x}" for c in stripped))
    head = [
        "//! Character tables of the BERT normaliser and pre-tokenizer, measured on",
        "//! HuggingFace `tokenizers` (whose Unicode data predates the standard",
        "//! library's) by `tests/python/minilm_reference.py --rust-tables DIR`.",
        "//! Generated: do not edit by hand.",
        "",
    ]
    tables = head + _rust_ranges(
        "PUNCTUATION", "Non-ASCII characters split off as words of their own.", punct
    )
    tables += [""] + _rust_ranges(
        "REMOVED", "Non-ASCII characters that text cleaning drops (controls, formats, ...).", removed
    )
    tables += [""] + _rust_ranges(
        "MARKS", "Characters that accent stripping drops: nonspacing marks.", marks
    )
    with open(f"{out_dir}/unicode_tables.rs", "w", encoding="utf-8") as f:
        f.write("\n".join(tables) + "\n")
    lines = head[:4] + [
        "",
        "/// What accent stripping turns each composed character into (its canonical",
        "/// decomposition without the marks): `composed>part.part` records in hex,",
        "/// separated by spaces. Hangul syllables are decomposed in code instead.",
        "#[rustfmt::skip]",
        'pub(super) const DECOMPOSED: &str = "\\',
    ]
    row = ""
    for rec in decomposed:
        if len(row) + len(rec) + 1 > 92:
            lines.append("    " + row + "\\")
            row = ""
        row += rec + " "
    lines.append("    " + row.rstrip() + '";')
    with open(f"{out_dir}/decompositions.rs", "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--rust-tables":
        write_rust_tables(sys.argv[2])
        return
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    model_dir = sys.argv[1]
    sentences = sys.argv[2:] or DEFAULT_SENTENCES
    w = load_safetensors(model_dir + "/model.safetensors")
    with open(model_dir + "/tokenizer.json", encoding="utf-8") as f:
        vocab = json.load(f)["model"]["vocab"]
    for sentence in sentences:
        ids = tokenize(sentence, vocab)
        mean = bert(ids, w).mean(0)
        norm = float(np.linalg.norm(mean))
        emb = mean / norm
        # float32 reprs are the shortest that round-trip, as clippy wants.
        values = [str(np.float32(v)) for v in emb]
        print(f"/// {sentence!r}")
        print(f"const IDS: [u32; {len(ids)}] = {ids};")
        print(f"const RAW_NORM: f32 = {str(np.float32(norm))};")
        print(f"const EMBEDDING: [f32; {len(emb)}] = [")
        for i in range(0, len(values), 7):
            print("    " + " ".join(f"{v}," for v in values[i : i + 7]))
        print("];")


if __name__ == "__main__":
    main()
