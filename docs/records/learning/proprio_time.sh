#!/usr/bin/env bash
# The time step in the proprioception (issue 14 item 3), A/B on paired seeds: the same data,
# training seed, steps and evaluation seeds, with `proprio_time` off (ARP / TAVP, 3 dims) and
# on (PerAct / RVT-2, 4 dims). Stage 1 only, fixed views; closed loop on every task.
# Usage: docs/records/learning/proprio_time.sh TVVE_BINARY DATA_DIR OUT_DIR STEPS BASE_CONFIG.toml
set -euo pipefail
tvve=$1 data=$2 out=$3 steps=${4:-300} base=$5
mkdir -p "$out"
cp "$base" "$out/time-off.toml"
sed -e 's/^proprio_dim = 3/proprio_dim = 4/' -e 's/^proprio_time = false/proprio_time = true/' \
  "$base" > "$out/time-on.toml"
for arm in off on; do
  config="$out/time-$arm.toml"
  run="$out/time-$arm"
  if [ ! -f "$run/done" ]; then
    rm -rf "$run"
    "$tvve" train --config "$config" --data "$data" --out "$run" --stage 1 --steps "$steps" \
      --batch 4 --seed 0 --val-max 24 --checkpoint-every 100000 2> "$out/time-$arm.train.log"
    touch "$run/done"
  fi
  "$tvve" eval --run "$run" --views fixed --episodes 10 --repeats 1 \
    --json "$out/time-$arm.eval.json" 2> "$out/time-$arm.eval.log"
done
