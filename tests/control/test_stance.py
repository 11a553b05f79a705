"""Tests of gaitstudio.control.stance: the compiled stance equals the step-by-step
generic one (StanceEvaluator.generic, any robot's reference), clamped legs
included, and a whole controller run is the same with either."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.controller import GaitController
from gaitstudio.control.stance import planar_stance, support_of
from gaitstudio.control.stance_evaluator import StanceEvaluator
from gaitstudio.cpg.generator import CpgState
from gaitstudio.gait.model import Gait
from gaitstudio.robot.leg_kinematics import NonFiniteError
from gaitstudio.robot.model import Robot


@pytest.fixture(scope="module")
def stances(robot: Robot) -> StanceEvaluator:
    return StanceEvaluator(robot, 1.0)


def _generic(stances: StanceEvaluator, state: CpgState, off: np.ndarray, mask: np.ndarray) -> tuple:
    return stances.generic(state, off, mask, stances.robot.standing_joint_angles)


def _assert_same(a: tuple, b: tuple) -> None:
    for name, x, y in zip(a._fields, a, b, strict=True):  # type: ignore[attr-defined]
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-12, err_msg=name)


@settings(max_examples=80, deadline=None)
@given(
    st.lists(st.floats(0.0, 2 * np.pi), min_size=6, max_size=6),
    st.lists(st.floats(0.3, 1.8), min_size=6, max_size=6),
    st.tuples(st.floats(-0.25, 0.25), st.floats(-0.25, 0.25)),
    st.lists(st.booleans(), min_size=6, max_size=6),
)
def test_planar_stance_equals_the_generic_one(
    stances: StanceEvaluator,
    theta: list[float],
    r: list[float],
    offset: tuple[float, float],
    grounded: list[bool],
) -> None:
    state = CpgState.at_phases(np.array(theta), np.array(r))
    off = np.array(offset)
    mask = np.array(grounded)
    model = stances.model
    assert model is not None
    fast = planar_stance(model, state.x, state.y, off, mask)
    _assert_same(fast, _generic(stances, state, off, mask))
    _assert_same(stances(state, off, mask, np.zeros((6, 3))), fast)  # the call is the kernel


def test_a_changed_mu_rebuilds_the_stance_model(robot: Robot, library: dict[str, Gait]) -> None:
    """The task map scales with 1/sqrt(mu): set_params must reach the kernel."""
    controller = GaitController(robot, library["wave"])
    controller.set_params(mu=2.5)
    state = CpgState.at_phases(np.linspace(0.3, 5.9, 6), np.sqrt(2.5))
    off, mask = np.array([0.01, -0.02]), np.ones(6, bool)
    model = controller._stances.model
    assert model is not None
    fast = planar_stance(model, state.x, state.y, off, mask)
    _assert_same(fast, _generic(controller._stances, state, off, mask))
    unit = StanceEvaluator(robot, 1.0).model
    assert unit is not None  # with mu = 1 the same state would put the feet elsewhere
    other = planar_stance(unit, state.x, state.y, off, mask)
    assert np.abs(other.feet - fast.feet).max() > 0.01


@pytest.mark.parametrize("offset", [(0.4, 0.0), (0.8, 0.0), (-0.6, 0.0), (0.0, 0.6), (0.5, 0.5)])
def test_out_of_reach_feet_are_clamped_on_the_ground_and_carry(
    stances: StanceEvaluator, offset: tuple[float, float]
) -> None:
    """A body far off its feet: the stance feet out of reach are clamped at
    their own height, nearer the hips, so they still carry the robot (a
    clamp that lifts a foot would take its support: support_of's rule,
    tested below)."""
    state = CpgState.at_phases(np.full(6, 1.5 * np.pi), 1.0)
    model = stances.model
    assert model is not None
    off = np.array(offset)
    far = planar_stance(model, state.x, state.y, off, np.ones(6, bool))
    assert far.clamped.any()
    np.testing.assert_allclose(far.feet[:, 2], stances.nominal[:, 2], atol=1e-9)
    np.testing.assert_array_equal(far.support, True)
    _assert_same(far, _generic(stances, state, off, np.ones(6, bool)))
    with pytest.raises(NonFiniteError):
        planar_stance(model, state.x, state.y, np.array([np.nan, 0.0]), np.ones(6, bool))


def test_a_run_is_the_same_with_the_generic_stance(robot: Robot, library: dict[str, Gait]) -> None:
    fast = GaitController(robot, library["quadruped"])
    generic = GaitController(robot, library["quadruped"])
    generic._stances = StanceEvaluator(robot, 1.0, compiled=False)  # every stance step by step
    assert generic._stances.model is None
    for tick in range(2500):
        if tick == 700:  # a live transition that needs the search and holds
            fast.request_transition(library["hind"])
            generic.request_transition(library["hind"])
        a, b = fast.step(0.001), generic.step(0.001)
        np.testing.assert_allclose(a.joint_targets, b.joint_targets, rtol=0, atol=1e-9)
        assert a.margin_m == pytest.approx(b.margin_m, abs=1e-9)
        np.testing.assert_array_equal(a.enabled, b.enabled)
    assert fast.search_stats == generic.search_stats
    assert fast.search_stats.steps > fast.search_stats.first_count + 100  # the search worked
    assert fast.held_s > 0.1


def test_support_drops_only_clamped_feet_above_the_ground() -> None:
    nominal = np.zeros((4, 3))
    feet = np.array([[0, 0, 0.01], [0, 0, 0.01], [0, 0, 0.001], [0, 0, 0.01]], float)
    clamped = np.array([True, False, True, True])
    grounded = np.array([True, True, True, False])
    out = np.empty(4, bool)
    support_of(feet, clamped, nominal, 0.002, grounded, out)
    np.testing.assert_array_equal(out, [False, True, True, False])
