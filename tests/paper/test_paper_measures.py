"""Tests of the per-tick measures of the tables (paper/measures.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.errors import GaitstudioError
from gaitstudio.paper.measures import (
    LockedCycle,
    coupled_every_tick_s,
    cycle_error_rad,
    searched_counts,
    window_stoppage_pct,
)
from gaitstudio.sim.run_result import RunTrace

PERIOD = 1.2
DT = 0.001


def _trace(
    theta: np.ndarray,
    clock: np.ndarray,
    following: np.ndarray | None = None,
    enabled: np.ndarray | None = None,
    checked: np.ndarray | None = None,
) -> RunTrace:
    t, n = theta.shape
    return RunTrace(
        time_s=DT * np.arange(1, t + 1),
        grounded=np.ones((t, n), bool),
        enabled=np.ones((t, n), bool) if enabled is None else enabled,
        checked=np.ones(t, np.int64) if checked is None else checked,
        margin_m=np.full(t, 0.05),
        step_time_s=np.full(t, 1e-4),
        base_x_m=np.zeros(t),
        clamped_support=np.zeros(t, bool),
        theta=theta,
        clock_s=clock,
        following=np.ones(t, bool) if following is None else following,
    )


def _walk(fraction: np.ndarray) -> np.ndarray:
    """Phases of a made-up two-legged gait at clock fractions (not linear)."""
    f = np.asarray(fraction)[:, None]
    return np.mod(2 * np.pi * f + np.array([0.0, np.pi]) + 0.3 * np.sin(2 * np.pi * f), 2 * np.pi)


def _steady(ticks: int, hold: slice | None = None) -> RunTrace:
    """A steady run: the clock advances by DT each tick except in ``hold``."""
    step = np.full(ticks, DT)
    if hold is not None:
        step[hold] = 0.0
    clock = np.mod(np.cumsum(step), PERIOD)
    return _trace(_walk(clock / PERIOD), clock)


def test_nearest_sample_wraps_around_the_cycle() -> None:
    cycle = LockedCycle(1.0, np.array([0.1, 0.5, 0.9]), np.array([[1.0], [5.0], [9.0]]))
    got = cycle.at(np.array([0.99, 0.02, 0.29, 0.31, 1.5, -0.05]))[:, 0]
    # 0.99 is nearer 0.9 than 0.1 (+1); 0.02 nearer 0.1 than 0.9 (-1); 1.5 is 0.5; -0.05 is 0.95
    np.testing.assert_array_equal(got, [9.0, 1.0, 1.0, 5.0, 5.0, 9.0])


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(0.0, 0.999), min_size=2, max_size=30, unique=True),
    st.floats(-3.0, 3.0, allow_nan=False),
)
def test_nearest_sample_is_circularly_nearest(fractions: list[float], query: float) -> None:
    f = np.sort(np.array(fractions))
    cycle = LockedCycle(2.0, f, np.arange(len(f), dtype=float)[:, None])
    j = int(cycle.at(np.array([query]))[0, 0])
    dist = np.abs(np.angle(np.exp(2j * np.pi * (f - query)))) / (2 * np.pi)
    assert dist[j] <= dist.min() + 1e-12


def test_locked_cycle_is_the_last_clock_cycle_and_matches_its_run() -> None:
    run = _steady(4000, hold=slice(3000, 3300))  # a hold in the last cycle
    cycle = LockedCycle.of_trace(run, PERIOD)
    covered = np.sum(np.mod(np.diff(cycle.fraction), 1.0))
    assert covered == pytest.approx(1.0, abs=2 * DT / PERIOD)
    assert len(cycle.fraction) >= round(PERIOD / DT) + 300  # the held ticks are samples too
    err = cycle_error_rad(run.theta, run.clock_s, cycle)
    assert np.nanmax(err) < 1e-9


def test_locked_cycle_needs_a_whole_recorded_cycle() -> None:
    with pytest.raises(GaitstudioError, match="less than one cycle"):
        LockedCycle.of_trace(_steady(1000), PERIOD)
    run = _steady(3000)
    clock = run.clock_s.copy()
    clock[-5] = np.nan  # a tick of a compiled physics batch
    with pytest.raises(GaitstudioError, match="recorded clocks"):
        LockedCycle.of_trace(_trace(run.theta, clock), PERIOD)


@pytest.mark.parametrize("offset", [0.1, -0.1, 2 * np.pi + 0.1, -2 * np.pi - 0.1])
def test_cycle_error_is_the_wrapped_phase_difference(offset: float) -> None:
    cycle = LockedCycle.of_trace(_steady(3000), PERIOD)
    clock = np.array([0.0, 0.3, 0.9, np.nan])
    theta = _walk(clock / PERIOD)
    theta[:, 1] += offset
    theta[3] = 0.0
    err = cycle_error_rad(theta, clock, cycle)
    np.testing.assert_allclose(err[:3], 0.1, atol=1e-6)
    assert math.isnan(err[3])


def test_coupling_every_tick_is_the_first_following_tick_within_tolerance() -> None:
    cycle = LockedCycle.of_trace(_steady(3000), PERIOD)
    ticks = 500
    clock = np.mod(DT * np.arange(1, ticks + 1), PERIOD)
    theta = _walk(clock / PERIOD)
    error = np.linspace(0.5, 0.0, ticks)  # converging
    theta[:, 0] += error
    following = np.arange(ticks) >= 100
    theta[50, 0] -= error[50]  # on the cycle, but the transition is not over yet
    trace = _trace(theta, clock, following=following)
    start = 0.0
    first = int(np.flatnonzero(error < 0.05)[0])  # tick index
    assert coupled_every_tick_s(trace, cycle, start) == pytest.approx(DT * (first + 1))
    assert coupled_every_tick_s(trace, cycle, start, tol_rad=1e-3) == pytest.approx(
        DT * (int(np.flatnonzero(error < 1e-3)[0]) + 1)
    )
    far = _trace(theta + 1.0, clock, following=following)
    assert coupled_every_tick_s(far, cycle, start) is None


def test_fixed_window_stoppage_counts_the_window_only() -> None:
    ticks, legs = 100, 4
    enabled = np.ones((ticks, legs), bool)
    checked = np.ones(ticks, np.int64)
    enabled[9, 0] = False  # tick 10 ends at 0.010 s: the window's first tick
    enabled[29, :2] = False  # tick 30 ends at 0.030 s: its last
    enabled[30, :] = False  # after the window
    enabled[8, :] = False  # before it (the tick ending at the request)
    enabled[15, :] = False
    checked[15] = 0  # held for the body: not stoppage, but in the denominator
    theta = np.zeros((ticks, legs))
    trace = _trace(theta, np.zeros(ticks), enabled=enabled, checked=checked)
    got = window_stoppage_pct(trace, start_s=0.009, window_s=0.021)
    assert got == pytest.approx(100.0 * 3 / (21 * legs))
    assert window_stoppage_pct(trace, start_s=1.0, window_s=0.5) == 0.0


def test_searched_counts_leave_held_ticks_out() -> None:
    checked = np.array([1, 0, 3, 1, 0, 7, 2], np.int64)
    trace = _trace(np.zeros((7, 2)), np.zeros(7), checked=checked)
    np.testing.assert_array_equal(searched_counts(trace, 0.001, 0.006), [3, 1, 7])
