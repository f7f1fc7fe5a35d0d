#!/usr/bin/env bash
# Where a training step's CPU time goes, by op class: `tvve bench train --profile` under
# `perf record` (the cpu-clock software event, so it works where hardware counters are not
# exposed), then benches/profile/op_classes.py groups the self time of each symbol.
#   bash benches/profile/train_ops.sh [tvve binary] [extra bench-train args...]
# Needs perf (Debian: linux-perf) and a release build (`cargo build --release`).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-target/release/tvve}
shift || true
data=$(mktemp /tmp/tvve-train-perf.XXXXXX)
perf record -q -e cpu-clock -F 499 -o "$data" -- "$bin" bench train --profile "$@"
perf report -i "$data" --stdio --no-children --sort symbol 2>/dev/null | python3 "$here/op_classes.py"
rm -f "$data"
