#!/usr/bin/env python3
"""Per-round throughput ratios of two arms of an interleaved `tvve bench train --json` run.

    python3 benches/profile/ratio_rounds.py DIR [BASE_ARM] [NEW_ARM]

Reads DIR/bench_train_small_{ARM}_{ROUND}.json (as docs/records/performance/bench_*.sh write
them) and prints, per round and summarised, two estimates of samples/s per arm: the JSON's own
`samples_per_s` (the median step after the first) and the fastest step after the first. On a
shared machine a neighbour only ever adds time, so the fastest step is the less disturbed
one; both are printed because neither is the "right" one on a noisy day.
"""
import glob
import json
import statistics as st
import sys


def arm(path):
    with open(path) as f:
        doc = json.load(f)
    steps = doc["step_s_all"][1:]
    return doc["samples_per_s"], doc["batch"] / min(steps)


def main():
    folder = sys.argv[1]
    base = sys.argv[2] if len(sys.argv) > 2 else "base"
    new = sys.argv[3] if len(sys.argv) > 3 else "final"
    rounds = len(glob.glob(f"{folder}/bench_train_small_{new}_*.json"))
    rows = []
    for r in range(1, rounds + 1):
        (bm, bf), (nm, nf) = (arm(f"{folder}/bench_train_small_{a}_{r}.json") for a in (base, new))
        rows.append((bm, nm, nm / bm, bf, nf, nf / bf))
        print(f"round {r}: median step {base} {bm:.2f} {new} {nm:.2f} ratio {nm / bm:.3f} | "
              f"fastest step {base} {bf:.2f} {new} {nf:.2f} ratio {nf / bf:.3f}")
    column = lambda i: [row[i] for row in rows]
    sd = lambda v: st.stdev(v) if len(v) > 1 else 0.0
    for i, name in ((2, "median-step ratio"), (5, "fastest-step ratio")):
        v = column(i)
        print(f"{name}: mean {st.mean(v):.3f} sd {sd(v):.3f} median {st.median(v):.3f} "
              f"range {min(v):.3f}-{max(v):.3f}")
    for i, name in ((0, base), (1, new)):
        v = column(i)
        print(f"{name}: {st.mean(v):.2f} +- {sd(v):.2f} samples/s (median step)")


if __name__ == "__main__":
    main()
