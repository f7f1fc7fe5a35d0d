"""Writes the hand-made bad model configs of tests/corpus/toml/ and their manifest, expected.tsv.

Each entry is the shipped `quick` preset (configs/quick.toml, this crate's own file) with one
edit, or bytes written by hand, and the substring of the error that
ModelConfig::from_toml_file must give for it; tests/corpus.rs checks every file against the
manifest. Run from anywhere: python3 crates/tvve-model/tests/corpus/make_corpus.py (no
third-party modules).
"""

import os

HERE = os.path.dirname(os.path.abspath(__file__))
with open(os.path.join(HERE, "..", "..", "configs", "quick.toml"), "rb") as f:
    QUICK = f.read()


def edit(old, new):
    assert old in QUICK, old
    return QUICK.replace(old, new, 1)


TOML = [
    ("empty", b"", "missing field `name`"),
    ("not_utf8", edit(b'name = "quick"', b'name = "qu\xffick"'), "not UTF-8 text (byte 169 is not valid UTF-8)"),
    ("not_toml", b"image_size: 64\n", "key with no value, expected `=`"),
    ("unknown_key", edit(b"zoom = 4.0\n", b"zoom = 4.0\nzooom = 3\n"), "unknown field `zooom`"),
    ("duplicate_key", edit(b"width = 128\n", b"width = 128\nwidth = 64\n"), "duplicate key"),
    ("missing_section", QUICK.split(b"[moe]")[0], "missing field `moe`"),
    ("width_string", edit(b"width = 128", b'width = "wide"'), 'invalid type: string "wide", expected usize'),
    ("width_negative", edit(b"width = 128", b"width = -1"), "invalid value: integer `-1`, expected usize"),
    ("width_float", edit(b"width = 128", b"width = 128.5"), "invalid type: floating point `128.5`, expected usize"),
    ("zoom_overflow", edit(b"zoom = 4.0", b"zoom = 1e400"), "floating-point number overflowed"),
    ("kind_unknown", edit(b'kind = "autoregressive"', b'kind = "transformer"'), "unknown variant `transformer`"),
    ("image_size_100", edit(b"image_size = 64", b"image_size = 100"),
     "image_size = 100: must be a positive multiple of patch_size 8"),
    ("heads_3", edit(b"heads = 4\n", b"heads = 3\n"), "heads = 3: must divide width"),
    ("depth_3", edit(b"depth = 4", b"depth = 3"), "depth = 3: must be even and >= 2"),
    ("proprio_dim_4", edit(b"proprio_dim = 3", b"proprio_dim = 4"), "proprio_dim = 4: must be 3 with proprio_time = false"),
    ("top_k_above_experts", edit(b"top_k = 2", b"top_k = 9"), "moe.top_k = 9: needs 1 <= top_k <= experts"),
    ("r_min_above_r_max", edit(b"r_min = 0.75", b"r_min = 2.0"), "mvep.r_min = 2 (r_max 1.3): needs 0 < r_min < r_max"),
    ("zoom_nan", edit(b"zoom = 4.0", b"zoom = nan"), "zoom = NaN: must be finite"),
    # Found by the fuzzer.
    ("image_size_65536", edit(b"image_size = 64", b"image_size = 65536"), "image_size = 65536: must be in 1..=1024"),
    ("image_size_zero", edit(b"image_size = 64", b"image_size = 0"), "image_size = 0: must be in 1..=1024"),
    ("width_2_pow_32", edit(b"width = 128", b"width = 4294967296"), "width = 4294967296: must be in 1..=4096"),
    ("teacher_noise_bins_2_pow_64_minus_1", edit(b"teacher_noise_bins = 2", b"teacher_noise_bins = 18446744073709551615"),
     "head.teacher_noise_bins = 18446744073709551615: must be in 0..=180"),
    ("patches_per_side_128", edit(b"image_size = 64\npatch_size = 8", b"image_size = 1024\npatch_size = 8"),
     "patch_size = 8: image_size 1024 / patch_size is more than 64 patches per side"),
    ("zoom_noise_inf", edit(b"zoom_noise = 0.1", b"zoom_noise = inf"), "zoom_noise = inf: must be finite"),
    ("capacity_factor_negative", edit(b"capacity_factor = 1.25", b"capacity_factor = -1.0"),
     "moe.capacity_factor = -1: must be positive"),
]


def main():
    os.makedirs(os.path.join(HERE, "toml"), exist_ok=True)
    rows = ["# file\texpected error substring (written by make_corpus.py)"]
    for name, data, expected in TOML:
        with open(os.path.join(HERE, "toml", name + ".toml"), "wb") as f:
            f.write(data)
        rows.append(f"toml/{name}.toml\t{expected}")
    with open(os.path.join(HERE, "expected.tsv"), "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
