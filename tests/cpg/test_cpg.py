"""Tests of the keyframe CPG (gaitstudio.cpg.generator with gaitstudio.cpg.state,
.maths and .scalar): each fails under wrong maths."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.cpg.generator import (
    START_PHASE,
    Cpg,
    CpgParams,
    CpgState,
    amplitude_step,
    closest_point,
    feedforward_term,
    foot_positions,
    forward_distance,
    hopf_derivative,
    kuramoto_term,
    mask_state,
    phases_at_many,
    psi,
    target_of,
    warped_cycle,
    warped_phase,
    wrap_phase,
    wrap_to_pi,
)
from gaitstudio.cpg.scalar import _advance_kernel
from gaitstudio.cpg.state import foot_positions_at_phases
from gaitstudio.errors import ControllerError, GaitstudioError
from gaitstudio.gait.files import resolve_gait
from gaitstudio.gait.model import Gait
from gaitstudio.jit import python_of as _python

TWO_PI = 2.0 * math.pi
LIBRARY = ("tripod", "wave", "tetrapod", "quadruped", "hind")
DT = 0.001


@pytest.fixture(scope="module")
def gaits() -> dict[str, Gait]:
    """The five library gaits."""
    return {name: resolve_gait(name) for name in LIBRARY}


def _uneven_gait() -> Gait:
    """A 3-keyframe gait with non-uniform keyframe times."""
    pi = math.pi
    return Gait(
        name="uneven",
        keyframes=np.array([[0, pi, 3 * pi / 2], [pi, 3 * pi / 2, 0], [3 * pi / 2, 0, pi]]),
        period_s=1.5,
        times=np.array([0.0, 0.25, 0.6]),
        legs=("1", "2", "3"),
    )


def _keyframe_errors(cpg: Cpg, duration_s: float, dt: float = DT) -> list[tuple[float, float]]:
    """Run ``duration_s`` [s]; at each keyframe instant, (time, max |phase error| [rad]).

    Steps are shortened to land on keyframe instants exactly.
    """
    out: list[tuple[float, float]] = []
    t = 0.0
    while t < duration_s - 1e-9:
        k = cpg.target_keyframe
        gait = cpg.gait
        h = min(dt, cpg.time_left_s) if cpg.time_left_s > 1e-12 else dt
        cpg.step(h)
        t += h
        if k is not None and cpg.target_keyframe != k:
            err = np.abs(wrap_to_pi(cpg.state.theta - gait.keyframes[k])).max()
            out.append((t, float(err)))
    return out


def _coupling_time(cpg: Cpg, limit_s: float, tol: float = 0.02) -> float:
    """First keyframe instant [s] from which a whole cycle of keyframes is within ``tol``.

    Runs until the coupling is confirmed or ``limit_s``; returns inf if never.
    """
    gait = cpg.gait
    t, since = 0.0, math.inf
    hits = 0
    while t < limit_s:
        k = cpg.target_keyframe
        h = min(DT, cpg.time_left_s) if cpg.time_left_s > 1e-12 else DT
        cpg.step(h)
        t += h
        if k is None or cpg.target_keyframe == k:
            continue
        err = np.abs(wrap_to_pi(cpg.state.theta - gait.keyframes[k])).max()
        if err >= tol:
            since, hits = math.inf, 0
            continue
        since = min(since, t)
        hits += 1
        if hits > gait.num_keyframes:
            return since
    return math.inf


# ---------------------------------------------------------------- pure functions


@given(st.floats(-1e6, 1e6, allow_nan=False))
def test_wrap_phase_is_in_range_and_congruent(theta: float) -> None:
    w = float(wrap_phase(theta))
    assert 0.0 <= w < TWO_PI
    turns = (theta - w) / TWO_PI
    assert abs(turns - round(turns)) < 1e-6


def test_wrap_phase_tiny_negative_is_not_two_pi() -> None:
    assert float(wrap_phase(-1e-18)) == 0.0
    assert float(wrap_phase(-0.5)) == pytest.approx(TWO_PI - 0.5)


@given(
    st.floats(0.0, TWO_PI, exclude_max=True),
    st.floats(-20.0, 20.0),
    st.floats(0.0, 0.3),
)
def test_forward_distance_range_and_meaning(theta: float, delta: float, tol: float) -> None:
    kappa = float(wrap_phase(theta + delta))
    d = float(forward_distance(np.array([theta]), np.array([kappa]), tol)[0])
    assert 0.0 <= d < TWO_PI
    if d > 0.0:  # theta moved forward by d lands on kappa
        assert abs(float(wrap_to_pi(theta + d - kappa))) < 1e-9
        assert d <= TWO_PI - tol + 1e-9
    else:  # kappa is at theta or at most tol behind it
        assert -tol - 1e-9 <= float(wrap_to_pi(kappa - theta)) <= 1e-9


def test_forward_distance_overshoot_counts_as_zero() -> None:
    theta = np.array([1.0, 1.0, 1.0])
    kappa = np.array([1.0, 0.97, 1.2])  # at, just behind, ahead
    d = forward_distance(theta, kappa, 0.05)
    np.testing.assert_allclose(d, [0.0, 0.0, 0.2], atol=1e-12)
    # without tolerance, just behind means almost a full cycle
    assert forward_distance(theta, kappa, 0.0)[1] == pytest.approx(TWO_PI - 0.03)


@given(st.floats(-2, 2), st.floats(-2, 2), st.floats(0.1, 10.0), st.floats(0.5, 3.0))
def test_hopf_derivative_turns_forward_and_attracts(
    x: float, y: float, w: float, mu: float
) -> None:
    r2 = x * x + y * y
    if r2 < 1e-4:
        return
    dx, dy = hopf_derivative(np.array([x]), np.array([y]), np.array([w]), 10.0, 10.0, mu)
    dtheta = (x * dy[0] - y * dx[0]) / r2
    dr = (x * dx[0] + y * dy[0]) / math.sqrt(r2)
    assert dtheta == pytest.approx(w, rel=1e-9)  # theta increases at psi
    assert dr == pytest.approx(10.0 * (mu - r2) * math.sqrt(r2), rel=1e-9, abs=1e-9)


def test_polar_update_matches_cartesian_rk4() -> None:
    """Exact amplitude + theta += psi dt equals RK4 of the Cartesian field (psi const)."""
    alpha, mu, w = 10.0, 2.25, 3.0
    x, y = np.array([0.3, -1.9]), np.array([0.1, 0.4])
    r0, th0 = np.hypot(x, y), np.arctan2(y, x)
    h, steps = 1e-4, 3000
    for _ in range(steps):
        k1 = hopf_derivative(x, y, w, alpha, alpha, mu)
        k2 = hopf_derivative(x + h / 2 * k1[0], y + h / 2 * k1[1], w, alpha, alpha, mu)
        k3 = hopf_derivative(x + h / 2 * k2[0], y + h / 2 * k2[1], w, alpha, alpha, mu)
        k4 = hopf_derivative(x + h * k3[0], y + h * k3[1], w, alpha, alpha, mu)
        x = x + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        y = y + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    t = h * steps
    np.testing.assert_allclose(np.hypot(x, y), amplitude_step(r0, t, alpha, mu), rtol=1e-7)
    np.testing.assert_allclose(wrap_to_pi(np.arctan2(y, x) - th0 - w * t), 0.0, atol=1e-7)


@pytest.mark.parametrize("mu", [1.0, 2.25])
def test_amplitude_converges_to_sqrt_mu(gaits: dict[str, Gait], mu: float) -> None:
    state = CpgState.at_phases(np.linspace(0.1, 6.0, 6), np.array([0.2, 2.0, 0.2, 2.0, 1.0, 3.0]))
    cpg = Cpg(gaits["tripod"], CpgParams(mu=mu), state)
    for _ in range(600):
        cpg.step(DT)
    np.testing.assert_allclose(cpg.state.r, math.sqrt(mu), atol=1e-3)


def test_warped_phase_rate_is_omega_under_psi() -> None:
    """dW/dt = dW/dtheta * psi = omega at any phase and amplitude."""
    rng = np.random.default_rng(3)
    theta = rng.uniform(0.01, TWO_PI - 0.01, 200)
    r = rng.uniform(0.3, 2.0, 200)
    omega = 2.0
    h = 1e-7
    rate = psi(np.full(200, omega), theta, r)
    dw = (warped_phase(theta + rate * h, r) - warped_phase(theta, r)) / h
    np.testing.assert_allclose(dw, omega, rtol=1e-4)
    # monotone, and one cycle is ~2pi for gamma = 0.65 ~ 2/pi, r = 1
    grid = np.linspace(0.0, TWO_PI, 2001)
    assert np.all(np.diff(warped_phase(grid)) > 0.0)
    assert float(warped_phase(np.array([TWO_PI]))[0]) == pytest.approx(float(warped_cycle(1.0)))
    assert float(warped_cycle(1.0)) == pytest.approx(TWO_PI, rel=0.02)


def test_feedforward_arrives_on_time_in_warped_phase() -> None:
    """omega_ff * P run through psi lands theta on kappa after P (stance and swing)."""
    theta0 = np.array([0.2, 3.5, 5.0, 2.5])
    kappa = np.array([2.0, 5.9, 0.5, 4.0])
    r = np.array([1.0, 1.0, 0.7, 1.0])
    period = 0.4
    theta = theta0.copy()
    h = 5e-5
    omega = feedforward_term(theta0, kappa, period, r)
    for _ in range(round(period / h)):
        theta = wrap_phase(theta + psi(omega, theta, r) * h)
    np.testing.assert_allclose(wrap_to_pi(theta - kappa), 0.0, atol=2e-3)
    with pytest.raises(ControllerError):
        feedforward_term(theta0, kappa, 0.0, r)


def test_kuramoto_sign_attracts_phase_differences() -> None:
    """Public term: the error in theta_2 - theta_1 shrinks; the flipped term makes it grow."""
    kappa = np.array([0.0, math.pi / 2])
    swing = np.array([True, True])

    def flipped(theta: np.ndarray, kappa: np.ndarray, mask: np.ndarray, lam: float) -> np.ndarray:
        e = theta - kappa
        return np.where(mask, -lam * np.sin(e[None, :] - e[:, None]).sum(axis=1), 0.0)

    def error_after(term) -> float:  # type: ignore[no-untyped-def]
        theta = np.array([0.0, math.pi / 2 + 0.6])
        for _ in range(2000):
            theta = theta + (3.0 + term(theta, kappa, swing, 2.0)) * 1e-3
        return abs(float(wrap_to_pi(theta[1] - theta[0] - math.pi / 2)))

    assert error_after(kuramoto_term) < 0.01
    assert error_after(flipped) > 0.6


def test_kuramoto_only_swing_and_not_held_legs() -> None:
    theta = np.array([0.5, 1.0, 4.0, math.pi / 2])
    kappa = np.array([1.0, 1.0, 1.0, math.pi / 2])
    swing = np.sin(theta) > 0.0
    active = np.array([True, True, True, False])
    term = kuramoto_term(theta, kappa, swing, 2.0, active)
    assert term[2] == 0.0 and term[3] == 0.0  # stance leg, held leg
    e = (theta - kappa)[:3]
    assert term[0] == pytest.approx(2.0 * np.sin(e - e[0]).sum())  # held leg exerts nothing
    assert term[0] > 0.0  # the lagging swing leg is pulled forward


# ---------------------------------------------------------------- scheduling


def test_target_of_non_uniform_times() -> None:
    gait = _uneven_gait()  # times 0, 0.25, 0.6 of 1.5 s
    assert target_of(gait, 0.1) == (1, pytest.approx(0.15 * 1.5))
    assert target_of(gait, 0.25) == (2, pytest.approx(0.35 * 1.5))  # strictly after
    assert target_of(gait, 0.8) == (0, pytest.approx(0.2 * 1.5))
    assert target_of(gait, 1.1) == (1, pytest.approx(0.15 * 1.5))


def test_phases_at_many_matches_gait(gaits: dict[str, Gait]) -> None:
    fractions = np.linspace(0.0, 1.0, 97, endpoint=False)
    for gait in [*gaits.values(), _uneven_gait()]:
        many = phases_at_many(gait, fractions)
        for f, row in zip(fractions, many, strict=True):
            np.testing.assert_allclose(row, gait.phases_at(float(f)), atol=1e-12)


# ---------------------------------------------------------------- Cpg behaviour


def test_fast_path_matches_reference(gaits: dict[str, Gait]) -> None:
    rng = np.random.default_rng(5)
    rules = ("forward", "signed", "off")
    for name, cgs, ff in itertools.product(("tripod", "quadruped"), (True, False), rules):
        params = CpgParams(constant_ground_speed=cgs, feedforward=ff)
        state = CpgState.at_phases(rng.uniform(0, TWO_PI, 6), rng.uniform(0.2, 2.0, 6))
        cpg = Cpg(gaits[name], params, state)
        for _ in range(150):
            fast, ref = cpg.propose(DT), cpg._propose_reference(DT)
            np.testing.assert_allclose(fast.x, ref.x, atol=1e-12)
            np.testing.assert_allclose(fast.y, ref.y, atol=1e-12)
            cpg.commit(fast, DT)


def test_compiled_update_equals_its_python(gaits: dict[str, Gait]) -> None:
    """The compiled kernel of the fast path against its own source, run by Python."""
    rng = np.random.default_rng(11)
    rules = ("forward", "signed", "off")
    for name, cgs, ff in itertools.product(("tripod", "wave"), (True, False), rules):
        cpg = Cpg(gaits[name], CpgParams(lam=1.5, constant_ground_speed=cgs, feedforward=ff))
        cpg.commit(CpgState.at_phases(rng.uniform(0, TWO_PI, 6), rng.uniform(0.2, 2.0, 6)), DT)
        for _ in range(60):
            plan, state, k = cpg._plan(), cpg.state, cpg._consts
            target = plan.target
            args = (
                state.theta, state.r, target.kappa, target.active, target.stance_integrals(k),
                plan.time_left_s, DT, k.vector, cpg._table.nominal_omega,
            )  # fmt: skip
            np.testing.assert_allclose(
                _advance_kernel(*args), _python(_advance_kernel)(*args), rtol=0, atol=1e-13
            )
            cpg.step(DT)


@pytest.mark.parametrize(("name", "seeds"), [*((name, 20) for name in LIBRARY), ("uneven", 5)])
def test_converges_to_keyframes_from_random_states(
    gaits: dict[str, Gait], name: str, seeds: int
) -> None:
    """Every keyframe of the second cycle (clock T .. 2T) is hit within 0.02 rad."""
    gait = gaits[name] if name in gaits else _uneven_gait()
    rng = np.random.default_rng(sum(map(ord, name)))
    period = gait.period_s
    until = period * (1.0 + gait.times[-1]) + 1e-4  # the last keyframe of cycle 2
    worst = 0.0
    for _ in range(seeds):
        theta = rng.uniform(0.0, TWO_PI, gait.num_legs)
        r = rng.uniform(0.2, 2.0, gait.num_legs)
        cpg = Cpg(gait, CpgParams(), CpgState.at_phases(theta, r))
        errors = _keyframe_errors(cpg, until)
        second = [e for t, e in errors if t > period - 1e-6]
        assert len(second) == gait.num_keyframes
        worst = max(worst, *second)
    assert worst < 0.02


def test_feedback_only_keeps_tripod_but_misses_tetrapod(gaits: dict[str, Gait]) -> None:
    """The paper's argument for the feedforward term (Section IV)."""
    feedback = CpgParams(feedforward=False, constant_ground_speed=False)
    rng = np.random.default_rng(11)
    tripod = gaits["tripod"]
    start = CpgState.at_phases(tripod.keyframes[0] + rng.uniform(-0.4, 0.4, 6))
    cpg = Cpg(tripod, feedback, start)
    for _ in range(int(6 * tripod.period_s / DT)):
        cpg.step(DT)
    theta = cpg.state.theta
    diffs = wrap_to_pi(
        theta[None, :]
        - theta[:, None]
        - (tripod.keyframes[0][None, :] - tripod.keyframes[0][:, None])
    )
    assert np.abs(diffs).max() < 0.02  # phase differences 0 and pi kept

    tetrapod = gaits["tetrapod"]
    start = CpgState.at_phases(np.full(6, START_PHASE))
    no_ff = _keyframe_errors(Cpg(tetrapod, feedback, start), 4 * tetrapod.period_s)
    with_ff = _keyframe_errors(Cpg(tetrapod, CpgParams(), start), 4 * tetrapod.period_s)
    late = 2 * tetrapod.period_s
    assert min(e for t, e in no_ff if t > late) > 0.3
    assert max(e for t, e in with_ff if t > late) < 0.02


