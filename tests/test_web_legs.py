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

from gaitstudio.sim_loop import RequestTransition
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
    assert gait.name == "without-1" and panel.posts[0] == RequestTransition(
        gait, gait.period_s / gait.num_keyframes, "auto"
    )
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
