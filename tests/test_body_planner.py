"""BodyPlanner: when the body target is recomputed, where it points, and holds."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gaitstudio.body import BodyParams, lift_xy
from gaitstudio.body_planner import BodyPlanner, _safe_point, _swinging
from gaitstudio.cpg import Cpg, CpgParams, CpgState, foot_positions
from gaitstudio.gait import Gait, load_library
from gaitstudio.phase import on_ground
from gaitstudio.robot import Robot, load_robot_spec

SQUARE = np.array([[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]])


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot(load_robot_spec("daisy"))


@pytest.fixture(scope="module")
def library() -> dict[str, Gait]:
    return load_library()


class _Setup:
    """A planner, a CPG standing at mid-stance, and the standing COM."""

    def __init__(self, robot: Robot, gait: Gait) -> None:
        spec = robot.spec
        nominal = np.asarray(robot.nominal_feet_in_body, float)
        mu = CpgParams().mu

        def task_feet(state: CpgState) -> np.ndarray:
            return foot_positions(state, nominal, spec.stride_length_m, spec.swing_clearance_m, mu)

        self.task_feet = task_feet
        gait = gait.for_robot(robot.leg_names)
        start = CpgState.at_phases(np.full(robot.num_legs, 1.5 * math.pi))
        self.cpg = Cpg(gait, CpgParams(), state=start)
        self.cpg.request_transition(gait, gait.period_s / gait.num_keyframes)
        parts = np.asarray(robot.leg_com_contributions(robot.standing_joint_angles))
        com = (np.asarray(robot.base_com_contribution) + parts.sum(axis=0)) / robot.mass_kg
        self.com_xy = com[:2]
        self.planner = BodyPlanner(robot, task_feet)
        self.contacts = np.ones(robot.num_legs, bool)

    def update(
        self, params: BodyParams, time_s: float, offset: np.ndarray, margin_m: float = 0.5
    ) -> None:
        """One planner update; ``margin_m``: the current stance's margin (Daisy
        standing: ~0.55 m; below ``hold_margin_m`` the target is first made
        safe for the current stance)."""
        self.planner.update(
            params, self.cpg, time_s, offset, np.zeros(2), self.com_xy, margin_m, self.contacts
        )


def test_disabled_body_translation_targets_the_centre_and_never_holds(
    robot: Robot, library: dict[str, Gait]
) -> None:
    s = _Setup(robot, library["wave"])
    s.update(BodyParams(), 0.0, np.zeros(2))
    s.planner.holding = True
    s.update(BodyParams(enabled=False), 0.001, np.zeros(2))
    assert not s.planner.holding
    assert np.array_equal(s.planner.target, np.zeros(2))


def test_target_is_reachable_and_recomputed_only_when_due(
    robot: Robot, library: dict[str, Gait]
) -> None:
    params = BodyParams()
    s = _Setup(robot, library["wave"])
    s.update(params, 0.0, np.zeros(2))
    target, geometry = s.planner.target.copy(), s.planner.geometry
    assert geometry is not None and np.all(np.isfinite(target))
    assert np.linalg.norm(target) > 1e-3  # the wave's first liftoff needs a shift
    # every foot on the ground now stays within reach with the body there
    feet = s.task_feet(s.cpg.state) - lift_xy(target)
    assert not np.any(robot.ik(feet).clamped & on_ground(s.cpg.state.theta))
    # same keyframe, before update_period_s: nothing is recomputed
    s.update(params, 0.5 * params.update_period_s, np.zeros(2))
    assert s.planner.geometry is geometry
    # after invalidate() it is, at once
    s.planner.invalidate()
    s.update(params, 0.5 * params.update_period_s, np.zeros(2))
    assert s.planner.geometry is not geometry
    np.testing.assert_allclose(s.planner.target, target, atol=1e-12)
    # and when the period is over
    geometry = s.planner.geometry
    s.update(params, 1.5 * params.update_period_s, np.zeros(2))
    assert s.planner.geometry is not geometry


def test_hold_starts_far_from_target_and_ends_when_settled_or_timed_out(
    robot: Robot, library: dict[str, Gait]
) -> None:
    params = BodyParams()
    s = _Setup(robot, library["wave"])
    s.update(params, 0.0, np.zeros(2))
    assert s.planner.holding  # the body is far from a target the COM needs
    target = s.planner.target.copy()
    # still far away: the hold goes on until max_hold_s ...
    s.update(params, 0.5 * params.max_hold_s, np.zeros(2))
    assert s.planner.holding
    s.update(params, params.max_hold_s + 1e-3, np.zeros(2))
    assert not s.planner.holding
    # ... or ends as soon as the body has settled on its target
    s = _Setup(robot, library["wave"])
    s.update(params, 0.0, np.zeros(2))
    assert s.planner.holding
    s.update(params, 0.01, target)
    assert not s.planner.holding
    # a threshold larger than any gap never holds
    s = _Setup(robot, library["wave"])
    s.update(dataclasses.replace(params, hold_threshold_m=10.0), 0.0, np.zeros(2))
    assert not s.planner.holding


def test_safe_point_is_inside_the_shrunk_polygon_nearest_the_com() -> None:
    fallback = np.array([9.0, 9.0])
    # COM outside, right of the square: nearest point of the square shrunk by 2 cm
    p = _safe_point(SQUARE, np.array([0.3, 0.0]), 0.02, fallback)
    np.testing.assert_allclose(p, [0.08, 0.0], atol=1e-9)
    # a COM already deep inside stays where it is
    np.testing.assert_allclose(_safe_point(SQUARE, np.zeros(2), 0.02, fallback), [0, 0])
    # fewer than 3 feet: no polygon, the fallback
    assert np.array_equal(_safe_point(SQUARE[:2], np.zeros(2), 0.02, fallback), fallback)


def test_swinging_means_in_the_air_and_not_yet_at_the_target() -> None:
    stance = np.full(3, 1.5 * math.pi)
    assert not _swinging(stance, stance + 0.3)
    air = np.array([0.5 * math.pi, 1.5 * math.pi, 1.5 * math.pi])
    assert _swinging(air, air + np.array([0.5, 0.0, 0.0]))  # on its way
    assert not _swinging(air, air)  # a raised leg at its target
    assert not _swinging(air, air + 2 * math.pi)  # same target one cycle on
