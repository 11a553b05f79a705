"""Footfall diagrams' data: ground-contact intervals per leg (paper Fig. 6).

From a gait's keyframes (:func:`footfall_data`, one cycle, ~20 ms) or from a
recorded run (:func:`footfall_from_trace`, e.g. the last seconds with a
transition window marked). Times in seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitstudio.gait.model import BoolArray, FloatArray, Gait
from gaitstudio.geometry.intervals import true_runs
from gaitstudio.studio.preview import PreviewError


@dataclass(frozen=True)
class Footfall:
    """Ground-contact intervals per leg, for a footfall diagram.

    Attributes:
        legs: leg names (one row of the diagram each).
        intervals_s: per leg, (start, end) contact intervals [s].
        duration_s: length of the time axis [s] (one period for a gait).
        start_s: start of the time axis [s] (0 for a gait).
        window: (start, end) [s] to mark (e.g. a transition), or None.
    """

    legs: tuple[str, ...]
    intervals_s: tuple[tuple[tuple[float, float], ...], ...]
    duration_s: float
    start_s: float = 0.0
    window: tuple[float, float] | None = None

    @property
    def duty_factors(self) -> tuple[float, ...]:
        """Per leg, the fraction of the time axis on the ground."""
        d = self.duration_s
        return tuple(sum(b - a for a, b in leg) / d if d > 0 else 0.0 for leg in self.intervals_s)


def footfall_data(gait: Gait, samples: int = 720) -> Footfall:
    """Contact intervals per leg over one cycle [s], from ``gait.footfall()``."""
    period = gait.period_s
    intervals = tuple(
        tuple((a * period, b * period) for a, b in leg) for leg in gait.footfall(samples)
    )
    return Footfall(tuple(gait.legs), intervals, period)


def footfall_from_trace(
    time_s: FloatArray,
    grounded: BoolArray,
    window: tuple[float, float] | None = None,
    legs: Sequence[str] | None = None,
) -> Footfall:
    """Contact intervals per leg from a recorded run.

    Args:
        time_s: (T,) increasing sample times [s].
        grounded: (T, N) True where a foot is on the ground; sample j holds
            until sample j + 1, so a contact starting at sample a and ending
            (first False) at sample b is [time_s[a], time_s[b]); one still on
            at the end closes at time_s[-1].
        window: (start, end) [s] to mark, e.g. the transition.
        legs: leg names; default "1".."N".

    Raises:
        PreviewError: shapes that do not fit, non-increasing times.
    """
    t = np.asarray(time_s, dtype=float)
    g = np.asarray(grounded, dtype=bool)
    if t.ndim != 1 or t.size == 0 or g.ndim != 2 or g.shape[0] != t.size:
        raise PreviewError(f"time_s (T,) and grounded (T, N) do not fit: {t.shape}, {g.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise PreviewError("time_s must be finite and strictly increasing")
    n = g.shape[1]
    names = tuple(str(i + 1) for i in range(n)) if legs is None else tuple(legs)
    if len(names) != n:
        raise PreviewError(f"{len(names)} leg names for {n} columns")
    if window is not None:
        if len(window) != 2 or not window[0] <= window[1]:
            raise PreviewError(f"window must be (start, end) with start <= end, got {window!r}")
        window = (float(window[0]), float(window[1]))
    out = []
    for i in range(n):
        leg = []
        for a, b in true_runs(g[:, i]):
            end = float(t[b]) if b < t.size else float(t[-1])
            if end > t[a]:
                leg.append((float(t[a]), end))
        out.append(tuple(leg))
    return Footfall(names, tuple(out), float(t[-1] - t[0]), float(t[0]), window)


__all__ = ["Footfall", "footfall_data", "footfall_from_trace"]
