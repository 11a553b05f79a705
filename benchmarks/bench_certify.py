"""Wall time of the kinematic certify sweep (issue 21: 2,160 runs on 2 cores, aim < 5 min).

Usage: ``.venv/bin/python benchmarks/bench_certify.py [--jobs 2] [--phases 24]
[--lambda 0,2,25] [--sources tripod,wave] [--physics] [--out DIR]``

Runs what ``gaitstudio certify`` runs (every ordered library pair x
``--phases`` trigger phases x lambda; ``--sources`` keeps the pairs out of
these source gaits only, for a subset), without the progress bar, and
prints one JSON object: runs, tasks, wall time, wall time per run and the
core time per run (wall x jobs / runs), the pass / fail counts, the
failures per reason and per pair. ``--out`` also writes certify's three
files there.
"""

from __future__ import annotations

import argparse
import json
import re
import time
from collections import Counter
from pathlib import Path

from gaitstudio.gait.files import load_library
from gaitstudio.paper.certify import GaitRef, failures, pairs_of, phases_of, plan_tasks
from gaitstudio.paper.certify_exec import run_tasks
from gaitstudio.paper.certify_report import write_all


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--phases", type=int, default=24)
    ap.add_argument("--lambda", dest="lambdas", default="0,2,25")
    ap.add_argument("--sources", default="", help="comma-separated source gaits (default all)")
    ap.add_argument("--physics", action="store_true")
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    lib = [GaitRef(n, g) for n, g in load_library().items()]
    pairs = pairs_of([], lib)
    if args.sources:
        keep = set(args.sources.split(","))
        pairs = [(a, b) for a, b in pairs if a.name in keep]
    lambdas = tuple(float(x) for x in args.lambdas.split(","))
    tasks = plan_tasks(pairs, phases_of(args.phases), lambdas, args.physics)
    t0 = time.perf_counter()
    results = run_tasks(tasks, args.jobs)
    wall = time.perf_counter() - t0
    rows = [r for res in results for r in res.rows]
    reasons: Counter[str] = Counter()
    per_pair: Counter[str] = Counter()
    for r in rows:
        why = failures(r)
        for w in why:
            reasons[re.sub(r"[-\d.]+", "N", w)] += 1  # numbers out: one key per kind
        if why:
            per_pair[f"{r.from_gait}->{r.to_gait} l={r.lam:g}"] += 1
    if args.out:
        write_all(Path(args.out), results, wall)
    fails = sum(per_pair.values())
    print(json.dumps({
        "mode": "physics" if args.physics else "kinematic",
        "runs": len(rows), "tasks": len(tasks), "jobs": args.jobs,
        "wall_s": round(wall, 1), "wall_per_run_ms": round(1e3 * wall / max(len(rows), 1), 1),
        "core_per_run_ms": round(1e3 * wall * args.jobs / max(len(rows), 1), 1),
        "pass": len(rows) - fails, "fail": fails,
        "failures_by_reason": dict(reasons.most_common()),
        "failing_runs_by_pair": dict(per_pair.most_common()),
    }, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
