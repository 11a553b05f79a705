"""Tests of the transition metrics (metrics.py): liftoffs, stoppage, coupling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.metrics import (
    TransitionRecorder,
    count_liftoffs,
    longest_true_run,
    phase_error,
)

DOWN = np.array([True, True, True, True])


def _recorder() -> TransitionRecorder:
    return TransitionRecorder("tripod", "wave", 2.0, 0.5, "closest-point", 0.25, 0.02)


def test_phase_error_wraps() -> None:
    assert phase_error(np.array([0.01]), np.array([2 * math.pi - 0.01])) == pytest.approx(0.02)
    assert phase_error(np.array([0.0, 1.0]), np.array([math.pi, 1.0])) == pytest.approx(math.pi)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.booleans()), min_size=1, max_size=8))
def test_a_liftoff_is_down_then_up(pairs: list[tuple[bool, bool]]) -> None:
    before, after = (np.array(v) for v in zip(*pairs, strict=True))
    assert count_liftoffs(before, after) == sum(b and not a for b, a in pairs)


def test_the_window_counts_liftoffs_stoppage_and_holds_until_coupled() -> None:
    rec = _recorder()
    up0 = np.array([False, True, True, True])
    all_on, one_off = np.ones(4, bool), np.array([True, False, True, True])
    rec.update(2.001, 0.001, DOWN, up0, one_off, False, False, math.inf)  # a liftoff
    rec.update(2.002, 0.001, up0, up0, all_on, True, False, math.inf)  # held: not stoppage
    rec.update(2.003, 0.001, up0, DOWN, all_on, False, True, 0.5)  # over, not coupled yet
    status = rec.status()
    assert status.liftoffs == 1 and status.stoppage_pct == pytest.approx(100 * 1 / 8)
    assert status.held_s == pytest.approx(0.001) and not status.coupled
    assert status.progress == pytest.approx(0.003 / 0.5)
    rec.update(2.6, 0.001, DOWN, DOWN, all_on, False, True, 0.01)  # within tol: coupled
    final = rec.status()
    assert final.coupled and final.coupled_after_s == pytest.approx(0.6)
    assert final.progress == 1.0


def test_nothing_changes_once_coupled() -> None:
    """After coupling the window is closed: later ticks count nothing, and
    the same status object is returned (the app asks for it every tick)."""
    rec = _recorder()
    rec.update(2.5, 0.001, DOWN, DOWN, np.ones(4, bool), False, True, 0.0)
    first = rec.status()
    assert first.coupled
    for k in range(5):
        rec.update(3.0 + k, 0.001, DOWN, ~DOWN, np.zeros(4, bool), k % 2 == 0, True, 0.0)
    assert rec.status() is first
    assert first.liftoffs == 0 and first.stoppage_pct == 0.0 and first.held_s == 0.0


@given(st.lists(st.booleans(), max_size=40))
def test_longest_true_run_is_the_longest_stretch(flags: list[bool]) -> None:
    best = run = 0
    for f in flags:
        run = run + 1 if f else 0
        best = max(best, run)
    assert longest_true_run(np.array(flags, bool)) == best
