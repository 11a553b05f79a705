"""Stability preview over one cycle: fast model, controller reference, warnings."""

from __future__ import annotations

import pytest

from gaitstudio.preview import PreviewError
from gaitstudio.robot import Robot
from gaitstudio.stability_preview import StabilityPreview, stability_preview


def test_tripod_stability_preview(robot: Robot, library: dict) -> None:
    preview = stability_preview(robot, library["tripod"])
    assert isinstance(preview, StabilityPreview)
    assert preview.fraction.shape == preview.margin_m.shape == preview.held.shape == (120,)
    assert preview.body_free_margin_m.shape == (120,)
    assert preview.unstable_intervals == ()
    assert preview.warnings == ()
    assert preview.min_margin_m > 0.0
    assert preview.min_body_free_margin_m > 0.0


def test_quadruped_needs_the_body(robot: Robot, library: dict) -> None:
    preview = stability_preview(robot, library["quadruped"])
    assert preview.min_body_free_margin_m <= 0.005  # the COM sits on an edge
    assert preview.min_margin_m > preview.min_body_free_margin_m
    assert preview.unstable_intervals == ()


def test_hind_body_free_warnings(robot: Robot, library: dict) -> None:
    preview = stability_preview(robot, library["hind"])
    assert preview.body_free_unstable_intervals
    assert preview.min_body_free_margin_m < -0.1
    # the fast model has no leg search: a brief dip just after a liftoff,
    # which the controller removes by delaying the leg, may remain
    assert preview.min_margin_m > -0.01
    assert preview.held.any()


def test_unstable_gait_is_named(robot: Robot, library: dict) -> None:
    from gaitstudio.body import BodyParams
    from gaitstudio.controller import ControllerParams

    params = ControllerParams(body=BodyParams(enabled=False))
    preview = stability_preview(robot, library["hind"], params)
    assert preview.unstable_intervals
    msg = preview.warnings[0]
    assert msg.startswith("unstable from ") and "% of the cycle (keyframe" in msg
    assert "min margin -" in msg


@pytest.mark.parametrize("name", ["tripod", "quadruped"])
def test_fast_method_agrees_with_the_controller(robot: Robot, library: dict, name: str) -> None:
    gait = library[name]
    fast = stability_preview(robot, gait, samples=60)
    slow = stability_preview(robot, gait, samples=60, method="controller", tick_s=0.005)
    assert slow.unstable_intervals == () and fast.unstable_intervals == ()
    assert slow.min_margin_m > 0.0 and fast.min_margin_m > 0.0


def test_stability_bad_arguments(robot: Robot, library: dict) -> None:
    with pytest.raises(PreviewError):
        stability_preview(robot, library["tripod"], samples=2)
    with pytest.raises(PreviewError):
        stability_preview(robot, library["tripod"], method="magic")
