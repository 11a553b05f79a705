"""The kinematic backend's compiled tick (``sim/kinematic_kernel.py``) against
its numpy path, bit for bit, and the backend's behaviour around it."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.controller import GaitController
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait.model import Gait
from gaitstudio.robot.model import Robot
from gaitstudio.sim.backend import KinematicBackend

_LEGS = 6


def _twins(robot: Robot) -> tuple[KinematicBackend, KinematicBackend]:
    return KinematicBackend(robot), KinematicBackend(robot)


def _same(a: KinematicBackend, b: KinematicBackend) -> None:
    sa, sb = a.state(), b.state()
    for name in ("base_position_in_world", "joint_angles", "feet_in_world", "com_in_world"):
        assert np.array_equal(getattr(sa, name), getattr(sb, name)), name
    assert np.array_equal(sa.foot_contacts, sb.foot_contacts)
    assert sa.time_s == sb.time_s


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(
        st.tuples(
            st.lists(st.booleans(), min_size=_LEGS, max_size=_LEGS),  # legs that move
            st.lists(st.floats(-0.05, 0.05), min_size=3 * _LEGS, max_size=3 * _LEGS),
        ),
        min_size=1,
        max_size=8,
    )
)
def test_the_compiled_tick_is_the_numpy_one_to_the_last_bit(
    robot: Robot, steps: list[tuple[list[bool], list[float]]]
) -> None:
    """Random joint moves (legs left at their angles keep their feet on the
    ground, so the base shift has some feet to average, or none): feet,
    contacts, base, COM and time agree exactly with the numpy path."""
    compiled, reference = _twins(robot)
    q = np.array(robot.standing_joint_angles, float)
    for moving, deltas in steps:
        q = q + np.where(np.array(moving)[:, None], np.reshape(deltas, (_LEGS, 3)), 0.0)
        contacts = compiled.advance(q, 0.004)
        reference._advance_numpy(q.copy(), 0.004)
        assert not contacts.flags.writeable
        _same(compiled, reference)


def test_a_walk_moves_the_base_as_the_numpy_path_does(
    robot: Robot, library: dict[str, Gait]
) -> None:
    """Two seconds of tripod: the base advances (the compiled path is the
    one taken) and every tick equals the numpy path's."""
    controller = GaitController(robot, library["tripod"])
    compiled, reference = _twins(robot)
    for _ in range(2000):
        snap = controller.step(0.001)
        compiled.advance(snap.joint_targets, 0.001)
        reference._advance_numpy(np.array(snap.joint_targets, float), 0.001)
        controller.observe(compiled.state())
    _same(compiled, reference)
    assert compiled.state().base_position_in_world[0] > 0.05


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_non_finite_angle_is_refused_and_nothing_moves(robot: Robot, bad: float) -> None:
    backend = KinematicBackend(robot)
    before = backend.state()
    q = np.array(robot.standing_joint_angles, float)
    q[2, 1] = bad
    with pytest.raises(GaitstudioError, match="finite"):
        backend.advance(q, 0.001)
    after = backend.state()
    assert np.array_equal(after.base_position_in_world, before.base_position_in_world)
    assert np.array_equal(after.joint_angles, before.joint_angles)


def test_a_wrong_shape_is_refused(robot: Robot) -> None:
    backend = KinematicBackend(robot)
    with pytest.raises(GaitstudioError):
        backend.advance(np.zeros((_LEGS - 1, 3)), 0.001)
