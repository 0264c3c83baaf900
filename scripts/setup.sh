#!/usr/bin/env bash
# From a fresh clone to results: installs what is missing, builds in Release and runs
# the main job on a mesh the project ships.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
echo "== shellspace energy data/plate.obj data/plate_rolled.obj"
build/shellspace energy data/plate.obj data/plate_rolled.obj
echo "== shellspace interpolate data/plate.obj data/plate_bent.obj --steps 4 --out build/out/plate_geodesic"
build/shellspace interpolate data/plate.obj data/plate_bent.obj --steps 4 --out build/out/plate_geodesic --quiet
