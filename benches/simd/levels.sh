#!/usr/bin/env bash
# Interleaved comparison of SIMD levels on one machine in one session:
#   bash benches/simd/levels.sh OLD_BINARY NEW_BINARY OUT_DIR [rounds]
# OLD_BINARY is a build without AVX-512 anywhere (gemm without `x86-v4`, tvve's kernels at
# AVX2); NEW_BINARY runs at TVVE_SIMD=avx2 (gemm's AVX-512 kernels, tvve's at AVX2) and at
# TVVE_SIMD=avx512 (both AVX-512), and `bench model` also at avx512 with `--precision bf16`
# (new-bf16: the linear layers in bf16). Each round runs every arm of every benchmark once,
# arms in a rotated order, and writes OUT_DIR/{bench}_{arm}_{round}.json: `bench model`
# (small, paper), `bench train --profile` for small (batch 8) and quick (batch 4). Summarise with
#   python3 benches/simd/summary.py OUT_DIR
set -euo pipefail
old=$1 new=$2 out=$3 rounds=${4:-3}
mkdir -p "$out"
arms=(old new-avx2 new-avx512)
for round in $(seq "$rounds"); do
  # Rotate the order each round, so that no arm always runs first or last.
  shift_by=$(((round - 1) % ${#arms[@]}))
  order=("${arms[@]:$shift_by}" "${arms[@]:0:$shift_by}")
  for bench in model train_small train_quick; do
    bench_arms=("${order[@]}")
    [ "$bench" = model ] && bench_arms+=(new-bf16)
    for arm in "${bench_arms[@]}"; do
      precision=f32
      case $arm in
        old) bin=$old level=auto ;;
        new-avx2) bin=$new level=avx2 ;;
        new-avx512) bin=$new level=avx512 ;;
        new-bf16) bin=$new level=avx512 precision=bf16 ;;
      esac
      case $bench in
        model) args=(bench model --json --repeats 10) ;;
        train_small) args=(bench train --json --profile --config small --batch 8 --steps 6) ;;
        train_quick) args=(bench train --json --profile --config quick --batch 4 --steps 6) ;;
      esac
      echo "round $round: $bench $arm" >&2
      [ "$precision" = bf16 ] && args+=(--precision bf16)
      TVVE_SIMD=$level "$bin" "${args[@]}" >"$out/${bench}_${arm}_${round}.json" 2>/dev/null
    done
  done
done
