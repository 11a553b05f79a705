"""What ``gaitstudio tables`` runs: its configuration and the plan made of it.

Apart from :mod:`gaitstudio.paper.tables` (which runs the plan) so that the
report (:mod:`gaitstudio.paper.tables_report`) can take both without
importing the runner back.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from gaitstudio.defaults import (
    DEFAULT_FEEDFORWARD,
    DEFAULT_JOBS,
    DEFAULT_ROBOT,
    FEEDFORWARD_CHOICES,
)
from gaitstudio.errors import GaitstudioError


@dataclass(frozen=True)
class TablesConfig:
    """What to run. ``phases``: trigger points as fractions of the source
    period, besides every keyframe of the source and, for a source with
    fewer than :data:`gaitstudio.paper.tables.LEAST_PHASES` keyframes, the midpoints between them
    (results are given per trigger phase and averaged over them); ``feedforwards``: the CPG rules
    measured, the default first (its numbers fill the four contract CSVs);
    ``reduced`` runs two transitions, one lambda and one trigger phase (for
    the test suite); ``jobs``: worker processes (the machine has 2 cores)."""

    out: Path = Path("docs/results")
    physics: bool = False
    phases: tuple[float, ...] = ()
    reduced: bool = False
    robot: str = DEFAULT_ROBOT
    jobs: int = DEFAULT_JOBS
    feedforwards: tuple[str, ...] = (
        DEFAULT_FEEDFORWARD,
        *(f for f in FEEDFORWARD_CHOICES if f != DEFAULT_FEEDFORWARD),
    )

    def __post_init__(self) -> None:
        bad = [f for f in self.feedforwards if f not in FEEDFORWARD_CHOICES]
        if bad or not self.feedforwards:
            raise GaitstudioError(
                f"tables: feedforwards {bad or '(none)'}: expected some of {FEEDFORWARD_CHOICES}"
            )
        if not all(0.0 <= p < 1.0 for p in self.phases):
            raise GaitstudioError(f"tables: phases must be fractions in [0, 1), got {self.phases}")


@dataclass(frozen=True)
class Plan:
    """The transitions each table needs; ``phases[source]``: its trigger
    phases (the config's, and every keyframe of the source)."""

    t1: tuple[tuple[str, str], ...]
    t23: tuple[str, ...]
    lambdas: tuple[float, ...]
    search: tuple[tuple[str, str], ...]
    phases: dict[str, tuple[float, ...]]
    feedforwards: tuple[str, ...]
    periods: dict[str, float]  #: short gait name -> period [s]


__all__ = ["Plan", "TablesConfig"]
