"""Stability preview over one cycle: fast model, controller reference, warnings."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gaitstudio.control.body import BodyParams
from gaitstudio.robot.model import Robot
from gaitstudio.studio.preview import PreviewError
from gaitstudio.studio.stability_preview import (
    StabilityPreview,
    _fast_stability,
    _follow,
    pd_settle_s,
    stability_preview,
)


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
    from gaitstudio.control.body import BodyParams
    from gaitstudio.control.controller import ControllerParams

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


def test_the_pd_settles_within_its_horizon() -> None:
    """From the far edge of its reach, at rest, the body's PD is at its
    target after pd_settle_s (a horizon too short, e.g. a wrong mode rate,
    leaves it short)."""
    for body in (BodyParams(), BodyParams(kp=20.0, kd=3.0), BodyParams(kp=80.0, kd=40.0)):
        reach = body.max_offset_m
        horizon = pd_settle_s(body)
        steps = math.ceil(horizon / 0.005)
        ox, oy, vx, vy = _follow(-reach, 0.0, 0.0, 0.0, reach, 0.0, steps, horizon / steps, body)
        assert math.hypot(ox - reach, oy) < 1e-6, body
        assert math.hypot(vx, vy) < 1e-5, body
        short = math.ceil(0.5 * horizon / 0.005)
        ox, *_ = _follow(-reach, 0.0, 0.0, 0.0, reach, 0.0, short, 0.005, body)
        assert abs(ox - reach) > 1e-6  # half the horizon is not enough


def test_a_very_long_period_costs_no_more_than_a_long_one(robot: Robot, library: dict) -> None:
    """The fast preview integrates the body's PD over at most its settling
    time per sample: the same result as integrating every step, and a
    1e6 s period (a typo) gives the 1e3 s period's margins without 1e6 s of
    steps."""
    from gaitstudio.control.controller_types import ControllerParams

    quadruped = library["quadruped"]
    fraction = np.arange(40) / 40
    params = ControllerParams()
    slow = dataclasses.replace(quadruped, period_s=600.0)
    capped = _fast_stability(robot, slow, params, fraction)
    full = _fast_stability(robot, slow, params, fraction, pd_horizon_s=math.inf)
    np.testing.assert_allclose(capped[0], full[0], atol=1e-7)
    np.testing.assert_allclose(capped[2], full[2], atol=1e-7)
    typo = dataclasses.replace(quadruped, period_s=1e6)
    long = dataclasses.replace(quadruped, period_s=1e3)
    np.testing.assert_allclose(
        _fast_stability(robot, typo, params, fraction)[0],
        _fast_stability(robot, long, params, fraction)[0],
        atol=1e-9,
    )
    preview = stability_preview(robot, typo)
    assert np.isfinite(preview.min_margin_m)
