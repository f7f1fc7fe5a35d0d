#!/usr/bin/env bash
# The expert-under-noise table of docs/records/precision-15-tasks.md: `tvve eval --policy expert`
# on every task of `tvve sim tasks` with seeded Gaussian noise on each keyframe action, position
# std in {0,5,10,20} mm per axis x rotation std in {0,5,10,20} deg per rotation-vector
# component, plus two one-axis sweeps at finer steps (mm alone, deg alone). One JSON per cell.
#
# usage (from the project root, after `cargo build --release`):
#   nohup nice -n 10 bash docs/records/precision/run.sh > docs/records/precision/run.log 2>&1 &
# EPISODES (default 200), SEED (default 0), TVVE (default target/release/tvve) and OUT (default
# docs/records/precision) override.
set -euo pipefail
cd "$(dirname "$0")/../../.."
EPISODES=${EPISODES:-200}
SEED=${SEED:-0}
OUT=${OUT:-docs/records/precision}
# Run a private copy, so that a rebuild of target/release/tvve during the run changes nothing.
bin=$(mktemp)
trap 'rm -f "$bin"' EXIT
cp "${TVVE:-target/release/tvve}" "$bin"
chmod +x "$bin"
mkdir -p "$OUT/grid" "$OUT/sweep"
start=$(date +%s)

cell() { # dir mm deg
  local file="$OUT/$1/mm${2}_deg${3}.json"
  local t0=$(date +%s)
  "$bin" eval --policy expert --episodes "$EPISODES" --repeats 1 --seed "$SEED" \
    --noise-mm "$2" --noise-deg "$3" --json "$file" 2>&1 | grep "mean success"
  echo "  -> $file ($(( $(date +%s) - t0 )) s)"
}

for mm in 0 5 10 20; do
  for deg in 0 5 10 20; do
    cell grid "$mm" "$deg"
  done
done
for mm in 1 2 3 7 15; do cell sweep "$mm" 0; done
for deg in 1 2 3 7 15; do cell sweep 0 "$deg"; done

echo "episodes $EPISODES per task and cell, seed $SEED, wall $(( $(date +%s) - start )) s"
"$bin" --version 2>/dev/null || true
