#!/usr/bin/env python3
"""Summary of benches/simd/levels.sh: per arm the median over rounds of each figure, and the
per-round ratios against the `old` arm (mean, min and max over rounds).

    python3 benches/simd/summary.py OUT_DIR
"""
import glob
import json
import os
import statistics as st
import sys

ARMS = ["old", "new-avx2", "new-avx512", "new-bf16"]


def figures(bench, doc):
    """The figures of one JSON document, by name (times in ms or s, throughput in samples/s)."""
    if bench == "model":
        return {f"{name} step ms": c["ms_median"] for name, c in doc["configs"].items()}
    out = {"step s": doc["step_s_median"], "samples/s": doc["samples_per_s"]}
    if "profile" in doc:
        out["GEMM peak GFLOP/s"] = doc["profile"]["gemm_peak_gflops"]
    return out


def main():
    folder = sys.argv[1]
    rows = {}
    machine = None
    for path in sorted(glob.glob(os.path.join(folder, "*.json"))):
        bench, arm, round_ = os.path.basename(path)[: -len(".json")].rsplit("_", 2)
        with open(path) as f:
            doc = json.load(f)
        if machine is None and "machine" in doc:
            machine = {k: v for k, v in doc["machine"].items() if k != "simd_level"}
        round_ = int(round_)
        for fig, value in figures(bench, doc).items():
            rows.setdefault((bench, fig), {}).setdefault(arm, {})[round_] = value
    print(f"machine (the SIMD level is each arm's): {json.dumps(machine)}\n")
    print("| benchmark | figure | " + " | ".join(ARMS) + " | " + " | ".join(f"{a} / old" for a in ARMS[1:]) + " |")
    print("|---|---|" + "---|" * (2 * len(ARMS) - 1))
    for (bench, fig), arms in sorted(rows.items()):
        meds = [st.median(arms[a].values()) if a in arms else float("nan") for a in ARMS]
        ratios = []
        for a in ARMS[1:]:
            per_round = [arms[a][r] / arms["old"][r] for r in arms.get(a, {}) if r in arms.get("old", {})]
            ratios.append(
                f"{st.mean(per_round):.3f} ({min(per_round):.3f}-{max(per_round):.3f})" if per_round else "-"
            )
        cells = " | ".join("-" if m != m else f"{m:.4g}" for m in meds)
        print(f"| {bench} | {fig} | {cells} | {' | '.join(ratios)} |")


if __name__ == "__main__":
    main()
