#!/usr/bin/env bash
# The interpolation benchmark on the faces of ../shared/data/faces (issue 3): K = 4 and
# 8, eta = 1/3 and 1e-3/3, the outer boundary loop fixed or not; Newton (default
# settings) and, for K = 4, Ceres' trust region. Writes docs/benchmarks/interpolation.csv.
# Each row is one process (its peak memory is the solve's). Timings are wall clock on
# whatever else the machine is doing: compare rows of one run.
set -euo pipefail
cd "$(dirname "$0")/.."
bench=build/bench/bench_interpolation
[ -x "$bench" ] || { echo "build first: cmake --build build"; exit 1; }
[ -d ../shared/data/faces ] || { echo "skipped: ../shared/data/faces absent"; exit 0; }
out=docs/benchmarks/interpolation.csv
mkdir -p docs/benchmarks
"$bench" --header > "$out.tmp"
for K in 4 8; do
  for eta in 0.3333333333333333 0.0003333333333333333; do
    for mask in 1 0; do
      "$bench" "$K" "$eta" "$mask" newton 2>/dev/null | tee -a "$out.tmp"
    done
  done
done
"$bench" 4 0.3333333333333333 1 newton cholesky 0 2>/dev/null | tee -a "$out.tmp"
"$bench" 4 0.3333333333333333 1 ceres 2>/dev/null | tee -a "$out.tmp"
mv "$out.tmp" "$out"
echo "wrote $out"
