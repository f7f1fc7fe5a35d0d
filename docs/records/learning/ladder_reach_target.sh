#!/usr/bin/env bash
# Learning ladder, first rung: reach_target alone, default recipe, `quick` config.
# Usage: docs/records/learning/ladder_reach_target.sh TVVE_BINARY OUT_DIR
set -euo pipefail
tvve=$1 out=$2
rm -rf "$out"; mkdir -p "$out"
"$tvve" sim gen --task reach_target --episodes 25 --out "$out/data" --seed 0 2> "$out/gen.log"
start=$(date +%s)
"$tvve" train --config quick --data "$out/data" --out "$out/run" --stage 1 --steps 800 \
  --seed 0 2> "$out/train.log"
echo "stage-1 training: $(( $(date +%s) - start )) s" | tee "$out/train_seconds.txt"
"$tvve" eval --run "$out/run" --views fixed --episodes 20 --repeats 1 \
  --json "$out/eval-fixed.json" 2> "$out/eval.log"