def _stance_speeds(cgs: bool, gait: Gait) -> np.ndarray:
    """Horizontal foot speeds [m/s] of leg 1 over one stance, outside the clamp zones."""
    params = CpgParams(constant_ground_speed=cgs)
    cpg = Cpg(gait, params, CpgState.at_phases(gait.keyframes[0]))
    nominal = np.zeros((6, 3))
    speeds = []
    prev = foot_positions(cpg.state, nominal, 0.2, 0.08)[0, 0]
    for _ in range(int(gait.period_s / DT)):
        theta = float(cpg.step(DT).theta[0])
        x = foot_positions(cpg.state, nominal, 0.2, 0.08)[0, 0]
        if math.sin(theta) < -(params.sin_clamp + 0.02):
            speeds.append((x - prev) / DT)
        prev = x
    return np.array(speeds)


def test_constant_grounded_velocity(gaits: dict[str, Gait]) -> None:
    speeds = _stance_speeds(True, gaits["tripod"])
    assert speeds.size > 300
    assert np.all(speeds < 0.0)  # stance feet move backward
    assert (speeds.max() - speeds.min()) / abs(speeds.mean()) < 0.05
    plain = _stance_speeds(False, gaits["tripod"])
    assert (plain.max() - plain.min()) / abs(plain.mean()) > 0.2


