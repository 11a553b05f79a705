"""Running statistics of the stable-arrangement search (the paper's Section VI.B).

How often the first arrangement (all legs) was stable, how many were
checked at most, how often the fallback ran: the numbers behind Table III
and the run JSON's ``search`` object.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from gaitstudio.control.arrangement import SearchResult


@dataclass
class SearchStats:
    """Running statistics of search results (paper Section VI.B numbers).

    Attributes:
        steps: searches added.
        first_count: searches solved by the first arrangement (checked == 1).
        within_5_count: searches with checked <= 5.
        within_10_count: searches with checked <= 10.
        max_checked: largest ``checked`` seen (0 before any search).
        fallback_count: searches that used the fallback.
    """

    steps: int = 0
    first_count: int = 0
    within_5_count: int = 0
    within_10_count: int = 0
    max_checked: int = 0
    fallback_count: int = 0

    def add(self, result: SearchResult) -> None:
        """Count one search result."""
        self.steps += 1
        self.first_count += result.checked == 1
        self.within_5_count += result.checked <= 5
        self.within_10_count += result.checked <= 10
        self.max_checked = max(self.max_checked, result.checked)
        self.fallback_count += bool(result.fallback)

    def add_first(self, times: int = 1) -> None:
        """Count ``times`` searches solved by the first (all-enabled)
        arrangement: :meth:`add` of such results, without building them (the
        common tick)."""
        self.steps += times
        self.first_count += times
        self.within_5_count += times
        self.within_10_count += times
        if self.max_checked < 1:
            self.max_checked = 1

    def add_counts(
        self, steps: int, first: int, within_5: int, within_10: int, most: int, fallbacks: int
    ) -> None:
        """Add the counts of ``steps`` searches counted elsewhere (the
        compiled tick): as many :meth:`add` calls, ``most`` their largest
        ``checked``."""
        self.steps += steps
        self.first_count += first
        self.within_5_count += within_5
        self.within_10_count += within_10
        self.max_checked = max(self.max_checked, most)
        self.fallback_count += fallbacks

    def _pct(self, count: int) -> float:
        """``count`` as a percentage of ``steps`` (0.0 before any search)."""
        return 100.0 * count / self.steps if self.steps else 0.0

    @property
    def first_arrangement_pct(self) -> float:
        """Percentage [%] of searches solved by the all-enabled arrangement."""
        return self._pct(self.first_count)

    @property
    def within_5_pct(self) -> float:
        """Percentage [%] of searches that checked 5 or fewer arrangements."""
        return self._pct(self.within_5_count)

    @property
    def within_10_pct(self) -> float:
        """Percentage [%] of searches that checked 10 or fewer arrangements."""
        return self._pct(self.within_10_count)

    def as_dict(self) -> dict[str, float | int]:
        """The summary as in the run JSON's ``search`` object."""
        return {
            "steps": self.steps,
            "first_arrangement_pct": self.first_arrangement_pct,
            "within_5_pct": self.within_5_pct,
            "within_10_pct": self.within_10_pct,
            "max_checked": self.max_checked,
            "fallback_count": self.fallback_count,
        }


__all__ = ["SearchStats"]
