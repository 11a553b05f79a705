"""Physics speed: bare MuJoCo backend vs. the same with the controller in the loop.

Usage: ``.venv/bin/python benchmarks/bench_physics.py [--seconds 3] [--gait tripod]``

Prints one JSON object: steps per second and real-time factor (physics
time per wall time; MuJoCo steps at 1 ms) for

- ``mj_step``: raw ``mujoco.mj_step`` on the same model (no Python state);
- ``bare``: ``MujocoBackend.step`` holding the standing joint targets, one
  1 ms step per call (includes building the BackendState every step, as
  the sim loop does);
- ``bare_walk_replay``: the physics of the walk alone: the joint targets
  the controller sent in a walk, recorded, then replayed open loop into a
  fresh backend (MuJoCo is deterministic: the same steps and contacts);
- ``controller``: the walk from its start-up at a 1 kHz control rate (the
  default of ``run`` and the sim loop) as ``gaitstudio run --physics`` runs
  it: stretches of fast ticks in one compiled call
  (:func:`gaitstudio.sim.physics_batch.fast_ticks`), the other ticks (start-up,
  retargets, searches) one by one;
- ``controller_tick_by_tick``: the same walk with every tick one by one,
  ``GaitController.step`` + ``MujocoBackend.step`` + ``GaitController.observe``
  (the web app's sim loop);
- ``multi_rate``: the same at lower control rates (``--control-hz``), the
  physics still at 1 ms: ``MujocoBackend.step(targets, dt)`` runs
  ``dt / 1 ms`` MuJoCo steps per control tick, against bare backends
  stepped the same way,

and the ratios (physics steps/s with the controller) / (bare steps/s) for
each (``ratio_tick_by_tick_over_bare`` for the tick-by-tick loop):
``ratio_controller_over_replay`` is the controller's overhead against
the physics cost itself (>= 0.5: the controller costs no more than the
physics of the walk it drives); ``ratio_controller_over_bare`` is against
the standing robot, whose few still contacts cost MuJoCo less than a walk;
and

- ``walk_split``: the walk at each control rate with every tick timed in
  two parts, controller vs backend (MuJoCo stepping the walking robot, and
  the read-out): the controller's overhead against the physics cost itself.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import mujoco
import numpy as np

from gaitstudio.control.controller import GaitController
from gaitstudio.gait.files import resolve_gait
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.sim.physics import MujocoBackend, PhysicsParams
from gaitstudio.sim.physics_batch import MAX_TICKS, FastRecord, fast_ticks

#: the control tick of the default loop [s] (MuJoCo's step is 1 ms too)
DT_S = 0.001


def _rate(step: Callable[[], object], seconds: float) -> tuple[int, float]:
    """Run ``step`` (returning the steps it took as an int, else one) for about
    ``seconds`` of wall time after a warm-up; (steps, wall seconds)."""
    for _ in range(50):  # warm-up
        step()
    n, t0 = 0, time.perf_counter()
    while True:
        for _ in range(100):
            done = step()
            n += done if isinstance(done, int) else 1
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


def _walk(
    robot: Robot, gait: str, control_dt_s: float, seconds: float, batched: bool = True
) -> dict[str, object]:
    """The walk at ``control_dt_s`` from its start-up: steps/s of MuJoCo.
    ``batched``: as ``gaitstudio run --physics`` runs it (stretches of fast
    ticks in one compiled call, :func:`gaitstudio.sim.physics_batch.fast_ticks`,
    the other ticks one by one); else every tick one by one, as the web
    app's sim loop does."""
    controller = GaitController(robot, resolve_gait(gait, robot.leg_names))
    walker = MujocoBackend(robot)
    walker.reset(controller.standing_joint_angles)
    start = walker.state().base_position_in_world.copy()
    record = FastRecord.empty(MAX_TICKS, robot.num_legs)

    def tick() -> int:
        if batched:
            done = fast_ticks(controller, walker, control_dt_s, MAX_TICKS, record).ticks
            if done:
                return done
        snap = controller.step(control_dt_s)
        controller.observe(walker.step(snap.joint_targets, control_dt_s))
        return 1

    ticks, wall = _rate(tick, seconds)
    substeps = max(1, round(control_dt_s / walker.timestep_s))
    end = walker.state()
    travel = end.base_position_in_world - start
    return _entry(
        ticks * substeps,
        wall,
        {
            "control_hz": round(1.0 / control_dt_s, 1),
            "gait": gait,
            "sim_s": round(ticks * substeps * DT_S, 3),
            "distance_m": round(float(np.linalg.norm(travel[:2])), 3),
            "fell": end.fell,
        },
    )


