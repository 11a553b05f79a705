"""Tests of the search statistics (search_stats.py)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitstudio.control.arrangement import SearchResult
from gaitstudio.control.search_stats import SearchStats


def test_search_stats_percentages() -> None:
    stats = SearchStats()
    assert stats.first_arrangement_pct == 0.0 and stats.steps == 0
    mask = np.ones(6, dtype=bool)
    for checked, fallback in [(1, False), (1, False), (4, False), (7, False), (64, True)]:
        stats.add(SearchResult(mask, checked, fallback, 0.0))
    assert stats.steps == 5
    assert stats.first_arrangement_pct == pytest.approx(40.0)
    assert stats.within_5_pct == pytest.approx(60.0)
    assert stats.within_10_pct == pytest.approx(80.0)
    assert stats.max_checked == 64
    assert stats.fallback_count == 1
    d = stats.as_dict()
    assert d["steps"] == 5 and d["within_10_pct"] == pytest.approx(80.0)
    assert set(d) == {
        "steps",
        "first_arrangement_pct",
        "within_5_pct",
        "within_10_pct",
        "max_checked",
        "fallback_count",
    }


def test_add_first_counts_as_adding_a_first_arrangement_result() -> None:
    fast, slow = SearchStats(), SearchStats()
    first = SearchResult(np.ones(6, bool), 1, False, 0.05)
    for stats in (fast, slow):
        stats.add(SearchResult(np.zeros(6, bool), 7, True, -0.01))
    for _ in range(3):
        fast.add_first()
        slow.add(first)
    assert fast == slow and fast.first_count == 3 and fast.max_checked == 7
    empty = SearchStats()
    empty.add_first()
    assert empty.max_checked == 1 and empty.first_arrangement_pct == 100.0


def test_counts_added_at_once_equal_the_searches_one_by_one() -> None:
    """``add_counts`` (the compiled tick's counts) is as many ``add`` calls."""
    checked = [1, 1, 3, 7, 12, 64, 1, 5]
    one = SearchStats()
    for c in checked:
        one.add(SearchResult(np.ones(6, bool), c, c == 64, 0.0))
    both = SearchStats()
    both.add(SearchResult(np.ones(6, bool), 2, False, 0.0))
    ref = SearchStats()
    ref.add(SearchResult(np.ones(6, bool), 2, False, 0.0))
    for c in checked:
        ref.add(SearchResult(np.ones(6, bool), c, c == 64, 0.0))
    both.add_counts(
        len(checked), sum(c == 1 for c in checked), sum(c <= 5 for c in checked),
        sum(c <= 10 for c in checked), max(checked), sum(c == 64 for c in checked),
    )  # fmt: skip
    assert both == ref
    assert one.max_checked == 64 and one.fallback_count == 1
