#!/usr/bin/env bash
# Regenerates the paper's figures of the gallery (docs/paper.md): runs every scene of
# data/scenes/paper/ and renders it into docs/images/paper/ (small PNGs: 128-colour
# palettes). Figs. 3 and 4 are extended by geodesic extrapolation from their ends and
# drawn as one path. The output folders stay in BUILD_DIR/paper/. Fig. 1 needs the third-party faces of ../shared/data/faces and is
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
python=${SHELLSPACE_PYTHON:-/usr/bin/python3}  # the renderer's Python (python3-pil)
out="$build/paper"  # the output folders, kept for a look at the numbers
rm -rf "$out"
mkdir -p "$out"
mkdir -p "$images"

# Palette PNGs keep the pictures small (flat shading, few colours).
shrink() {
  "$python" - "$@" <<'PY'
import sys
from PIL import Image
for path in sys.argv[1:]:
    Image.open(path).convert("RGB").quantize(colors=128, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
PY
}

# render NAME FOLDER SCENE [WIDTH]: strip and plot of FOLDER as $images/NAME_{strip,plot}.png.
render() {
  "$tool" render "$2" --scene "$3" --no-html --width "${4:-1000}" --strip "$images/$1_strip.png" \
    --plot "$images/$1_plot.png"
  shrink "$images/$1_strip.png" "$images/$1_plot.png"
}

# figure NAME [WIDTH]: runs the scene NAME.json into $out/NAME and renders it.
figure() {
  echo "== $1"
  "$tool" run "$scenes/$1.json" --quiet --out "$out/$1"
  render "$1" "$out/$1" "$scenes/$1.json" "${2:-1000}"
}

# path NAME FOLDER...: one path folder $out/NAME of a path and its extrapolations, with
# the material of the path's summary; render draws it as a plain path (per-step W).
# The path is the first folder without "-"; an extrapolation's first two shapes are
# two of the path's, dropped: a folder after the path continues it, a folder given as
# -FOLDER (before the path) is an extrapolation backwards, taken in reverse.
path() {
  "$python" - "$out" "$@" <<'PY'
import json, os, shutil, sys
out, name, folders = sys.argv[1], sys.argv[2], sys.argv[3:]
target = os.path.join(out, name)
os.makedirs(target)
shapes = []
path = None
for folder in folders:
    backwards = folder.startswith("-")
    folder = folder.lstrip("-")
    paths = [os.path.join(folder, f) for f in sorted(os.listdir(folder)) if f.startswith("shape_")]
    if backwards:
        shapes += paths[:1:-1]
    elif path is None:
        path = folder
        shapes += paths
    else:
        shapes += paths[2:]
material = json.load(open(os.path.join(path, "summary.json")))["material"]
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

# aligned FROM ONTO OUT: the mesh FROM rigidly aligned onto ONTO (Kabsch), written to OUT.
# A geodesic's inner shapes sit in an arbitrary rigid placement (their gauge), which an
# extrapolation's predictor s_k + (s_k - s_{k-1}) would continue as a rotation; W, and so
# the step's equation, does not depend on it.
aligned() {
  "$python" - "$build/python" "$@" <<'PY'
import sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import shellspace
moving, faces = shellspace.read_mesh(sys.argv[2])
target, _ = shellspace.read_mesh(sys.argv[3])
mc, tc = moving.mean(axis=0), target.mean(axis=0)
u, _, vt = np.linalg.svd((moving - mc).T @ (target - tc))
rotation = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt
shellspace.write_mesh(sys.argv[4], (moving - mc) @ rotation + tc, faces)
PY
}

# Fig. 3: the geodesic (t in [0, 1]) and 2 extrapolation steps at each end, from the end
# shape and its neighbour aligned onto it (the steps are large: the quasi-Newton's chord
# iteration stalls and Newton-Krylov finishes them).
echo "== fig03_interpolate"
"$tool" run "$scenes/fig03_interpolate.json" --quiet --out "$out/fig03"
"$tool" render "$out/fig03" --data-only > /dev/null
aligned "$out/fig03/shape_05.obj" "$out/fig03/shape_06.obj" "$out/fig03_s5_aligned.obj"
aligned "$out/fig03/shape_01.obj" "$out/fig03/shape_00.obj" "$out/fig03_s1_aligned.obj"
"$tool" extrapolate "$out/fig03_s5_aligned.obj" "$out/fig03/shape_06.obj" --thickness 1 --steps 2 --quiet \
  --out "$out/fig03_forward"
"$tool" extrapolate "$out/fig03_s1_aligned.obj" "$out/fig03/shape_00.obj" --thickness 1 --steps 2 --quiet \
  --out "$out/fig03_backward"
path fig03_path -"$out/fig03_backward" "$out/fig03" "$out/fig03_forward"
render fig03_interpolate "$out/fig03_path" "$scenes/fig03_interpolate.json"
steps() {
  "$python" -c 'import json, sys; print("W per step:", " ".join("%.6g" % s["total"] for s in json.load(open(sys.argv[1]))["steps"]))' \
    "$1/dissipation.json"
}
steps "$out/fig03_path"

# Fig. 4: the K = 4 geodesic, its statistics, and 2 extrapolation steps beyond it.
echo "== fig04_large_deformation"
"$tool" run "$scenes/fig04_large_deformation.json" --quiet --out "$out/fig04"
"$tool" render "$out/fig04" --data-only > /dev/null
"$python" -c 'import json, sys; print("linear deviation:", json.dumps(json.load(open(sys.argv[1]))["linear_deviation"]))' \
  "$out/fig04/dissipation.json"
"$tool" extrapolate "$out/fig04/shape_03.obj" "$out/fig04/shape_04.obj" --bending-weight 1e-5 --steps 2 --quiet \
  --out "$out/fig04_forward"
path fig04_path "$out/fig04" "$out/fig04_forward"
render fig04_large_deformation "$out/fig04_path" "$scenes/fig04_large_deformation.json"
steps "$out/fig04_path"

figure fig06_07_combine 800
figure fig08_mode5
figure fig09_mode2
figure fig09_mode4
figure fig10_triangle_thick 800
figure fig10_triangle_thin 800
figure fig11_holonomy
echo "wrote $(ls "$images" | wc -l) pictures to $images"
