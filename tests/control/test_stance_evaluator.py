"""Tests of gaitstudio.control.stance_evaluator beyond the compiled-vs-generic
equivalence of tests/control/test_stance.py: the COM, the task map's scale with mu,
the off-ground test of clamped feet."""

from __future__ import annotations

import numpy as np
import pytest

from gaitstudio.control.stance_evaluator import GROUND_TOL_M, StanceEvaluator
from gaitstudio.cpg.generator import CpgState, foot_positions
from gaitstudio.robot.model import Robot


def test_the_com_of_the_parts_is_the_robots(robot: Robot) -> None:
    stances = StanceEvaluator(robot, 1.0)
    q = np.asarray(robot.standing_joint_angles, float) + 0.05
    parts = np.asarray(robot.leg_com_contributions(q), float)
    np.testing.assert_allclose(stances.com(parts), robot.com_in_body(q), atol=1e-12)


def test_the_task_map_follows_mu(robot: Robot) -> None:
    stances = StanceEvaluator(robot, 1.0)
    state = CpgState.at_phases(np.linspace(0.2, 6.0, 6), np.sqrt(2.0))
    unit = stances.task_feet(state)
    stances.set_mu(2.0)
    assert stances.mu == 2.0 and stances.model is not None
    scaled = stances.task_feet(state)
    spec = robot.spec
    expected = foot_positions(
        state, robot.nominal_feet_in_body, spec.stride_length_m, spec.swing_clearance_m, 2.0
    )
    np.testing.assert_allclose(scaled, expected, atol=1e-15)
    assert np.abs(scaled - unit).max() > 0.01  # r = sqrt(2) is the nominal size at mu = 2


def test_only_clamped_feet_above_the_ground_leave_the_support(robot: Robot) -> None:
    stances = StanceEvaluator(robot, 1.0, compiled=False)
    assert stances.model is None
    feet = np.asarray(robot.nominal_feet_in_body, float).copy()
    feet[0, 2] += 2 * GROUND_TOL_M  # lifted and clamped: off the ground
    feet[1, 2] += 2 * GROUND_TOL_M  # lifted but not clamped: IK reached it, still counted
    feet[2, 2] += 0.5 * GROUND_TOL_M  # clamped, within the tolerance
    clamped = np.array([True, False, True, False, False, False])
    assert stances.off_ground(feet, clamped).tolist() == [True] + [False] * 5


def test_a_stance_far_out_of_reach_has_clamped_legs(robot: Robot) -> None:
    stances = StanceEvaluator(robot, 1.0, compiled=False)
    state = CpgState.at_phases(np.full(6, 1.5 * np.pi), 1.0)
    seed = np.asarray(robot.standing_joint_angles, float)
    near = stances(state, np.zeros(2), np.ones(6, bool), seed)
    far = stances(state, np.array([0.4, 0.0]), np.ones(6, bool), seed)
    assert not near.clamped.any() and far.clamped.any()
    assert far.margin_m < near.margin_m
    assert near.margin_m == pytest.approx(
        stances.generic(state, np.zeros(2), np.ones(6, bool), seed).margin_m
    )
