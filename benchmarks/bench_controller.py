"""Controller tick (CPG + search + body translation + IK) over the 20 transitions.

Plain script (not a test): prints one JSON object with the median, p99,
p99.9 and max tick time [us] over every tick of the 20 ordered transitions
among the paper's five gaits (6 s of robot time each, transition at 2 s),
the three worst ticks (pair and tick index: tick 0 is a run's first tick,
2000 the request's), and the wall time of the whole sweep [s]. One
transition (hind -> tripod) runs first, untimed, as a control loop warms up
before it drives a robot: the process's first ticks pay numba's first-call
dispatch and the first table builds. Its worst tick is reported apart
(``warmup_max_us``) so the cold start stays visible. Run on an otherwise
idle machine:

    .venv/bin/python benchmarks/bench_controller.py
"""

from __future__ import annotations

import itertools
import json
import time

import numpy as np

from gaitstudio.gait.files import load_library
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.sim.runner import RunConfig, run

GAITS = ("tripod", "wave", "tetrapod", "quadruped", "hind")


def main() -> None:
    robot = Robot(load_robot_spec("daisy"))
    lib = load_library()
    warmup = run(
        RunConfig(gait="hind", to="tripod", at_s=2.0, duration_s=6.0),
        robot=robot, gaits=(lib["hind"], lib["tripod"]),
    )  # fmt: skip
    ticks: list[np.ndarray] = []
    worst: list[tuple[float, str, int]] = []
    unstable = 0
    start = time.perf_counter()
    for src, dst in itertools.permutations(GAITS, 2):
        cfg = RunConfig(gait=src, to=dst, at_s=2.0, duration_s=6.0)
        result = run(cfg, robot=robot, gaits=(lib[src], lib[dst]))
        ticks.append(result.trace.step_time_s)
        unstable += result.unstable_steps
        k = int(np.argmax(result.trace.step_time_s))
        worst.append((float(result.trace.step_time_s[k]) * 1e6, f"{src}->{dst}", k))
    sweep_s = time.perf_counter() - start
    us = np.concatenate(ticks) * 1e6
    print(
        json.dumps(
            {
                "transitions": 20,
                "ticks": int(us.size),
                "tick_us": {
                    "median": round(float(np.median(us)), 1),
                    "p99": round(float(np.percentile(us, 99)), 1),
                    "p99.9": round(float(np.percentile(us, 99.9)), 1),
                    "max": round(float(us.max()), 1),
                },
                "worst_ticks": [
                    {"us": round(t, 1), "pair": pair, "tick": k}
                    for t, pair, k in sorted(worst, reverse=True)[:3]
                ],
                "warmup_max_us": round(float(warmup.trace.step_time_s.max()) * 1e6, 1),
                "sweep_s": round(sweep_s, 2),
                "unstable_steps": unstable,
            }
        )
    )


if __name__ == "__main__":
    main()
