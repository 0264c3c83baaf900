#!/usr/bin/python3
"""The scaling study of docs/scaling.md: predicts the wall time of a 200-shape and a
1,000-shape distance matrix and of a 200-shape PGA on 1 to 256 nodes of 32 cores, by
simulating shellspace's MPI scheduling with the per-item costs that
scripts/scaling_costs.py measured (docs/scaling_costs.json), and writes the section
"Scaling study" of docs/scaling.md (everything from its heading to the end of the file;
the part above it is left as it is).

The model (each assumption is also printed into the page):
  - distances, PGA's logarithms: items handed out dynamically by rank 0 in index order
    (src/distributed/distributed_items.h). One rank per core, one thread per rank. A
    worker that finishes sends its result and asks for the next item; rank 0's
    dispatcher serves requests and results one at a time (a single server: a queue
    forms once the ranks ask faster than it serves), each result costing it the
    journal's append and flush. Every message has a latency and its bytes a bandwidth.
  - an item's cost: drawn (seeded) from the measured per-item times, relative to their
    mean, scaled to the mean of the mesh studied (the faces, else the plates).
  - the geodesic mean (PGA's first part): its Newton iterations (as measured on that
    mesh) each cost the part that is dealt over the processes (element evaluation, block
    factorizations and solves, per path) divided by the processes, plus the part every
    process repeats (CG's products with the whole Hessian, the vector operations, the
    mean's own block), plus one all-gather of every path's gradient and Hessian values
    per iteration and one of the preconditioned residual per CG iteration. The mean
    runs one rank per node with 32 threads (its replicated Hessian is that of all paths).
  - the rest of PGA (covariance, eigenvectors, principal geodesics) runs on rank 0.

Usage: python3 scripts/scaling_study.py [--costs docs/scaling_costs.json]
           [--page docs/scaling.md] [--print]
"""
import argparse
import json
import math
import os
import heapq

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEADING = "## Scaling study"
NODES = [1, 2, 4, 8, 16, 32, 64, 128, 256]
CORES_PER_NODE = 32
# Interconnect and rank 0 (assumed, not measured here: the machine has no network).
LATENCY = 5e-6            # seconds per message (InfiniBand-class MPI latency)
BANDWIDTH = 5e9           # bytes per second per link
DISPATCH = 20e-6          # rank 0's handling of one request (message, bookkeeping)
POLL = 0.5e-3             # the dispatcher's mean wait before it sees a message (polls every ~1 ms)
MEAN_NEWTON_CG = 25       # CG iterations per Newton iteration of the mean (measured range 6-30)
# Parallel efficiency of 32 threads on one node's share of the mean (element evaluation
# and the block factorizations scale; memory bandwidth limits the rest).
THREAD_EFFICIENCY = 0.6


def simulate_hand_out(costs, workers, journal_seconds, result_bytes):
    """Wall time of a dynamic hand-out of `costs` (seconds, in index order) to `workers`
    workers, rank 0's dispatcher a single FIFO server. Returns (time, busy fraction of
    the dispatcher, idle fraction of the workers at the end)."""
    n = len(costs)
    message = LATENCY
    result_message = LATENCY + result_bytes / BANDWIDTH
    # Events: (time, kind, worker). Kind 0: a request arrives at rank 0; 1: a result arrives.
    events = [(message, 0, w) for w in range(workers)]
    heapq.heapify(events)
    server_free = 0.0
    busy = 0.0
    next_item = 0
    finish = [0.0] * workers
    while events:
        t, kind, w = heapq.heappop(events)
        start = max(t + POLL, server_free)
        service = DISPATCH + (journal_seconds if kind == 1 else 0.0)
        server_free = start + service
        busy += service
        if kind == 1:
            # The result is recorded; the worker's next request follows it at once.
            heapq.heappush(events, (t + 1e-9, 0, w))
            continue
        if next_item < n:
            c = costs[next_item]
            next_item += 1
            done = server_free + message + c
            finish[w] = done
            heapq.heappush(events, (done + result_message, 1, w))
    total = max(server_free, max(finish))
    work = sum(costs)
    idle = 1.0 - work / (workers * total) if total > 0 else 0.0
    return total, busy / total if total > 0 else 0.0, idle


def item_costs(samples, mean_cost, count, rng):
    """`count` costs drawn from the samples' relative distribution, scaled to mean_cost."""
    relative = np.asarray(samples, dtype=float)
    relative = relative / relative.mean()
    return list(rng.choice(relative, size=count, replace=True) * mean_cost)


