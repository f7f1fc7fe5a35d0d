#!/usr/bin/env python3
"""Independent numpy reference for the MiniLM-L6 text encoder (all-MiniLM-L6-v2).

Regenerates the reference vectors stored in `crates/tvve-model/tests/minilm.rs`.
It needs numpy only: the safetensors file, the WordPiece tokenizer and the
6-layer BERT are all written out here in float64, separately from the Rust
code, so that the Rust test compares two implementations rather than one.

Usage:
    python3 minilm_reference.py MODEL_DIR ["sentence" ...]

MODEL_DIR holds `model.safetensors` and `tokenizer.json`. For each sentence it
prints the token ids, the L2 norm of the raw mean-pooled vector and the
normalised 384-d embedding, formatted as Rust constants.

The Rust side tokenizes with HuggingFace's `tokenizers` crate; the WordPiece
tokenizer here stays as the independent check of its ids.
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


def main():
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
