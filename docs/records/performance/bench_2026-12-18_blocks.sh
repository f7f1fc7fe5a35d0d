#!/usr/bin/env bash
# The same-session, interleaved comparison behind docs/records/performance-log.md's "Leaf scoring in the
# point search, larger linear blocks, steps on the pool" section:
#   bash docs/records/performance/bench_2026-12-18_blocks.sh OUT_DIR BIN_DIR [ROUNDS]
# BIN_DIR holds three release builds (`cargo build --release` at each commit):
#   tvve-base   3e5458b, before issue 15's kernels;
#   tvve-final  f2da95b, the previous session's main;
#   tvve-new    this session's build.
# Training runs 16 steps (median step time after the warm-up); the JSON files land in OUT_DIR.
set -euo pipefail
out=$1 bins=$2 rounds=${3:-3}
for round in $(seq 1 "$rounds"); do
  for arm in base final new; do
    "$bins/tvve-$arm" bench train --steps 16 --json > "$out/bench_train_small_${arm}_${round}.json" 2>/dev/null
    "$bins/tvve-$arm" bench model --configs small --repeats 30 --json > "$out/bench_model_small_${arm}_${round}.json" 2>/dev/null
  done
done
for arm in base final new; do
  "$bins/tvve-$arm" bench model --configs paper --repeats 3 --json > "$out/bench_model_paper_${arm}.json" 2>/dev/null
done
"$bins/tvve-new" bench train --steps 8 --profile --json > "$out/bench_train_small_new_profile.json" 2>/dev/null
