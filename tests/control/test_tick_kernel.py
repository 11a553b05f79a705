"""Tests of gaitstudio.control.tick_kernel: the compiled full update equals its
steps (the body's PD step, the CPG's proposal, the ground test, the
compiled stance); the compiled tick equals its Python, hands the search to
Python, ends holds by the planner's rule; and a whole controller run is the
same with the compiled tick and with the Python tick."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.body import BodyParams, pd_step
from gaitstudio.control.compiled_tick import CompiledTick
from gaitstudio.control.controller import GaitController
from gaitstudio.control.stance import planar_stance
from gaitstudio.control.stance_evaluator import StanceEvaluator
from gaitstudio.control.tick_kernel import (
    C_HOLD_START,
    C_ON_TIME,
    C_SAFE,
    C_TX,
    C_TY,
    FLOATS_PER_LEG,
    T_HOLDING,
    TICK_FULL,
    TICK_HELD,
    control_tick,
    full_update,
    hold_ends,
    unpack,
)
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
    """The controller with its compiled tick and with its Python tick, step by
    step: the same ticks, through a live transition that needs the search
    and holds."""
    fast = GaitController(robot, library[source])
    steps = GaitController(robot, library[source])
    steps._use_kernel = False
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


def _walking(robot: Robot, gait: Gait, seconds: float) -> GaitController:
    controller = GaitController(robot, gait)
    for _ in range(round(seconds / DT)):
        controller.advance(DT)
    return controller


@pytest.mark.parametrize("held", [False, True])
def test_the_compiled_tick_equals_its_python(
    robot: Robot, library: dict[str, Gait], held: bool
) -> None:
    """``control_tick`` compiled and as Python (its ``py_func``) write the
    same state, for the common tick and for the held tick (the body moving
    toward a target 3 cm away)."""
    controller = _walking(robot, library["tripod"], 1.5)
    tick = controller.compiled_tick(DT)
    assert tick is not None
    tick = tick._replace(consts=np.array(tick.consts))  # (shared, read-only)
    if held:
        tick.totals[T_HOLDING] = 1.0
        tick.consts[C_HOLD_START] = controller.time_s  # (a hold that has just begun)
        tick.consts[[C_TX, C_TY]] = tick.body[:2] + 0.03
        tick.consts[C_SAFE] = 0.0
        tick.consts[C_ON_TIME] = 0.0
    twin = CompiledTick(*(np.array(a) if isinstance(a, np.ndarray) else a for a in tick))
    code = control_tick(*tick.kernel_args(DT))
    assert code == python_of(control_tick)(*twin.kernel_args(DT))
    assert code == (TICK_HELD if held else TICK_FULL)
    for name in ("block", "body", "totals", "feet", "joint_angles", "parts", "clamped", "support"):
        np.testing.assert_allclose(
            getattr(tick, name), getattr(twin, name), rtol=0, atol=1e-13, err_msg=name
        )
    moved = tick.body[:2] - controller.body_offset_m
    assert held == bool(np.all(moved > 0))  # held: the body went toward (+3 cm, +3 cm)


@pytest.mark.parametrize(("gait", "margin_m"), [("quadruped", 0.09), ("wave", 0.07)])
def test_the_compiled_search_is_the_pythons(
    robot: Robot, library: dict[str, Gait], gait: str, margin_m: float
) -> None:
    """With a search margin the walk often cannot keep, ticks search deep
    (more than 5 arrangements): the compiled tick and the Python tick take
    the same arrangement each tick."""
    fast = GaitController(robot, library[gait])
    ref = GaitController(robot, library[gait])
    ref._use_kernel = False
    for c in (fast, ref):
        c.set_params(search_margin_m=margin_m)
    for _ in range(1500):
        a, b = fast.step(DT), ref.step(DT)
        np.testing.assert_array_equal(a.enabled, b.enabled)
        np.testing.assert_array_equal(a.joint_targets, b.joint_targets)
        np.testing.assert_array_equal(a.phases, b.phases)
        assert (a.arrangements_checked, a.fallback, a.margin_m, a.held) == (
            b.arrangements_checked, b.fallback, b.margin_m, b.held
        )  # fmt: skip
    assert fast.search_stats == ref.search_stats
    stats = fast.search_stats
    assert stats.first_count < stats.steps - 50 and stats.max_checked > 5
    np.testing.assert_array_equal(fast._wait_tick, ref._wait_tick)


@pytest.mark.parametrize(
    ("gap", "speed", "time_left", "held_for", "safe", "ends"),
    [(0.0005, 0.01, 0.0, 0.0, False, True),  # settled
     (0.0005, 0.2, 0.0, 0.0, False, False),  # close, but moving
     (0.002, 0.01, 0.0, 0.0, False, False),  # slow, but not close
     (0.05, 0.2, 0.0, 0.0, True, True),  # safe
     (0.05, 0.2, 0.0, 0.5, False, True),  # held the longest hold
     (0.05, 0.2, 0.0, 0.4, False, False),  # not yet
     (0.05, 0.2, 0.3, 0.0, False, True),  # on time: 0.3 s x 0.2 m/s >= 5 cm
     (0.05, 0.2, 0.2, 0.0, False, False),  # not on time: 4 cm < 5 cm
     (0.0, 0.2, -1.0, 0.0, False, True),  # at the target: on time, even late
     (0.01, 0.2, -1.0, 0.0, False, False)],  # late: no time left (not negative)
)  # fmt: skip
def test_a_hold_ends_by_the_planners_rule(
    gap: float, speed: float, time_left: float, held_for: float, safe: bool, ends: bool
) -> None:
    """``hold_ends`` with a settle tolerance of 1 mm below 0.05 m/s, a
    longest hold of 0.5 s and an on-time speed of 0.2 m/s (the gap along x,
    the speed along y)."""
    got = hold_ends(gap, 0.0, 0.0, 0.0, 0.0, speed, time_left, 10.0 + held_for,
                    10.0, 0.5, 0.001, 0.05, safe, 0.2)  # fmt: skip
    assert got is ends
