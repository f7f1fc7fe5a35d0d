#!/usr/bin/env bash
# The same-session, interleaved comparison behind docs/records/performance-log.md's "tenth change" section:
#   bash docs/records/performance/bench_2026-12-18_tenth.sh OUT_DIR BIN_DIR [ROUNDS]
# BIN_DIR holds three release builds (`cargo build --release --all-features` at each commit):
#   tvve-base    3e5458b, before issue 15's kernels;
#   tvve-new     ae93125, the ninth change (this session's start for training: 39402dc only
#                changed farthest point sampling's portable path);
#   tvve-final   this change.
# Each round runs stage-1 training (16 steps) for the three arms in turn, then the `small`
# inference step (30 repeats) for new and final; `paper` inference once per arm at the end.
# The JSON files land in OUT_DIR.
set -euo pipefail
out=$1 bins=$2 rounds=${3:-6}
mkdir -p "$out"
train() { "$bins/tvve-$1" bench train --steps 16 --json > "$out/bench_train_small_$1_$2.json" 2>/dev/null; }
model() { "$bins/tvve-$1" bench model --configs "$2" --repeats "$3" --json > "$out/bench_model_$2_$1_$4.json" 2>/dev/null; }
for round in $(seq 1 "$rounds"); do
  train base "$round"
  train new "$round"
  train final "$round"
  model new small 30 "$round"
  model final small 30 "$round"
done
for arm in new final; do
  model "$arm" paper 3 1
done
