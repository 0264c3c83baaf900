#!/usr/bin/env bash
# Builds shellspace and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
# ctest runs nproc tests at once; OpenBLAS's own threads on top of that oversubscribe
# the cores, and its spin-waiting threads then slow CHOLMOD's factorizations by an
# order of magnitude (docs/solvers.md, "Threads").
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
ctest --test-dir build --output-on-failure -j"$(nproc)"