def mean_time(n, nodes, data, m_payload):
    """The geodesic mean of n shapes on `nodes` nodes (one rank of 32 threads each)."""
    split = data["mean_split"]
    iterations = split["iterations_per_solve"]
    per_path = split["distributed_per_path"] / (CORES_PER_NODE * THREAD_EFFICIENCY)
    repeated = split["repeated_per_path"] / (CORES_PER_NODE * THREAD_EFFICIENCY)
    processes = nodes
    compute = n * per_path / processes + n * repeated + split["constant"]
    # One all-gather of every path's values per Newton iteration (each process receives
    # them all), one of the residual per CG iteration.
    gather = lambda bytes_per_path: (math.ceil(math.log2(max(processes, 1))) * LATENCY +
                                     (processes - 1) / processes * n * bytes_per_path / BANDWIDTH)
    communication = 0.0
    if processes > 1:
        communication = gather(m_payload["mean_path_iteration_bytes"]) + \
            MEAN_NEWTON_CG * gather(m_payload["mean_path_cg_bytes"])
    per_iteration = compute + communication
    # The initial paths (one geodesic per path, dealt round-robin) and the coarse level.
    start = math.ceil(n / (processes * CORES_PER_NODE * THREAD_EFFICIENCY)) * split["initial_path"]
    return iterations * per_iteration * split["levels"] + start, per_iteration, communication / per_iteration


def load_costs(path):
    with open(path) as f:
        return json.load(f)


def mesh_data(costs):
    """The mesh the study is about (the faces where known) and its per-item costs: the
    faces' own where they were run, else the plates' scaled by the ratio of the faces'
    mean pair time (docs/performance.md) to the plates'."""
    sets = costs["datasets"]
    plates = sets["plates"]
    name = "faces" if "faces" in sets else "plates"
    d = sets[name]
    measured = "distances" in d
    plate_pairs = plates["distances"]["pair_seconds"]
    pair_rel = [x / np.mean(plate_pairs) for x in plate_pairs]
    plate_logs = plates["pga"]["logarithm_seconds"]
    log_rel = [x / np.mean(plate_logs) for x in plate_logs]
    if measured and name == "faces":
        pair_rel += [x / np.mean(d["distances"]["pair_seconds"]) for x in d["distances"]["pair_seconds"]]
        log_rel += [x / np.mean(d["pga"]["logarithm_seconds"]) for x in d["pga"]["logarithm_seconds"]]
    pair_mean = float(np.mean(d["distances"]["pair_seconds"])) if measured else d["pair_mean_seconds"]
    scale = pair_mean / float(np.mean(plate_pairs))  # the mesh's cost against the plates'
    log_mean = float(np.mean(d["pga"]["logarithm_seconds"])) if measured else scale * float(np.mean(plate_logs))
    # The mean's split on the plates (a + b n per iteration; the dealt share from the
    # run on two ranks), scaled to the mesh.
    pm = plates["mean"]
    b_total = sum(pm[p]["per_path_iteration"] for p in ("derivatives", "linear", "line_search"))
    a_total = sum(pm[p]["per_iteration"] for p in ("derivatives", "linear", "line_search"))
    dealt = pm.get("dealt_fraction", 0.5)
    iterations = pm["iterations"]
    if measured and name == "faces":
        run = d["mean"]["runs"][0]
        scale = run["joint_seconds"] / max(1, run["iterations"]) / (a_total + b_total * run["n"])
        iterations = run["iterations"]
    split = {
        "iterations_per_solve": iterations,
        "levels": 1.5,  # the K/2 level's iterations cost about half the K level's
        "distributed_per_path": scale * b_total * dealt,
        "repeated_per_path": scale * b_total * (1 - dealt),
        "constant": scale * max(0.0, a_total),
        "initial_path": log_mean,
    }
    pga = d["pga"] if measured else plates["pga"]
    tail = max(0.0, pga["seconds"] - pga["mean_seconds"] - sum(pga["logarithm_seconds"]))
    return {
        "name": name,
        "measured": measured,
        "scale": scale,
        "vertices": d["distances"]["vertices"] if measured else d["vertices"],
        "pair_mean": pair_mean,
        "pair_rel": pair_rel,
        "log_mean": log_mean,
        "log_rel": log_rel,
        "payloads": d["payloads"],
        "mean_split": split,
        "dealt": dealt,
        "pga_tail": tail if measured else scale * tail,
        "pga_shapes_measured": pga["shapes"],
        "spread_pairs": max(pair_rel) / min(pair_rel),
        "spread_logs": max(log_rel) / min(log_rel),
    }


def hms(seconds):
    if seconds >= 86400:
        return f"{seconds / 86400:.1f} d"
    if seconds >= 3600:
        return f"{seconds / 3600:.1f} h"
    if seconds >= 60:
        return f"{seconds / 60:.1f} min"
    return f"{seconds:.1f} s"


