#!/usr/bin/env bash
# Regenerates the paper's figures of the gallery (docs/paper.md): runs every scene of
# data/scenes/paper/ and renders it into docs/images/paper/ (small PNGs: 256-colour
# palettes). Figs. 3 and 4 are extended by geodesic extrapolation from their ends and
# drawn as one path. Fig. 1 needs the third-party faces of ../shared/data/faces and is
# skipped with a message where they are absent.
# Usage: bash scripts/paper_figures.sh [BUILD_DIR]   (default build/; builds the tool)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j"$(nproc)" --target shellspace_cli
tool="$build/shellspace"
scenes=data/scenes/paper
images=docs/images/paper
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
mkdir -p "$images"

# Palette PNGs keep the pictures small (flat shading, few colours).
shrink() {
  python3 - "$@" <<'PY'
import sys
from PIL import Image
for path in sys.argv[1:]:
    Image.open(path).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
PY
}

# render NAME FOLDER SCENE: strip and plot of FOLDER as $images/NAME_{strip,plot}.png.
render() {
  "$tool" render "$2" --scene "$3" --no-html --width 1000 --strip "$images/$1_strip.png" --plot "$images/$1_plot.png"
  shrink "$images/$1_strip.png" "$images/$1_plot.png"
}

# figure NAME: runs the scene NAME.json into $out/NAME and renders it.
figure() {
  echo "== $1"
  "$tool" run "$scenes/$1.json" --quiet --out "$out/$1"
  render "$1" "$out/$1" "$scenes/$1.json"
}

# path NAME FOLDER...: the shapes of the folders in order (a folder given as -FOLDER in
# reverse, without its first shape) as one path folder $out/NAME, with the material of
# the first folder's summary: render draws it as a plain path (per-step W).
path() {
  python3 - "$out" "$@" <<'PY'
import json, os, shutil, sys
out, name, folders = sys.argv[1], sys.argv[2], sys.argv[3:]
target = os.path.join(out, name)
os.makedirs(target)
shapes = []
for folder in folders:
    files = sorted(f for f in os.listdir(folder.lstrip("-")) if f.startswith("shape_"))
    paths = [os.path.join(folder.lstrip("-"), f) for f in files]
    shapes += paths[:0:-1] if folder.startswith("-") else paths[1:] if shapes else paths
material = json.load(open(os.path.join(folders[0].lstrip("-"), "summary.json")))["material"]
for k, shape in enumerate(shapes):
    shutil.copy(shape, os.path.join(target, "shape_%02d.obj" % k))
json.dump({"material": material, "files": ["shape_%02d.obj" % k for k in range(len(shapes))]},
          open(os.path.join(target, "summary.json"), "w"), indent=2)
PY
}

if [ -f ../shared/data/faces/neutral.ply ]; then
  figure fig01_faces_transport
else
  echo "== fig01_faces_transport: skipped (the third-party faces ../shared/data/faces are absent)"
fi

figure fig02_helix_twist

# Fig. 3: the geodesic (t in [0, 1]) and 3 extrapolation steps at each end.
echo "== fig03_interpolate"
"$tool" run "$scenes/fig03_interpolate.json" --quiet --out "$out/fig03"
"$tool" render "$out/fig03" --data-only > /dev/null
"$tool" extrapolate "$out/fig03/shape_05.obj" "$out/fig03/shape_06.obj" --thickness 1 --steps 2 --quiet \
  --out "$out/fig03_forward"
"$tool" extrapolate "$out/fig03/shape_01.obj" "$out/fig03/shape_00.obj" --thickness 1 --steps 2 --quiet \
  --out "$out/fig03_backward"
path fig03_path -"$out/fig03_backward" "$out/fig03" "$out/fig03_forward"
render fig03_interpolate "$out/fig03_path" "$scenes/fig03_interpolate.json"

# Fig. 4: the K = 4 geodesic, its statistics, and 2 extrapolation steps beyond it.
echo "== fig04_large_deformation"
"$tool" run "$scenes/fig04_large_deformation.json" --quiet --out "$out/fig04"
"$tool" render "$out/fig04" --data-only > /dev/null
python3 -c 'import json, sys; print("linear deviation:", json.dumps(json.load(open(sys.argv[1]))["linear_deviation"]))' \
  "$out/fig04/dissipation.json"
"$tool" extrapolate "$out/fig04/shape_03.obj" "$out/fig04/shape_04.obj" --bending-weight 1e-5 --steps 1 --quiet \
  --out "$out/fig04_forward"
path fig04_path "$out/fig04" "$out/fig04_forward"
render fig04_large_deformation "$out/fig04_path" "$scenes/fig04_large_deformation.json"

figure fig06_07_combine
figure fig08_mode5
figure fig09_mode2
figure fig09_mode4
figure fig10_triangle_thick
figure fig10_triangle_thin
figure fig11_holonomy
echo "wrote $(ls "$images" | wc -l) pictures to $images"
