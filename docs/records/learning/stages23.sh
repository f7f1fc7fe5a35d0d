#!/usr/bin/env bash
# Learning rates of stage 2 (PPO on MVEP) and stage 3 (fine-tuning with MVEP's views), each
# started from the same stage-1 run (paired: same data, seeds and validation episodes).
# Stage 2 is judged by its reward (the loss gap between MVEP's sampled views and the fixed
# views, normalised; higher = MVEP's views help the frozen model more) over its last rounds,
# stage 3 by held-out validation.
# Usage: docs/records/learning/stages23.sh TVVE_BINARY DATA_DIR STAGE1_RUN OUT_DIR
set -euo pipefail
tvve=$1 data=$2 stage1=$3 out=$4
mkdir -p "$out"
for lr in 1e-4 4e-4 1.6e-3; do
  run="$out/s2-lr$lr"
  [ -f "$run/done" ] && continue
  rm -rf "$run"; cp -r "$stage1" "$run"
  "$tvve" train --config "$run/config.toml" --data "$data" --out "$run" --stage 2 --steps 24 \
    --batch 4 --lr "$lr" --seed 0 --checkpoint-every 100000 2> "$out/s2-lr$lr.log"
  touch "$run/done"
done
for lr in 1.5e-4 6e-4 2.4e-3; do
  run="$out/s3-lr$lr"
  [ -f "$run/done" ] && continue
  rm -rf "$run"; cp -r "$out/s2-lr4e-4" "$run"
  "$tvve" train --config "$run/config.toml" --data "$data" --out "$run" --stage 3 --steps 200 \
    --batch 4 --lr "$lr" --seed 0 --val-max 24 --val-every 50 --checkpoint-every 100000 \
    2> "$out/s3-lr$lr.log"
  touch "$run/done"
done