def test_leg_at_target_waits_and_does_not_loop(gaits: dict[str, Gait]) -> None:
    tripod = gaits["tripod"]
    clock = 0.3  # halfway to keyframe 1 at 0.6 s
    theta = tripod.phases_at(0.25)
    theta[0] = tripod.keyframes[1][0]  # already at its target
    theta[1] = wrap_phase(tripod.keyframes[1][1] + 0.02)  # just past its target
    cpg = Cpg(tripod, CpgParams(), CpgState.at_phases(theta), clock_s=clock)
    for _ in range(250):
        cpg.step(DT)
        assert abs(float(wrap_to_pi(cpg.state.theta[0] - theta[0]))) < 1e-9
        assert abs(float(wrap_to_pi(cpg.state.theta[1] - theta[1]))) < 1e-9


@pytest.mark.parametrize("name", ["quadruped", "hind"])
def test_raised_legs_stay_raised(gaits: dict[str, Gait], name: str) -> None:
    gait = gaits[name]
    raised = gait.raised_legs
    assert raised.sum() == 2
    cpg = Cpg(gait)
    first_keyframe = gait.times[1] * gait.period_s
    travel = np.zeros(6)
    prev = cpg.state.theta
    for i in range(int(2 * gait.period_s / DT)):
        theta = cpg.step(DT).theta
        travel += wrap_phase(theta - prev)
        prev = theta
        if (i + 1) * DT >= first_keyframe:
            assert np.abs(theta[raised] - math.pi / 2).max() < 0.01
    assert np.all(travel[~raised] > 1.9 * TWO_PI)  # the others walk two cycles
    # without feedforward, held legs get no nominal speed and no coupling
    idle = Cpg(gait, CpgParams(feedforward=False), CpgState.at_phases(gait.keyframes[1]))
    rates = idle.derivative()
    assert np.all(rates[raised] == 0.0) and np.all(rates[~raised] > 0.0)


