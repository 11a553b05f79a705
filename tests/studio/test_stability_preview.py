"""Stability preview over one cycle: fast model, controller reference, warnings."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.body import BodyParams
from gaitstudio.control.controller import ControllerParams
from gaitstudio.gait.model import Gait
from gaitstudio.robot.model import Robot
from gaitstudio.sim.runner import RunConfig, run
from gaitstudio.studio.preview import PreviewError
from gaitstudio.studio.stability_preview import (
    MAX_CONTROLLER_PERIOD_S,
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
    assert preview.min_margin_m >= ControllerParams().search_margin_m - 1e-9  # the search's
    assert preview.held.any()
    fast = stability_preview(robot, library["hind"], method="fast")
    # the fast model has no leg search: a brief dip just after a liftoff,
    # which the controller removes by delaying the leg, may remain
    assert fast.min_margin_m > -0.01 and fast.held.any()


def _assert_the_preview_is_the_run(robot: Robot, gait: Gait, samples: int) -> None:
    """The preview's margin per sample is the least margin of the ticks of
    ``gaitstudio run`` (kinematic, 1 ms) in that part of the same cycle:
    the cycle from the gait clock's first wrap after two periods to the
    next, binned by the clock."""
    preview = stability_preview(robot, gait, samples=samples)
    assert preview.method == "controller"
    period = gait.period_s
    config = RunConfig(gait=gait.name, duration_s=6.0 * period + 2.0)
    trace = run(config, robot, (gait, None)).trace
    clock, margin = trace.clock_s, trace.margin_m
    warm = int(np.flatnonzero(trace.time_s >= 2.0 * period)[0])  # the start-up's last tick
    wraps = [k for k in range(warm + 1, len(clock)) if clock[k] < clock[k - 1] - 0.5 * period]
    cycle = slice(wraps[0], wraps[1])
    bins = np.minimum((clock[cycle] / period * samples).astype(int), samples - 1)
    expected = np.full(samples, np.inf)
    np.minimum.at(expected, bins, margin[cycle])
    np.testing.assert_array_equal(preview.margin_m, expected)
    held = np.zeros(samples, bool)
    np.logical_or.at(held, bins, ~trace.enabled[cycle].any(axis=1))
    assert (preview.held <= held).all()  # a held tick enables no leg


@pytest.mark.parametrize("name", ["tripod", "quadruped", "hind"])
def test_the_preview_is_the_robots_own_kinematic_run(
    robot: Robot, library: dict, name: str
) -> None:
    """Issue 23 item 3: the editor's preview and the robot agree, exactly
    (the same controller, tick by tick); the fast model misses quadruped's
    least margin by ~16 cm."""
    _assert_the_preview_is_the_run(robot, library[name], 60)
    assert stability_preview(robot, library[name], samples=60, method="fast").method == "fast"


@settings(max_examples=3, deadline=None)
@given(
    rows=st.lists(
        st.lists(st.integers(0, 7).map(lambda k: k * math.pi / 4), min_size=6, max_size=6),
        min_size=2,
        max_size=5,
    ),
    period=st.floats(0.8, 2.5),
    samples=st.integers(8, 90),
)
def test_any_gaits_preview_is_its_kinematic_run(
    robot: Robot, rows: list[list[float]], period: float, samples: int
) -> None:
    """The same over gaits drawn at random (keyframes on the pi/4 grid, any
    period from 0.8 to 2.5 s, any sample count), stable or not."""
    gait = Gait(name="drawn", keyframes=np.array(rows), period_s=period)
    _assert_the_preview_is_the_run(robot, gait, samples)


def test_a_long_period_previews_with_the_fast_model(robot: Robot, library: dict) -> None:
    slow = dataclasses.replace(library["tripod"], period_s=MAX_CONTROLLER_PERIOD_S + 1.0)
    assert stability_preview(robot, slow, samples=24).method == "fast"


def test_unstable_gait_is_named(robot: Robot, library: dict) -> None:
    params = ControllerParams(body=BodyParams(enabled=False), leg_search=False)
    preview = stability_preview(robot, library["hind"], params)
    assert preview.unstable_intervals
    msg = preview.warnings[0]
    assert msg.startswith("unstable from ") and "% of the cycle (keyframe" in msg
    assert "min margin -" in msg


@pytest.mark.parametrize("name", ["tripod", "quadruped"])
def test_fast_method_agrees_with_the_controller(robot: Robot, library: dict, name: str) -> None:
    gait = library[name]
    fast = stability_preview(robot, gait, samples=60, method="fast")
    slow = stability_preview(robot, gait, samples=60)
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


def test_a_gait_the_search_must_hold_back_is_flagged(robot: Robot, library: dict) -> None:
    """Every left leg (1, 3, 5) swinging at once: the controller never lets
    the COM out (its search keeps legs back), so the margin alone would say
    "stable"; the preview flags the moments the robot does not walk the
    gait as drawn. The library's gaits have none once walking."""
    side = Gait("side", np.array([[0.0, math.pi] * 3, [math.pi, 0.0] * 3]), 1.2)
    preview = stability_preview(robot, side, samples=40)
    assert preview.unstable_intervals == () and preview.kept_back.any()
    assert preview.kept_back_intervals and "keeps legs from moving" in preview.warnings[-1]
    for name in ("tripod", "wave", "tetrapod"):
        assert not stability_preview(robot, library[name], samples=40).kept_back.any(), name
