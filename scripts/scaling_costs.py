#!/usr/bin/env python3
"""Measures the per-item costs that the scaling study (scripts/scaling_study.py) feeds
into its simulation of the MPI scheduling, from runs of the shellspace tool here.

Every run uses one thread (--threads 1, --workers 1), so that a cost is one core's:
  - distances: the seconds of every pair (summary.json `pairs`), plate collection and,
    where ../shared/data/faces exists, the four faces (outer boundary fixed);
  - PGA: the seconds of every logarithm (summary.json `logarithms`) and of the mean;
  - the geodesic mean's joint Newton solve: the per-iteration seconds of its element
    evaluation ("derivatives"), its linear solves and its line search (the solver's
    closing stderr line), on the first n shapes of the plate collection for several n,
    so that each part is fitted as a + b n (b: the per-path part, a: the rest).
It also records each mesh's size and, from it, the bytes communicated per item (the
result record of a pair; a logarithm's 3 m coordinates; the per-path share of the mean's
gradient and Hessian values that the ranks exchange per iteration).

Usage: python3 scripts/scaling_costs.py [--cli build/shellspace] [--faces DIR]
           [--faces-from-performance] [--out docs/scaling_costs.json]
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PLATES = os.path.join(ROOT, "data", "collection")
FACE_NAMES = ["neutral", "smile", "disgust", "surprise"]
NEWTON_LINE = re.compile(r"newton: (\d+) iterations .*?, ([0-9.]+) s \(derivatives ([0-9.]+), "
                         r"linear solves ([0-9.]+), line search ([0-9.]+)\)")


def run(args, out):
    """Runs the tool with --out `out`, returns (summary, stderr, its CPU seconds over its
    wall seconds). The summaries' times are wall times: on a machine shared with other
    work a one-thread run gets only part of a core, and this ratio converts them back
    to one core's."""
    start = time.monotonic()
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(args + ["--out", out, "--threads", "1"], stdout=subprocess.DEVNULL, stderr=err,
                                text=True)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.monotonic() - start
        err.seek(0)
        stderr = err.read()
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        sys.exit(f"scaling_costs: {' '.join(args)} failed ({code}): {stderr.strip()[-400:]}")
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f), stderr, min(1.0, (usage.ru_utime + usage.ru_stime) / wall)


def plate_list():
    with open(os.path.join(PLATES, "shapes.txt")) as f:
        names = [line.strip() for line in f if line.strip() and not line.strip().startswith("#")]
    return [os.path.join(PLATES, n) for n in names]


def distances(cli, shapes, extra, K, tmp, label):
    summary, _, cpu = run([cli, "distances", *shapes, "--steps", str(K), "--workers", "1", "--quiet", *extra],
                          os.path.join(tmp, "d_" + label))
    return {"label": label, "steps_K": K, "vertices": summary["vertices"], "faces": summary["faces"],
            "pair_seconds": [cpu * p["seconds"] for p in summary["pairs"]],
            "pair_iterations": [p["iterations"] + p["coarse_iterations"] for p in summary["pairs"]],
            "seconds": cpu * summary["seconds"], "cpu_over_wall": cpu}


def pga(cli, shapes, extra, K, tmp, label):
    summary, _, cpu = run([cli, "pga", *shapes, "--steps", str(K), "--modes", "1", "--quiet", *extra],
                          os.path.join(tmp, "p_" + label))
    return {"label": label, "steps_K": K, "vertices": summary["vertices"], "faces": summary["faces"],
            "shapes": summary["shapes"],
            "logarithm_seconds": [cpu * l["seconds"] for l in summary["logarithms"]],
            "mean_seconds": cpu * summary["mean"]["seconds"], "seconds": cpu * summary["seconds"],
            "cpu_over_wall": cpu}


