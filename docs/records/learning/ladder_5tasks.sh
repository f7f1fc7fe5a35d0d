#!/usr/bin/env bash
# Learning ladder, second rung: five tasks, default recipe, `quick` config, stage 1 only
# (fixed views), about an hour of training on 2 cores. Resumable: run it again after a cut-off
# and training continues from the last checkpoint (`tvve train --resume`).
# Usage: docs/records/learning/ladder_5tasks.sh TVVE_BINARY OUT_DIR [STEPS]
set -euo pipefail
tvve=$1 out=$2 steps=${3:-6000}
tasks="reach_target pick_and_lift take_plug_out turn_tap put_block_in_bin"
mkdir -p "$out"
if [ ! -f "$out/data.done" ]; then
  rm -rf "$out/data"
  for t in $tasks; do
    "$tvve" sim gen --task "$t" --episodes 25 --out "$out/data" --seed 0 2>> "$out/gen.log"
  done
  touch "$out/data.done"
fi
resume=()
[ -d "$out/run/checkpoints" ] && resume=(--resume)
start=$(date +%s)
"$tvve" train --config quick --data "$out/data" --out "$out/run" --stage 1 --steps "$steps" \
  --seed 0 --checkpoint-every 500 "${resume[@]}" 2>> "$out/train.log"
echo "stage-1 training (this invocation): $(( $(date +%s) - start )) s" | tee -a "$out/train_seconds.txt"
"$tvve" eval --run "$out/run" --views fixed --episodes 20 --repeats 1 \
  --json "$out/eval-fixed.json" 2> "$out/eval.log"
