#!/usr/bin/env bash
# The same-session, interleaved comparison behind docs/records/performance-log.md's "Attention without kept
# probabilities, batches in two parts" section:
#   bash docs/records/performance/bench_2026-12-18_micro.sh OUT_DIR BIN_DIR [ROUNDS [FIRST [train]]]
# (FIRST numbers the rounds from there; `train` runs only the training arms base and new.)
# BIN_DIR holds three release builds (`cargo build --release` at each commit):
#   tvve-base   3e5458b, before issue 15's kernels;
#   tvve-final  36f5c83, the previous session's main;
#   tvve-new    this session's build, run twice: with --micro-batches 1 (arm new1: the attention
#               change alone) and with the default 2 (arm new).
# Training runs 16 steps (median step time after the warm-up); the JSON files land in OUT_DIR.
set -euo pipefail
out=$1 bins=$2 rounds=${3:-3} first=${4:-1} only=${5:-}
train() { "$bins/tvve-$1" bench train --steps 16 --json "${@:3}" > "$out/bench_train_small_$2.json" 2>/dev/null; }
model() { "$bins/tvve-$1" bench model --configs "$2" --repeats "$3" --json > "$out/bench_model_$2_$4.json" 2>/dev/null; }
for round in $(seq "$first" $((first + rounds - 1))); do
  train base "base_$round"
  if [ "$only" = train ]; then
    train new "new_$round"
    continue
  fi
  train final "final_$round"
  train new "new1_$round" --micro-batches 1
  train new "new_$round"
  for arm in base final new; do
    model "$arm" small 30 "${arm}_$round"
  done
done
[ "$only" = train ] && exit 0
for arm in base final new; do
  model "$arm" paper 3 "$arm"
done
"$bins/tvve-new" bench train --steps 8 --profile --json > "$out/bench_train_small_new_profile.json" 2>/dev/null
