#!/usr/bin/env bash
# The same-session, interleaved comparison behind docs/records/performance-log.md's "eleventh session"
# section (a measurement only: no code changed):
#   bash docs/records/performance/bench_2026-12-18_eleventh.sh OUT_DIR BIN_DIR [ROUNDS]
# BIN_DIR holds two release builds:
#   tvve-base    3e5458b (`cargo build --release --locked --bin tvve`), before issue 15;
#   tvve-final   7f2902d (`cargo test --workspace --release --all-features --locked`, as .ci/run).
# Each round runs 16 steps of stage-1 training for base, then final. The JSON files (with every
# step's time in `step_s_all`) land in OUT_DIR.
set -euo pipefail
out=$1 bins=$2 rounds=${3:-8}
mkdir -p "$out"
for round in $(seq 1 "$rounds"); do
  for arm in base final; do
    "$bins/tvve-$arm" bench train --steps 16 --json > "$out/bench_train_small_${arm}_$round.json" 2>/dev/null
  done
done
