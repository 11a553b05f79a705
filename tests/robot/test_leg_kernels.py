"""Tests of gaitstudio.robot.leg_kernels: the compiled loops equal their own Python,
and flag non-finite inputs (the maths itself is checked against Pinocchio in
tests/robot/test_robot.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.jit import python_of as _python
from gaitstudio.robot import leg_kernels
from gaitstudio.robot.leg_kinematics import NonFiniteError, planar_feet, planar_ik
from gaitstudio.robot.model import Robot

FAST = settings(max_examples=60, deadline=None)
_offsets = st.lists(st.floats(-0.35, 0.35), min_size=18, max_size=18)


def _targets(robot: Robot, offsets: list[float]) -> np.ndarray:
    """Nominal feet moved by up to 35 cm per axis: many are out of reach."""
    return np.asarray(robot.nominal_feet_in_body) + np.reshape(offsets, (6, 3))


@FAST
@given(_offsets)
def test_ik_and_com_equal_their_python(robot: Robot, offsets: list[float]) -> None:
    legs = robot.leg_constants
    assert legs is not None
    targets = _targets(robot, offsets)
    angles, clamped, ok = leg_kernels.ik(legs.ik, targets)
    ref_angles, ref_clamped, ref_ok = _python(leg_kernels.ik)(legs.ik, targets)
    assert ok and ref_ok
    np.testing.assert_allclose(angles, ref_angles, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(clamped, ref_clamped)
    parts, _ = leg_kernels.com_parts(legs.com, angles)
    np.testing.assert_allclose(
        parts, _python(leg_kernels.com_parts)(legs.com, angles)[0], rtol=0, atol=1e-13
    )
    fused = leg_kernels.ik_with_com(legs.ik, legs.com, targets)
    np.testing.assert_array_equal(fused[0], angles)
    np.testing.assert_array_equal(fused[2], parts)


@FAST
@given(st.lists(st.floats(-3.2, 3.2), min_size=18, max_size=18))
def test_feet_equal_their_python(robot: Robot, angles: list[float]) -> None:
    legs = robot.leg_constants
    assert legs is not None
    q = np.reshape(angles, (6, 3))
    feet, ok = leg_kernels.feet(legs.feet, q)
    ref, ref_ok = _python(leg_kernels.feet)(legs.feet, q)
    assert ok and ref_ok
    np.testing.assert_allclose(feet, ref, rtol=0, atol=1e-13)


def test_ik_then_feet_round_trips_a_reachable_target(robot: Robot) -> None:
    legs = robot.leg_constants
    assert legs is not None
    targets = np.asarray(robot.nominal_feet_in_body) + [0.03, -0.02, 0.04]
    angles, clamped, ok = leg_kernels.ik(legs.ik, targets)
    assert ok and not clamped.any()
    np.testing.assert_allclose(leg_kernels.feet(legs.feet, angles)[0], targets, atol=1e-12)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_are_flagged_and_raised(robot: Robot, bad: float) -> None:
    legs = robot.leg_constants
    assert legs is not None
    targets = np.array(robot.nominal_feet_in_body, dtype=float)
    targets[3, 1] = bad
    assert not leg_kernels.ik(legs.ik, targets)[2]
    assert not leg_kernels.ik_with_com(legs.ik, legs.com, targets)[3]
    q = np.array(robot.standing_joint_angles, dtype=float)
    q[5, 2] = bad
    assert not leg_kernels.feet(legs.feet, q)[1]
    assert not leg_kernels.com_parts(legs.com, q)[1]
    with pytest.raises(NonFiniteError):
        planar_ik(legs, targets)
    with pytest.raises(NonFiniteError):
        planar_feet(legs, q)
