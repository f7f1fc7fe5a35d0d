#!/usr/bin/env bash
# Stage-1 learning-rate x batch sweep at a fixed wall time (about 6 minutes of training each on a
# 2-core machine: 225 steps of batch 4 = 52 steps of batch 16 at the measured 1.6 s / 7.0 s per
# step), judged by held-out validation (the last 10 % of each task's episodes).
# Usage: docs/records/learning/sweep.sh TVVE_BINARY DATA_DIR OUT_DIR
# DATA_DIR: tvve sim gen --task {reach_target,push_buttons,close_drawer} --episodes 25 --seed 0
set -euo pipefail
tvve=$1 data=$2 out=$3
mkdir -p "$out"
for lr in 6e-4 2.4e-3 6e-3; do
  for batch in 4 16; do
    steps=$(( batch == 4 ? 225 : 52 ))
    run="$out/lr$lr-b$batch"
    [ -f "$run/done" ] && continue
    rm -rf "$run"
    start=$(date +%s)
    "$tvve" train --config small --data "$data" --out "$run" --stage 1 --steps "$steps" \
      --batch "$batch" --lr "$lr" --seed 0 --val-max 24 --val-every $(( steps / 3 )) \
      --checkpoint-every 100000 2> "$out/lr$lr-b$batch.log"
    echo $(( $(date +%s) - start )) > "$run/done"
  done
done
