"""`gaitstudio run`: the JSON contract of DESIGN.md, from the command line."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

TOP_KEYS = {
    "robot": str,
    "gait": str,
    "to": (str, type(None)),
    "mode": str,
    "duration_s": float,
    "dt_s": float,
    "lambda": float,
    "feedforward": str,  # "forward" or "signed"
    "seed": (int, type(None)),  # null: no --seed
    "distance_m": float,
    "fell": bool,
    "unstable_steps": int,
    "min_stability_margin_m": float,
    "transition": (dict, type(None)),
    "search": dict,
    "step_time_us": dict,
    "clamped_support_ticks": (int, type(None)),  # null in physics
    "longest_stall_s": float,
}
TRANSITION_KEYS = {
    "start_s": float,
    "requested_s": float,
    "coupled_after_s": (float, type(None)),
    "target": str,
    "liftoffs": int,
    "leg_stoppage_pct": float,
}
SEARCH_KEYS = {
    "steps": int,
    "first_arrangement_pct": float,
    "within_5_pct": float,
    "within_10_pct": float,
    "max_checked": int,
}


def _run(*args: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-m", "gaitstudio", "run", *args, "--json"],
        capture_output=True,
        text=True,
        timeout=240,
        check=True,
    )
    return json.loads(out.stdout)


def _check(obj: dict, spec: dict) -> None:
    assert set(obj) == set(spec), set(obj) ^ set(spec)
    for key, typ in spec.items():
        value = obj[key]
        ok = isinstance(value, typ) or (typ is float and isinstance(value, int))
        assert ok and not (typ is int and isinstance(value, bool)), (key, value)


def test_run_json_has_every_key_with_sane_values() -> None:
    data = _run("--gait", "tripod", "--to", "wave", "--at", "1.5", "--duration", "4")
    _check(data, TOP_KEYS)
    _check(data["transition"], TRANSITION_KEYS)
    _check(data["search"], SEARCH_KEYS)
    assert set(data["step_time_us"]) == {"median", "p99", "max", "ticks_timed"}
    assert data["step_time_us"]["ticks_timed"] == 4000  # kinematic: every tick one by one
    assert data["mode"] == "kinematic" and data["to"] == "wave"
    assert data["fell"] is False and data["unstable_steps"] == 0
    assert data["distance_m"] > 0.1
    assert data["search"]["steps"] == 4000
    t = data["transition"]
    assert t["start_s"] == pytest.approx(1.5, abs=1e-3)
    assert t["requested_s"] == pytest.approx(2.4 / 6)
    assert t["target"] in ("closest-point", "keyframe")
    assert t["coupled_after_s"] is not None and t["coupled_after_s"] >= t["requested_s"] - 1e-9
    assert 0.0 <= t["leg_stoppage_pct"] <= 100.0
    s = data["search"]
    assert s["first_arrangement_pct"] <= s["within_5_pct"] <= s["within_10_pct"] <= 100.0
    assert (
        data["step_time_us"]["median"] <= data["step_time_us"]["p99"] <= data["step_time_us"]["max"]
    )


def test_run_without_transition_has_null_transition() -> None:
    data = _run("--gait", "tetrapod", "--duration", "1.0", "--dt", "0.002", "--lambda", "5")
    _check(data, TOP_KEYS)
    assert data["transition"] is None and data["to"] is None
    assert data["dt_s"] == 0.002 and data["lambda"] == 5.0
    assert data["search"]["steps"] == 500


def test_run_bad_gait_is_a_clear_error() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "gaitstudio", "run", "--gait", "nosuchgait", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 1
    assert "nosuchgait" in out.stderr and "Traceback" not in out.stderr


def test_clamped_support_and_stall_equal_a_replay_of_the_controller() -> None:
    """The two keys certify judges, recounted from the controller's own
    snapshots on a kinematic run (a transition that clamps support feet at
    the time of writing; the counts must match whatever they are)."""
    import dataclasses

    import numpy as np

    from gaitstudio.control.controller import ControllerParams, GaitController
    from gaitstudio.control.metrics import longest_true_run
    from gaitstudio.gait.files import resolve_gait
    from gaitstudio.gait.phase import on_ground
    from gaitstudio.robot.model import Robot, load_robot_spec
    from gaitstudio.sim.backend import KinematicBackend
    from gaitstudio.sim.runner import RunConfig, run

    robot = Robot(load_robot_spec("daisy"))
    src, dst = resolve_gait("tripod"), resolve_gait("quadruped")
    cfg = RunConfig(gait="tripod", to="quadruped", at_s=2.83, duration_s=5.0)
    result = run(cfg, robot=robot, gaits=(src, dst))
    base = ControllerParams()
    params = ControllerParams(cpg=dataclasses.replace(base.cpg, lam=cfg.lam))
    controller = GaitController(robot, src, params)
    backend = KinematicBackend(robot)
    backend.reset(controller.standing_joint_angles)
    clamped, stalled = 0, []
    for k in range(round(cfg.duration_s / cfg.dt_s)):
        if k == round(cfg.at_s / cfg.dt_s):
            controller.request_transition(dst)
        snap = controller.step(cfg.dt_s)
        controller.observe(backend.step(snap.joint_targets, cfg.dt_s))
        clamped += bool((snap.ik_clamped & on_ground(snap.phases)).any())
        if k >= round(cfg.at_s / cfg.dt_s):
            stalled.append(snap.held or not snap.enabled.any())
    assert result.clamped_support_ticks == clamped
    assert result.longest_stall_s == longest_true_run(np.array(stalled)) * cfg.dt_s
    data = result.as_json_dict()
    assert data["clamped_support_ticks"] == clamped


def test_a_physics_run_searches_with_the_physics_margin() -> None:
    """The controller that drives MuJoCo keeps liftoffs 2 cm inside
    (``ControllerParams.physics_search_margin_m``); a kinematic run keeps
    the 5 mm of the paper's reproduction."""
    from gaitstudio.control.controller import ControllerParams
    from gaitstudio.sim.runner import RunConfig, RunLoop

    params = ControllerParams()
    assert params.for_physics().search_margin_m == params.physics_search_margin_m == 0.02
    assert params.for_physics().with_changes(lam=3.0).search_margin_m == 0.02
    kinematic = RunLoop(RunConfig(gait="tripod", duration_s=0.01))
    physics = RunLoop(RunConfig(gait="tripod", duration_s=0.01, physics=True))
    assert kinematic.controller.params.search_margin_m == params.search_margin_m == 0.005
    assert physics.controller.params.search_margin_m == 0.02
