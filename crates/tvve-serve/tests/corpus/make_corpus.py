"""Writes the hand-made bad /act requests of tests/corpus/ and their manifest, expected.tsv.

binary/*.tvv are bodies of the TVV1 binary frame, json/*.json JSON bodies; each comes with the
field its ApiError must name and a substring of its message. tests/corpus.rs checks every file
against the manifest (decoding, then the request checks). Run from anywhere:
python3 crates/tvve-serve/tests/corpus/make_corpus.py (no third-party modules).
"""

import json
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
W, H = 8, 6
RGB = [(i * 7) % 256 for i in range(W * H * 3)]
DEPTH = [0.5] * (W * H)
EXTRINSICS = [[1, 0, 0, 0.2], [0, -1, 0, 0], [0, 0, -1, 1.3], [0, 0, 0, 1]]


def camera(name="front", rgb=None, depth=None, **changes):
    c = {"name": name, "width": W, "height": H, "rgb": RGB if rgb is None else rgb,
         "depth": DEPTH if depth is None else depth,
         "intrinsics": {"fx": 10.0, "fy": 10.0, "cx": 3.5, "cy": 2.5}, "extrinsics": EXTRINSICS}
    c.update(changes)
    return c


def request(cameras=None, **changes):
    r = {"cameras": [camera()] if cameras is None else cameras,
         "gripper": {"open": True}, "instruction": "open the drawer"}
    r.update(changes)
    return r


def js(value):
    return json.dumps(value).encode()


def frame(header, payload=b""):
    return b"TVV1" + struct.pack("<I", len(header)) + header + payload


PAYLOAD = bytes(RGB) + struct.pack("<%df" % (W * H), *DEPTH)
RGB_REF = {"offset": 0, "len": W * H * 3, "dtype": "u8"}
DEPTH_REF = {"offset": W * H * 3, "len": W * H, "dtype": "f32"}


def ref_frame(rgb=RGB_REF, depth=DEPTH_REF, payload=PAYLOAD):
    return frame(js(request([camera(rgb=rgb, depth=depth)])), payload)


BINARY = [
    ("empty", b"", "frame", "the body has 0 bytes"),
    ("magic_tvv2", b"TVV2\0\0\0\0{}", "frame", 'magic is "TVV2", expected "TVV1"'),
    ("header_length_2_pow_32_minus_1", b"TVV1\xff\xff\xff\xff{}", "frame",
     "header length 4294967295 exceeds the 2 bytes after the length field"),
    ("header_length_past_end", b"TVV1\x10\x00\x00\x00{}", "frame", "header length 16 exceeds the 2 bytes"),
    ("header_not_json", frame(b"abc"), "header", "header is not valid JSON"),
    ("header_not_utf8", frame(b'{"cameras": "\xff\xfe"}'), "cameras", "header is not valid JSON: invalid unicode"),
    ("rgb_past_payload", ref_frame(rgb={"offset": 10, "len": W * H * 3, "dtype": "u8"}, payload=PAYLOAD[:100]),
     "cameras[0].rgb", "offset 10 + 144 x 1 bytes runs past the payload's 100 bytes"),
    ("depth_len_2_pow_62", ref_frame(depth={"offset": 144, "len": 2 ** 62, "dtype": "f32"}),
     "cameras[0].depth", "offset 144 + 4611686018427387904 x 4 bytes runs past the payload's 336 bytes"),
    ("depth_offset_2_pow_64_minus_1", ref_frame(depth={"offset": 2 ** 64 - 1, "len": 48, "dtype": "f32"}),
     "cameras[0].depth", "runs past the payload's 336 bytes"),
    ("depth_dtype_u8", ref_frame(depth={"offset": 144, "len": 48, "dtype": "u8"}),
     "cameras[0].depth.dtype", 'expected "f32", got "u8"'),
    ("depth_dtype_f16", ref_frame(depth={"offset": 144, "len": 48, "dtype": "f16"}),
     "cameras[0].depth.dtype", "unknown variant `f16`"),
    ("offset_2_pow_64", ref_frame(rgb={"offset": 2 ** 64, "len": 144, "dtype": "u8"}),
     "cameras[0].rgb.offset", "expected usize"),
    ("ref_with_stride", ref_frame(rgb={"offset": 0, "len": 144, "dtype": "u8", "stride": 3}),
     "cameras[0].rgb.stride", "unknown field `stride`"),
    ("depth_nan_everywhere", ref_frame(payload=bytes(RGB) + b"\xff\xff\xff\x7f" * (W * H)),
     "cameras", "none of the 0 valid points"),
]