def test_step_mask_propose_commit_and_hold(gaits: dict[str, Gait]) -> None:
    cpg = Cpg(gaits["wave"])
    before = cpg.state
    proposal = cpg.propose(DT)
    assert cpg.state is before and cpg.clock_s == 0.0  # propose does not commit
    enabled = np.array([True, False, True, False, True, True])
    after = cpg.step(DT, enabled)
    np.testing.assert_array_equal(after.x[~enabled], before.x[~enabled])
    np.testing.assert_array_equal(after.y[~enabled], before.y[~enabled])
    np.testing.assert_allclose(after.theta[enabled], proposal.theta[enabled])
    assert cpg.clock_s == pytest.approx(DT)
    cpg.hold_clock = True
    cpg.step(DT)
    assert cpg.clock_s == pytest.approx(DT)
    cpg.hold_clock = False
    masked = mask_state(cpg.propose(DT), cpg.state, np.zeros(6, dtype=bool))
    assert masked == cpg.state
    with pytest.raises(ControllerError):
        cpg.step(0.0)
    with pytest.raises(ControllerError):
        cpg.step(DT, np.ones(5, dtype=bool))


def test_predict_plays_a_copy(gaits: dict[str, Gait]) -> None:
    cpg = Cpg(gaits["tetrapod"])
    for _ in range(100):
        cpg.step(DT)
    state, clock = cpg.state, cpg.clock_s
    coarse = cpg.predict(0.4, 0.01)
    fine = cpg.predict(0.4, DT)
    assert cpg.state is state and cpg.clock_s == clock
    twin = Cpg(gaits["tetrapod"], state=state, clock_s=clock)
    for _ in range(400):
        twin.step(DT)
    np.testing.assert_allclose(wrap_to_pi(fine.theta - twin.state.theta), 0.0, atol=1e-9)
    assert np.abs(wrap_to_pi(coarse.theta - fine.theta)).max() < 0.05
    assert np.abs(wrap_to_pi(fine.theta - state.theta)).max() > 0.5  # it moved


