"""Writes the hand-made bad PLY files of tests/corpus/ply/ and their manifest, expected.tsv.

Each entry is bytes written by hand and the substring of the error that `read_ply` must give
for it; tests/corpus.rs checks every file against the manifest. Run from anywhere:
python3 crates/tvve-geom/tests/corpus/make_corpus.py (no third-party modules).
"""

import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

XYZ = b"property float x\nproperty float y\nproperty float z\n"


def ascii_ply(count, props, body):
    return b"ply\nformat ascii 1.0\nelement vertex " + count + b"\n" + props + b"end_header\n" + body


def binary_ply(count, props, body, endian=b"little"):
    return (b"ply\nformat binary_" + endian + b"_endian 1.0\nelement vertex " + count + b"\n"
            + props + b"end_header\n" + body)


ONE_LE = struct.pack("<3f", 0.5, -1.0, 2.0)

PLY = [
    ("empty", b"", "line 1: file ends before `end_header`"),
    ("not_ply", b"plx\nformat ascii 1.0\n", "line 1: not a ply file (the first line must be `ply`)"),
    ("no_format", b"ply\nelement vertex 1\n" + XYZ + b"end_header\n1 2 3\n", "no `format` line"),
    ("format_middle_endian", b"ply\nformat binary_middle_endian 1.0\n",
     "line 2: unsupported format `binary_middle_endian 1.0`"),
    ("header_not_utf8", b"ply\nformat ascii 1.0\ncomment \xff\xfe\n", "line 3: not valid text"),
    ("no_end_header", b"ply\nformat ascii 1.0\nelement vertex 1\n" + XYZ, "file ends before `end_header`"),
    ("no_vertex_element", b"ply\nformat ascii 1.0\nelement face 0\nend_header\n", "no `vertex` element"),
    ("count_negative", ascii_ply(b"-3", XYZ, b""), "line 3: element count `-3` is not a count"),
    ("count_2_pow_64", ascii_ply(b"18446744073709551616", XYZ, b""),
     "element count `18446744073709551616` is not a count"),
    ("ascii_count_2_pow_32", ascii_ply(b"4294967296", XYZ, b"1 2 3\n"),
     "file ends after 1 of 4294967296 `vertex` records"),
    ("binary_count_2_pow_32_minus_1", binary_ply(b"4294967295", XYZ, ONE_LE),
     "file ends after 1 of 4294967295 `vertex` records"),
    ("binary_record_cut", binary_ply(b"2", XYZ, ONE_LE + ONE_LE[:7]),
     "file ends after 1 of 2 `vertex` records"),
    ("big_endian_empty_body", binary_ply(b"1", XYZ, b"", b"big"), "file ends after 0 of 1 `vertex` records"),
    ("camera_before_vertex_cut",
     b"ply\nformat binary_little_endian 1.0\nelement camera 1000\nproperty double fx\n"
     b"element vertex 1\n" + XYZ + b"end_header\n" + ONE_LE,
     "file ends after 1 of 1000 `camera` records"),
    ("missing_z", ascii_ply(b"1", b"property float x\nproperty float y\n", b"1 2\n"),
     "element `vertex` has no property `z`"),
    ("list_on_vertex", ascii_ply(b"1", XYZ + b"property list uchar int idx\n", b"1 2 3 0\n"),
     "vertex property `idx` is a list; vertex properties must be scalars"),
    ("list_before_vertex",
     b"ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int idx\n"
     b"element vertex 1\n" + XYZ + b"end_header\n",
     "list property on `face` before `vertex` cannot be skipped"),
    ("colour_int16", ascii_ply(b"1", XYZ + b"property short red\nproperty short green\nproperty short blue\n",
                               b"1 2 3 4 5 6\n"),
     "colour property `red` must be uchar, ushort, float or double"),
    ("unknown_type", ascii_ply(b"1", b"property float128 x\n", b""), "unknown property type `float128`"),
    ("property_before_element", b"ply\nformat ascii 1.0\nproperty float x\n", "line 3: `property` before `element`"),
    ("unknown_keyword", b"ply\nformat ascii 1.0\nvertex 3\n", "cannot parse header line `vertex 3`"),
    ("bad_number", ascii_ply(b"2", XYZ, b"1 2 3\n4 abc 6\n"),
     "line 9: vertex 1, property `y`: `abc` is not a number"),
    ("too_few_values", ascii_ply(b"1", XYZ, b"1 2\n"), "line 8: vertex 0 has 2 values, expected 3"),
    ("too_many_values", ascii_ply(b"1", XYZ, b"1 2 3 4\n"), "vertex 0 has 4 values, expected 3"),
    ("ascii_body_cut", ascii_ply(b"3", XYZ, b"1 2 3\n4 5 6\n"), "file ends after 2 of 3 `vertex` records"),
]


def main():
    os.makedirs(os.path.join(HERE, "ply"), exist_ok=True)
    rows = ["# file\texpected error substring (written by make_corpus.py)"]
    for name, data, expected in PLY:
        with open(os.path.join(HERE, "ply", name + ".ply"), "wb") as f:
            f.write(data)
        rows.append(f"ply/{name}.ply\t{expected}")
    with open(os.path.join(HERE, "expected.tsv"), "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
