#!/usr/bin/env bash
# The same-session, interleaved comparison behind docs/records/performance-log.md's "Row-blocked linear
# layers, the inference softmax and fused convolutions" section:
#   bash docs/records/performance/bench_2026-12-17_conv.sh OUT_DIR BIN_DIR
# BIN_DIR holds three release builds (`cargo build --release` at each commit):
#   tvve-base  3e5458b, before issue 15's kernels;
#   tvve-old   c4bb594, the previous session's main;
#   tvve-new   5dfbb07, row-blocked linear layers, the inference softmax, fused convolutions.
# The JSON files land in OUT_DIR (here renamed with the date and `conv_`).
set -euo pipefail
out=$1 bins=$2
for round in 1 2; do
  for arm in base old new; do
    "$bins/tvve-$arm" bench train --steps 5 --json > "$out/bench_train_small_${arm}_${round}.json" 2>/dev/null
    "$bins/tvve-$arm" bench model --configs small --repeats 20 --json > "$out/bench_model_small_${arm}_${round}.json" 2>/dev/null
  done
done
for arm in base old new; do
  "$bins/tvve-$arm" bench model --configs paper --repeats 3 --json > "$out/bench_model_paper_${arm}.json" 2>/dev/null
done
"$bins/tvve-new" bench train --steps 5 --profile --json > "$out/bench_train_small_new_profile.json" 2>/dev/null