def _assert_stepped_to(got: CpgState, twin: Cpg, until: float, dt: float) -> None:
    """``got`` is, to the last bit, ``twin`` after the loop of ``propose`` /
    ``commit`` that ``predict(until, dt)`` stands for (a shorter last step)."""
    remaining = until
    while remaining > 1e-12:
        h = min(dt, remaining)
        twin.commit(twin.propose(h), h)
        remaining -= h
    for row in ("x", "y", "theta", "r"):
        np.testing.assert_array_equal(getattr(got, row), getattr(twin.state, row), err_msg=row)


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(["tripod", "wave", "tetrapod", "quadruped"]),
    theta=st.lists(st.floats(0.0, 2 * math.pi), min_size=6, max_size=6),
    clock=st.floats(0.0, 10.0),
    until=st.floats(0.0, 2.5),
    dt=st.sampled_from([0.01, 0.02, 0.0137, 0.25]),
    lam=st.sampled_from([0.0, 2.0, 25.0]),
)
def test_predict_is_its_steps_to_the_last_bit(
    gaits: dict[str, Gait], name: str, theta: list, clock: float, until: float, dt: float,
    lam: float,
) -> None:  # fmt: skip
    """``predict`` (its full steps in one compiled ``run``) equals the loop of
    ``propose`` / ``commit`` it stands for, shorter last step included."""
    gait = gaits[name]
    cpg = Cpg(gait, CpgParams(lam=lam), CpgState.at_phases(np.array(theta), 0.9), clock_s=clock)
    got = cpg.predict(until, dt)
    twin = Cpg(gait, CpgParams(lam=lam), CpgState.at_phases(np.array(theta), 0.9), clock_s=clock)
    _assert_stepped_to(got, twin, until, dt)


@settings(max_examples=40, deadline=None)
@given(
    src=st.sampled_from(["tripod", "wave", "tetrapod", "quadruped"]),
    dst=st.sampled_from(["tripod", "wave", "tetrapod", "quadruped"]),
    theta=st.lists(st.floats(0.0, 2 * math.pi), min_size=6, max_size=6),
    duration=st.sampled_from([0.0, 0.001, 0.05, 0.3, 0.6, 1.7]),
    before=st.integers(0, 40),
    until=st.floats(0.0, 2.5),
    dt=st.sampled_from([0.01, 0.02, 0.0137, 0.25]),
    lam=st.sampled_from([0.0, 2.0, 25.0]),
)
def test_predict_in_a_transition_is_its_steps_to_the_last_bit(
    gaits: dict[str, Gait], src: str, dst: str, theta: list, duration: float, before: int,
    until: float, dt: float, lam: float,
) -> None:  # fmt: skip
    """``predict`` during a transition (its steps before the end without the
    commit's bookkeeping), through the transition's end and beyond, equals
    the loop of ``propose`` / ``commit`` it stands for."""
    cpgs = [
        Cpg(gaits[src], CpgParams(lam=lam), CpgState.at_phases(np.array(theta), 0.9))
        for _ in range(2)
    ]
    for cpg in cpgs:
        cpg.request_transition(gaits[dst], duration)
        for _ in range(before):
            cpg.step(0.01)
    cpg, twin = cpgs
    running = cpg.transition is not None
    got = cpg.predict(until, dt)
    assert (cpg.transition is not None) == running  # played on a copy
    _assert_stepped_to(got, twin, until, dt)


@pytest.mark.parametrize(
    "changes",
    [{}, {"lam": 0.0}, {"feedforward": False}, {"constant_ground_speed": False}, {"mu": 2.0}],
)
def test_run_equals_its_step_calls(gaits: dict[str, Gait], changes: dict) -> None:
    params = dataclasses.replace(CpgParams(), **changes)
    rng = np.random.default_rng(3)
    for gait in gaits.values():
        start = CpgState.at_phases(rng.uniform(0, 2 * math.pi, gait.num_legs), 0.6)
        clock = float(rng.uniform(0, gait.period_s))
        stepped, ran = (Cpg(gait, params, state=start, clock_s=clock) for _ in range(2))
        phases = np.array([stepped.step(0.007).theta for _ in range(400)])
        np.testing.assert_array_equal(ran.run(0.007, 400), phases)  # to the last bit
        np.testing.assert_array_equal(ran.state.r, stepped.state.r)
        np.testing.assert_array_equal(ran.state.x, stepped.state.x)
        assert (ran.clock_s, ran.time_s) == (stepped.clock_s, stepped.time_s)
        assert ran.target_keyframe == stepped.target_keyframe


