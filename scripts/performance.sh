#!/usr/bin/env bash
# Regenerates docs/performance.md: builds the CLI and the benchmarks, runs every row as
# its own process (so that its peak memory is its own), and writes one table with the
# command, the result, the computation's time, the process's wall time and its peak
# resident memory (/usr/bin/time -v where installed, Debian package `time`). The rows
# on the faces of ../shared/data/faces run only where that folder exists.
#
#   scripts/performance.sh [--build DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=build
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$2"; shift ;;
    *) echo "usage: scripts/performance.sh [--build DIR]"; exit 2 ;;
  esac
  shift
done
[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$build" -j2 --target shellspace_cli bench_energy bench_interpolation bench_extrapolation \
      bench_transport bench_scene bench_mean bench_collections bench_read_memory bench_spline bench_hierarchy \
      bench_multires
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rows="$work/rows"
: > "$rows"
faces=0
[ -f ../shared/data/faces/neutral.ply ] && faces=1
cores=$(nproc)
load=$(cut -d' ' -f1 /proc/loadavg)

# row ID WHAT COMMAND...: runs COMMAND (as written, from the clone) and records its
# output, exit code, wall time and peak memory for the table.
row() {
  local id="$1" what="$2"
  shift 2
  echo "performance: $*" >&2
  local status=0
  if [ -x /usr/bin/time ]; then
    /usr/bin/time -v -o "$work/$id.time" "$@" > "$work/$id.out" 2> "$work/$id.err" || status=$?
  else
    "$@" > "$work/$id.out" 2> "$work/$id.err" || status=$?
  fi
  printf '%s\t%s\t%s\t%s\n' "$id" "$what" "$status" "${*/#$build\//build/}" >> "$rows"
}

cli="$build/shellspace"
# The CLI on the shipped meshes (data/), each subcommand's built-in example or a shipped scene.
row energy "elastic energy, plate -> rolled plate (441 vertices)" \
    "$cli" energy data/plate.obj data/plate_rolled.obj --json
row interpolate "geodesic, plate -> bent plate, K = 4" \
    "$cli" interpolate data/plate.obj data/plate_bent.obj --steps 4 --json
row scene "geodesic, hexagon, only its centre free (scene), K = 2" \
    "$cli" run data/scenes/interpolate_hexagon_local.json --json
row extrapolate "9 extrapolation steps, hexagon (331 vertices)" "$cli" extrapolate --json
row transport "transport of a bump along plate -> bent plate, 4 rungs" "$cli" transport --json
row combine "combining two variations of the plate, methods A, B, C" "$cli" combine --json
row holonomy "holonomy around a geodesic triangle of plates" "$cli" holonomy --json
row triangle "geodesic triangle of plates and its barycenter" "$cli" triangle --json
row modes "6 eigenmodes of the metric, hexagon with bump, and a shot" "$cli" modes --json
# Collections: the shipped plate collection (data/collection, 10 plates of 289 vertices).
row mean "elastic average of the plate collection" "$cli" mean --list data/collection/shapes.txt --json
row geodesic_mean "geodesic mean of the plate collection, K = 2" \
    "$cli" mean --list data/collection/shapes.txt --geodesic --steps 2 --json
# The geodesic mean shared by two MPI ranks of one thread each (docs/collections.md), where
# the tool has MPI: the same result as the row above (one process, its default threads).
if command -v mpirun > /dev/null && ldd "$cli" | grep -q libmpi; then
  row geodesic_mean_mpi2 "geodesic mean of the plate collection, K = 2, mpirun -np 2, one thread per rank" \
      mpirun --allow-run-as-root --oversubscribe -np 2 "$cli" mean --list data/collection/shapes.txt --geodesic \
      --steps 2 --threads 1 --json
fi
row pga "PGA of the plate collection at its geodesic mean, K = 2 (one principal geodesic)" \
    "$cli" pga --list data/collection/shapes.txt --steps 2 --modes 1 --json
row distances "distance matrix of the plate collection, K = 2 (45 pairs)" \
    "$cli" distances --list data/collection/shapes.txt --steps 2 --json

# A large extrapolation step (bench_extrapolation): 3 steps from the shipped cylinder
# subdivided once (2112 vertices), s_1 = s_0 + 0.3 (twisted - s_0), eta = 1e-3.
shot_row() {
  row "shot_$1" "$2" "$build/bench/bench_extrapolation" "--benchmark_filter=^BM_ShootLargeStep/$1/30/" \
      --benchmark_format=json
}
shot_row quasi_newton "3 extrapolation steps with a large first step, cylinder subdivided (2112 vertices), quasi-Newton (default)"
shot_row lu "the same, Newton with LU"
# Multiresolution shots (ExtrapolationOptions::levels): single level and two levels
# alternating, the cylinder's exact coarse level (544 vertices) below it.
# levels_row ID WHAT FILTER (a benchmark name without BM_, up to its arguments)
levels_row() {
  row "shot_$1" "$2" "$build/bench/bench_extrapolation" "--benchmark_filter=^BM_$3/" --benchmark_format=json
}
levels_row levels30_single "the cylinder shot, s_1 = 0.3 twist, single level" ShootLargeStep/quasi_newton_levels/30/1
levels_row levels30 "the same, 2 levels" ShootLargeStep/quasi_newton_levels/30/2
levels_row levels35_single "the cylinder shot, s_1 = 0.35 twist, single level" ShootLargeStep/quasi_newton_levels/35/1
levels_row levels35 "the same, 2 levels" ShootLargeStep/quasi_newton_levels/35/2

# Peak memory of reading a mesh (bench_read_memory: each file read in a process of its
# own; its peak MB column is the writing parent's, the result has the readers').
row read_memory "peak memory of ReadMesh, a grid of 1M vertices and 2M triangles in each format, \
and LoadShape refusing 1M unused vertices" "$build/bench/bench_read_memory" 1000000

# The mesh hierarchy (bench_hierarchy): one decimated level of ~100k vertices with 2 and 5
# shapes, and the exact levels of a twice-subdivided plate.
# hierarchy_row ID BENCHMARK WHAT
hierarchy_row() {
  row "hierarchy_$1" "$3" "$build/bench/bench_hierarchy" "--benchmark_filter=^BM_$2/" --benchmark_format=json
}
hierarchy_row plate2 DecimatePlate/2 "mesh hierarchy: decimation to a quarter, plate 158 x 158 subdivided once, 2 shapes"
hierarchy_row plate5 DecimatePlate/5 "the same, 5 shapes"
hierarchy_row exact ExactLevelsPlate "mesh hierarchy: the 2 exact levels of a plate subdivided twice, 2 shapes"

# Multiresolution against single-level geodesics (bench_multires, K = 4): data/plate.obj
# subdivided 2 to 4 times (6561 to 103k vertices) and bent as in the study (eta = 1e-3),
# with the hierarchy BuildMeshHierarchy makes (decimated levels, about a quarter each:
# the bent plate is not a subdivided shape), and the faces (exact subdivision levels).
# The 103k-vertex rows take minutes each (a single-level solve about 20 on 2 cores).
# multires_row ID WHAT ARGS...
multires_row() {
  local id="$1" what="$2"
  shift 2
  row "multires_$id" "$what" nice "$build/bench/bench_multires" "$@"
}
multires_row plate6k_single "plate 6561 vertices, K = 4, single level" plate 2 4 1
multires_row plate6k "the same, 3 levels" plate 2 4 3
multires_row plate26k_single "plate 25921 vertices, K = 4, single level" plate 3 4 1
multires_row plate26k "the same, 3 levels" plate 3 4 3
multires_row plate103k_single "plate 103041 vertices, K = 4, single level" plate 4 4 1
multires_row plate103k "the same, 3 levels" plate 4 4 3
if [ $faces = 1 ]; then
  multires_row faces28k_single "faces subdivided once (28273 vertices), K = 4, eta = 1/3, boundary fixed, single level" \
      faces 1 4 1
  multires_row faces28k "the same, 2 levels (the exact level of 7118 vertices)" faces 1 4 2
  multires_row faces114k_single "faces subdivided twice (112694 vertices), the same, single level" faces 2 4 1
  multires_row faces114k "the same, 3 levels (the exact levels)" faces 2 4 3
fi

# The derivatives of W (bench_energy: the faces neutral -> smile where present, else an
# 85 x 85 plate rolled by pi).
scene="plate 85 x 85 -> rolled"
[ $faces = 1 ] && scene="faces neutral -> smile"
energy_row() {
  row "energy_$1" "$2, $scene" "$build/bench/bench_energy" "--benchmark_filter=BM_$1\$" --benchmark_format=json
}
energy_row ReferenceGradient "W and both gradients, hand-derived"
energy_row ReferenceGradientAndHessians "W, both gradients and the three Hessian blocks, hand-derived"
energy_row NestedJetGradientAndHessians "the same by nested Jets of the Ceres functors"
energy_row AutodiffGradientBothShapes "W and gradient by Ceres autodiff, both shapes variable"
energy_row AutodiffGradientDeformedOnly "W and gradient by Ceres autodiff, undeformed shape constant"
energy_row AutodiffJacobianDeformedOnly "residual Jacobian by Ceres autodiff, undeformed shape constant"

if [ $faces = 1 ]; then
  # Geodesics neutral -> smile (7118 vertices), outer boundary fixed unless "free".
  row faces_k4 "faces geodesic, K = 4, eta = 1/3" \
      "$build/bench/bench_interpolation" 4 0.3333333333333333 1 newton
  row faces_k4_free "faces geodesic, K = 4, eta = 1/3, free boundary" \
      "$build/bench/bench_interpolation" 4 0.3333333333333333 0 newton
  row faces_k4_soft "faces geodesic, K = 4, eta = 1e-3/3 (automatic continuation)" \
      "$build/bench/bench_interpolation" 4 0.0003333333333333333 1 newton
  row faces_k8 "faces geodesic, K = 8, eta = 1/3" \
      "$build/bench/bench_interpolation" 8 0.3333333333333333 1 newton
  row faces_k4_cholesky "faces geodesic, K = 4, eta = 1/3, whole-Hessian Cholesky, no coarse to fine" \
      "$build/bench/bench_interpolation" 4 0.3333333333333333 1 newton cholesky 0
  row faces_reduced "faces geodesic, K = 4, only the mouth free (798 vertices), reduced model" \
      "$build/bench/bench_scene" reduced
  row faces_full "the same, full model" "$build/bench/bench_scene" full
  # One extrapolation step (bench_extrapolation): s_0 = neutral, s_1 a tenth of the way
  # to the smile, eta = 1e-3/3, boundary free unless said otherwise.
  step_row() {
    # (The benchmarks are registered with a fixed iteration count: "BM_Name/iterations:5".)
    row "faces_$1" "$2" "$build/bench/bench_extrapolation" "--benchmark_filter=^BM_$1/" --benchmark_format=json
  }
  step_row StepQuasiNewton "faces extrapolation step, quasi-Newton (default)"
  step_row ShootFourStepsQuasiNewton "faces, 4 extrapolation steps with one Extrapolator (time per step)"
  step_row StepNewtonLU "faces extrapolation step, Newton with LU"
  step_row StepNewtonLUReuse "faces extrapolation step, Newton keeping its LU"
  step_row StepQuasiNewtonLinearBoundary "faces extrapolation step, quasi-Newton, boundary fixed and moving linearly"
  step_row StepCeres "faces extrapolation step, Ceres least squares"
  levels_row faces28k_single "faces subdivided once (28273 vertices), 3 extrapolation steps, s_1 a tenth of the way \
to the smile, single level" ShootFacesSubdivided/10/1
  levels_row faces28k "the same, 2 levels (the exact level of 7118 vertices)" ShootFacesSubdivided/10/2
  # The means of the four faces (bench_mean): each next to what its speed target compares it with.
  mean_row() {
    row "facesmean_$1" "$2" "$build/bench/bench_mean" "--benchmark_filter=^BM_$1/" --benchmark_format=json
  }
  mean_row ElasticAverage "faces elastic average of the four faces"
  mean_row InterpolationNewtonIterationK2 "one Newton iteration of the faces geodesic neutral -> smile, K = 2"
  mean_row GeodesicMean "faces geodesic mean of the four faces, K = 4"
  mean_row GeodesicsFromElasticAverage "faces elastic average, then the four geodesics to it one after another, K = 4"
  # The faces' 4 x 4 distance matrix (bench_collections), K = 4, next to its pairs' single solves.
  row facesdist_matrix "faces distance matrix of the four faces, K = 4 (6 pairs)" \
      "$build/bench/bench_collections" "--benchmark_filter=^BM_DistanceMatrixAgainstPairs/" --benchmark_format=json
  # PGA with projection of each face left out (bench_collections), K = 4.
  row facespga_loo "faces PGA of each three faces at their geodesic mean, the fourth projected, K = 4" \
      "$build/bench/bench_collections" "--benchmark_filter=^BM_PgaLeaveOneOutProjection/" --benchmark_format=json
  # The key-frame spline through the four faces (bench_spline), next to the piecewise
  # geodesic that initializes it (the speed target: within 10 times its time).
  row facesspline_PiecewiseGeodesic "faces piecewise geodesic through the four faces, 4 steps per segment" \
      "$build/bench/bench_spline" "--benchmark_filter=^BM_PiecewiseGeodesic/" --benchmark_format=json
  row facesspline_Spline "faces spline through the four faces as key frames, 4 steps per segment (K = 12)" \
      "$build/bench/bench_spline" "--benchmark_filter=^BM_Spline/" --benchmark_format=json
  hierarchy_row faces2 DecimateFaces/2 "mesh hierarchy: decimation to a quarter, faces subdivided twice, neutral and smile"
  hierarchy_row faces5 DecimateFaces/5 "the same, the four faces and the mean of smile and disgust"
  # Schild's ladder: disgust along the 4-step geodesic neutral -> smile (paper Fig. 1).
  row faces_transport "faces transport, disgust along neutral -> smile, 4 rungs, K = 4" \
      "$build/bench/bench_transport" 4 1
fi

python3 - "$work" "$rows" "$faces" "$cores" "$load" > "$work/performance.md" <<'PYTHON'
import json, re, sys

work, rows_file, faces, cores, load = sys.argv[1:6]


def g(x):
    return f"{x:.4g}" if isinstance(x, float) else str(x)


def sci(x):
    return f"{x:.2e}"


def peak_mb(rid):
    try:
        text = open(f"{work}/{rid}.time").read()
    except OSError:
        return None, None
    kb = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", text)
    seconds = None
    if wall:
        seconds = 0.0
        for part in wall.group(1).split(":"):
            seconds = 60 * seconds + float(part)
    return (int(kb.group(1)) / 1024.0 if kb else None), seconds


def cli_json(out):
    return json.loads(out[out.index("{"):out.rindex("}") + 1])


def parse(rid, out):
    """(result, seconds of the computation) of one row."""
    if rid == "energy":
        d = cli_json(out)
        return f"W = {d['total']:.10g} (membrane {d['membrane']:.4g}, bending {d['bending']:.4g})", None
    if rid in ("interpolate", "scene"):
        d = cli_json(out)
        return (f"E = {d['path_energy']:.10g}, {d['iterations']} + {d['coarse_iterations']} coarse iterations, "
                f"EL {sci(d['el_residual'])}"), d["seconds"]
    if rid == "extrapolate":
        d = cli_json(out)
        steps = d["steps"]
        return (f"W[s_9, s_10] = {steps[-1]['total']:.6g}, {sum(s['iterations'] for s in steps)} iterations, "
                f"max residual {sci(max(s['residual'] for s in steps))}"), d["seconds"]
    if rid == "transport":
        d = cli_json(out)
        return (f"W[target, transported] = {d['transported_energy']['total']:.6g} "
                f"(variation {d['variation_energy']['total']:.6g})"), d["seconds"] + d["base_seconds"]
    if rid == "combine":
        d = cli_json(out)
        diff = d["differences"]
        return "differences " + ", ".join(f"{k} {sci(v)}" for k, v in sorted(diff.items())), None
    if rid == "holonomy":
        d = cli_json(out)
        return f"L2 distance {sci(d['holonomy_l2'])} ({d['relative_holonomy']:.3g} of the variation)", d["seconds"]
    if rid == "triangle":
        d = cli_json(out)
        return (f"objective {d['objective']:.6g}, edge lengths "
                + ", ".join(f"{x:.4g}" for x in d["edge_lengths"])), d["seconds"]
    if rid == "modes":
        d = cli_json(out)
        values = ", ".join(f"{m['eigenvalue']:.4g}" for m in d["modes"][:3])
        return f"eigenvalues {values}, ...", d["seconds"] + d["shot"]["seconds"]
    if rid in ("mean", "geodesic_mean", "geodesic_mean_mpi2"):
        d = cli_json(out)
        extra = f" + {d['elastic_average_iterations'] + d['coarse_iterations']} start" if rid != "mean" else ""
        return (f"objective {d['objective']:.10g}, {d['iterations']}{extra} iterations, "
                f"gradient {sci(d['el_residual'])}"), d["seconds"]
    if rid == "pga":
        d = cli_json(out)
        explained = ", ".join(f"{x:.3g}" for x in d["explained_fractions"][:3])
        return (f"explained {explained}, ...; mean {d['mean']['iterations']} iterations, "
                f"{sum(l['iterations'] + l['coarse_iterations'] for l in d['logarithms'])} for the logarithms"), \
            d["seconds"]
    if rid == "distances":
        d = cli_json(out)
        iterations = sum(p["iterations"] + p["coarse_iterations"] for p in d["pairs"])
        largest = max(max(row) for row in d["distances"])
        return (f"{len(d['pairs'])} pairs, {iterations} iterations, largest distance {largest:.4g}, "
                f"{d['workers']} workers"), d["seconds"]
    if rid == "read_memory":
        parts, seconds = [], 0.0
        for line in out.strip().splitlines():
            d = json.loads(line)
            seconds += d["seconds"]
            parts.append(f"{d['format']} {d['peak_mb']:.1f} MB for a {d['file_mb']:.0f} MB file "
                         f"(mesh {d['mesh_mb']:.1f} MB)")
        return "; ".join(parts), seconds
    if rid == "facesdist_matrix":
        b = json.loads(out)["benchmarks"][0]
        if "error_message" in b:
            return b["error_message"], None
        return (f"{int(b['workers'])} workers; its pairs one by one {b['pairs_sum_1']:.3g} s on 1 thread, "
                f"{b['pairs_sum']:.3g} s on {int(b['cores'])}; matrix / (pairs on 1 thread / cores) "
                f"{b['ratio']:.3g}"), b["matrix"]
    if rid == "facespga_loo":
        b = json.loads(out)["benchmarks"][0]
        unit = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[b.get("time_unit", "ns")]
        if "error_message" in b:
            return b["error_message"], None
        return (f"mean W[s, r] {b['error_W']:.6g} on 2 modes; {int(b['mean_iterations'])} Newton iterations of the "
                f"means, {int(b['log_iterations'])} of the logarithms, converged {int(b['converged'])}"), \
            b["real_time"] * unit
    if rid.startswith("hierarchy_"):
        b = json.loads(out)["benchmarks"][0]
        unit = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[b.get("time_unit", "ns")]
        if "error_message" in b:
            return b["error_message"], None
        return (f"{int(b['vertices'])} -> {int(b['coarse_vertices'])} vertices ({int(b['levels'])} levels), "
                f"{int(b['shapes'])} shapes"), b["real_time"] * unit
    if rid.startswith("facesspline_"):
        b = json.loads(out)["benchmarks"][0]
        unit = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[b.get("time_unit", "ns")]
        if "error_message" in b:
            return b["error_message"], None
        if "spline_energy" not in b:
            return f"{int(b['iterations'])} Newton iterations", b["real_time"] * unit
        return (f"F {b['spline_energy']:.8g} (piecewise geodesic {b['piecewise_energy']:.8g}), "
                f"{int(b['iterations'])} Gauss-Newton iterations ({int(b['cg_iterations'])} CG), "
                f"{int(b['evaluations'])} evaluations of F, reduced gradient "
                f"{sci(b['residual'])}, converged {int(b['converged'])}"), b["real_time"] * unit
    if rid.startswith("facesmean_"):
        b = json.loads(out)["benchmarks"][0]
        unit = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[b.get("time_unit", "ns")]
        if "error_message" in b:
            return b["error_message"], None
        if "objective" not in b:
            return f"{int(b['iterations'])} iterations in {b['solve_seconds']:.3g} s: time per iteration", \
                b["real_time"] * unit
        start = f" + {int(b['average_iterations'])} of its elastic average" if "average_iterations" in b else ""
        gradient = f", gradient {sci(b['el_residual'])}" if "el_residual" in b else ""
        return (f"objective {b['objective']:.10g}, {int(b['iterations'])}{start} iterations{gradient}"), \
            b["real_time"] * unit
    if rid.startswith("shot_"):
        b = json.loads(out)["benchmarks"][0]
        return (f"{int(b['iterations'])} iterations, {int(b['krylov_iterations'])} GMRES iterations, "
                f"{int(b['factorizations'])} factorizations, converged {int(b['converged'])}"), b["shot_s"]
    if rid.startswith("energy_") or (rid.startswith("faces_") and out.lstrip().startswith("{")):
        d = json.loads(out)
        b = d["benchmarks"][0]
        unit = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[b.get("time_unit", "ns")]
        if "error_message" in b:
            return b["error_message"], None
        if rid.startswith("energy_"):
            return (f"W = {b['energy']:.10g}" if "energy" in b else "-"), b["real_time"] * unit
        if "seconds_per_step" in b:
            return (f"{b['iterations_per_step']:.3g} iterations per step, converged {int(b['converged'])}"), \
                b["seconds_per_step"]
        return (f"{int(b['iterations'])} iterations, {int(b['factorizations'])} factorizations, residual "
                f"{sci(b['residual'])}, converged {int(b['converged'])}"), b["real_time"] * unit
    if rid.startswith("multires_"):
        f = out.strip().splitlines()[-1].split(",")
        levels = f", per level (vertices:iterations+coarse:s:initial EL) {f[13]}" if len(f) > 13 and f[13] else ""
        return (f"E = {f[11]}, {f[6]} + {f[7]} coarse iterations, EL {f[8]} (tolerance {f[9]}), "
                f"converged {f[10]}{levels}"), float(f[5])
    if rid.startswith("faces_k"):
        f = out.strip().splitlines()[-1].split(",")
        return (f"E = {f[12]}, {f[8]} + {f[9]} coarse iterations, EL {f[10]}, converged {f[11]}"), float(f[7])
    if rid in ("faces_reduced", "faces_full"):
        f = out.strip().splitlines()[-1].split(",")
        return f"E = {float(f[7]):.10g}, {f[6]} iterations, EL {f[8]}, {f[9]} variables", float(f[4])
    if rid == "faces_transport":
        base = re.search(r"base geodesic .*?: ([\d.]+) s", out)
        transport = re.search(r"^transport ([\d.]+) s", out, re.M)
        w = re.search(r"W\[smile, transported\].*total (\S+)", out)
        seconds = float(transport.group(1)) + float(base.group(1)) if base and transport else None
        return f"W[smile, transported] = {w.group(1) if w else '?'}", seconds
    raise ValueError("no output")


lines = ["# Performance", ""]
lines.append(
    "Generated by `bash scripts/performance.sh`, which runs every row as its own process and writes this page. "
    f"Times are wall-clock seconds on the machine that ran the script ({cores} cores, load average {load} when "
    "it started; other work on the machine slows every row alike, so compare rows of one run): *time* is the "
    "computation as the program reports it (loading and writing excluded; for the Google Benchmark rows the "
    "mean of its runs, for shooting per step), *process* the whole process including loading, *peak MB* the "
    "process's peak resident memory (`/usr/bin/time -v`). EL is the Euler-Lagrange residual (max-norm of the "
    "path energy's gradient over the free coordinates), residual the extrapolation's `|F|_inf`. "
    "How the solvers work: [solvers.md](solvers.md); the speed-accuracy trade: [study/study.md](study/study.md).")
lines.append("")
lines.append("Scenes: the shipped meshes of `data/` (the subcommands' built-in examples), and where "
             "`../shared/data/faces` exists the faces of the paper's Figure 1 (7118 vertices, 14037 faces; "
             "`mu = lambda = 1`; the outer boundary loop, 145 vertices, fixed unless said otherwise).")
lines.append("")
lines.append("| what | command | result | time s | process s | peak MB |")
lines.append("| --- | --- | --- | --- | --- | --- |")
for line in open(rows_file):
    rid, what, status, command = line.rstrip("\n").split("\t")
    out = open(f"{work}/{rid}.out").read()
    try:
        result, seconds = parse(rid, out)
    except (ValueError, KeyError, IndexError) as error:
        result, seconds = f"(no result: {error})", None
    if status != "0":
        result = f"exit code {status}: {result}"
    mb, wall = peak_mb(rid)
    cell = lambda x, f: f(x) if x is not None else "-"
    lines.append(f"| {what} | `{command}` | {result} | {cell(seconds, lambda s: f'{s:.3g}')} | "
                 f"{cell(wall, lambda s: f'{s:.3g}')} | {cell(mb, lambda m: f'{m:.0f}')} |")
if faces != "1":
    lines.append("")
    lines.append("The faces rows were skipped: `../shared/data/faces` was absent.")
lines.append("")
lines.append("The benchmark binaries (`build/bench/`): `bench_energy` times `W` with its gradients and Hessians "
             "(the hand-derived reference against Ceres autodiff and nested Jets; `--benchmark_filter`); "
             "`bench_interpolation K ETA MASK SOLVER [LINEAR_SOLVER] [COARSE_TO_FINE] [CONTINUATION]` one faces "
             "geodesic as a CSV row (`--header` prints the header); `bench_scene [reduced|full]` the reduced "
             "against the full model with only the mouth free; `bench_extrapolation` one extrapolation step on "
             "the faces with every solver, free and with the boundary fixed; `bench_transport [RUNGS] [EPSILON] "
             "[--no-warm-start] [--preview | --reference]` Schild's ladder on the faces with the time split of "
             "every geodesic; `bench_mean` the means of the four faces next to one K = 2 Newton iteration and to the "
             "elastic average followed by the four geodesics to it; `bench_collections` the faces' distance matrix "
             "with every worker and thread setting next to its pairs' single solves, and PGA with projection of "
             "each face left out.")
print("\n".join(lines))
PYTHON
cp "$work/performance.md" docs/performance.md
echo "wrote docs/performance.md"
