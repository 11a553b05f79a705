"""Footfall data from a gait and from a recorded run."""

from __future__ import annotations

import numpy as np
import pytest

from gaitstudio.gait.footfall import Footfall, footfall_data, footfall_from_trace
from gaitstudio.studio.preview import PreviewError


def test_footfall_of_tripod(library: dict) -> None:
    gait = library["tripod"]
    ff = footfall_data(gait)
    assert isinstance(ff, Footfall)
    assert ff.duration_s == gait.period_s and ff.legs == gait.legs
    assert ff.duty_factors == pytest.approx((0.5,) * 6, abs=1e-9)
    for leg in ff.intervals_s:
        assert sum(b - a for a, b in leg) == pytest.approx(0.6)


def test_footfall_from_trace() -> None:
    t = np.arange(6) * 0.1
    grounded = np.array(
        [[1, 0], [1, 0], [0, 0], [0, 1], [1, 1], [1, 1]],
        dtype=bool,
    )
    ff = footfall_from_trace(t, grounded, window=(0.1, 0.3), legs=("a", "b"))
    assert ff.legs == ("a", "b")
    assert np.allclose(ff.intervals_s[0], ((0.0, 0.2), (0.4, 0.5)))
    assert np.allclose(ff.intervals_s[1], ((0.3, 0.5),))
    assert ff.window == (0.1, 0.3)
    assert ff.duration_s == pytest.approx(0.5)
    with pytest.raises(PreviewError):
        footfall_from_trace(t, grounded[:3])
    with pytest.raises(PreviewError):
        footfall_from_trace(t[::-1], grounded)
    with pytest.raises(PreviewError):
        footfall_from_trace(t, grounded, window=(0.3, 0.1))
