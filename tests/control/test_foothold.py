"""Foothold adaptation (gaitstudio/control/foothold.py) and the controller's use of it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.foothold import (
    FADE_RAD,
    INWARD_M,
    REACH_MARGIN_M,
    landed,
    landing_point,
    landing_shift,
    shift_weight,
)
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.sim.runner import RunConfig, RunLoop

TWO_PI = 2.0 * math.pi


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot(load_robot_spec("daisy"))


def test_shift_weight_is_whole_in_stance_and_fades_over_the_first_part_of_the_swing() -> None:
    theta = np.array(
        [
            math.pi,
            1.5 * math.pi,
            TWO_PI - 1e-9,
            0.0,
            0.5 * FADE_RAD,
            FADE_RAD,
            0.5 * math.pi,
            0.99 * math.pi,
        ]
    )
    weight = shift_weight(theta)
    np.testing.assert_allclose(weight, [1, 1, 1, 1, 0.5, 0, 0, 0], atol=1e-9)


@given(st.floats(-20.0, 20.0), st.integers(-3, 3))
def test_shift_weight_wraps_and_stays_in_0_1(theta: float, turns: int) -> None:
    a = shift_weight(np.array([theta]))[0]
    b = shift_weight(np.array([theta + turns * TWO_PI]))[0]
    assert 0.0 <= a <= 1.0
    assert a == pytest.approx(b, abs=1e-6)


@given(
    st.lists(st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)), min_size=1, max_size=6),
    st.lists(st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)), min_size=6, max_size=6),
)
def test_landing_shift_moves_the_target_just_past_the_point_reached(
    reached: list[tuple[float, float]], targets: list[tuple[float, float]]
) -> None:
    r = np.array(reached)
    t = np.array(targets[: len(r)])
    moved = t + landing_shift(r, t)
    gap = r - t
    length = np.hypot(gap[:, 0], gap[:, 1])
    for i in range(len(r)):
        if length[i] <= 1e-12:
            np.testing.assert_array_equal(moved[i], t[i])
        else:  # on the line target -> reached, INWARD_M beyond the reached point
            beyond = moved[i] - r[i]
            assert np.hypot(*beyond) == pytest.approx(INWARD_M, rel=1e-6, abs=1e-12)
            assert np.dot(beyond, gap[i]) > 0


def test_landed_is_the_crossing_into_stance() -> None:
    before = np.array([3.1, 3.2, 6.2, 0.1, 3.14, 1.0])
    after = np.array([3.15, 3.25, 0.05, 0.2, 3.1416, 1.1])
    np.testing.assert_array_equal(landed(before, after), [True, False, False, False, True, False])


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 5),
    st.floats(0.05, 0.6),
    st.floats(-math.pi, math.pi),
)
def test_landing_point_is_the_farthest_reachable_point_toward_the_target(
    robot: Robot, leg: int, reach_m: float, heading: float
) -> None:
    """A target put out of reach in any direction: without a margin the
    landing point is on the segment from the nominal foot, IK reaches it,
    and 1 mm farther along the segment it does not (it is the farthest
    point, not merely one); the default stands REACH_MARGIN_M back."""
    anchor = np.asarray(robot.nominal_feet_in_body, float)
    targets = anchor.copy()
    targets[leg, :2] += reach_m * np.array([math.cos(heading), math.sin(heading)])
    if not robot.ik(targets).clamped[leg]:
        return  # still in reach: nothing to adapt
    constants = robot.leg_constants
    assert constants is not None
    edge = landing_point(constants.ik, anchor, targets, leg, margin_m=0.0)
    way = targets[leg, :2] - anchor[leg, :2]
    unit = way / np.linalg.norm(way)
    s = float(np.dot(edge - anchor[leg, :2], way) / np.dot(way, way))
    assert 0.0 <= s < 1.0
    np.testing.assert_allclose(edge, anchor[leg, :2] + s * way, atol=1e-9)
    feet = anchor.copy()
    feet[leg, :2] = edge
    assert not robot.ik(feet).clamped[leg]
    feet[leg, :2] = edge + 1e-3 * unit
    assert robot.ik(feet).clamped[leg]
    # the default stands REACH_MARGIN_M back along the track (not behind the anchor)
    point = landing_point(constants.ik, anchor, targets, leg)
    back = float(np.dot(edge - point, unit))
    assert back == pytest.approx(min(REACH_MARGIN_M, s * np.linalg.norm(way)), abs=1e-9)
    feet[leg, :2] = point
    assert not robot.ik(feet).clamped[leg]


def _hind_to_quadruped(adapt: bool) -> RunLoop:
    """Hind -> quadruped at 0.125 of hind's cycle after its start-up (7.671 s),
    lambda 0: the front leg 1 comes down while the body stands ~0.29 m back,
    held there by the three feet down (the margin pinned at the search's)."""
    loop = RunLoop(RunConfig(gait="hind", to="quadruped", at_s=7.671, duration_s=14.0, lam=0.0))
    loop.controller.set_params(foothold_adaptation=adapt)
    loop.advance()
    return loop


def test_a_foot_that_lands_out_of_reach_stands_where_it_reached() -> None:
    """Without the adaptation leg 1 lands clamped and is dragged at full
    reach for ~0.5 s (523 ticks, 2026-12-25); with it no support foot is
    ever clamped, the transition couples, and the shifts have faded by the
    end (the compiled tick runs again)."""
    loop = _hind_to_quadruped(True)
    adapted = loop.result()
    dragged = _hind_to_quadruped(False).result()
    assert dragged.clamped_support_ticks is not None and dragged.clamped_support_ticks > 300
    assert adapted.clamped_support_ticks == 0
    assert adapted.unstable_steps == 0
    assert adapted.min_margin_m >= 0.005 - 1e-4
    assert adapted.transition is not None and adapted.transition.coupled_after_s is not None
    assert loop.controller.compiled_ready()


def test_a_foothold_on_the_track_never_costs_the_margin_the_search_kept() -> None:
    """Hind -> wave at 8.231 s, lambda 25 (phase 0.375 of the full certify
    sweep): a front foot lands out of reach where its point on the track
    would leave the COM 2.1 mm inside (the search kept 5 mm); it stands
    where the IK's clamp put it instead, and no tick of the run is below
    the search margin or has a clamped support foot (896 before the
    adaptation)."""
    config = RunConfig(
        gait="hind", to="wave", at_s=8.231, duration_s=16.331, lam=25.0, stop_after_coupled_s=0.5
    )
    loop = RunLoop(config)
    loop.advance()
    result = loop.result()
    assert result.clamped_support_ticks == 0
    assert result.min_margin_m >= 0.005 - 1e-6
    assert result.transition is not None and result.transition.coupled


@pytest.mark.parametrize(
    ("source", "dest", "at_s", "lam", "duration_s"),
    [("pentapod", "tetrapod", 5.607, 25.0, 11.107), ("tripod", "hind", 3.06, 2.0, 11.36)],
)
def test_a_landed_foot_stands_inside_its_reach_not_on_its_edge(
    source: str, dest: str, at_s: float, lam: float, duration_s: float
) -> None:
    """Two moments of the full certify sweep where a foot landed on the
    very edge of its reach (or a hair above the ground, in reach there) and
    the body, still moving away, took it out of reach within a tick: 10 and
    2 clamped support ticks with the foot on the edge; none with it
    REACH_MARGIN_M inside, the foot checked on the ground."""
    config = RunConfig(
        gait=source, to=dest, at_s=at_s, duration_s=duration_s, lam=lam, stop_after_coupled_s=0.5
    )
    loop = RunLoop(config)
    loop.advance()
    result = loop.result()
    assert result.clamped_support_ticks == 0
    assert result.unstable_steps == 0
    assert result.transition is not None and result.transition.coupled