def mean_split(cli, shapes, extra, K, tmp, label):
    """The final joint solve's per-iteration split (its closing `newton:` line is the last)."""
    summary, stderr, cpu = run([cli, "mean", *shapes, "--geodesic", "--steps", str(K), *extra],
                               os.path.join(tmp, f"m_{label}_{len(shapes)}"))
    lines = NEWTON_LINE.findall(stderr)
    if not lines:
        sys.exit("scaling_costs: no Newton summary line in the mean's stderr")
    iterations, total, derivatives, linear, line_search = lines[-1]
    it = max(1, int(iterations))
    return {"n": len(shapes), "iterations": int(iterations), "seconds": cpu * summary["seconds"],
            "cpu_over_wall": cpu, "joint_seconds": cpu * float(total),
            "derivatives_per_iteration": cpu * float(derivatives) / it,
            "linear_per_iteration": cpu * float(linear) / it, "line_search_per_iteration": cpu * float(line_search) / it,
            "vertices": summary.get("vertices"), "faces": summary.get("faces")}


def journal_record_seconds(folder, count=50):
    """Median time to append a 100-byte record to a file and flush it to disk (fsync), as
    rank 0's journal does per finished item."""
    path = os.path.join(folder, "journal_probe")
    times = []
    with open(path, "ab") as f:
        for _ in range(count):
            start = time.monotonic()
            f.write(b"x" * 100)
            f.flush()
            os.fsync(f.fileno())
            times.append(time.monotonic() - start)
    times.sort()
    return times[len(times) // 2]


def mean_under_mpi(cli, shapes, K, tmp, ranks):
    """The joint solve's per-iteration seconds (rank 0's) under mpirun -np `ranks`."""
    mpirun = shutil.which("mpirun")
    if not mpirun:
        return None
    out = os.path.join(tmp, f"mpi_{ranks}")
    proc = subprocess.run([mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), cli, "mean", *shapes,
                           "--geodesic", "--steps", str(K), "--threads", "1", "--out", out],
                          capture_output=True, text=True)
    lines = NEWTON_LINE.findall(proc.stderr)
    if proc.returncode != 0 or not lines:
        print(f"scaling_costs: the mean under mpirun failed: {proc.stderr.strip()[-300:]}", file=sys.stderr)
        return None
    iterations, total = int(lines[-1][0]), float(lines[-1][1])
    return total / max(1, iterations)


