#!/usr/bin/env bash
# Fuzzes the mesh readers (OBJ, PLY: ReadMesh + Topology::FromFaces) and the scene
# reader (scene JSON: ParseScene + CheckScene, fuzz/fuzz_scene_reader.cc) with
# libFuzzer under AddressSanitizer and UndefinedBehaviorSanitizer, each for a bounded
# time:
#
#   bash scripts/fuzz.sh [SECONDS_PER_READER=600] [JOBS=1] [READERS="obj ply scene"]
#
# Builds with clang in build-fuzz/ (clang and libclang-rt-14-dev from Debian), seeds
# each fuzzer with the shipped meshes or scenes and small hand-written files, keeps the
# corpus in build-fuzz/corpus/, and copies every crashing, leaking or timing-out input
# to tests/data/fuzz_regressions/ (commit them: test_mesh_io reads each mesh, and
# test_cli_policy checks each scene with `shellspace run --check`; both require a clean
# error or a valid input). Exit status 1 if any was found.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-600}"
jobs="${2:-1}"
readers="${3:-obj ply scene}"
source scripts/deps.sh
for p in clang libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    { echo "fuzz.sh: installing $p"; $( [ "$(id -u)" -ne 0 ] && echo sudo ) apt-get install -y -qq --no-install-recommends "$p"; }
done
cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSHELLSPACE_FUZZ=ON \
  -DSHELLSPACE_BUILD_TESTS=OFF -DSHELLSPACE_BUILD_APPS=OFF -DSHELLSPACE_BUILD_BENCHMARKS=OFF \
  -DSHELLSPACE_BUILD_EXAMPLES=OFF >/dev/null
targets=()
for format in $readers; do targets+=("fuzz_${format}_reader"); done
cmake --build build-fuzz -j2 --target "${targets[@]}"
found=0
for format in $readers; do
  extension="$format"
  [ "$format" = scene ] && extension=json
  corpus="build-fuzz/corpus/$format"
  artifacts="build-fuzz/artifacts/$format/"
  mkdir -p "$corpus" "$artifacts"
  # Seeds: small shipped meshes and tiny files in every variant the readers accept.
  if [ "$format" = scene ]; then
    # The shipped scenes (their shapes exist in the fuzzer's sandbox) and small variants.
    for f in data/scenes/*.json; do cp "$f" "$corpus/seed_$(basename "$f")"; done
    printf '{"task": "energy", "shapes": ["a.obj", "b.obj"]}' >"$corpus/seed_minimal.json"
    printf '{"task": "interpolate", "shapes": ["a.obj", "b.obj"], "fixed": {"indices": [0, 1], "boxes": [{"min": [0, 0, 0], "max": [1, 1, 1]}]}, "free": {"rings": [{"vertex": 3, "n": 2}]}, "output": {"dir": "out", "keep_unconverged": true}}' >"$corpus/seed_selections.json"
  elif [ "$format" = obj ]; then
    cp data/hexagon.obj "$corpus/seed_hexagon.obj"
    printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$corpus/seed_triangle.obj"
    printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1/1 2/2/2 3/3/3 4/4/4\nvt 0 0\nvn 0 0 1\n' >"$corpus/seed_quad.obj"
  else
    printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' >"$corpus/seed_ascii.ply"
    python3 - "$corpus/seed_binary.ply" <<'PY'
import struct, sys
header = (b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
          b"property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n")
body = struct.pack("<9d", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<B3i", 3, 0, 1, 2)
open(sys.argv[1], "wb").write(header + body)
PY
  fi
  echo "fuzz.sh: fuzzing the $format reader for ${seconds} s"
  set +e
  parallel=()
  [ "$jobs" -gt 1 ] && parallel=(-jobs="$jobs" -workers="$jobs")  # logs: build-fuzz/fuzz-N.log
  [ "$format" = scene ] && parallel+=(-dict=../fuzz/scene.dict)      # the keys and values of docs/scenes.md
  (cd build-fuzz && ./fuzz/fuzz_${format}_reader "../$corpus" -max_total_time="$seconds" -rss_limit_mb=2048 \
    -timeout=10 -max_len=65536 "${parallel[@]}" -artifact_prefix="../$artifacts" -print_final_stats=1 \
    2>&1 | tail -n 25)
  set -e
  for f in "$artifacts"*; do
    [ -e "$f" ] || continue
    found=1
    cp "$f" "tests/data/fuzz_regressions/${format}_$(basename "$f").$extension"
    echo "fuzz.sh: FOUND $(basename "$f") -> tests/data/fuzz_regressions/"
  done
done
exit $found