def study(costs, journal_seconds):
    d = mesh_data(costs)
    rng = np.random.default_rng(1)
    rows = []
    pairs = {n: item_costs(d["pair_rel"], d["pair_mean"], n * (n - 1) // 2, rng) for n in (200, 1000)}
    logs = item_costs(d["log_rel"], d["log_mean"], 200, rng)
    result = d["payloads"]["pair_result_bytes"]
    log_bytes = d["payloads"]["logarithm_bytes"]
    for nodes in NODES:
        workers = nodes * CORES_PER_NODE
        row = {"nodes": nodes, "cores": workers}
        for n in (200, 1000):
            t, busy, idle = simulate_hand_out(pairs[n], workers, journal_seconds, result)
            row[f"d{n}"] = t
            row[f"d{n}_busy"] = busy
            row[f"d{n}_idle"] = idle
        m, per_iteration, comm = mean_time(200, nodes, d, d["payloads"])
        t_logs, busy, idle = simulate_hand_out(logs, workers, journal_seconds, log_bytes)
        row["pga"] = m + t_logs + d["pga_tail"]
        row["pga_mean"] = m
        row["pga_mean_comm"] = comm
        row["pga_logs"] = t_logs
        rows.append(row)
    return d, rows, pairs, logs


def page(costs, d, rows, pairs, logs, journal_seconds):
    serial_d200 = sum(pairs[200])
    serial_d1000 = sum(pairs[1000])
    lines = [HEADING, "",
             "Generated by `python3 scripts/scaling_study.py` from the per-item costs that "
             "`python3 scripts/scaling_costs.py` measured here (`docs/scaling_costs.json`: one thread per run, each run's "
             "times scaled by its CPU time over its wall time to one core's, "
             f"K = {costs['steps_K']}, load average {costs['load_average_at_start']:.1f} when it started on a "
             "2-core machine shared with other work, so the costs are on the high side). The predictions are a "
             "simulation, not runs on a cluster.", "",
             "### Measured per-item costs (one core)", "",
             "| what | mesh | items | mean | min | max | max / min |", "|---|---|---|---|---|---|---|"]
    for name, data in costs["datasets"].items():
        if "distances" not in data:
            lines.append(f"| distance pair (K = {costs['steps_K']} geodesic), mean only | {name}, {data['vertices']} "
                         f"vertices | from `{data['source']}` | {data['pair_mean_seconds']:.3g} s | | | |")
            continue
        ps = data["distances"]["pair_seconds"]
        lines.append(f"| distance pair (K = {costs['steps_K']} geodesic) | {name}, {data['distances']['vertices']} "
                     f"vertices | {len(ps)} | {np.mean(ps):.3g} s | {min(ps):.3g} s | {max(ps):.3g} s | "
                     f"{max(ps) / min(ps):.1f} |")
        ls = data["pga"]["logarithm_seconds"]
        lines.append(f"| PGA logarithm (from the mean) | {name} | {len(ls)} | {np.mean(ls):.3g} s | {min(ls):.3g} s | "
                     f"{max(ls):.3g} s | {max(ls) / min(ls):.1f} |")
        runs = data["mean"]["runs"]
        last = runs[-1]
        lines.append(f"| geodesic mean, one joint Newton iteration ({last['n']} paths) | {name} | "
                     f"{last['iterations']} | {last['joint_seconds'] / max(1, last['iterations']):.3g} s | | | |")
    pm = costs["datasets"]["plates"]["mean"]
    lines += ["",
              "The geodesic mean's joint Newton iteration on the plates, fitted as `a + b n` over "
              f"n = {', '.join(str(r['n']) for r in pm['runs'])} paths (seconds per iteration):", "",
              "| part | a (per iteration) | b (per path) |", "|---|---|---|"]
    for part in ("derivatives", "linear", "line_search"):
        lines.append(f"| {part.replace('_', ' ')} | {pm[part]['per_iteration']:.3g} | "
                     f"{pm[part]['per_path_iteration']:.3g} |")
    if not d["measured"]:
        lines += ["", f"The {d['name']}' other costs are the plates' times {d['scale']:.0f} (the ratio of their mean "
                  "pair times): the faces' own runs did not fit into the time the measurement had on this machine."]
    if "dealt_fraction" in pm:
        lines += ["", f"Of the per-path part, {pm['dealt_fraction']:.0%} (the element evaluation: derivatives and line "
                  "search) is counted as dealt over the processes, the linear solves as repeated on every process "
                  "(a low count: their block factorizations and preconditioner solves are dealt too, CG's products "
                  "with the whole Hessian and the vector operations are repeated)."]
    if "mpi_per_iteration" in pm:
        r = pm["mpi_per_iteration"]
        lines += ["", f"Under `mpirun` on this machine (load average {r['load_average']:.1f}, 2 cores, plates): rank 0's "
                  f"wall time per joint Newton iteration {r['ranks_1']:.3g} s with one rank, {r['ranks_2']:.3g} s with "
                  "two; on a machine this loaded the collectives wait for the other rank to be scheduled."]
    p = d["payloads"]
    lines += ["",
              f"Communicated per item ({d['name']}, {d['vertices']} vertices): a pair's result "
              f"{p['pair_result_bytes']} B; a logarithm {p['logarithm_bytes'] / 1e3:.0f} kB; per path and Newton "
              f"iteration of the mean {p['mean_path_iteration_bytes'] / 1e6:.1f} MB (its gradient and Hessian values), "
              f"per path and CG iteration {p['mean_path_cg_bytes'] / 1e3:.0f} kB. Rank 0's journal: "
              f"{journal_seconds * 1e3:.2f} ms per record (append and flush, measured here on the local disk).",
              "",
              "### Assumptions", "",
              f"- Nodes of {CORES_PER_NODE} cores; distances and logarithms one rank per core, one thread each; the "
              f"mean one rank per node with {CORES_PER_NODE} threads at {THREAD_EFFICIENCY:.0%} parallel efficiency.",
              f"- Item costs drawn (seeded) from the measured ones relative to their mean (max / min "
              f"{d['spread_pairs']:.1f} for pairs, {d['spread_logs']:.1f} for logarithms), scaled to the "
              f"{d['name']}' mean; items handed out in index order.",
              f"- Messages: {LATENCY * 1e6:.0f} us latency, {BANDWIDTH / 1e9:.0f} GB/s; rank 0's dispatcher a single "
              f"server, {DISPATCH * 1e6:.0f} us per request and a mean {POLL * 1e3:.1f} ms before it sees a message "
              "(it polls), plus the journal's record per result.",
              f"- The mean: {d['mean_split']['iterations_per_solve']} Newton iterations at K (as measured), half as "
              f"many again at K/2, {MEAN_NEWTON_CG} CG iterations per Newton iteration; its per-path costs the "
              f"plates' fit scaled to this mesh, {d['dealt']:.0%} of them dealt over the processes.",
              f"- PGA's rest (covariance, eigenvectors, principal geodesics) serial on rank 0: "
              f"{d['pga_tail']:.1f} s as for {d['pga_shapes_measured']} shapes (its n^2 covariance "
              "products are not scaled up).",
              "- Not modelled: memory (the mean holds every path's Hessian on every rank), failures, the file "
              "system's contention, stragglers beyond the measured spread.",
              "",
              f"### Predicted wall time ({d['name']}, {d['vertices']} vertices, K = {costs['steps_K']})", "",
              f"One core: 200-shape distance matrix {hms(serial_d200)} (19,900 pairs), 1,000 shapes "
              f"{hms(serial_d1000)} (499,500 pairs).", "",
              "| nodes | cores | distances, 200 shapes | (speed-up) | distances, 1,000 shapes | (speed-up) | "
              "rank 0 busy (1,000) | PGA, 200 shapes | of it the mean | mean's communication share |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['nodes']} | {r['cores']} | {hms(r['d200'])} | {serial_d200 / r['d200']:.0f} | "
                     f"{hms(r['d1000'])} | {serial_d1000 / r['d1000']:.0f} | {r['d1000_busy']:.0%} | "
                     f"{hms(r['pga'])} | {hms(r['pga_mean'])} | {r['pga_mean_comm']:.0%} |")
    best = min(rows, key=lambda r: r["d200"])
    lines += ["",
              "Reading the table: the distance matrices scale almost linearly until the last items' imbalance "
              "(a pair of up to the largest measured cost left running while the others are idle) and rank 0's "
              "per-result journal record, a single server, take over; "
              f"the 200-shape matrix is fastest at {best['nodes']} nodes ({hms(best['d200'])}). The PGA's "
              "geodesic mean does not scale like the items: every process repeats CG's products with the whole "
              "Hessian and receives every path's Hessian values each iteration, so beyond a few nodes its time is "
              "that repeated part and the all-gathers.", ""]
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--costs", default=os.path.join(ROOT, "docs", "scaling_costs.json"))
    parser.add_argument("--page", default=os.path.join(ROOT, "docs", "scaling.md"))
    parser.add_argument("--print", action="store_true", help="print the section instead of writing the page")
    args = parser.parse_args()
    costs = load_costs(args.costs)
    journal_seconds = costs.get("journal_record_seconds", 1e-3)
    d, rows, pairs, logs = study(costs, journal_seconds)
    section = page(costs, d, rows, pairs, logs, journal_seconds)
    if args.print:
        print(section)
        return
    text = open(args.page).read() if os.path.exists(args.page) else ""
    head = text.split(HEADING)[0].rstrip()
    head = head + "\n\n" if head else ""
    with open(args.page, "w") as f:
        f.write(head + section)
    print(f"wrote {args.page}")


if __name__ == "__main__":
    main()
