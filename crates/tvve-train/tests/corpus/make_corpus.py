"""Writes the hand-made bad run-folder files of tests/corpus/ and their manifest, expected.tsv.

Each entry is bytes written by hand (burnpack headers and CBOR metadata, JSON, TOML, pointer
text), the file of a run folder it replaces (model.burnpack and state.json of the checkpoint,
checkpoints/latest, config.toml, vocabulary.json, tasks.json of the run) and the substring of
the error loading must give; tests/corpus.rs copies each over a fresh run folder of a tiny
model (2 tasks, num_tasks 18) and checks the error (config/width_zero.toml is tvve-model's
quick preset with one edit). Run from anywhere:
python3 crates/tvve-train/tests/corpus/make_corpus.py (no third-party modules).
"""

import json
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def cbor(v):
    """CBOR (RFC 8949) of ints >= 0, str, bytes, lists and dicts: what burnpack metadata uses."""
    def head(major, n):
        if n < 24:
            return bytes([major << 5 | n])
        for extra, fmt in [(24, ">B"), (25, ">H"), (26, ">I"), (27, ">Q")]:
            if n < 1 << (8 * struct.calcsize(fmt)):
                return bytes([major << 5 | extra]) + struct.pack(fmt, n)
        raise ValueError(n)
    if isinstance(v, int):
        return head(0, v)
    if isinstance(v, str):
        b = v.encode()
        return head(3, len(b)) + b
    if isinstance(v, bytes):
        return head(2, len(v)) + v
    if isinstance(v, list):
        return head(4, len(v)) + b"".join(cbor(x) for x in v)
    if isinstance(v, dict):
        return head(5, len(v)) + b"".join(cbor(k) + cbor(x) for k, x in v.items())
    raise TypeError(v)


def burnpack(metadata, data=b"", version=1, size=None):
    """Header ("NRUB", version, metadata size), metadata, padding to 256, data."""
    meta = metadata if isinstance(metadata, bytes) else cbor(metadata)
    n = len(meta) if size is None else size
    out = b"NRUB" + struct.pack("<HI", version, n) + meta
    return out + b"\0" * (-len(out) % 256) + data


def tensor(shape, start, end, dtype="F32"):
    return {"dtype": dtype, "shape": shape, "data_offsets": [start, end], "param_id": 7}


def one(t, data=b""):
    return burnpack({"tensors": {"mvt1.patch.weight": t}}, data)


BURNPACK = [
    ("empty", b"", "Invalid header: insufficient bytes"),
    ("safetensors_bytes", struct.pack("<Q", 2) + b"{}", "Invalid magic number"),
    ("version_2", burnpack({"tensors": {}}, version=2), "Unsupported version"),
    ("metadata_size_2_pow_31", burnpack(b"", size=2 ** 31), "Metadata size 2147483648 exceeds maximum allowed size"),
    ("metadata_past_end", burnpack(cbor({"tensors": {}}), size=1000)[:40], "Invalid header: insufficient bytes"),
    ("metadata_not_cbor", burnpack(b"\xff\xfe\xfd"), "Metadata deserialization error"),
    ("metadata_not_a_map", burnpack(cbor([1, 2, 3])), "Metadata deserialization error"),
    ("dtype_f128", one(tensor([1], 0, 16, "F128"), b"\0" * 16), "unknown variant"),
    ("no_tensors", burnpack({"tensors": {}}), "Missing tensors"),
    ("tensor_past_end", one(tensor([1024], 0, 4096)), "File truncated: expected at least 4352 bytes, got 256 bytes"),
    ("shape_disagrees", one(tensor([2], 0, 4), b"\0" * 4), "declares 4 bytes but its shape [2] and dtype F32 need 8"),
    ("shape_overflows", one(tensor([2 ** 62, 2 ** 62], 0, 4), b"\0" * 4), "byte length calculation overflows u64"),
    ("tensor_2_pow_40_bytes", one(tensor([2 ** 38], 0, 2 ** 40)), "exceeds maximum allowed size"),
    ("offsets_reversed", one(tensor([2], 8, 0), b"\0" * 8), "end 256 < start 264"),
]

