"""Controller tick (CPG + search + body translation + IK) over the 20 transitions.

Plain script (not a test): prints one JSON object with the median, p99,
p99.9 and max tick time [us] over every tick of the 20 ordered transitions
among the paper's five gaits (6 s of robot time each on the kinematic
backend, transition requested at 2 s, as ``gaitstudio run`` runs them), the
three worst ticks (pair and tick index: tick 0 is a run's first tick, 2000
the first after the request), and the wall time of the whole sweep [s].

Each tick is timed twice: by the wall clock (``perf_counter``: what a 1 kHz
loop has to meet) and by the thread's CPU time (``thread_time``: the work
the tick did, without the time the OS or the VM took the core away). A
wall-clock spike whose CPU time is small is preemption, not code; the two
are reported side by side (``tick_us`` and ``tick_cpu_us``), and each worst
tick with both.

One transition (hind -> tripod) runs first, untimed, as a control loop
warms up before it drives a robot: the process's first ticks pay numba's
first-call dispatch and the first table builds. Its worst tick is reported
apart (``warmup_max_us``) so the cold start stays visible. Run on an
otherwise idle machine:

    .venv/bin/python benchmarks/bench_controller.py
"""

from __future__ import annotations

import itertools
import json
import time

import numpy as np

from gaitstudio.control.controller import GaitController
from gaitstudio.gait.files import load_library
from gaitstudio.gait.model import Gait
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.sim.backend import KinematicBackend

GAITS = ("tripod", "wave", "tetrapod", "quadruped", "hind")
DT_S = 0.001
TICKS = 6000
REQUEST_TICK = 2000


def _transition(robot: Robot, src: Gait, dst: Gait) -> tuple[np.ndarray, np.ndarray, int]:
    """Wall and CPU time [s] of each controller tick of one run, and its
    unstable ticks."""
    controller = GaitController(robot, src)
    backend = KinematicBackend(robot)
    backend.reset(controller.standing_joint_angles)
    wall = np.empty(TICKS)
    cpu = np.empty(TICKS)
    for k in range(TICKS):
        if k == REQUEST_TICK:
            controller.request_transition(dst)
        w0, c0 = time.perf_counter(), time.thread_time()
        snap = controller.step(DT_S)
        c1, w1 = time.thread_time(), time.perf_counter()
        wall[k], cpu[k] = w1 - w0, c1 - c0
        controller.observe(backend.step(snap.joint_targets, DT_S))
    return wall, cpu, controller.unstable_steps


def _stats(us: np.ndarray) -> dict[str, float]:
    return {
        "median": round(float(np.median(us)), 1),
        "p99": round(float(np.percentile(us, 99)), 1),
        "p99.9": round(float(np.percentile(us, 99.9)), 1),
        "max": round(float(us.max()), 1),
    }


def main() -> None:
    robot = Robot(load_robot_spec("daisy"))
    lib = load_library()
    warm_wall, _, _ = _transition(robot, lib["hind"], lib["tripod"])
    walls: list[np.ndarray] = []
    cpus: list[np.ndarray] = []
    worst: list[tuple[float, float, str, int]] = []
    unstable = 0
    start = time.perf_counter()
    for src, dst in itertools.permutations(GAITS, 2):
        wall, cpu, bad = _transition(robot, lib[src], lib[dst])
        walls.append(wall)
        cpus.append(cpu)
        unstable += bad
        for k in np.argsort(wall)[-3:]:
            worst.append((float(wall[k]) * 1e6, float(cpu[k]) * 1e6, f"{src}->{dst}", int(k)))
    sweep_s = time.perf_counter() - start
    wall_us = np.concatenate(walls) * 1e6
    cpu_us = np.concatenate(cpus) * 1e6
    print(
        json.dumps(
            {
                "transitions": 20,
                "ticks": int(wall_us.size),
                "tick_us": _stats(wall_us),
                "tick_cpu_us": _stats(cpu_us),
                "worst_ticks": [
                    {"us": round(w, 1), "cpu_us": round(c, 1), "pair": pair, "tick": k}
                    for w, c, pair, k in sorted(worst, reverse=True)[:5]
                ],
                "warmup_max_us": round(float(warm_wall.max()) * 1e6, 1),
                "sweep_s": round(sweep_s, 2),
                "unstable_steps": unstable,
            }
        )
    )


if __name__ == "__main__":
    main()
