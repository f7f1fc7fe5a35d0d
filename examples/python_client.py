#!/usr/bin/env python3
"""A minimal client of `tvve serve` (standard library + NumPy only).

It builds one synthetic observation -- a table top (z = 0.752 m, RLBench's) with a red box on
it, seen by two RGB-D cameras with consistent OpenCV intrinsics and camera-to-world extrinsics --
sends it to POST /act once as JSON and once in the binary TVV1 encoding, and prints both
actions and their timings. A real robot fills the same fields from its cameras.

    tvve serve --run runs/first --addr 127.0.0.1:8080 &
    python3 examples/python_client.py --url http://127.0.0.1:8080

Conventions (docs/serving.md): world frame in metres; extrinsics are
camera-to-world 4x4 in OpenCV camera axes (x right, y down, z forward); intrinsics are OpenCV's
K (pixel centres at integer coordinates); rgb is uint8 HWC, row 0 at the top; depth is float32
metres along the optical axis with NaN for an invalid pixel (null in JSON, which has no NaN);
quaternions are xyzw.
"""

import argparse
import json
import struct
import sys
import urllib.error
import urllib.request

import numpy as np

TABLE_Z = 0.752
BOX_MIN = np.array([0.2, -0.05, TABLE_Z])
BOX_MAX = np.array([0.3, 0.05, TABLE_Z + 0.1])


def look_at(eye, target):
    """Camera-to-world 4x4 of a camera at `eye` looking at `target`, OpenCV axes, z up."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    e = np.eye(4)
    e[:3, 0], e[:3, 1], e[:3, 2], e[:3, 3] = right, down, forward, eye
    return e


def render(eye, size, fov_deg=60.0):
    """Ray-casts the table and the box: rgb (H, W, 3) uint8, depth (H, W) float32, K, E."""
    e = look_at(eye, [0.25, 0.0, TABLE_Z])
    f = size / 2.0 / np.tan(np.radians(fov_deg) / 2.0)
    c = (size - 1) / 2.0  # OpenCV: pixel centres at integers
    v, u = np.mgrid[0:size, 0:size].astype(float)
    cam = np.stack([(u - c) / f, (v - c) / f, np.ones_like(u)], axis=-1)  # camera z = 1
    rays = cam @ e[:3, :3].T
    origin = e[:3, 3]
    depth = np.full((size, size), np.inf)
    rgb = np.zeros((size, size, 3), np.uint8)
    # The table plane.
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (TABLE_Z - origin[2]) / rays[..., 2]
    hit = origin + rays * t[..., None]
    table = (rays[..., 2] < 0) & (np.abs(hit[..., 0]) < 1) & (np.abs(hit[..., 1]) < 1)
    depth[table] = t[table]
    rgb[table] = (150, 120, 90)
    # The box (slab test).
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = (BOX_MIN - origin) / rays
        hi = (BOX_MAX - origin) / rays
    t0 = np.maximum(np.minimum(lo, hi).max(axis=-1), 0.0)
    t1 = np.maximum(lo, hi).min(axis=-1)
    box = (t0 <= t1) & (t0 < depth)
    depth[box] = t0[box]
    rgb[box] = (200, 30, 30)
    depth = np.where(np.isfinite(depth), depth, np.nan).astype(np.float32)  # misses: invalid
    return rgb, depth, (f, f, c, c), e


def cameras(size):
    """Two cameras: in front of the table and above it."""
    out = []
    for name, eye in [("front", [1.1, 0.0, 1.4]), ("overhead", [0.0, 0.3, 1.8])]:
        rgb, depth, k, e = render(eye, size)
        out.append((name, rgb, depth, k, e))
    return out


def header(cams, args, arrays):
    """The request; `arrays(name, rgb, depth)` gives the two array fields."""
    body = {
        "cameras": [],
        "gripper": {"pose": [0.25, 0.0, 1.1, 0.0, 1.0, 0.0, 0.0], "open": True},
        "instruction": args.instruction,
        "views": args.views,
        "seed": 0,
    }
    if args.task:
        body["task"] = args.task
    for name, rgb, depth, (fx, fy, cx, cy), e in cams:
        cam = {
            "name": name,
            "width": rgb.shape[1],
            "height": rgb.shape[0],
            "intrinsics": {"fx": fx, "fy": fy, "cx": cx, "cy": cy},
            "extrinsics": e.tolist(),
        }
        cam["rgb"], cam["depth"] = arrays(rgb, depth)
        body["cameras"].append(cam)
    return body


def json_body(cams, args):
    def arrays(rgb, depth):
        d = [None if np.isnan(x) else float(x) for x in depth.ravel()]
        return rgb.ravel().tolist(), d

    return json.dumps(header(cams, args, arrays), allow_nan=False).encode()


def binary_body(cams, args):
    """b"TVV1" + u32 LE header length + JSON header + raw little-endian payload."""
    payload = bytearray()

    def arrays(rgb, depth):
        refs = []
        for a, dtype in [(rgb, "u8"), (depth, "f32")]:
            raw = a.astype("<f4" if dtype == "f32" else "u1").tobytes()
            refs.append({"offset": len(payload), "len": a.size, "dtype": dtype})
            payload.extend(raw)
        return refs

    head = json.dumps(header(cams, args, arrays), allow_nan=False).encode()
    return b"TVV1" + struct.pack("<I", len(head)) + head + bytes(payload)


def post(url, body, content_type):
    req = urllib.request.Request(url + "/act", data=body, headers={"Content-Type": content_type})
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            return json.load(r)
    except urllib.error.HTTPError as e:
        detail = e.read().decode(errors="replace")
        sys.exit(f"POST /act ({content_type}) -> {e.code}: {detail}")


def show(label, reply, size):
    a = reply["action"]
    print(f"{label} ({size} bytes): task {reply['task']}"
          f"{' (inferred)' if reply['task_inferred'] else ''}, {reply['points']} points")
    print(f"  position {a[0]:.4f} {a[1]:.4f} {a[2]:.4f}  quaternion xyzw "
          f"{a[3]:.4f} {a[4]:.4f} {a[5]:.4f} {a[6]:.4f}  open {a[7]:.0f}  ignore_collisions {a[8]:.0f}")
    t = reply["timings_ms"]
    print("  timings ms: " + ", ".join(f"{k} {v:.1f}" for k, v in t.items()))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--url", default="http://127.0.0.1:8080", help="the server (default %(default)s)")
    p.add_argument("--instruction", default="pick up the red block and lift it")
    p.add_argument("--task", default=None, help="one of the run's tasks (default: inferred)")
    p.add_argument("--views", default="learned", choices=["learned", "fixed", "random"])
    p.add_argument("--size", type=int, default=64, help="image side in pixels (default 64)")
    args = p.parse_args()
    url = args.url.rstrip("/")

    cams = cameras(args.size)
    body = json_body(cams, args)
    j = post(url, body, "application/json")
    show("json", j, len(body))
    body = binary_body(cams, args)
    b = post(url, body, "application/x-tvve")
    show("binary", b, len(body))
    same = j["action"] == b["action"]
    print(f"same action from both encodings: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
