"""Speed of the robot queries the controller makes every tick, and Daisy's reach.

Run: ``.venv/bin/python benchmarks/bench_robot.py [--robot daisy] [--repeats 20000]``.
Prints one JSON object: per query the median and p99 time of one call [us]
(timed one call at a time with perf_counter_ns), then a reachability summary
of the gait workspace (nominal x +- stride/2, contact z from -standing_height
to clearance above it) with and without body offsets.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import numpy as np

from gaitstudio.robot.model import Robot, load_robot_spec


def _time_us(func: Callable[[], object], repeats: int) -> dict[str, float]:
    """Median and p99 of one call [us]."""
    for _ in range(200):
        func()
    samples = np.empty(repeats)
    clock = time.perf_counter_ns
    for i in range(repeats):
        start = clock()
        func()
        samples[i] = clock() - start
    samples /= 1000.0
    return {
        "median": round(float(np.median(samples)), 2),
        "p99": round(float(np.percentile(samples, 99)), 2),
    }


def _timings(robot: Robot, repeats: int) -> dict[str, dict[str, float]]:
    """Timings of the hot-path queries on a walking-like pose."""
    rng = np.random.default_rng(0)
    feet = robot.nominal_feet_in_body + rng.uniform(-0.05, 0.05, robot.nominal_feet_in_body.shape)
    angles = robot.ik(feet).joint_angles
    return {
        "ik_us": _time_us(lambda: robot.ik(feet), repeats),
        "leg_com_contributions_us": _time_us(lambda: robot.leg_com_contributions(angles), repeats),
        "foot_positions_in_body_us": _time_us(
            lambda: robot.foot_positions_in_body(angles), repeats
        ),
        "com_in_body_us": _time_us(lambda: robot.com_in_body(angles), repeats),
        "ik_numerical_us": _time_us(lambda: robot.ik_numerical(feet), max(repeats // 100, 20)),
    }


def _reach(
    robot: Robot, offsets_m: tuple[float, ...] = (0.0, 0.05, 0.10, 0.15)
) -> dict[str, object]:
    """Share of unreachable (clamped) targets of the gait workspace, per body offset radius."""
    half = robot.spec.stride_length_m / 2
    dxs = np.linspace(-half, half, 15)
    lifts = np.linspace(0.0, robot.spec.swing_clearance_m, 5)
    angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    out: dict[str, object] = {}
    for radius in offsets_m:
        shifts = (
            [np.zeros(2)]
            if radius == 0
            else [radius * np.array([np.cos(a), np.sin(a)]) for a in angles]
        )
        grounded = np.zeros(robot.num_legs)
        raised = np.zeros(robot.num_legs)
        n_ground = n_raised = 0
        for shift in shifts:
            for dx in dxs:
                for lift in lifts:
                    feet = robot.nominal_feet_in_body.copy()
                    feet[:, 0] += dx
                    feet[:, :2] -= shift  # the body moved by +shift
                    feet[:, 2] += lift
                    clamped = robot.ik(feet).clamped
                    if lift == 0.0:
                        grounded += clamped
                        n_ground += 1
                    else:
                        raised += clamped
                        n_raised += 1
        out[f"offset_{radius:.2f}m"] = {
            "legs": list(robot.leg_names),
            "grounded_unreachable_pct": np.round(100 * grounded / n_ground, 1).tolist(),
            "raised_unreachable_pct": np.round(100 * raised / n_raised, 1).tolist(),
        }
    out["max_safe_offset_m"] = _max_safe_offset(robot, dxs)
    return out


def _max_safe_offset(robot: Robot, dxs: np.ndarray) -> dict[str, float]:
    """Largest body offset [m] per direction [deg] keeping all grounded stride feet reachable."""
    result = {}
    for deg in range(0, 360, 45):
        direction = np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg))])
        best = 0.0
        for radius in np.arange(0.0, 0.301, 0.005):
            ok = True
            for dx in dxs:
                feet = robot.nominal_feet_in_body.copy()
                feet[:, 0] += dx
                feet[:, :2] -= radius * direction
                if robot.ik(feet).num_clamped:
                    ok = False
                    break
            if not ok:
                break
            best = float(radius)
        result[str(deg)] = round(best, 3)
    return result


def main() -> None:
    """Print the benchmark JSON."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robot", default="daisy")
    parser.add_argument("--repeats", type=int, default=20000)
    args = parser.parse_args()
    robot = Robot(load_robot_spec(args.robot))
    report = {"robot": robot.spec.name, "closed_form": robot.uses_closed_form}
    report.update(_timings(robot, args.repeats))
    report["reach"] = _reach(robot)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
