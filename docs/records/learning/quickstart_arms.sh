#!/usr/bin/env bash
# The quickstart arms of docs/records/learning-runs.md ("Toward 60 %"), each a full `tvve quickstart`
# (demos, stages 1 -> 2 -> 3, closed loop learned vs fixed views), plus the stage-1-only
# augmentation A/B on the first arm's data. Arms 5-8 ran two at a time.
# Usage: docs/records/learning/quickstart_arms.sh TVVE_BINARY OUT_DIR
set -euo pipefail
tvve=$1 out=$2
mkdir -p "$out"; cd "$out"
old=reach_target,pick_and_lift,take_plug_out new=reach_target,turn_tap,toilet_seat_down
# 4: MVEP starting at the fixed views, the previous defaults otherwise (5 episodes per task).
"$tvve" quickstart --out qs4 --tasks $old --steps 1200 --episodes 5 2> qs4.log
# 5, 6: another seed; twice the demos.
"$tvve" quickstart --out qs-a2 --tasks $old --steps 1200 --seed 1 --episodes 10 2> qs-a2.log &
"$tvve" quickstart --out qs-b1 --tasks $old --steps 1200 --demos 50 --episodes 10 2> qs-b1.log
wait
# Stage 1 alone on arm 4's data, with and without augmentation, fixed views, 10 episodes.
for arm in base noaug; do
  flag=(); [ $arm = noaug ] && flag=(--no-augment)
  "$tvve" train --config quick --data qs4/data --out $arm --stage 1 --steps 1200 --seed 0 \
    "${flag[@]}" 2> $arm.log
  "$tvve" eval --run $arm --views fixed --episodes 10 --repeats 1 --json $arm/eval-fixed.json \
    2> $arm.eval.log
done
# 7, 8: the tasks whose instructions leave at most two objects to choose from.
"$tvve" quickstart --out qs-t1 --tasks $new --steps 1200 --episodes 10 2> qs-t1.log &
"$tvve" quickstart --out qs-t2 --tasks $new --steps 1500 --episodes 10 2> qs-t2.log
wait
# The defaults now (arm 8's settings, five validations per stage), alone on the machine.
/usr/bin/time -v "$tvve" quickstart --out qs-final 2> qs-final.log