JSON = [
    ("empty", b"", "body", "body is not valid JSON: EOF while parsing"),
    ("not_json", b"cameras=1", "body", "body is not valid JSON: expected value"),
    ("nan_depth", js(request()).replace(b"0.5", b"NaN", 1), "cameras[0].depth[0]", "JSON has no NaN"),
    ("trailing_garbage", js(request()) + b"}", "body", "trailing characters"),
    ("gripper_open_string", js(request(gripper={"open": "yes"})), "gripper.open",
     'invalid type: string "yes", expected a boolean'),
    ("missing_instruction", js({"cameras": [camera()], "gripper": {"open": True}}), "instruction",
     "missing field `instruction`"),
    ("rgb_300", js(request([camera(rgb=[300] + RGB[1:])])), "cameras[0].rgb[0]",
     "invalid value: integer `300`, expected u8"),
    ("intrinsics_typo", js(request([{("instrinsics" if k == "intrinsics" else k): v
                                     for k, v in camera().items()}])),
     "cameras[0].instrinsics", "unknown field `instrinsics`"),
    ("views_sideways", js(request(views="sideways")), "views", "unknown variant `sideways`"),
    ("width_zero", js(request([camera(width=0)])), "cameras[0].width", "must be in 1..=8192, got 0"),
    ("width_2_pow_64", js(request([camera(width=2 ** 64)])), "cameras[0].width", "expected usize"),
    ("width_9000", js(request([camera(width=9000)])), "cameras[0].width", "must be in 1..=8192, got 9000"),
    ("depth_count_47", js(request([camera(depth=DEPTH[1:])])), "cameras[0].depth",
     "expected height x width = 6 x 8 = 48 values (f32 metres), got 47"),
    ("depth_1e39", js(request([camera(depth=[1e39] + DEPTH[1:])])), "cameras[0].depth",
     "pixel (row 0, column 0) has depth inf"),
    ("depth_zero", js(request([camera(depth=DEPTH[:9] + [0] + DEPTH[10:])])), "cameras[0].depth",
     "pixel (row 1, column 1) has depth 0"),
    ("extrinsics_scaled", js(request([camera(extrinsics=[[2, 0, 0, 0.2]] + EXTRINSICS[1:])])),
     "cameras[0].extrinsics", "is not a rotation"),
    ("focal_negative", js(request([camera(intrinsics=[[-10, 0, 3.5], [0, -10, 2.5], [0, 0, 1]])])),
     "cameras[0].intrinsics", "fx = -10, fy = -10"),
    ("skewed_intrinsics", js(request([camera(intrinsics=[10, 0.5, 3.5, 0, 10, 2.5, 0, 0, 1])])),
     "cameras[0].intrinsics", "K[0][1] = 0.5 but must be 0"),
    ("same_camera_twice", js(request([camera(), camera()])), "cameras[1].name",
     "`front` is also the name of cameras[0]"),
    ("unknown_task", js(request(task="fly")), "task", "`fly` is not a task of this run"),
    ("pose_zero_quaternion", js(request(gripper={"open": True, "pose": [0, 0, 1, 0, 0, 0, 0]})),
     "gripper.pose", "has zero norm"),
    ("no_camera", js(request([])), "cameras", "no camera in the request"),
    # Found by the fuzzer: a key serde cannot name was reported as field `` or `?`.
    ("empty_key", b'{""cameras": []}', "body", "unknown field ``"),
    ("cut_in_key", js(request())[:34], "cameras[0]", "EOF while parsing a string"),
    ("cut_in_top_level_key", b'{"cam', "body", "EOF while parsing a string"),
]


def main():
    rows = ["# file\tfield\texpected error substring (written by make_corpus.py)"]
    for sub, entries, ext in [("binary", BINARY, "tvv"), ("json", JSON, "json")]:
        os.makedirs(os.path.join(HERE, sub), exist_ok=True)
        for name, data, field, expected in entries:
            with open(os.path.join(HERE, sub, f"{name}.{ext}"), "wb") as f:
                f.write(data)
            rows.append(f"{sub}/{name}.{ext}\t{field}\t{expected}")
    with open(os.path.join(HERE, "expected.tsv"), "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
