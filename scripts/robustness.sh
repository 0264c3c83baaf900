#!/usr/bin/env bash
# Regenerates docs/robustness.md: interpolation for every shipped pair of data/ (meshes
# that share connectivity) and generated ones (bench/robustness_data.cc), the bending
# weight eta from 1e-8 to 1e2 by decades, K = 2 and 8, each cell its own CLI process;
# and extrapolation shots of 10 steps with a small and a large first step. Each cell
# says converged or not, iterations (the final solve's, and all with continuation and
# coarse levels), time, and why a cell did not converge. A benchmark, not a test.
#
#   scripts/robustness.sh [--quick] [--only NAMES] [--build DIR] [--cli PATH] [--timeout S] [--jobs N]
#                         [--out FILE]
#
# --quick: a subset (4 pairs, 5 bending weights), for a check while working. --only: the
# cases (pairs or shots) whose names are in the comma-separated list, e.g.
# plate_rolled,cylinder_twisted_2pi, with every bending weight (or --quick's).
# --cli: the shellspace executable to measure (default DIR/shellspace); the generated
# inputs come from DIR's robustness_data either way, so that another build's CLI can be
# measured on the same inputs. --timeout: seconds per cell (default 300): interpolation
# cells get them as the CLI's --time-limit, so that a cell that runs out of time says
# where it was and why it was slow; a cell still running a minute later (or a shot
# longer than the timeout) is killed and reported as timed out. Each cell runs single-threaded (--threads 1);
# --jobs: cells run at once (default 1; up to the number of cores keeps each cell on a
# core of its own, so that its time stays what one thread needs).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build cli="" quick=0 only="" timeout=300 jobs=1 out=docs/robustness.md
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --only) only="$2"; shift ;;
    --build) build="$2"; shift ;;
    --cli) cli="$2"; shift ;;
    --timeout) timeout="$2"; shift ;;
    --jobs) jobs="$2"; shift ;;
    --out) out="$2"; shift ;;
    *) echo "usage: scripts/robustness.sh [--quick] [--only NAMES] [--build DIR] [--cli PATH] [--timeout S] [--jobs N] [--out FILE]"
       exit 2 ;;
  esac
  shift
