"""true_runs: the runs of True in a boolean sequence."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from gaitstudio.geometry.intervals import true_runs


def test_runs_open_and_close_at_the_ends() -> None:
    assert true_runs([]) == []
    assert true_runs([False, False]) == []
    assert true_runs([True]) == [(0, 1)]
    assert true_runs([True, True, False, True]) == [(0, 2), (3, 4)]
    assert true_runs(np.array([False, True, True, False, False, True, True])) == [(1, 3), (5, 7)]


@given(st.lists(st.booleans(), max_size=60))
def test_runs_cover_exactly_the_true_samples(flags: list[bool]) -> None:
    runs = true_runs(flags)
    covered = [False] * len(flags)
    for start, end in runs:
        assert 0 <= start < end <= len(flags)
        assert all(flags[start:end])
        assert start == 0 or not flags[start - 1]  # maximal on both sides
        assert end == len(flags) or not flags[end]
        covered[start:end] = [True] * (end - start)
    assert covered == flags
    assert [s for s, _ in runs] == sorted(s for s, _ in runs)