def fit(xs, ys):
    """Least-squares a + b x."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else 0.0
    return my - b * mx, b


def payloads(m, edges, K):
    """Bytes exchanged per item (doubles of 8 bytes)."""
    # Upper triangle of one free shape's 3m x 3m block: 6 per vertex, 9 per edge; an
    # off-diagonal block between two shapes: 9 per vertex and 18 per edge.
    diagonal, off_diagonal = 6 * m + 9 * edges, 9 * m + 18 * edges
    return {
        "pair_result_bytes": 8 * 8,  # energy, distance, length, residual, iterations, ...
        "logarithm_bytes": 8 * 3 * m,
        # Per path and Newton iteration: the gradient of its K - 1 inner shapes and its
        # share of the mean's, the Hessian values of its K - 1 diagonal blocks, K - 1
        # off-diagonal ones and its share of the mean's diagonal block.
        "mean_path_iteration_bytes": 8 * (3 * m * K + diagonal * K + off_diagonal * (K - 1)),
        # Per path and CG iteration: the preconditioned residual of its blocks.
        "mean_path_cg_bytes": 8 * 3 * m * (K - 1),
    }


def faces_from_performance(page, K):
    """The faces' mean pair time and mesh size from docs/performance.md (its row of the
    faces' distance matrix, pairs one by one on one thread), for runs that cannot afford
    the faces' pairs themselves; the study scales the plates' costs by it."""
    text = open(page).read()
    size = re.search(r"faces of the paper's Figure 1 \((\d+) vertices, (\d+) faces", text)
    row = re.search(r"faces distance matrix of the four faces, K = (\d+) \((\d+) pairs\).*?its pairs one by one "
                    r"([0-9.]+) s on 1 thread", text)
    if not size or not row:
        sys.exit(f"scaling_costs: {page} has no faces distance-matrix row to take the faces' costs from")
    if int(row.group(1)) != K:
        sys.exit(f"scaling_costs: {page}'s faces pairs are K = {row.group(1)}, not {K}")
    m, faces = int(size.group(1)), int(size.group(2))
    return {"source": os.path.relpath(page, ROOT), "vertices": m, "faces": faces,
            "pair_mean_seconds": float(row.group(3)) / int(row.group(2)),
            "payloads": payloads(m, int(round(1.5 * faces)), K)}


def add_mpi(cli, plates, K, tmp, result):
    """The journal's record time; the share of the mean's per-path part that the
    processes divide among them, counted low: the element evaluation (derivatives, line
    search) only, the linear solves (whose factorizations and preconditioner solves are
    dealt too, CG's products repeated) as repeated; and, for the record, rank 0's
    per-iteration wall time under mpirun -np 1 and -np 2."""
    result["journal_record_seconds"] = journal_record_seconds(tmp)
    mean = result["datasets"]["plates"]["mean"]
    b = {p: max(0.0, mean[p]["per_path_iteration"]) for p in ("derivatives", "linear", "line_search")}
    total = sum(b.values())
    mean["dealt_fraction"] = (b["derivatives"] + b["line_search"]) / total if total > 0 else 0.0
    run = mean["runs"][-1]
    one = mean_under_mpi(cli, plates[:run["n"]], K, tmp, 1)
    two = mean_under_mpi(cli, plates[:run["n"]], K, tmp, 2)
    if one is not None and two is not None:
        mean["mpi_per_iteration"] = {"ranks_1": one, "ranks_2": two, "load_average": os.getloadavg()[0]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cli", default=os.path.join(ROOT, "build", "shellspace"))
    parser.add_argument("--faces", default=os.path.join(ROOT, "..", "shared", "data", "faces"))
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "scaling_costs.json"))
    parser.add_argument("--steps", type=int, default=4, help="K of every run (default 4)")
    parser.add_argument("--faces-from-performance", action="store_true",
                        help="take the faces' mean pair time from docs/performance.md instead of running them")
    parser.add_argument("--mpi-only", action="store_true",
                        help="only add the mean's run under mpirun -np 2 and the journal's record time to --out")
    args = parser.parse_args()
    K = args.steps
    load = os.getloadavg()[0]
    plates = plate_list()
    if args.mpi_only:
        with open(args.out) as f:
            result = json.load(f)
        with tempfile.TemporaryDirectory() as tmp:
            add_mpi(args.cli, plates, K, tmp, result)
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)
        print(f"wrote {args.out}")
        return
    result = {"steps_K": K, "load_average_at_start": load, "threads": 1, "datasets": {}}
    with tempfile.TemporaryDirectory() as tmp:
        data = {"distances": distances(args.cli, plates, [], K, tmp, "plates"),
                "pga": pga(args.cli, plates, [], K, tmp, "plates")}
        split = [mean_split(args.cli, plates[:n], [], K, tmp, "plates") for n in (2, 4, 6, 8, 10)]
        data["mean"] = {"runs": split}
        for part in ("derivatives", "linear", "line_search"):
            a, b = fit([r["n"] for r in split], [r[part + "_per_iteration"] for r in split])
            data["mean"][part] = {"per_iteration": a, "per_path_iteration": b}
        data["mean"]["iterations"] = split[-1]["iterations"]
        m, f = data["distances"]["vertices"], data["distances"]["faces"]
        data["payloads"] = payloads(m, int(round(1.5 * f)), K)
        result["datasets"]["plates"] = data
        faces = [os.path.join(args.faces, n + ".ply") for n in FACE_NAMES]
        if all(os.path.exists(p) for p in faces) and not args.faces_from_performance:
            fixed = ["--fixed-boundary"]
            data = {"distances": distances(args.cli, faces, fixed, K, tmp, "faces"),
                    "pga": pga(args.cli, faces, fixed, K, tmp, "faces")}
            run_ = mean_split(args.cli, faces, fixed, K, tmp, "faces")
            # One n only: the plates' ratio of the per-path part to the whole per
            # iteration splits it (the same code, a larger mesh).
            data["mean"] = {"runs": [run_], "iterations": run_["iterations"]}
            m, f = data["distances"]["vertices"], data["distances"]["faces"]
            data["payloads"] = payloads(m, int(round(1.5 * f)), K)
            result["datasets"]["faces"] = data
        elif args.faces_from_performance:
            result["datasets"]["faces"] = faces_from_performance(os.path.join(ROOT, "docs", "performance.md"), K)
        else:
            print(f"scaling_costs: {args.faces} not found, the faces are left out", file=sys.stderr)
        add_mpi(args.cli, plates, K, tmp, result)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