done
[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release > /dev/null
if [ -z "$cli" ]; then
  cmake --build "$build" -j2 --target shellspace_cli robustness_data
  cli="$build/shellspace"
else
  cmake --build "$build" -j2 --target robustness_data
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/bench/robustness_data" --out "$work/data" > "$work/inputs"

pairs=(plate:plate_rolled plate:plate_bent plate:plate_bump hexagon:hexagon_bump cylinder:cylinder_twisted
       face:face_smile)
etas=(1e-8 1e-7 1e-6 1e-5 1e-4 1e-3 1e-2 1e-1 1e0 1e1 1e2)
if [ $quick = 1 ]; then
  pairs=(plate:plate_rolled hexagon:hexagon_bump face:face_smile)
  etas=(1e-8 1e-5 1e-3 1e-1 1e1)
fi
cases="$work/cases"
: > "$cases"
for p in "${pairs[@]}"; do
  echo "pair ${p#*:} data/${p%%:*}.obj data/${p#*:}.obj" >> "$cases"
done
if [ $quick = 1 ]; then grep '^pair saddle ' "$work/inputs" >> "$cases"; else grep '^pair ' "$work/inputs" >> "$cases"; fi
grep '^shot ' "$work/inputs" >> "$cases"
if [ -n "$only" ]; then
  awk -v only=",$only," 'index(only, "," $2 ",") > 0' "$cases" > "$cases.only"
  mv "$cases.only" "$cases"
  [ -s "$cases" ] || { echo "robustness: no case is named in --only $only"; exit 2; }
fi
results="$work/results"
: > "$results"
load_start=$(cut -d' ' -f1 /proc/loadavg)

# cell INDEX KIND NAME ETA K COMMAND...: runs the command with a time limit and records
# its JSON summary (or the timeout) as one line of $work/cells/INDEX.
mkdir -p "$work/cells"
cell() {
  local index="$1" kind="$2" name="$3" eta="$4" k="$5"
  shift 5
  echo "robustness: $kind $name eta $eta K $k" >&2
  local status=0 start end
  start=$(date +%s.%N)
  local limit="$timeout"
  [ "$kind" = pair ] && limit=$((timeout + 60))
  timeout "$limit" "$@" > "$work/cells/$index.out" 2> "$work/cells/$index.err" || status=$?
  end=$(date +%s.%N)
  python3 - "$kind" "$name" "$eta" "$k" "$status" "$start" "$end" "$work/cells/$index.out" "$work/cells/$index.err" \
      > "$work/cells/$index" <<'PY'
import json, sys
kind, name, eta, k, status, start, end, out, err = sys.argv[1:]
row = {"kind": kind, "name": name, "eta": eta, "K": int(k), "status": int(status),
       "wall": float(end) - float(start)}
try:
    row["summary"] = json.load(open(out))
except Exception:
    lines = [l.strip() for l in open(err) if l.strip()]
    row["error"] = lines[-1] if lines else ""
print(json.dumps(row))
PY
}

# launch ARGS...: runs `cell` in the background, at most $jobs at once.
index=0
launch() {
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  index=$((index + 1))
  cell "$(printf '%05d' $index)" "$@" < /dev/null &
}
while read -r kind name a b; do
  for eta in "${etas[@]}"; do
    if [ "$kind" = pair ]; then
      for k in 2 8; do
        launch pair "$name" "$eta" "$k" "$cli" interpolate "$a" "$b" -K "$k" --bending-weight "$eta" --threads 1 --json \
          --time-limit "$timeout"
      done
    else
      launch shot "$name" "$eta" 10 "$cli" extrapolate "$a" "$b" -N 10 --bending-weight "$eta" --threads 1 --json
    fi
  done
done < "$cases"
wait
cat "$work"/cells/[0-9][0-9][0-9][0-9][0-9] > "$results"

python3 - "$results" "$timeout" "$quick" "$(nproc)" "$load_start" "$(cut -d' ' -f1 /proc/loadavg)" "$jobs" "$only" \
    > "$out" <<'PY'
import json, sys
results, timeout, quick, cores, load0, load1, jobs, only = sys.argv[1:]
rows = [json.loads(l) for l in open(results)]

def cell(r):
    s = r.get("summary")
    if s is None:
        if r["status"] == 124:
            return "timeout", None, "timed out after %d s" % (int(timeout) + (60 if r["kind"] == "pair" else 0))
        return "error", None, r.get("error", "")
    if r["kind"] == "pair":
        total = s.get("iterations", 0) + s.get("coarse_iterations", 0)
        state = "yes" if s.get("converged") else ("time limit" if s.get("termination") == "time_limit" else "no")
        return state, (s.get("iterations", 0), total), s.get("message", "")
    steps = s.get("steps", [])
    its = sum(st.get("iterations", 0) for st in steps)
    msg = s.get("message", "") or ""
    return ("yes" if s.get("converged") else "no"), (max([st.get("iterations", 0) for st in steps] or [0]), its), msg

out = []
out.append("# Robustness")
out.append("")
out.append("Generated by `scripts/robustness.sh%s%s%s` (do not edit by hand): every cell is one run of the" % (
    " --quick" if quick == "1" else "", (" --only %s" % only) if only else "", (" --jobs %s" % jobs) if jobs != "1" else ""))
out.append("`shellspace` CLI with its defaults and `--threads 1`, limited to %s s (interpolation: `--time-limit %s`)%s." % (
    timeout, timeout, (", %s cells at once" % jobs) if jobs != "1" else ""))
out.append("Inputs: the shipped pairs of `data/` and the generated ones of `bench/robustness_data.cc`")
out.append("(plates of 21 x 21 and 41 x 41 vertices rolled by pi and bent by pi / 2, a saddle into the")
out.append("saddle turned by 45 degrees, the cylinder twisted by 2 pi). Machine: %s cores, load average" % cores)
out.append("%s at the start and %s at the end" % (load0, load1))
out.append("(times are wall clock of the computation as the CLI reports it and vary with the load).")
out.append("")
pair_rows = [r for r in rows if r["kind"] == "pair"]
shot_rows = [r for r in rows if r["kind"] == "shot"]
def summary(rs, label):
    conv = [r for r in rs if cell(r)[0] == "yes"]
    its = [cell(r)[1][1] for r in rs if cell(r)[1] is not None]
    times = [r["summary"].get("seconds", r["wall"]) if r.get("summary") else r["wall"] for r in rs]
    return "%s: %d of %d converged; worst iteration count %s; worst time %.1f s." % (
        label, len(conv), len(rs), max(its) if its else "-", max(times) if times else 0.0)
out.append("**Summary.** " + summary(pair_rows, "interpolation cells") + " " + summary(shot_rows, "extrapolation shots"))
out.append("")
out.append("## Interpolation")
out.append("")
out.append("Per cell: converged, Newton iterations of the final solve / all iterations (continuation")
out.append("levels and coarse-to-fine levels included), seconds. Cells that did not converge are listed")
out.append("below the table with the CLI's reason.")
out.append("")
def unique(values):
    seen = []
    for v in values:
        if v not in seen: seen.append(v)
    return seen
etas = unique(r["eta"] for r in rows)

# One table: a row per (name, K) of `rs`, a column per eta; the cells that did not
# converge are listed below it with their reason.
def table(rs, header, ks):
    out.append("| %s | " % header + ("K | " if len(ks) > 1 or ks[0] != 10 else "") +
               " | ".join("eta " + e for e in etas) + " |")
    out.append("| --- | " + ("--- | " if len(ks) > 1 or ks[0] != 10 else "") + " | ".join("---" for _ in etas) + " |")
    failures = []
    for n in unique(r["name"] for r in rs):
        for k in ks:
            cells = []
            for e in etas:
                match = [r for r in rs if r["name"] == n and r["K"] == k and r["eta"] == e]
                if not match: cells.append(""); continue
                r = match[0]
                c, its, msg = cell(r)
                t = r["summary"].get("seconds", r["wall"]) if r.get("summary") else r["wall"]
                if c == "yes": cells.append("%d / %d, %.1f s" % (its[0], its[1], t))
                else:
                    cells.append("**%s**%s, %.1f s" % ("not converged" if c == "no" else c,
                                                       (" %d / %d" % its) if its else "", t))
                    failures.append("- %s%s, eta = %s: %s" % (n, ", K = %d" % k if k != 10 else "", e, msg))
            label = ("%d | " % k) if len(ks) > 1 or ks[0] != 10 else ""
            out.append("| %s | %s%s |" % (n, label, " | ".join(cells)))
    out.append("")
    if failures:
        out.append("Not converged:")
        out.append("")
        out.extend(failures)
        out.append("")

table(pair_rows, "pair", (2, 8))
out.append("## Extrapolation")
out.append("")
out.append("Shots of 10 steps from s_0 = A with s_1 = s_0 + h (B - A), the default quasi-Newton solver.")
out.append("Per cell: converged, most iterations of one step / all iterations, seconds.")
out.append("")
table(shot_rows, "shot", (10,))
print("\n".join(out))
PY
echo "robustness: wrote $out" >&2
