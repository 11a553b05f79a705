"""Tests of the transition target choice (transition_target.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.transition_target import (
    REACHED_RAD,
    STABLE_MARGIN_M,
    choose_target,
    closest_fraction,
    forward_cost,
)
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import Gait

TWO_PI = 2 * math.pi
phase = st.floats(0.0, TWO_PI, exclude_max=True)


def test_forward_cost_counts_forward_and_wraps() -> None:
    assert forward_cost(np.array([1.0]), np.array([1.5])) == pytest.approx(0.25)
    # 6.2 -> 0.1 is 0.18 rad forward, across 2 pi (not 6.1 rad back)
    assert forward_cost(np.array([6.2]), np.array([0.1])) == pytest.approx(
        (0.1 + TWO_PI - 6.2) ** 2
    )
    # a target just behind is reached; one further behind is a lap away
    assert forward_cost(np.array([1.0 + 0.5 * REACHED_RAD]), np.array([1.0])) == 0.0
    assert forward_cost(np.array([1.1]), np.array([1.0])) == pytest.approx((TWO_PI - 0.1) ** 2)
    assert forward_cost(np.array([0.0, 1.0]), np.array([0.5, 1.5])) == pytest.approx(0.5)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(phase, phase), min_size=1, max_size=6), st.integers(-3, 3))
def test_forward_cost_is_blind_to_whole_turns(pairs: list[tuple[float, float]], k: int) -> None:
    theta, phases = (np.array(v) for v in zip(*pairs, strict=True))
    cost = forward_cost(theta, phases)
    assert 0.0 <= cost <= len(pairs) * TWO_PI**2
    assert forward_cost(theta + k * TWO_PI, phases) == pytest.approx(cost, abs=1e-9)


def test_closest_fraction_finds_the_point_the_legs_are_at(library: dict[str, Gait]) -> None:
    for name in ("tripod", "wave"):
        gait = library[name]
        for tau in (0.0, 0.3, 0.71):
            theta = gait.phases_at(tau) - 0.01  # a hair behind the point tau
            best = closest_fraction(theta, gait)
            # no worse than tau itself, and near it: points up to REACHED_RAD
            # behind the legs count as reached (cost 0), so a sample or three
            # before tau can tie or win
            assert forward_cost(theta, gait.phases_at(best)) <= forward_cost(
                theta, gait.phases_at(tau)
            )
            gap = abs(best - tau)
            assert min(gap, 1.0 - gap) <= 0.02, (name, tau, best)  # fractions wrap at 1
        far = closest_fraction(gait.phases_at(0.5), gait)
        assert abs(far - 0.5) <= 0.02  # and not the start of the cycle


def _never(_: np.ndarray) -> float:
    raise AssertionError("no stability test was needed")


def test_an_index_or_closest_point_needs_no_stability_test(library: dict[str, Gait]) -> None:
    tripod, theta = library["tripod"], np.zeros(6)
    assert choose_target(theta, tripod, 1, _never) == ("keyframe", 1)
    assert choose_target(theta, tripod, np.int64(0), _never) == ("keyframe", 0)
    assert choose_target(theta, tripod, "closest-point", _never) == (
        "closest-point",
        "closest-point",
    )


@pytest.mark.parametrize("bad", [2, -1, True, "nearest", ""])
def test_a_bad_choice_is_refused(library: dict[str, Gait], bad: object) -> None:
    with pytest.raises(ControllerError):
        choose_target(np.zeros(6), library["tripod"], bad, _never)  # type: ignore[arg-type]


def test_auto_takes_the_closest_point_when_it_is_stable(library: dict[str, Gait]) -> None:
    wave = library["wave"]
    theta = wave.phases_at(0.4) - 0.01
    seen: list[np.ndarray] = []

    def margin(phases: np.ndarray) -> float:
        seen.append(phases)
        return STABLE_MARGIN_M

    assert choose_target(theta, wave, "auto", margin) == ("closest-point", "closest-point")
    np.testing.assert_allclose(seen[0], wave.phases_at(closest_fraction(theta, wave)))


def test_else_the_closest_stable_keyframe_else_the_closest(library: dict[str, Gait]) -> None:
    wave = library["wave"]
    theta = wave.keyframes[2] - 0.01  # keyframe 2 is the closest, then 3, 4, ...
    unstable = {2}

    def margin(phases: np.ndarray) -> float:
        for k in unstable:
            if np.allclose(phases, wave.keyframes[k]):
                return STABLE_MARGIN_M - 1e-6
        return STABLE_MARGIN_M if any(np.allclose(phases, kf) for kf in wave.keyframes) else 0.0

    assert choose_target(theta, wave, "auto", margin) == ("keyframe", 3)
    assert choose_target(theta, wave, "keyframe", margin) == ("keyframe", 3)
    unstable = set(range(wave.num_keyframes))
    assert choose_target(theta, wave, "keyframe", margin) == ("keyframe", 2)


@settings(max_examples=40, deadline=None)
@given(st.lists(phase, min_size=6, max_size=6), st.sampled_from(["tripod", "wave", "pentapod"]))
def test_closest_fraction_is_the_cpg_closest_point(
    library: dict[str, Gait], theta: list[float], name: str
) -> None:
    """The point "auto" checks is the one the CPG heads for (one function)."""
    from gaitstudio.cpg.generator import closest_point

    gait, th = library[name], np.array(theta)
    for tol in (0.0, REACHED_RAD, 0.2):
        assert closest_fraction(th, gait, tol) == closest_point(gait, th, tol)[0]


def test_forward_cost_takes_the_cpg_tolerance() -> None:
    theta, target = np.array([1.1]), np.array([1.0])  # 0.1 rad past the target
    assert forward_cost(theta, target, tol=0.2) == 0.0
    assert forward_cost(theta, target, tol=0.05) == pytest.approx((TWO_PI - 0.1) ** 2)
