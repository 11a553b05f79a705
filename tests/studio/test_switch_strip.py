"""The safe-switch strip (switch_strip.py): each moment's prediction, the best one."""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaitstudio.control.controller import GaitController
from gaitstudio.errors import ControllerError
from gaitstudio.gait.files import load_library
from gaitstudio.sim.backend import KinematicBackend
from gaitstudio.studio.switch_strip import STRIP_DT_S, SwitchStrip, predict_strip, strip_moments
from gaitstudio.studio.transition_preview import TransitionPrediction, predict_transition

#: every ordered pair of the built-in library (drawn from at random)
PAIRS = list(itertools.permutations(sorted(load_library()), 2))


@given(
    period=st.floats(0.1, 5.0),
    moments=st.integers(1, 48),
    dt=st.sampled_from([0.001, 0.002, 0.004]),
)
def test_moments_start_at_zero_lie_on_the_tick_grid_and_rise(
    period: float, moments: int, dt: float
) -> None:
    if period < moments * dt:
        with pytest.raises(ControllerError, match="needs a period"):
            strip_moments(period, moments, dt)
        return
    times = strip_moments(period, moments, dt)
    assert len(times) == moments and times[0] == 0.0
    assert all(abs(t / dt - round(t / dt)) < 1e-9 for t in times)
    assert all(b > a for a, b in itertools.pairwise(times))
    assert times[-1] < period
    # each within half a tick of the even spacing
    assert all(abs(t - j * period / moments) <= dt / 2 + 1e-12 for j, t in enumerate(times))


@pytest.mark.parametrize("dt", [0.0, -0.001, math.nan, math.inf])
def test_a_bad_check_tick_is_refused_before_any_walk(robot: Any, library: Any, dt: float) -> None:
    c = GaitController(robot, library["tripod"])
    with pytest.raises(ControllerError, match="check needs dt_s > 0"):
        predict_strip(c, library["wave"], check_dt_s=dt)
    assert c.time_s == 0.0  # refused before the strip walked the controller


def test_moments_refuse_nonsense() -> None:
    with pytest.raises(ControllerError, match="at least one moment"):
        strip_moments(1.0, 0)
    with pytest.raises(ControllerError):
        strip_moments(1.0, 4, math.nan)


