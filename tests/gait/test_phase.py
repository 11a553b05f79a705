"""Tests of gaitstudio.gait.phase: wrapping and forward distances, arrays and scalars."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitstudio.gait.phase import forward_phase_distance, in_stance, on_ground, wrap_phases

TWO_PI = 2 * math.pi
finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(st.lists(finite, min_size=1, max_size=8))
def test_wrap_phases_lands_in_range_and_keeps_the_angle(values: list[float]) -> None:
    wrapped = wrap_phases(np.array(values))
    assert ((wrapped >= 0.0) & (wrapped < TWO_PI)).all()
    np.testing.assert_allclose(np.cos(wrapped), np.cos(values), atol=1e-6)
    np.testing.assert_allclose(np.sin(wrapped), np.sin(values), atol=1e-6)


def test_wrap_phases_never_gives_two_pi_or_minus_zero() -> None:
    wrapped = wrap_phases(np.array([-1e-300, TWO_PI, -0.0, -TWO_PI]))
    assert wrapped.tolist() == [0.0, 0.0, 0.0, 0.0]
    assert not np.signbit(wrapped).any()


def test_forward_distance_goes_counter_clockwise_for_scalars_and_arrays() -> None:
    assert float(forward_phase_distance(0.0, 1.0)) == pytest.approx(1.0)
    assert float(forward_phase_distance(1.0, 0.0)) == pytest.approx(TWO_PI - 1.0)
    assert float(forward_phase_distance(6.2, 0.1)) == pytest.approx(0.1 + TWO_PI - 6.2)
    np.testing.assert_allclose(
        forward_phase_distance(np.array([0.0, 3.0]), np.array([math.pi, 3.0])), [math.pi, 0.0]
    )


def test_stance_and_ground_include_touchdown_and_liftoff() -> None:
    phases = np.array([0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi])
    assert in_stance(phases).tolist() == [True, False, True, True]
    assert on_ground(phases).tolist() == [True, False, True, True]
    assert on_ground(np.array([math.pi - 1e-12])).tolist() == [True]  # a rounding error short
