#!/usr/bin/env bash
# Paired, interleaved comparison of `tvve bench train` between two builds (e.g. the commit
# before a change and after it), on one machine in one session:
#   bash benches/profile/ab_train.sh OLD_BINARY NEW_BINARY [rounds] [extra bench-train args]
# Each round runs OLD, NEW, and NEW with glibc's malloc defaults (TVVE_MALLOC=system), and prints
# the median and minimum step time, the peak resident memory and the CPU seconds (user + sys:
# other work on a shared machine disturbs them much less than wall time). Default: 3 rounds of 7
# steps, batch 8.
set -euo pipefail
old=$1 new=$2 rounds=${3:-3}
shift 3 || shift $#
args=("$@")
[ ${#args[@]} -eq 0 ] && args=(--steps 7 --batch 8)
json=$(mktemp) times=$(mktemp)
for round in $(seq "$rounds"); do
  for arm in old new new-system-malloc; do
    case $arm in
      old) bin=$old malloc=default ;;
      new) bin=$new malloc=default ;;
      new-system-malloc) bin=$new malloc=system ;;
    esac
    TVVE_MALLOC=$malloc /usr/bin/time -f "%U %S %M" -o "$times" "$bin" bench train --json "${args[@]}" \
      >"$json" 2>/dev/null
    python3 - "$round" "$arm" "$json" "$times" <<'PY'
import json, sys
round_, arm, doc, times = sys.argv[1], sys.argv[2], json.load(open(sys.argv[3])), open(sys.argv[4]).read().split()
steps = doc["step_s_all"][:-1] or doc["step_s_all"]  # the last step writes the final checkpoint
print(json.dumps({"round": int(round_), "arm": arm, "step_s_median": round(doc["step_s_median"], 3),
                  "step_s_min": round(min(steps), 3), "samples_per_s": round(doc["samples_per_s"], 3),
                  "cpu_s": round(float(times[0]) + float(times[1]), 2), "max_rss_mb": int(times[2]) // 1024}))
PY
  done
done
rm -f "$json" "$times"