def test_run_during_a_transition_or_a_held_clock_steps(gaits: dict[str, Gait]) -> None:
    stepped, ran = Cpg(gaits["wave"]), Cpg(gaits["wave"])
    for cpg in (stepped, ran):
        cpg.request_transition(gaits["tripod"], 0.3)
    phases = np.array([stepped.step(DT).theta for _ in range(500)])
    np.testing.assert_array_equal(ran.run(DT, 500), phases)  # through the transition's end
    assert ran.gait.name == stepped.gait.name == "tripod"
    ran.hold_clock = stepped.hold_clock = True
    phases = np.array([stepped.step(DT).theta for _ in range(50)])
    np.testing.assert_array_equal(ran.run(DT, 50), phases)
    assert ran.clock_s == stepped.clock_s
    assert ran.run(DT, 0).shape == (0, 6)
    with pytest.raises(ControllerError):
        ran.run(DT, -1)


def test_foot_positions_at_phases_is_foot_positions_per_row() -> None:
    rng = np.random.default_rng(0)
    nominal = rng.uniform(-0.5, 0.5, (5, 3))
    theta = rng.uniform(-7, 7, (4, 3, 5))  # any leading shape; wrapped
    mu = 2.0
    many = foot_positions_at_phases(theta, nominal, 0.2, 0.08, mu)
    assert many.shape == (4, 3, 5, 3)
    for idx in np.ndindex(4, 3):
        state = CpgState.at_phases(theta[idx], math.sqrt(mu))
        np.testing.assert_array_equal(many[idx], foot_positions(state, nominal, 0.2, 0.08, mu))
    with pytest.raises(ControllerError):
        foot_positions_at_phases(theta, nominal[:4], 0.2, 0.08)


def test_foot_positions_task_space_map() -> None:
    nominal = np.array([[0.5, 0.5, -0.2]] * 4)
    mu = 4.0
    state = CpgState.at_phases(np.array([0.0, math.pi, math.pi / 2, 1.5 * math.pi]), 2.0)
    feet = foot_positions(state, nominal, 0.2, 0.08, mu)
    np.testing.assert_allclose(feet[:, 0], [0.4, 0.6, 0.5, 0.5], atol=1e-12)  # liftoff rear
    np.testing.assert_allclose(feet[:, 2], [-0.2, -0.2, -0.12, -0.2], atol=1e-12)
    np.testing.assert_allclose(feet[:, 1], 0.5)
    with pytest.raises(ControllerError):
        foot_positions(state, nominal[:3], 0.2, 0.08)


def test_params_validation_and_replacement(gaits: dict[str, Gait]) -> None:
    for bad in (
        {"alpha": 5.0},
        {"mu": 0.0},
        {"lam": -1.0},
        {"sin_clamp": 0.0},
        {"omega_max": math.nan},
    ):
        with pytest.raises(GaitstudioError):
            CpgParams(**bad)
    cpg = Cpg(gaits["tripod"])
    cpg.params = dataclasses.replace(cpg.params, lam=5.0)
    assert cpg.params.lam == 5.0
    with pytest.raises(ControllerError):
        cpg.params = "fast"  # type: ignore[assignment]
    with pytest.raises(ControllerError):
        Cpg(gaits["tripod"], state=CpgState.at_phases(np.zeros(3)))


# ---------------------------------------------------------------- transitions


def test_closest_point_is_zero_on_the_destination_cycle(gaits: dict[str, Gait]) -> None:
    for gait in gaits.values():
        for tau0 in (0.0, 0.1234, 0.5, 0.777):
            tau, cost = closest_point(gait, gait.phases_at(tau0))
            assert cost == 0.0
            assert abs((tau - tau0 + 0.5) % 1.0 - 0.5) < 1.0 / 720


@pytest.mark.parametrize(("source", "destination"), list(itertools.permutations(LIBRARY, 2)))
def test_fast_transition_couples_within_two_cycles(
    gaits: dict[str, Gait], source: str, destination: str
) -> None:
    src, dst = gaits[source], gaits[destination]
    for fraction in (0.1, 0.35, 0.6, 0.85):
        state = CpgState.at_phases(src.phases_at(fraction))
        cpg = Cpg(src, CpgParams(), state, clock_s=fraction * src.period_s)
        status = cpg.request_transition(dst, 0.001)
        cpg.step(DT)
        assert cpg.transition is None and cpg.gait is dst
        assert cpg.clock_s == pytest.approx(status.tau * dst.period_s, abs=1e-9)
        assert _coupling_time(cpg, 3.0 * dst.period_s) <= 2.0 * dst.period_s