@settings(
    max_examples=4, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(pair=st.sampled_from(PAIRS), start=st.floats(0.8, 2.0), moments=st.integers(2, 4))
def test_each_moment_is_the_transition_requested_then(
    robot: Any, library: Any, pair: tuple[str, str], start: float, moments: int
) -> None:
    """A strip's moment j is the prediction of a copy walked to it at the
    strip's tick, then told to transition (equal to the last bit)."""
    src, dst = library[pair[0]], library[pair[1]]
    c = GaitController(robot, src)
    for _ in range(round(start * src.period_s / 0.001)):
        c.step(0.001)
    strip = predict_strip(
        copy.deepcopy(c, memo={id(robot): robot}), dst, 0.3, "auto", moments=moments
    )
    assert c.transition is None  # the controller given was a copy
    assert strip.source == src.name and strip.destination == dst.name and strip.steady
    assert strip.start_s == c.time_s and strip.period_s == src.period_s
    assert strip.moments_s == strip_moments(src.period_s, moments)
    walker = copy.deepcopy(c, memo={id(robot): robot})
    backend = KinematicBackend(robot)
    walker.observe(backend.reset(walker.snapshot().joint_targets))
    ticks = 0
    for moment, got in zip(strip.moments_s, strip.predictions, strict=True):
        for _ in range(round(moment / STRIP_DT_S) - ticks):
            snap = walker.step(STRIP_DT_S)
            walker.observe(backend.step(snap.joint_targets, STRIP_DT_S))
            ticks += 1
        want = predict_transition(
            copy.deepcopy(walker, memo={id(robot): robot}), dst, 0.3, "auto", dt_s=STRIP_DT_S
        )
        assert got == want


def _prediction(
    margin_m: float, stoppage: float, coupled: float | None = 0.5
) -> TransitionPrediction:
    return TransitionPrediction("wave", 0.4, margin_m, 0, stoppage, 1, coupled, 8.6)


def _strip(predictions: list[TransitionPrediction], start_s: float = 2.0) -> SwitchStrip:
    n = len(predictions)
    return SwitchStrip(
        "tripod", "wave", start_s, 1.2, strip_moments(1.2, n), tuple(predictions), STRIP_DT_S,
        0.005, True,
    )  # fmt: skip


def test_the_best_moment_is_safe_first_then_widest_margin_then_least_stoppage() -> None:
    strip = _strip([
        _prediction(0.30, 0.0, None),  # widest, but never couples: unsafe
        _prediction(0.004, 0.0),  # under the search margin: unsafe
        _prediction(0.10, 2.0),
        _prediction(0.10, 1.0),  # ties on margin, less stoppage
        _prediction(0.10, 1.0),  # the same: the earlier wins
    ])  # fmt: skip
    assert [strip.safe(i) for i in range(5)] == [False, False, True, True, True]
    assert strip.best() == 3
    all_unsafe = _strip([_prediction(-0.01, 0.0), _prediction(0.001, 5.0)])
    assert all_unsafe.best() == 1  # the least bad
    assert strip.ranked()[:3] == [3, 4, 2]


def test_the_best_is_the_first_check_that_is_safe() -> None:
    """A 4 ms favourite whose 1 ms check is unsafe gives way to the next
    checked moment; with no safe check, the strip's own order decides."""
    strip = _strip([_prediction(0.10, 1.0), _prediction(0.20, 0.0), _prediction(0.05, 0.0)])
    assert strip.best() == 1 and strip.best_prediction() is strip.predictions[1]
    worse, fine = _prediction(0.001, 0.0), _prediction(0.09, 3.0)
    checked = dataclasses.replace(strip, checked=((1, worse), (0, fine)), check_dt_s=0.001)
    assert checked.best() == 0 and checked.best_prediction() is fine
    none_safe = dataclasses.replace(strip, checked=((1, worse),), check_dt_s=0.001)
    assert none_safe.best() == 1 and none_safe.best_prediction() is worse


@settings(
    max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(pair=st.sampled_from(PAIRS), start=st.floats(0.8, 2.0))
def test_when_best_goes_exactly_as_its_check_at_1_ms(
    robot: Any, library: Any, pair: tuple[str, str], start: float
) -> None:
    """Issue 25: the controller itself, walked at 1 ms to the strip's best
    moment and told to transition there (as the sim loop fires a scheduled
    request), goes exactly as the strip's check of that moment predicted."""
    src, dst = library[pair[0]], library[pair[1]]
    c = GaitController(robot, src)
    backend = KinematicBackend(robot)
    c.observe(backend.reset(c.snapshot().joint_targets))
    for _ in range(round(start * src.period_s / 0.001)):
        c.observe(backend.step(c.step(0.001).joint_targets, 0.001))
    strip = predict_strip(copy.deepcopy(c, memo={id(robot): robot}), dst, 0.3, "auto", moments=4)
    assert strip.check_dt_s == 0.001 and strip.checked
    best = strip.best()
    for _ in range(round((strip.start_s + strip.moments_s[best] - c.time_s) / 0.001)):
        c.observe(backend.step(c.step(0.001).joint_targets, 0.001))
    c.request_transition(dst, 0.3, "auto")
    status = c.transition
    assert status is not None
    least = math.inf
    for _ in range(math.ceil(strip.best_prediction().horizon_s / 0.001)):
        snap = c.step(0.001)
        c.observe(backend.step(snap.joint_targets, 0.001))
        least = min(least, snap.margin_m)
        if c.transition_coupled:
            break
    status = c.transition
    assert status is not None
    want = strip.best_prediction()
    assert (least, status.stoppage_pct, status.liftoffs, status.coupled_after_s) == (
        want.min_margin_m,
        want.stoppage_pct,
        want.liftoffs,
        want.coupled_after_s,
    )


@given(index=st.integers(0, 23), now=st.floats(0.0, 50.0), lead=st.floats(0.0, 0.5))
def test_the_next_occurrence_is_the_first_at_or_after_now_plus_lead(
    index: int, now: float, lead: float
) -> None:
    strip = _strip([_prediction(0.1, 0.0)] * 24)
    t = strip.next_time_s(index, now, lead)
    phase = (t - strip.start_s - strip.moments_s[index]) / strip.period_s
    assert abs(phase - round(phase)) < 1e-6  # the same moment of a cycle
    assert t >= now + lead - 1e-9
    assert t < max(now + lead, strip.start_s + strip.moments_s[index]) + strip.period_s + 1e-9


@given(
    start=st.floats(0.0, 50.0),
    cycles=st.integers(0, 20),
    present=st.floats(0.0, 1.2, exclude_max=True),
    n=st.integers(1, 30),
)
def test_the_moment_of_a_request_is_the_first_at_or_after_it_in_its_cycle(
    start: float, cycles: int, present: float, n: int
) -> None:
    strip = _strip([_prediction(0.1, 0.0)] * n, start_s=start)
    index = strip.moment_at(start + cycles * strip.period_s + present)
    moments = strip.moments_s
    phase = (start + cycles * strip.period_s + present - start) % strip.period_s
    later = [i for i, m in enumerate(moments) if m >= phase - 1e-9]
    # the first moment at or after the present, else the next cycle's first
    assert index == (later[0] if later else 0)
    assert strip.moment_at(start) == 0
