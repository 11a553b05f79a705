"""The legs panel (web_panels/legs.py): failing a leg synthesises a gait
off the GUI threads and transitions into it; restoring goes back."""

from __future__ import annotations

import math
import time
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import viser

from gaitstudio.sim.sim_loop import RequestTransition
from gaitstudio.web_panels.legs import FAILED, WORKING, LegsPanel, raised_text
from gaitstudio.web_panels.preview_compute import LocalPreviews

LEGS = ("1", "2", "3", "4", "5", "6")


def test_raised_text_reads_the_failed_legs_phases() -> None:
    phases = np.array([math.pi / 2, 4.0, 4.0, 4.0, 4.0, 2 * math.pi + 1.0])
    assert raised_text(phases, LEGS, ()) == ""
    assert raised_text(phases, LEGS, ("1",)) == "Failed: leg 1 raised (1.57 rad)"
    assert raised_text(phases, LEGS, ("2", "6")) == (
        "Failed: leg 2 down (4.00 rad), leg 6 raised (1.00 rad)"
    )


def _wait(predicate: Any, timeout_s: float = 60.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


@pytest.fixture
def panel(robot: Any, library: Any) -> Any:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    posts: list[Any] = []
    shown: list[Any] = []
    gaits = {name: g.for_robot(LEGS) for name, g in library.items()}
    legs = LegsPanel(
        srv.gui, LEGS, posts.append, LocalPreviews(robot), lambda: gaits, shown.append,
        lambda: "tripod",
    )  # fmt: skip
    yield SimpleNamespace(legs=legs, posts=posts, shown=shown, gaits=gaits)
    legs.close()
    srv.stop()


def test_failing_a_leg_walks_a_synthesised_gait_and_restoring_goes_back(panel: Any) -> None:
    legs = panel.legs
    legs.handles.legs[0].value = FAILED
    legs._on_leg(None)  # what the dropdown's update does
    assert _wait(lambda: panel.posts)
    gait = panel.shown[0]
    # the controller's default time (one keyframe interval, or the body's way)
    assert gait.name == "without-1" and panel.posts[0] == RequestTransition(gait, None, "auto")
    np.testing.assert_allclose(gait.keyframes[:, 0], math.pi / 2)
    assert legs.failed == ("1",) and "Walking **without-1**" in legs.status
    phases = np.full(6, 4.0)
    phases[0] = math.pi / 2
    legs.update(SimpleNamespace(controller=SimpleNamespace(phases=phases, gait_name="without-1")))
    assert "leg 1 raised" in legs.handles.status.content
    legs.handles.legs[0].value = WORKING
    legs._on_leg(None)
    assert _wait(lambda: len(panel.posts) == 2)
    back = panel.posts[1]
    assert back.gait is panel.gaits["tripod"] and legs.failed == ()
    assert "back to **tripod**" in legs.status


def test_no_stable_gait_changes_nothing_and_says_why(panel: Any) -> None:
    legs = panel.legs
    legs.request(("1", "3"))
    assert _wait(lambda: "no statically stable gait" in legs.status)
    assert panel.posts == [] and panel.shown == [] and legs.failed == ()
    assert "no swing order of legs 2, 4, 5, 6" in legs.status


def test_dragging_a_failed_legs_gizmo_moves_that_foot_on_the_controller(
    panel: Any, robot: Any, library: Any
) -> None:
    """The gizmo's drag posts one command; run on the controller it puts the
    raised foot 5 cm forward (and a target out of reach is refused there)."""
    from gaitstudio.control.controller import GaitController
    from gaitstudio.errors import ControllerError
    from gaitstudio.sim.sim_loop import Call

    c = GaitController(robot, library["pentapod"])
    for _ in range(3000):
        c.step(0.001)
    foot = c.snapshot().foot_targets_in_body[0]
    panel.legs.drag(0, foot + np.array([0.05, 0.0, 0.0]))
    (command,) = panel.posts
    assert isinstance(command, Call)
    command.fn(c)  # what the sim loop does with it
    snap = c.step(0.001)
    assert snap.foot_targets_in_body[0][0] - foot[0] == pytest.approx(0.05, abs=5e-3)
    panel.legs.drag(0, foot + np.array([2.0, 0.0, 0.0]))
    with pytest.raises(ControllerError, match="cannot reach"):
        panel.posts[-1].fn(c)


def test_a_gizmo_appears_for_the_failed_leg_while_its_gait_runs(panel: Any) -> None:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        legs = LegsPanel(
            srv.gui, LEGS, panel.posts.append, LocalPreviews(None), lambda: panel.gaits,
            panel.shown.append, lambda: "tripod", scene=srv.scene,
        )  # fmt: skip
        legs._failed = ("1",)
        legs.synthesised[("1",)] = "without-1"
        feet = np.zeros((6, 3))
        feet[0] = (0.6, 0.5, -0.1)
        ctrl = SimpleNamespace(
            gait_name="without-1", phases=np.full(6, 4.0), foot_targets_in_body=feet
        )
        legs.update(SimpleNamespace(controller=ctrl, error=None))
        assert set(legs._gizmos) == {0}
        np.testing.assert_allclose(legs._gizmos[0].position, feet[0])
        assert "Drag a failed leg" in legs.handles.status.content
        err = "Traceback...\ngaitstudio.errors.ControllerError: arm: leg 1 cannot reach (2, 0, 0) m"
        legs.update(SimpleNamespace(controller=ctrl, error=err))
        assert "Arm: leg 1 cannot reach" in legs.handles.status.content
        legs.update(
            SimpleNamespace(
                controller=SimpleNamespace(
                    gait_name="tripod", phases=np.full(6, 4.0), foot_targets_in_body=feet
                ),
                error=None,
            )
        )
        assert legs._gizmos == {}  # back on all legs: no arm
        legs.close()
    finally:
        srv.stop()