def test_timed_transition_reaches_destination_phases(gaits: dict[str, Gait]) -> None:
    tripod, wave = gaits["tripod"], gaits["wave"]
    cpg = Cpg(tripod, CpgParams(), CpgState.at_phases(tripod.phases_at(0.3)), clock_s=0.36)
    status = cpg.request_transition(wave, 0.5, target=2)
    assert (status.target, status.keyframe, status.destination) == ("keyframe", 2, "wave")
    assert status.tau == pytest.approx(wave.times[2])
    for _ in range(250):
        cpg.step(DT)
    running = cpg.transition
    assert running is not None and running.progress == pytest.approx(0.5)
    for _ in range(250):
        cpg.step(DT)
    assert cpg.transition is None and cpg.gait is wave
    assert np.abs(wrap_to_pi(cpg.state.theta - wave.keyframes[2])).max() < 0.02
    assert cpg.clock_s == pytest.approx(wave.times[2] * wave.period_s, abs=1e-9)


def test_new_request_replaces_and_set_gait_keeps_fraction(gaits: dict[str, Gait]) -> None:
    cpg = Cpg(gaits["tripod"], clock_s=0.3)
    cpg.request_transition(gaits["wave"], 1.0)
    for _ in range(100):
        cpg.step(DT)
    second = cpg.request_transition(gaits["tetrapod"], 0.2)
    assert second.destination == "tetrapod" and second.start_s == pytest.approx(0.1)
    assert cpg.transition_destination == "tetrapod"
    for _ in range(200):
        cpg.step(DT)
    assert cpg.gait.name == "tetrapod" and cpg.transition is None
    assert cpg.transition_destination is None
    fraction = cpg.clock_s / cpg.gait.period_s
    cpg.set_gait(gaits["hind"])
    assert cpg.clock_s / gaits["hind"].period_s == pytest.approx(fraction)
    with pytest.raises(ControllerError):
        cpg.request_transition(gaits["wave"], -1.0)
    with pytest.raises(ControllerError):
        cpg.request_transition(gaits["wave"], 0.5, target=9)
    with pytest.raises(ControllerError):
        cpg.request_transition(gaits["wave"], 0.5, target="nearest")
    with pytest.raises(ControllerError):
        cpg.set_gait(_uneven_gait())


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.0, TWO_PI, exclude_max=True), min_size=6, max_size=6))
def test_cpg_phases_stay_wrapped(theta: list[float]) -> None:
    cpg = Cpg(resolve_gait("tetrapod"), state=CpgState.at_phases(np.array(theta)))
    for _ in range(50):
        out = cpg.step(0.01).theta
        assert np.all((out >= 0.0) & (out < TWO_PI))


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(0.0, TWO_PI, exclude_max=True), min_size=6, max_size=6),
    st.floats(0.2, 2.0),
    st.floats(0.0, 2.4),
)
def test_rates_are_bounded_and_never_backward(theta: list[float], r: float, clock: float) -> None:
    params = CpgParams()
    cpg = Cpg(resolve_gait("wave"), params, CpgState.at_phases(np.array(theta), r), clock)
    rate = cpg.derivative()
    swing = np.sin(np.array(theta)) > 0.0
    assert np.all(rate >= 0.0)
    assert np.all(rate[swing] <= params.omega_max + 1e-9)
    stance_bound = params.omega_max * params.gamma / (r * params.sin_clamp)
    assert np.all(rate[~swing] <= stance_bound + 1e-9)


def _swing_leg_short_of_its_target(cpg: Cpg, short_rad: float) -> int:
    """Put one leg in the air ``short_rad`` [rad] short of a target it
    reaches in the air or at touchdown, the others at their targets; its index."""
    kappa = cpg.target_phases
    (candidates,) = np.nonzero((kappa > short_rad + 0.1) & (kappa <= math.pi))
    leg = int(candidates[0])
    theta = kappa.copy()
    theta[leg] -= short_rad
    cpg.commit(CpgState.at_phases(theta, 1.0), DT, advance_clock=False)
    return leg


@pytest.mark.parametrize("lam", [0.0, 25.0])
def test_a_swing_leg_with_its_target_ahead_keeps_the_least_swing_rate(
    gaits: dict[str, Gait], lam: float
) -> None:
    """Issue 21: 10 mrad short of its target with ~0.6 s left, the paper's
    feedforward gives a swing leg ~0.02 rad/s (it hovers mm above the
    ground), and a Kuramoto pull clips it to 0 (it never lands). With
    ``min_swing_omega`` it moves at least that fast, compiled and reference
    alike; 0 restores the paper's rule."""
    for least in (2.0, 0.0):
        cpg = Cpg(gaits["tripod"], CpgParams(lam=lam, min_swing_omega=least))
        leg = _swing_leg_short_of_its_target(cpg, 0.01)
        if lam > 0.0:  # the other legs lag their targets: the pull on `leg` is backward
            theta = cpg.state.theta.copy()
            others = np.arange(len(theta)) != leg
            theta[others] -= 0.3
            cpg.commit(CpgState.at_phases(theta, 1.0), DT, advance_clock=False)
        before = cpg.state.theta[leg]
        for proposal in (cpg.propose(DT), cpg._propose_reference(DT)):
            rate = float(np.mod(proposal.theta[leg] - before, TWO_PI)) / DT
            if least > 0.0:
                assert rate == pytest.approx(least, rel=1e-9)
            else:
                assert rate < 0.1


def test_min_swing_omega_is_validated() -> None:
    for bad in (-1.0, math.nan, CpgParams().omega_max + 1.0):
        with pytest.raises(ControllerError, match="min_swing_omega"):
            CpgParams(min_swing_omega=bad)


