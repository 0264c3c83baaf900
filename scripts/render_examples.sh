#!/usr/bin/env bash
# Regenerates the pictures the README shows (docs/images/) from a shipped example:
# the discrete geodesic from data/plate.obj to data/plate_bent.obj with K = 4 steps,
# rendered by `shellspace render` (strip coloured by local dissipation, per-step plot).
# Usage: bash scripts/render_examples.sh [BUILD_DIR]   (default build/; builds the tool)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j"$(nproc)" --target shellspace_cli
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$build/shellspace" interpolate data/plate.obj data/plate_bent.obj --steps 4 --quiet --out "$out/path"
mkdir -p docs/images
"$build/shellspace" render "$out/path" --no-html --width 1000 \
  --strip docs/images/interpolation_strip.png --plot docs/images/interpolation_dissipation.png
