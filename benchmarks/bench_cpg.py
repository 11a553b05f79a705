"""Benchmark of the keyframe CPG hot path (plain script, prints JSON).

Times one ``Cpg.step(0.001)`` for a 6-legged gait over many steps, and the
controller's pattern ``propose`` + mask + ``commit``. Target: median <= 30 us.

Usage: ``.venv/bin/python benchmarks/bench_cpg.py [--steps 20000] [--gait wave]``
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from gaitstudio.cpg.generator import Cpg, CpgParams, mask_state
from gaitstudio.gait.files import resolve_gait

DT_S = 0.001


def _stats(samples_s: list[float]) -> dict[str, float]:
    """Median, p99 and max [us] of durations [s]."""
    us = np.asarray(samples_s) * 1e6
    return {
        "median": round(float(np.median(us)), 2),
        "p99": round(float(np.percentile(us, 99)), 2),
        "max": round(float(us.max()), 2),
    }


def bench_step(gait_name: str, steps: int) -> dict[str, float]:
    """Durations of ``step(DT_S)`` [us]."""
    cpg = Cpg(resolve_gait(gait_name), CpgParams())
    for _ in range(1000):  # warm-up, past the start-up convergence
        cpg.step(DT_S)
    clock = time.perf_counter
    samples = []
    for _ in range(steps):
        t0 = clock()
        cpg.step(DT_S)
        samples.append(clock() - t0)
    return _stats(samples)


def bench_propose_commit(gait_name: str, steps: int) -> dict[str, float]:
    """Durations of propose + mask (every 8th step one leg disabled) + commit [us]."""
    cpg = Cpg(resolve_gait(gait_name), CpgParams())
    for _ in range(1000):
        cpg.step(DT_S)
    masks = [np.ones(cpg.gait.num_legs, dtype=bool) for _ in range(8)]
    masks[0][0] = False
    clock = time.perf_counter
    samples = []
    for i in range(steps):
        mask = masks[i % 8]
        t0 = clock()
        proposal = cpg.propose(DT_S)
        if not mask.all():
            proposal = mask_state(proposal, cpg.state, mask)
        cpg.commit(proposal, DT_S)
        samples.append(clock() - t0)
    return _stats(samples)


def bench_predict(gait_name: str, repeats: int) -> dict[str, float]:
    """Durations of ``predict(0.5 s, 0.01 s)`` [us] (50 coarse steps)."""
    cpg = Cpg(resolve_gait(gait_name), CpgParams())
    clock = time.perf_counter
    samples = []
    for _ in range(repeats):
        t0 = clock()
        cpg.predict(0.5, 0.01)
        samples.append(clock() - t0)
        cpg.step(DT_S)
    return _stats(samples)


def bench_cpu_mean(gait_name: str, steps: int) -> float:
    """Mean CPU time (thread clock, insensitive to other processes) of one step [us]."""
    cpg = Cpg(resolve_gait(gait_name), CpgParams())
    for _ in range(1000):
        cpg.step(DT_S)
    t0 = time.thread_time()
    for _ in range(steps):
        cpg.step(DT_S)
    return round((time.thread_time() - t0) / steps * 1e6, 2)


def main() -> None:
    """Run the benchmarks and print one JSON object."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--gait", default="wave")
    args = parser.parse_args()
    result = {
        "gait": args.gait,
        "legs": 6,
        "dt_s": DT_S,
        "steps": args.steps,
        "load_average_1min": round(os.getloadavg()[0], 2),
        "step_us": bench_step(args.gait, args.steps),
        "propose_commit_us": bench_propose_commit(args.gait, args.steps),
        "step_cpu_mean_us": bench_cpu_mean(args.gait, args.steps),
        "predict_0p5s_us": bench_predict(args.gait, 200),
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