@pytest.mark.parametrize("cgs", [True, False])
def test_signed_feedforward_lets_a_leg_ahead_wait(gaits: dict[str, Gait], cgs: bool) -> None:
    """The paper's printed feedforward, (kappa - theta) / P signed: a stance
    leg 0.3 or 1.5 rad *ahead* of its target waits (omega clipped at 0,
    never backwards), where the forward rule sends it round the cycle; a
    leg 0.3 or 3 rad *behind* moves forward alike under both (3 rad: a
    swing step of pi a little short stays forward); 2 rad ahead (past
    SIGNED_REACH_RAD) it goes round as well. Compiled and reference alike."""

    def rate(rule: str, offset: float) -> float:
        params = CpgParams(lam=0.0, feedforward=rule, constant_ground_speed=cgs)
        cpg = Cpg(gaits["wave"], params)
        kappa = cpg.target_phases
        (stance,) = np.nonzero((kappa > math.pi + 0.5) & (kappa < TWO_PI - 0.5))
        leg = int(stance[0])
        theta = kappa.copy()
        theta[leg] = kappa[leg] + offset
        cpg.commit(CpgState.at_phases(theta, 1.0), DT, advance_clock=False)
        rates = []
        for proposal in (cpg.propose(DT), cpg._propose_reference(DT)):
            step = float(wrap_to_pi(proposal.theta[leg] - cpg.state.theta[leg]))
            rates.append(step / DT)
        assert rates[0] == pytest.approx(rates[1], abs=1e-9)
        return rates[0]

    for ahead in (0.3, 1.5):
        assert rate("signed", ahead) == 0.0  # waits
        assert rate("forward", ahead) > 1.0  # goes round
    for offset in (-0.3, -3.0, 2.0):  # behind; behind by ~a swing step; far ahead
        assert rate("signed", offset) == pytest.approx(rate("forward", offset), rel=1e-12)
        assert rate("signed", offset) > 0.0


def test_feedforward_rules_are_validated_and_the_former_flag_is_read() -> None:
    assert CpgParams(feedforward=True).feedforward == "forward"
    assert CpgParams(feedforward=False).feedforward == "off"
    assert CpgParams(feedforward="signed").feedforward == "signed"
    for bad in ("backward", "", None, 1):
        with pytest.raises(ControllerError, match="feedforward"):
            CpgParams(feedforward=bad)  # type: ignore[arg-type]


def test_the_signed_closest_point_lets_legs_ahead_wait(gaits: dict[str, Gait]) -> None:
    """Three legs 0.2 rad ahead of the tripod at tau = 0.3, three 0.2 rad
    behind: forward (legs only move forward) the closest point is ~0.2 rad
    further on, less the 0.05 rad that counts as reached (tau ~0.324, where
    the legs ahead are met); on the phase
    torus (the signed feedforward: legs ahead wait) it is tau = 0.3 itself."""
    tripod = gaits["tripod"]
    theta = tripod.phases_at(0.3) + np.array([0.2, 0.2, 0.2, -0.2, -0.2, -0.2])
    tau_fwd, _ = closest_point(tripod, theta)
    tau_signed, cost = closest_point(tripod, theta, signed=True)
    assert tau_signed == pytest.approx(0.3, abs=2e-3)
    assert cost == pytest.approx(6 * 0.2**2, rel=0.05)
    assert tau_fwd == pytest.approx(0.3 + (0.2 - 0.05) / TWO_PI, abs=2e-3)
    for rule, tau in (("forward", tau_fwd), ("signed", tau_signed)):  # the CPG heads there
        cpg = Cpg(tripod, CpgParams(feedforward=rule), CpgState.at_phases(theta))
        cpg.request_transition(tripod, 0.5, target="closest-point")
        assert cpg.transition is not None
        assert float(cpg.transition.tau) == pytest.approx(tau, abs=1e-9)


LIBRARY_NAMES = ("tripod", "wave", "tetrapod", "quadruped", "pentapod", "hind")


@settings(max_examples=20, deadline=None)
@given(
    src=st.sampled_from(LIBRARY_NAMES),
    dst=st.sampled_from(LIBRARY_NAMES),
    cycles=st.floats(0.0, 2.0),
    transition=st.booleans(),
)
def test_following_phases_are_the_target_after_this_one(
    src: str, dst: str, cycles: float, transition: bool
) -> None:
    """``Cpg.following_phases`` is what ``target_phases`` becomes once the
    CPG has reached its present target: the next keyframe in a steady gait,
    and in a transition the destination's keyframe after the end (drawn:
    the gaits, the moment, with or without a transition)."""
    a, b = resolve_gait(src), resolve_gait(dst)
    cpg = Cpg(a)
    dt = 0.001
    for _ in range(round(cycles * a.period_s / dt)):
        cpg.step(dt)
    if transition:
        cpg.request_transition(b, b.period_s / b.num_keyframes)
    following = cpg.following_phases
    assert following is not None
    following = following.copy()
    target = cpg.target_phases
    for _ in range(round(5.0 / dt)):
        cpg.step(dt)
        if cpg.target_phases is not target and not np.array_equal(cpg.target_phases, target):
            break
    else:
        pytest.fail("the target never changed")
    assert cpg.transition is None
    np.testing.assert_array_equal(cpg.target_phases, following)
