#!/usr/bin/env bash
# bf16 against f32 in closed loop: the same trained run on the same evaluation episodes (same
# seed, tasks, episodes and views), once per precision:
#   bash benches/simd/bf16_closed_loop.sh TVVE_BINARY RUN_DIR OUT_DIR [episodes]
# writes OUT_DIR/eval_{f32,bf16}.json and prints success and first-action error per task.
set -euo pipefail
bin=$1 run=$2 out=$3 episodes=${4:-25}
mkdir -p "$out"
for precision in f32 bf16; do
  "$bin" eval --run "$run" --episodes "$episodes" --repeats 1 --views learned,fixed --seed 0 \
    --precision "$precision" --json "$out/eval_$precision.json" 2>"$out/eval_$precision.log"
done
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
docs = {p: json.load(open(f"{out}/eval_{p}.json")) for p in ("f32", "bf16")}
def entries(doc):
    # "compare" holds every entry (run x views) with its report.
    return [c["report"] for c in doc["compare"]]
print("| views | task | f32 success % | bf16 success % | f32 first action mm / deg | bf16 first action mm / deg |")
print("|---|---|---:|---:|---:|---:|")
for a, b in zip(entries(docs["f32"]), entries(docs["bf16"])):
    for task in a["tasks"]:
        ta, tb = a["tasks"][task], b["tasks"][task]
        fa, fb = ta["first_action"], tb["first_action"]
        print(f"| {a['views']} | {task} | {ta['success_mean']:.1f} | {tb['success_mean']:.1f} | "
              f"{fa['position_mm_median']:.1f} / {fa['rotation_deg_median']:.1f} | "
              f"{fb['position_mm_median']:.1f} / {fb['rotation_deg_median']:.1f} |")
    print(f"| {a['views']} | **mean** | {a['mean']:.1f} | {b['mean']:.1f} | | |")
    la, lb = a["latency_ms"], b["latency_ms"]
    print(f"| {a['views']} | step latency ms (mean; MVT-1, MVT-2 + head) | {la['total']:.1f} "
          f"({la['mvt1']:.1f}, {la['mvt2_head']:.1f}) | {lb['total']:.1f} ({lb['mvt1']:.1f}, "
          f"{lb['mvt2_head']:.1f}) | | |")
PY
