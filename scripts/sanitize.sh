#!/usr/bin/env bash
# Builds everything with AddressSanitizer + UndefinedBehaviorSanitizer
# (-DSHELLSPACE_SANITIZE=ON, RelWithDebInfo) in build-asan/ and runs the whole test
# suite there; any sanitizer report fails the test that triggered it.
#
#   bash scripts/sanitize.sh [ctest arguments, e.g. -R Extrapolation]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/deps.sh
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSHELLSPACE_SANITIZE=ON \
  -DSHELLSPACE_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-asan -j2
# detect_leaks: Ceres/glog keep a few process-lifetime singletons; LeakSanitizer is
# on (the default) and any leak it reports fails the test.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_stack_use_after_return=1}"
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"  # see scripts/test.sh
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
ctest --test-dir build-asan -j2 --output-on-failure "$@"
