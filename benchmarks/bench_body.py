"""Speed of the body translation's geometry: compiled against the Python baseline.

Run: ``.venv/bin/python benchmarks/bench_body.py [--gait tripod] [--repeats 2000]``.
Prints one JSON object, every figure measured in this one process:

- ``predictive_target_us``: one body target (the controller's call, with
  the preferred-point rule) on the stances of one cycle of the gait: the
  compiled :func:`gaitstudio.control.body.predictive_target` against the same target
  composed from :mod:`gaitstudio.geometry.convex` (``_predictive_target_reference``,
  the code it replaced), median [us] and their ratio;
- ``reachable_us``: the reach bound of a body offset (6-step bisection of
  IK calls), compiled against the robot's own IK (``_reachable_generic``);
- ``stability_preview_ms``: the editor's fast stability preview of each
  library gait, median of a few runs [ms].
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable

import numpy as np

from gaitstudio.control.body import _predictive_target_reference, predictive_target
from gaitstudio.control.body_planner import BodyPlanner
from gaitstudio.control.stance_evaluator import StanceEvaluator
from gaitstudio.cpg.generator import CpgState, phases_at_many
from gaitstudio.gait.files import load_library, resolve_gait
from gaitstudio.gait.phase import on_ground
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.studio.stability_preview import stability_preview


def _median_us(calls: list[Callable[[], object]], repeats: int) -> float:
    """Median time [us] of one call, cycling through ``calls``."""
    for call in calls:
        call()
    samples = np.empty(repeats)
    clock = time.perf_counter_ns
    for i in range(repeats):
        call = calls[i % len(calls)]
        start = clock()
        call()
        samples[i] = clock() - start
    return round(float(np.median(samples)) / 1000.0, 2)


def _pair(fast: list[Callable[[], object]], slow: list[Callable[[], object]], repeats: int) -> dict:
    compiled = _median_us(fast, repeats)
    python = _median_us(slow, repeats)
    return {"compiled": compiled, "python": python, "speedup": round(python / compiled, 1)}


def main() -> None:
    """Run the benchmarks and print JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gait", default="tripod")
    ap.add_argument("--repeats", type=int, default=2000)
    args = ap.parse_args()
    robot = Robot(load_robot_spec("daisy"))
    gait = resolve_gait(args.gait, robot.leg_names)
    stances = StanceEvaluator(robot, 1.0)
    com = stances.com(np.asarray(robot.leg_com_contributions(robot.standing_joint_angles)))[:2]

    # stances along one cycle: the feet now and a quarter period later
    theta = phases_at_many(gait, np.arange(24) / 24)
    later = np.roll(theta, -6, axis=0)
    feet = [stances.task_feet(CpgState.at_phases(t)) for t in theta]
    feet_later = [stances.task_feet(CpgState.at_phases(t)) for t in later]
    cases = [
        (f[:, :2], on_ground(t), g[:, :2], on_ground(u))
        for f, t, g, u in zip(feet, theta, feet_later, later, strict=True)
    ]
    results: dict[str, object] = {"gait": gait.name}

    def target(fn: Callable[..., object], case: tuple) -> Callable[[], object]:
        return lambda: fn(*case, preferred_xy=com, margin_m=0.02)

    results["predictive_target_us"] = _pair(
        [target(predictive_target, c) for c in cases],
        [target(_predictive_target_reference, c) for c in cases],
        args.repeats,
    )

    planner = BodyPlanner(robot, stances.task_feet)
    down = [on_ground(t) for t in theta]
    down_later = [on_ground(t) for t in later]
    supports = [
        ((f, d), (g, e)) for f, d, g, e in zip(feet, down, feet_later, down_later, strict=True)
    ]
    angle = np.linspace(0, 2 * math.pi, len(supports), endpoint=False)
    offsets = [0.2 * np.array([math.cos(a), math.sin(a)]) for a in angle]  # mostly out of reach
    results["reachable_us"] = _pair(
        [lambda s=s, o=o: planner._reachable(o, s) for s, o in zip(supports, offsets, strict=True)],
        [
            lambda s=s, o=o: planner._reachable_generic(o, s)
            for s, o in zip(supports, offsets, strict=True)
        ],
        max(args.repeats // 4, 50),
    )

    previews: dict[str, float] = {}
    for name, each in sorted(load_library().items()):
        stability_preview(robot, each)  # warm-up
        runs = []
        for _ in range(5):
            start = time.perf_counter()
            stability_preview(robot, each)
            runs.append(time.perf_counter() - start)
        previews[name] = round(1e3 * float(np.median(runs)), 1)
    results["stability_preview_ms"] = previews
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
