"""Per-tick measures of a run that ``gaitstudio tables`` adds to the
transition metrics of :mod:`gaitstudio.control.metrics` (which are counted live, tick
by tick, by the controller).

- :class:`LockedCycle`: a gait's own cycle as the controller walks it
  (phases against the gait clock, from a steady run). Between keyframes it
  departs from straight-line interpolation of the keyframes (constant ground
  speed warps stance, Kuramoto bends swing), so coupling judged against it
  can be judged at every tick, not only at keyframes.
- :func:`coupled_every_tick_s`: the first tick after the transition at which
  every leg is within a tolerance of the destination's locked cycle at the
  destination clock.
- :func:`window_stoppage_pct`: leg stoppage over a window of fixed length
  (the paper's Table II denominators are fixed numbers of leg updates).
- :func:`searched_counts`: arrangements checked per searched tick in a window.

Times are the trace's controller times [s] (a tick's row is stamped with the
time at its end); phases in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gaitstudio.errors import GaitstudioError
from gaitstudio.sim.run_result import RunTrace

FloatArray = NDArray[np.float64]

EVERY_TICK_TOL_RAD = 0.05
"""Tolerance [rad] of :func:`coupled_every_tick_s` (issue 24: the locked
cycle is only sampled at the ticks of one cycle, and legs swing fast)."""


@dataclass(frozen=True)
class LockedCycle:
    """A gait's cycle as walked: ``theta[j]`` (N phases [rad]) at the clock
    fraction ``fraction[j]`` in [0, 1), sorted by fraction."""

    period_s: float
    fraction: FloatArray
    theta: FloatArray

    def __post_init__(self) -> None:
        f, th = np.asarray(self.fraction, float), np.asarray(self.theta, float)
        if f.ndim != 1 or th.ndim != 2 or len(f) != len(th) or len(f) < 2:
            raise GaitstudioError(
                f"LockedCycle: need (S,) fractions and (S, N) phases, S >= 2; got "
                f"{f.shape} and {th.shape}"
            )
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(th))):
            raise GaitstudioError("LockedCycle: fractions and phases must be finite")
        if np.any(np.diff(f) < 0) or f[0] < 0 or f[-1] >= 1:
            raise GaitstudioError("LockedCycle: fractions must be sorted in [0, 1)")

    @classmethod
    def of_trace(cls, trace: RunTrace, period_s: float) -> LockedCycle:
        """The last full clock cycle of a steady run (no transition) of a gait
        of period ``period_s`` [s]; raises when the run is shorter than one
        cycle of clock advance or its last ticks were not recorded."""
        clock = np.asarray(trace.clock_s, float)
        if len(clock) < 2 or not np.all(np.isfinite(clock)):
            raise GaitstudioError("LockedCycle: the run needs recorded clocks (a kinematic run)")
        step = np.mod(np.diff(clock), period_s)  # clock advance per tick (0 while held)
        covered = np.cumsum(step[::-1])  # advance over the last 1, 2, ... ticks
        full = np.flatnonzero(covered >= period_s - 1e-9)
        if full.size == 0:
            raise GaitstudioError(
                f"LockedCycle: the run's clock covers {covered[-1]:.3f} s, less than one "
                f"cycle of {period_s:g} s"
            )
        rows = slice(len(clock) - 1 - int(full[0]), len(clock))
        fraction = np.mod(clock[rows] / period_s, 1.0)
        order = np.argsort(fraction, kind="stable")
        return cls(float(period_s), fraction[order], np.asarray(trace.theta[rows], float)[order])

    def at(self, fraction: FloatArray) -> FloatArray:
        """(M, N) phases at the (M,) clock fractions: the nearest sample
        (circularly; fractions taken mod 1)."""
        f = np.mod(np.asarray(fraction, float), 1.0)
        ext = np.concatenate([self.fraction - 1.0, self.fraction, self.fraction + 1.0])
        j = np.clip(np.searchsorted(ext, f), 1, len(ext) - 1)
        nearest = np.where(f - ext[j - 1] <= ext[j] - f, j - 1, j) % len(self.fraction)
        return self.theta[nearest]


def cycle_error_rad(theta: FloatArray, clock_s: FloatArray, cycle: LockedCycle) -> FloatArray:
    """(T,) largest wrapped phase difference [rad, in [0, pi]] between each
    row of ``theta`` (T, N) and ``cycle`` at the clock ``clock_s`` (T,) [s];
    NaN where the row is not recorded."""
    th = np.asarray(theta, float)
    clock = np.asarray(clock_s, float)
    out = np.full(len(clock), np.nan)
    ok = np.isfinite(clock) & np.all(np.isfinite(th), axis=1)
    if ok.any():
        ref = cycle.at(clock[ok] / cycle.period_s)
        d = np.angle(np.exp(1j * (th[ok] - ref)))
        out[ok] = np.max(np.abs(d), axis=1)
    return out


def coupled_every_tick_s(
    trace: RunTrace, cycle: LockedCycle, start_s: float, tol_rad: float = EVERY_TICK_TOL_RAD
) -> float | None:
    """Time from the request at ``start_s`` [s] to the first tick at which
    the CPG follows the destination (its transition over) and every leg is
    within ``tol_rad`` of the destination's locked ``cycle`` at the
    destination clock; None when no recorded tick is."""
    err = cycle_error_rad(trace.theta, trace.clock_s, cycle)
    hit = np.flatnonzero(np.asarray(trace.following, bool) & (err < tol_rad))
    return None if hit.size == 0 else float(trace.time_s[hit[0]] - start_s)


def _window(trace: RunTrace, start_s: float, end_s: float) -> NDArray[np.bool_]:
    """Rows of the ticks that ran in (start_s, end_s] (a row's time is its end)."""
    t = np.asarray(trace.time_s, float)
    return (t > start_s + 1e-9) & (t <= end_s + 1e-9)


def window_stoppage_pct(trace: RunTrace, start_s: float, window_s: float) -> float:
    """Leg stoppage [%] over the ticks of ``window_s`` [s] from ``start_s``:
    legs the search disabled / (legs x ticks of the window). Ticks held for
    the body count in the denominator and not as stoppage (as in
    :mod:`gaitstudio.control.metrics`); ticks past the run's end are not counted."""
    rows = _window(trace, start_s, start_s + window_s)
    if not rows.any():
        return 0.0
    searched = np.asarray(trace.checked)[rows] > 0
    disabled = ~np.asarray(trace.enabled, bool)[rows] & searched[:, None]
    return 100.0 * float(np.count_nonzero(disabled)) / float(disabled.size)


def searched_counts(trace: RunTrace, start_s: float, end_s: float) -> NDArray[np.int64]:
    """Arrangements checked at each searched tick in (start_s, end_s] [s]
    (ticks held for the body run no search and are left out)."""
    c = np.asarray(trace.checked)[_window(trace, start_s, end_s)]
    return c[c > 0].astype(np.int64)


__all__ = [
    "EVERY_TICK_TOL_RAD",
    "LockedCycle",
    "coupled_every_tick_s",
    "cycle_error_rad",
    "searched_counts",
    "window_stoppage_pct",
]
