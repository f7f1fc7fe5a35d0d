#!/usr/bin/env python3
"""NumPy peer of tvve's Rust point-cloud renderer, for `tvve bench render`.

The same job in vectorised NumPy, used as the speed peer in the benchmark and
as a parity oracle in tests. Semantics (must match the Rust renderer exactly):

* cloud: float32 (N, 6) = x, y, z, r, g, b in the normalised cube frame.
* view: 16 float32 = a row-major 3x4 world-to-camera matrix M, then ax, bx,
  ay, by. c = M[:, :3] @ p + M[:, 3], evaluated in float32 as
  ((M[i,0]*x + M[i,1]*y) + M[i,2]*z) + M[i,3]; orthographic projection
  u = ax*c_x + bx, v = ay*c_y + by, depth = c_z; col = floor(u), row = floor(v).
  A point is kept iff 0 <= col < S, 0 <= row < S and depth >= 0.
* z-buffer: per pixel the kept point with the smallest (depth, index) wins,
  via the packed key (float32 bits of depth << 32) | index (uint64; -0.0 is
  folded to +0.0 so the bits stay monotonic); empty = 0xFFFFFFFFFFFFFFFF.
* splat (plus, radius 1.344 px): final key = min over the pixel and its
  existing 4-neighbours (no wrap-around).
* features (V, 10, S, S) float32: 0-2 xyz / m (m = max |coord| over the whole
  cloud, 1 if 0); 3-5 rgb; 6 depth minus the float64 mean of the view's
  valid winner depths (cast to float32); empty pixels get 0 in 0-5 and -1 in
  6; 7 linspace(-1, 1, V)[view]; 8 linspace(-1, 1, S)[row];
  9 linspace(-1, 1, S)[col].

Usage: numpy_render.py --cloud CLOUD.f32 --cameras CAMS.f32 --size S
       [--repeats R] [--warmup W] [--out OUT.f32]
Prints one JSON line with the median/min render time in ms.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

EMPTY = np.uint64(0xFFFFFFFFFFFFFFFF)


def render_view(cloud, cam, size):
    """Return the splatted (S, S) uint64 key buffer of one view."""
    x, y, z = cloud[:, 0], cloud[:, 1], cloud[:, 2]
    m = cam[:12].reshape(3, 4)
    ax, bx, ay, by = cam[12:16]
    cx, cy, cz = (((m[i, 0] * x + m[i, 1] * y) + m[i, 2] * z) + m[i, 3] for i in range(3))
    u = ax * cx + bx
    v = ay * cy + by
    keep = (u >= 0) & (u < size) & (v >= 0) & (v < size) & (cz >= 0)
    idx = np.flatnonzero(keep)
    depth = cz[idx] + np.float32(0.0)  # fold -0.0 into +0.0
    pix = np.floor(v[idx]).astype(np.intp) * size + np.floor(u[idx]).astype(np.intp)
    keys = (depth.view(np.uint32).astype(np.uint64) << np.uint64(32)) | idx.astype(np.uint64)
    buf = np.full(size * size, EMPTY, dtype=np.uint64)
    np.minimum.at(buf, pix, keys)
    buf = buf.reshape(size, size)
    out = buf.copy()
    np.minimum(out[1:], buf[:-1], out=out[1:])
    np.minimum(out[:-1], buf[1:], out=out[:-1])
    np.minimum(out[:, 1:], buf[:, :-1], out=out[:, 1:])
    np.minimum(out[:, :-1], buf[:, 1:], out=out[:, :-1])
    return out


def render(cloud, cams, size):
    """Render all views; return float32 features of shape (V, 10, S, S)."""
    n_views = cams.shape[0]
    scale = np.abs(cloud[:, :3]).max() if len(cloud) else np.float32(0)
    scale = np.float32(scale if scale != 0 else 1)
    lin_v = np.linspace(-1, 1, n_views).astype(np.float32)
    lin_s = np.linspace(-1, 1, size).astype(np.float32)
    feats = np.zeros((n_views, 10, size, size), dtype=np.float32)
    for k in range(n_views):
        key = render_view(cloud, cams[k], size)
        valid = key != EMPTY
        win = (key[valid] & np.uint64(0xFFFFFFFF)).astype(np.intp)
        wdepth = (key[valid] >> np.uint64(32)).astype(np.uint32).view(np.float32)
        f = feats[k]
        f[0:3][:, valid] = (cloud[win, :3] / scale).T
        f[3:6][:, valid] = cloud[win, 3:6].T
        f[6] = -1
        if wdepth.size:
            f[6][valid] = wdepth - np.float32(wdepth.mean(dtype=np.float64))
        f[7] = lin_v[k]
        f[8] = lin_s[:, None]
        f[9] = lin_s[None, :]
    return feats


def fail(msg):
    print(f"numpy_render: {msg}", file=sys.stderr)
    sys.exit(2)


def load(path, width, what):
    if not os.path.isfile(path):
        fail(f"{what} file not found: {path}")
    data = np.fromfile(path, dtype="<f4")
    if data.size % width:
        fail(f"{what} file {path} has {data.size} floats, not a multiple of {width}")
    return data.astype(np.float32).reshape(-1, width)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cloud", required=True)
    ap.add_argument("--cameras", required=True)
    ap.add_argument("--size", type=int, required=True)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--out")
    args = ap.parse_args()
    if args.size <= 0:
        fail(f"--size must be positive, got {args.size}")
    if args.repeats <= 0 or args.warmup < 0:
        fail("--repeats must be >= 1 and --warmup >= 0")
    cloud = load(args.cloud, 6, "cloud")
    cams = load(args.cameras, 16, "cameras")
    for _ in range(args.warmup):
        render(cloud, cams, args.size)
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        feats = render(cloud, cams, args.size)
        times.append((time.perf_counter() - t0) * 1e3)
    if args.out:
        feats.astype("<f4").tofile(args.out)
    print(json.dumps({
        "ms_median": float(np.median(times)), "ms_min": float(min(times)),
        "repeats": args.repeats, "points": int(cloud.shape[0]),
        "views": int(cams.shape[0]), "size": args.size, "numpy": np.__version__,
    }))


if __name__ == "__main__":
    main()