STATE = {"stage": 1, "step": 20, "seed": 7, "total_steps": 100}


def state(**changes):
    s = dict(STATE)
    s.update(changes)
    return json.dumps({k: v for k, v in s.items() if v is not None}).encode()


STATE_JSON = [
    ("empty", b"", "EOF while parsing a value"),
    ("not_json", b"stage=1", "expected value"),
    ("missing_step", state(step=None), "missing field `step`"),
    ("stage_300", state(stage=300), "invalid value: integer `300`, expected u8"),
    ("step_negative", state(step=-1), "invalid value: integer `-1`, expected usize"),
    ("seed_2_pow_64", state(seed=2 ** 64), "expected u64"),
    ("trailing_garbage", state() + b"}", "trailing characters"),
]

LATEST = [
    ("names_missing_folder", b"stage1-step-99999999", "which lacks model.safetensors"),
    ("absolute_path", b"/etc", "`/etc` is not the name of a checkpoint folder"),
    ("dot_dot", b"..\n", "`..` is not the name of a checkpoint folder"),
    ("climbs_out", b"stage1-step-00000020/../../..", "is not the name of a checkpoint folder"),
    ("empty", b"", "`` is not the name of a checkpoint folder"),
    ("not_utf8", b"stage1-step-\xff", "not UTF-8 text (byte 12)"),
]

WORDS = ["<pad>", "<unk>", "block", "drawer", "lift", "open", "red", "the"]
VOCABULARY = [
    ("one_word", json.dumps({"words": ["<pad>"]}).encode(), "1 words: a vocabulary starts with `<pad>` and `<unk>`"),
    ("no_pad", json.dumps({"words": WORDS[1:]}).encode(), "instead of `<pad>`, `<unk>`"),
    ("unsorted", json.dumps({"words": WORDS[:2] + ["the", "open"]}).encode(),
     "words 2 and 3 (`the`, `open`) are not sorted without repeats"),
    ("words_not_a_list", b'{"words": 3}', "invalid type: integer `3`, expected a sequence"),
    ("not_json", b"<pad> <unk>", "not valid JSON for this file: expected value"),
]

TASKS = [
    ("no_task", b"[]", "config.toml has room for 1..=18 (num_tasks)"),
    ("19_tasks", json.dumps([f"task_{i}" for i in range(19)]).encode(), "19 tasks, but"),
    ("repeated", json.dumps(["open_drawer", "open_drawer"]).encode(), "task 1 `open_drawer` is empty or repeated"),
    ("blank", json.dumps(["  ", "open_drawer"]).encode(), "task 0 `  ` is empty or repeated"),
    ("a_map", b'{"open_drawer": 0}', "invalid type: map, expected a sequence"),
]

with open(os.path.join(HERE, "..", "..", "..", "tvve-model", "configs", "quick.toml"), "rb") as f:
    QUICK = f.read()
CONFIG = [
    ("width_zero", QUICK.replace(b"width = 128", b"width = 0", 1), "width = 0: must be in 1..=4096"),
    ("not_toml", b"[model\n", "TOML parse error"),
]


def main():
    rows = ["# file\treplaces\texpected error substring (written by make_corpus.py)"]
    groups = [
        ("burnpack", "model.burnpack", BURNPACK, "burnpack"),
        ("state", "state.json", STATE_JSON, "json"),
        ("latest", "latest", LATEST, "txt"),
        ("vocabulary", "vocabulary.json", VOCABULARY, "json"),
        ("tasks", "tasks.json", TASKS, "json"),
        ("config", "config.toml", CONFIG, "toml"),
    ]
    for sub, target, entries, ext in groups:
        os.makedirs(os.path.join(HERE, sub), exist_ok=True)
        for name, data, expected in entries:
            with open(os.path.join(HERE, sub, f"{name}.{ext}"), "wb") as f:
                f.write(data)
            rows.append(f"{sub}/{name}.{ext}\t{target}\t{expected}")
    with open(os.path.join(HERE, "expected.tsv"), "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
