"""Physics speed: bare MuJoCo backend vs. the same with the controller in the loop.

Usage: ``.venv/bin/python benchmarks/bench_physics.py [--seconds 3] [--gait tripod]``

Prints one JSON object: steps per second and real-time factor (sim time per
wall time at a 1 ms control tick) for

- ``bare``: ``MujocoBackend.step`` holding the standing joint targets
  (includes building the BackendState every tick, as the sim loop does);
- ``mj_step``: raw ``mujoco.mj_step`` on the same model (no Python state);
- ``controller``: ``GaitController.step`` + ``MujocoBackend.step`` walking
  the gait (if ``gaitstudio.controller`` imports),

and the ratio bare / controller.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import mujoco
import numpy as np

from gaitstudio.physics import MujocoBackend, PhysicsParams
from gaitstudio.robot import Robot, load_robot_spec

DT_S = 0.001


def _rate(step: Callable[[], object], seconds: float) -> tuple[int, float]:
    """Run ``step`` for about ``seconds`` of wall time; (steps, wall seconds)."""
    for _ in range(50):  # warm-up
        step()
    n, t0 = 0, time.perf_counter()
    while True:
        for _ in range(100):
            step()
        n += 100
        wall = time.perf_counter() - t0
        if wall >= seconds:
            return n, wall


def _entry(steps: int, wall: float, extra: dict[str, object] | None = None) -> dict[str, object]:
    rate = steps / wall
    out: dict[str, object] = {
        "steps": steps,
        "wall_s": round(wall, 3),
        "steps_per_s": round(rate, 1),
        "real_time_factor": round(rate * DT_S, 2),
    }
    out.update(extra or {})
    return out


def main() -> None:
    """Run the benchmarks and print JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--gait", default="tripod")
    args = ap.parse_args()
    robot = Robot(load_robot_spec("daisy"))
    results: dict[str, object] = {"dt_s": DT_S, "timestep_s": PhysicsParams().timestep_s}

    backend = MujocoBackend(robot)
    stand = np.array(robot.standing_joint_angles)
    steps, wall = _rate(lambda: backend.step(stand, DT_S), args.seconds)
    results["bare"] = _entry(steps, wall, {"fell": backend.state().fell})

    model, data = backend.model, backend.data
    steps, wall = _rate(lambda: mujoco.mj_step(model, data), args.seconds)
    results["mj_step"] = _entry(steps, wall)

    try:
        from gaitstudio.controller import GaitController
        from gaitstudio.gait_files import resolve_gait
    except ImportError as exc:  # controller not written yet
        results["controller"] = {"skipped": str(exc)}
    else:
        controller = GaitController(robot, resolve_gait(args.gait, robot.leg_names))
        walker = MujocoBackend(robot)
        walker.reset(controller.standing_joint_angles)
        start = walker.state().base_position_in_world.copy()

        def tick() -> None:
            snap = controller.step(DT_S)
            walker.step(snap.joint_targets, DT_S)

        steps, wall = _rate(tick, args.seconds)
        end = walker.state()
        travel = end.base_position_in_world - start
        results["controller"] = _entry(
            steps,
            wall,
            {
                "gait": args.gait,
                "sim_s": round(steps * DT_S, 3),
                "distance_m": round(float(np.linalg.norm(travel[:2])), 3),
                "fell": end.fell,
            },
        )
        bare = results["bare"]["steps_per_s"]  # type: ignore[index]
        results["ratio_bare_over_controller"] = round(bare / (steps / wall), 2)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
