"""A predicted transition is the transition (transition_preview.py)."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaitstudio.control.controller import GaitController
from gaitstudio.errors import ControllerError
from gaitstudio.sim.backend import KinematicBackend
from gaitstudio.studio.transition_preview import (
    TransitionPrediction,
    pack,
    predict_transition,
    unpack,
)

PAIRS = [("tripod", "wave"), ("wave", "tetrapod"), ("tetrapod", "quadruped"), ("tripod", "hind"),
         ("pentapod", "tripod"), ("quadruped", "tetrapod")]  # fmt: skip


def _walk(robot: Any, gait: Any, ticks: int) -> tuple[GaitController, KinematicBackend]:
    c = GaitController(robot, gait)
    b = KinematicBackend(robot)
    c.observe(b.reset(c.standing_joint_angles))
    for _ in range(ticks):
        snap = c.step(0.001)
        c.observe(b.step(snap.joint_targets, 0.001))
    return c, b


def _actual(c: GaitController, b: KinematicBackend, gait: Any, ttime: Any) -> dict[str, Any]:
    """The same request on the controller itself, run as the app runs it."""
    c.request_transition(gait, ttime, "auto")
    status = c.transition
    assert status is not None
    horizon = status.requested_s + 3.0 * gait.period_s + 1.0
    least, unstable = float("inf"), 0
    for _ in range(math.ceil(horizon / 0.001)):  # as predict_transition counts them
        snap = c.step(0.001)
        c.observe(b.step(snap.joint_targets, 0.001))
        least, unstable = min(least, snap.margin_m), unstable + (snap.margin_m < 0)
        if snap.transition is not None and snap.transition.coupled:
            break
    s = c.transition
    assert s is not None
    return {"min_margin_m": least, "unstable_ticks": unstable, "stoppage_pct": s.stoppage_pct,
            "liftoffs": s.liftoffs, "coupled_after_s": s.coupled_after_s}  # fmt: skip


@settings(max_examples=3, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.sampled_from(PAIRS), st.integers(1500, 4500), st.sampled_from([None, 0.001, 0.6]))
def test_the_prediction_for_now_is_the_transition_then_requested(
    robot: Any, library: Any, pair: tuple[str, str], tick: int, ttime: float | None
) -> None:
    src, dst = library[pair[0]], library[pair[1]]
    c, b = _walk(robot, src, tick)
    copied = copy.deepcopy(c, memo={id(robot): robot})
    predicted = predict_transition(copied, dst, ttime, "auto")
    # through the bytes the app sends its worker process: the same
    shipped = predict_transition(unpack(pack(c), robot), dst, ttime, "auto")
    assert shipped == predicted
    actual = _actual(c, b, dst, ttime)
    got = {k: getattr(predicted, k) for k in actual}
    assert got == actual  # exact: the kinematic controller is deterministic
    status = c.transition
    assert status is not None and status.min_margin_m == predicted.min_margin_m
    assert predicted.destination == pair[1]
    assert predicted.line().startswith("Predicted: min margin ")


def test_the_line_says_what_a_user_reads() -> None:
    p = TransitionPrediction("wave", 0.4, 0.0512, 0, 1.234, 3, 0.8, 8.6)
    assert p.line() == (
        "Predicted: min margin 5.1 cm, stoppage 1.2 %, liftoffs 3, coupled after 0.80 s "
        "(a 0.40 s transition)"
    )
    never = TransitionPrediction("hind", 1.1, -0.01, 4, 9.0, 7, None, 8.6)
    assert never.line().endswith("not coupled within 8.6 s (a 1.10 s transition)")


def test_unpack_refuses_other_objects(robot: Any) -> None:
    import pickle

    with pytest.raises(ControllerError, match="not a packed controller"):
        unpack(pickle.dumps({"a": 1}), robot)
    with pytest.raises(ControllerError, match="dt_s"):
        predict_transition(GaitController(robot, _gait(robot)), _gait(robot), dt_s=0.0)


def _gait(robot: Any) -> Any:
    from gaitstudio.gait.files import load_library

    return load_library()["tripod"]
