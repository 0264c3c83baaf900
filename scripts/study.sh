#!/usr/bin/env bash
# The speed-accuracy study: builds bench/study, runs every configuration as
# its own process (so each row's peak memory is its solve's), and writes
# docs/study/study.csv, docs/study/study.md and docs/study/*.png
# (scripts/study_plots.py, Debian's /usr/bin/python3 with python3-matplotlib).
#
#   scripts/study.sh [--quick] [--build DIR]
#
# --quick: minutes (plate up to 6561 vertices, faces K = 8 headline rows only);
# without it the full study (plate up to 103041 vertices, faces K = 2 .. 32 and the
# solver knobs on the faces): under an hour on 2 cores. The faces rows need
# ../shared/data/faces and are skipped with a message when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
quick=0
build=build
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --build) build="$2"; shift ;;
    *) echo "usage: scripts/study.sh [--quick] [--build DIR]"; exit 2 ;;
  esac
  shift
done
[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$build" -j2 --target study
study="$build/bench/study"
export OPENBLAS_NUM_THREADS=1
out=docs/study
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
csv="$work/study.csv"
"$study" --header > "$csv"
log="$work/study.log"

# run KNOB VALUE ARGS...: one row (stderr to the log).
run() {
  local knob="$1" value="$2"
  shift 2
  echo "study: $knob = $value: $*" >&2
  "$study" --knob "$knob" --value "$value" "$@" 2>> "$log" | tee -a "$csv"
}

faces=1
[ -f ../shared/data/faces/neutral.ply ] || { faces=0; echo "study: skipped the faces rows: ../shared/data/faces absent"; }

if [ $quick = 1 ]; then max_level=2; knob_level=0; Kmax=32; else max_level=4; knob_level=1; Kmax=32; fi

# 1. Time resolution K (plate, 441 vertices) against K = Kmax at the reference accuracy.
run K-reference $Kmax --scene plate --K $Kmax --accuracy reference --save-reference "$work/plate_K.ref" > /dev/null
for K in 2 4 8 16 32; do
  run K "$K" --scene plate --K "$K" --reference "$work/plate_K.ref" --repeats 3
done

# 2. Mesh resolution and scaling (plate subdivided, K = 2) against the finest level.
run level-reference $max_level --scene plate --level $max_level --K 2 --accuracy reference \
    --save-reference "$work/plate_level.ref" > /dev/null
for level in $(seq 0 $max_level); do
  repeats=3; [ $level -ge 3 ] && repeats=1
  run level "$level" --scene plate --level "$level" --K 2 --reference "$work/plate_level.ref" --repeats $repeats
done
# Scaling in K at a fixed mesh (the time-vs-K rows above are on 441 vertices).

# 3. Solver knobs (plate level knob_level, K = 4) against its reference.
common=(--scene plate --level $knob_level --K 4 --reference "$work/plate_knobs.ref")
run reference reference --scene plate --level $knob_level --K 4 --accuracy reference \
    --save-reference "$work/plate_knobs.ref" > /dev/null
for a in preview default reference; do run accuracy $a "${common[@]}" --accuracy $a --repeats 3; done
for t in 1e-2 1e-4 1e-6 1e-8 1e-10 1e-12; do run tolerance $t "${common[@]}" --tolerance $t --repeats 3; done
run linear-solver pcg "${common[@]}" --linear pcg --repeats 3
run linear-solver cholesky "${common[@]}" --linear cholesky --repeats 3
for o in auto amd metis nesdis; do run ordering $o "${common[@]}" --linear cholesky --ordering $o --repeats 3; done
for n in 1 2; do run threads $n "${common[@]}" --threads $n --repeats 3; done
run hessian hand "${common[@]}" --hessian hand --repeats 3
# (a whole autodiff solve takes ~50x the hand-derived one: full study only)
[ $quick = 1 ] || run hessian autodiff "${common[@]}" --hessian autodiff
run solver newton "${common[@]}" --solver newton
ceres_iterations=50; [ $quick = 1 ] && ceres_iterations=25
run solver ceres-lm-suitesparse "${common[@]}" --solver ceres --max-iterations $ceres_iterations
run solver ceres-dogleg-suitesparse "${common[@]}" --solver ceres --ceres-strategy dogleg --max-iterations $ceres_iterations
run solver ceres-lm-eigen "${common[@]}" --solver ceres --ceres-linear eigen --max-iterations $ceres_iterations
run solver ceres-lm-cgnr "${common[@]}" --solver ceres --ceres-linear cgnr --max-iterations $ceres_iterations
# Initialization and continuation: iterations and time to the same tolerance.
for c in 1 0; do run coarse-to-fine $c "${common[@]}" --K 8 --coarse-to-fine $c --reference none; done
run init linear "${common[@]}" --coarse-to-fine 0 --init linear
run init paper "${common[@]}" --coarse-to-fine 0 --init paper
for c in -1 0 1 2; do run continuation $c "${common[@]}" --continuation $c; done
# Derivatives: one evaluation of W's gradient and all Hessian blocks.
for h in hand autodiff; do run derivatives $h --scene plate --level $knob_level --mode jacobian --hessian $h --repeats 3; done

# 4. The faces, neutral -> smile.
if [ $faces = 1 ]; then
  run faces-reference 8 --scene faces --K 8 --accuracy reference --save-reference "$work/faces8.ref" > /dev/null
  for a in preview default; do run faces-accuracy $a --scene faces --K 8 --accuracy $a --reference "$work/faces8.ref"; done
  run faces-accuracy reference --scene faces --K 8 --accuracy reference --reference "$work/faces8.ref"
  run faces-extrapolation-reference reference --scene faces --K 8 --mode extrapolate --accuracy reference \
      --save-reference "$work/faces_step.ref" > /dev/null
  for a in preview default reference; do
    run faces-extrapolation $a --scene faces --K 8 --mode extrapolate --accuracy $a --reference "$work/faces_step.ref" --repeats 3
  done
  run faces-extrapolation lu --scene faces --K 8 --mode extrapolate --extrapolation-solver lu \
      --reference "$work/faces_step.ref" --repeats 3
  for h in hand autodiff; do run faces-derivatives $h --scene faces --mode jacobian --hessian $h --repeats 3; done
  if [ $quick = 0 ]; then
    run faces-K-reference 32 --scene faces --K 32 --accuracy reference --save-reference "$work/faces_K.ref" > /dev/null
    for K in 2 4 8 16 32; do run faces-K "$K" --scene faces --K "$K" --reference "$work/faces_K.ref"; done
    fk=(--scene faces --K 4 --reference "$work/faces4.ref")
    run faces-knobs-reference 4 --scene faces --K 4 --accuracy reference --save-reference "$work/faces4.ref" > /dev/null
    run faces-knobs newton-pcg "${fk[@]}"
    run faces-knobs newton-cholesky "${fk[@]}" --linear cholesky --coarse-to-fine 0
    run faces-knobs no-coarse-to-fine "${fk[@]}" --coarse-to-fine 0
    run faces-knobs threads-1 "${fk[@]}" --threads 1
    # (autodiff Hessians in a faces solve: ~10x the derivative time, see the faces-derivatives rows)
    run faces-knobs tolerance-1e-6 "${fk[@]}" --tolerance 1e-6
    run faces-knobs tolerance-1e-8 "${fk[@]}" --tolerance 1e-8
    run faces-knobs ceres-lm "${fk[@]}" --solver ceres --max-iterations 30
  fi
fi

cp "$csv" "$out/study.csv"
cp "$log" "$out/study.log"
/usr/bin/python3 scripts/study_plots.py "$out/study.csv" "$out" $([ $quick = 1 ] && echo --quick)
echo "wrote $out/study.csv, $out/study.md and the plots in $out"