def _split(robot: Robot, gait: str, control_dt_s: float, seconds: float) -> dict[str, object]:
    """The walk of :func:`_walk` with each tick timed in two parts: the
    controller (``step`` + ``observe``) and the backend (``MujocoBackend.step``,
    i.e. MuJoCo stepping the *walking* robot plus the state read-out). This
    is "controller overhead vs the physics cost itself"; the bare backend
    holds a standing robot, whose contacts cost MuJoCo less than walking."""
    controller = GaitController(robot, resolve_gait(gait, robot.leg_names))
    walker = MujocoBackend(robot)
    walker.reset(controller.standing_joint_angles)
    clock = time.perf_counter
    for _ in range(50):
        controller.observe(walker.step(controller.step(control_dt_s).joint_targets, control_dt_s))
    ctrl_s = phys_s = 0.0
    ticks = 0
    end = clock() + seconds
    while clock() < end:
        t0 = clock()
        targets = controller.step(control_dt_s).joint_targets
        t1 = clock()
        state = walker.step(targets, control_dt_s)
        t2 = clock()
        controller.observe(state)
        ctrl_s += (t1 - t0) + (clock() - t2)
        phys_s += t2 - t1
        ticks += 1
    return {
        "control_hz": round(1.0 / control_dt_s, 1),
        "ticks": ticks,
        "controller_us_per_tick": round(1e6 * ctrl_s / ticks, 1),
        "physics_us_per_tick": round(1e6 * phys_s / ticks, 1),
        "controller_over_physics": round(ctrl_s / phys_s, 3),
    }


def _replay(robot: Robot, gait: str, control_dt_s: float, seconds: float) -> dict[str, object]:
    """The physics of the walk alone: the joint targets of the walk at
    ``control_dt_s``, recorded first, replayed open loop into a fresh
    backend (MuJoCo is deterministic, so the robot takes the same steps and
    contacts as with the controller). Its steps/s against :func:`_walk`'s
    is "the controller's overhead against the physics cost itself"."""
    controller = GaitController(robot, resolve_gait(gait, robot.leg_names))
    recorder = MujocoBackend(robot)
    recorder.reset(controller.standing_joint_angles)
    substeps = max(1, round(control_dt_s / recorder.timestep_s))
    targets = []
    for _ in range(max(1000, int(seconds * 20_000 / substeps))):  # ~1 s of wall per 20k steps
        snap = controller.step(control_dt_s)
        targets.append(snap.joint_targets)
        controller.observe(recorder.step(snap.joint_targets, control_dt_s))
    backend = MujocoBackend(robot)
    backend.reset(controller.standing_joint_angles)
    step = backend.step
    t0 = time.perf_counter()
    for joint_targets in targets:
        step(joint_targets, control_dt_s)
    wall = time.perf_counter() - t0
    ticks = len(targets)
    end = backend.state()
    return _entry(
        ticks * substeps, wall, {"fell": end.fell, "sim_s": round(ticks * substeps * DT_S, 3)}
    )


def _bare(robot: Robot, control_dt_s: float, seconds: float) -> dict[str, object]:
    """A backend holding the standing targets, stepped per control tick."""
    backend = MujocoBackend(robot)
    stand = np.array(robot.standing_joint_angles)
    ticks, wall = _rate(lambda: backend.step(stand, control_dt_s), seconds)
    substeps = max(1, round(control_dt_s / backend.timestep_s))
    return _entry(ticks * substeps, wall, {"fell": backend.state().fell})


def _ratio(walk: dict[str, object], bare: dict[str, object]) -> float:
    return round(float(walk["steps_per_s"]) / float(bare["steps_per_s"]), 3)  # type: ignore[arg-type]


def main() -> None:
    """Run the benchmarks and print JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--gait", default="tripod")
    ap.add_argument(
        "--control-hz", default="500,200", help="lower control rates to measure too (comma list)"
    )
    args = ap.parse_args()
    robot = Robot(load_robot_spec("daisy"))
    results: dict[str, object] = {"timestep_s": PhysicsParams().timestep_s}

    backend = MujocoBackend(robot)
    model, data = backend.model, backend.data
    steps, wall = _rate(lambda: mujoco.mj_step(model, data), args.seconds)
    results["mj_step"] = _entry(steps, wall)

    bare = _bare(robot, DT_S, args.seconds)
    walk = _walk(robot, args.gait, DT_S, args.seconds)
    one_by_one = _walk(robot, args.gait, DT_S, args.seconds, batched=False)
    replay = _replay(robot, args.gait, DT_S, args.seconds)
    results["bare"] = bare
    results["bare_walk_replay"] = replay
    results["controller"] = walk
    results["controller_tick_by_tick"] = one_by_one
    results["ratio_controller_over_bare"] = _ratio(walk, bare)
    results["ratio_controller_over_replay"] = _ratio(walk, replay)
    results["ratio_tick_by_tick_over_bare"] = _ratio(one_by_one, bare)
    results["controller_us_per_tick"] = round(
        1e6 / float(walk["steps_per_s"]) - 1e6 / float(bare["steps_per_s"]),
        1,  # type: ignore[arg-type]
    )
    rows = []
    for hz in (float(h) for h in args.control_hz.split(",") if h.strip()):
        bare_hz = _bare(robot, 1.0 / hz, args.seconds)
        walk_hz = _walk(robot, args.gait, 1.0 / hz, args.seconds)
        replay_hz = _replay(robot, args.gait, 1.0 / hz, args.seconds)
        rows.append(
            {"control_hz": hz, "bare": bare_hz, "bare_walk_replay": replay_hz,
             "controller": walk_hz, "ratio_controller_over_bare": _ratio(walk_hz, bare_hz),
             "ratio_controller_over_replay": _ratio(walk_hz, replay_hz)}
        )  # fmt: skip
    results["multi_rate"] = rows
    rates = [DT_S] + [1.0 / float(h) for h in args.control_hz.split(",") if h.strip()]
    results["walk_split"] = [_split(robot, args.gait, dt, args.seconds) for dt in rates]
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
