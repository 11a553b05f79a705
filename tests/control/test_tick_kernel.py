"""Tests of gaitstudio.control.tick_kernel: the compiled full update equals its
steps (the body's PD step, the CPG's proposal, the ground test, the
compiled stance), and a whole controller run is the same with either."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.body import BodyParams, pd_step
from gaitstudio.control.controller import GaitController
from gaitstudio.control.stance import planar_stance
from gaitstudio.control.stance_evaluator import StanceEvaluator
from gaitstudio.control.tick_kernel import FLOATS_PER_LEG, full_update, unpack
from gaitstudio.cpg.generator import Cpg, CpgParams, CpgState
from gaitstudio.gait.model import Gait
from gaitstudio.gait.phase import on_ground
from gaitstudio.jit import python_of
from gaitstudio.robot.leg_kinematics import NonFiniteError
from gaitstudio.robot.model import Robot

DT = 0.001
_six = {"min_size": 6, "max_size": 6}
_xy = st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3))


def _args(
    cpg: Cpg, measured: np.ndarray, offset: tuple, velocity: tuple, target: tuple,
    body: BodyParams, stances: StanceEvaluator, dt: float,
) -> tuple:  # fmt: skip
    assert stances.model is not None
    return (
        *cpg.update_args(dt), measured, *offset, *velocity, *target,
        body.kp, body.kd, body.max_offset_m, body.max_speed_mps, float(body.enabled),
        *stances.model.kernel_constants(),
    )  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(
    name=st.sampled_from(["tripod", "wave", "quadruped"]),
    theta=st.lists(st.floats(0.0, 2 * np.pi), **_six),
    r=st.lists(st.floats(0.3, 1.8), **_six),
    measured=st.lists(st.booleans(), **_six),
    offset=_xy,
    velocity=_xy,
    target=_xy,
    enabled=st.booleans(),
    dt=st.sampled_from([0.001, 0.002, 0.005]),
)
def test_full_update_equals_its_steps(
    robot: Robot, library: dict[str, Gait], name: str, theta: list, r: list, measured: list,
    offset: tuple, velocity: tuple, target: tuple, enabled: bool, dt: float,
) -> None:  # fmt: skip
    stances = StanceEvaluator(robot, 1.0)
    cpg = Cpg(library[name], CpgParams(lam=1.5), CpgState.at_phases(np.array(theta), np.array(r)))
    body = BodyParams(enabled=enabled)
    contacts = np.array(measured)
    got = unpack(*full_update(*_args(cpg, contacts, offset, velocity, target, body, stances, dt)))
    block, moved, grounded = got.block, got.body, got.grounded
    off, vel = np.array(offset), np.array(velocity)
    if enabled:
        off, vel = pd_step(off, vel, np.array(target), dt, body)
    np.testing.assert_array_equal(moved, [*off, *vel])
    proposal = cpg.propose(dt)
    np.testing.assert_array_equal(
        block, np.stack([proposal.theta, proposal.r, proposal.x, proposal.y])
    )
    want_grounded = on_ground(proposal.theta) & contacts
    np.testing.assert_array_equal(grounded, want_grounded)
    assert stances.model is not None
    want = planar_stance(stances.model, proposal.x, proposal.y, off, want_grounded)
    assert got.ok
    for field, expected in zip(want._fields, want, strict=True):
        np.testing.assert_array_equal(getattr(got, field), expected, err_msg=field)


def test_the_kernel_equals_its_python(robot: Robot, library: dict[str, Gait]) -> None:
    stances = StanceEvaluator(robot, 1.0)
    cpg = Cpg(library["tripod"], CpgParams(), CpgState.at_phases(np.full(6, 4.0), np.ones(6)))
    args = _args(
        cpg, np.ones(6, bool), (0.01, -0.02), (0.1, 0.0), (0.05, 0.03), BodyParams(), stances, DT
    )
    floats, flags = full_update(*args)
    assert floats.shape == (FLOATS_PER_LEG * 6 + 9,) and flags.shape == (18,)
    for got, want in zip((floats, flags), python_of(full_update)(*args), strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13)


def test_a_non_finite_offset_is_reported_not_walked(robot: Robot, library: dict[str, Gait]) -> None:
    stances = StanceEvaluator(robot, 1.0)
    cpg = Cpg(library["tripod"], CpgParams())
    body = BodyParams(enabled=False)
    args = _args(cpg, np.ones(6, bool), (np.nan, 0.0), (0.0, 0.0), (0.0, 0.0), body, stances, DT)
    assert unpack(*full_update(*args)).ok is False


@pytest.mark.parametrize(("source", "dest"), [("quadruped", "hind"), ("tetrapod", "pentapod")])
def test_a_run_is_the_same_step_by_step(
    robot: Robot, library: dict[str, Gait], source: str, dest: str
) -> None:
    """The controller with the compiled update and with its steps: the same
    ticks, through a live transition that needs the search and holds."""
    fast = GaitController(robot, library[source])
    steps = GaitController(robot, library[source])
    steps._full_update = steps._full_update_steps  # type: ignore[method-assign]
    for tick in range(2500):
        if tick == 700:
            fast.request_transition(library[dest])
            steps.request_transition(library[dest])
        a, b = fast.step(DT), steps.step(DT)
        np.testing.assert_array_equal(a.joint_targets, b.joint_targets)
        np.testing.assert_array_equal(a.body_offset_m, b.body_offset_m)
        np.testing.assert_array_equal(a.enabled, b.enabled)
        np.testing.assert_array_equal(a.grounded, b.grounded)
        assert a.margin_m == b.margin_m
        assert (a.arrangements_checked, a.fallback) == (b.arrangements_checked, b.fallback)
    assert fast.search_stats == steps.search_stats
    assert fast.search_stats.steps > fast.search_stats.first_count  # the search ran
    assert fast.held_s == steps.held_s


def test_a_non_finite_offset_stops_the_tick_and_shared_arrays_are_read_only(
    robot: Robot, library: dict[str, Gait]
) -> None:
    """The compiled path refuses a non-finite foot target as the step-by-step
    one does, and what a fast tick hands out cannot be written."""
    controller = GaitController(robot, library["tripod"])
    for _ in range(1200):
        snap = controller.step(DT)
    assert snap.arrangements_checked == 1  # a fast tick
    for name in ("phases", "amplitudes", "grounded", "foot_targets_in_body", "joint_targets",
                 "ik_clamped", "body_offset_m", "com_in_body"):  # fmt: skip
        assert not getattr(snap, name).flags.writeable, name
    controller._offset = np.array([np.nan, 0.0])
    with pytest.raises(NonFiniteError):
        controller.step(DT)
