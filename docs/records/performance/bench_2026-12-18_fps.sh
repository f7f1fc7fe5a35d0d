#!/usr/bin/env bash
# The same-session, interleaved comparison behind docs/records/performance-log.md's "Blocked farthest point
# sampling, release builds without debug info" section:
#   bash docs/records/performance/bench_2026-12-18_fps.sh OUT_DIR BIN_DIR [ROUNDS]
# BIN_DIR holds three release builds (`cargo build --release --all-features` at each commit):
#   tvve-base     3e5458b, before issue 15's kernels;
#   tvve-before   72ee33c, the eighth change (d302bb2) without debug info: this session's start;
#   tvve-new      ae93125, blocked farthest point sampling.
# Each round runs stage-1 training (16 steps; base and new, whose training code is the eighth
# change's) and the `small` inference step (30 repeats; before and new), in alternation; then
# `paper` inference once per arm. The JSON files land in OUT_DIR.
set -euo pipefail
out=$1 bins=$2 rounds=${3:-4}
mkdir -p "$out"
train() { "$bins/tvve-$1" bench train --steps 16 --json > "$out/bench_train_small_$1_$2.json" 2>/dev/null; }
model() { "$bins/tvve-$1" bench model --configs "$2" --repeats "$3" --json > "$out/bench_model_$2_$1_$4.json" 2>/dev/null; }
for round in $(seq 1 "$rounds"); do
  train base "$round"
  model before small 30 "$round"
  train new "$round"
  model new small 30 "$round"
done
for arm in before new; do
  model "$arm" paper 3 1
done
