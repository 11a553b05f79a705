"""Transition metrics: liftoffs, leg stoppage, coupling time (paper Tables I-III).

Definitions (used by ``gaitstudio run`` and ``gaitstudio tables``):

- *transition window*: from the tick the transition is requested until the
  tick the legs are coupled to the destination gait (or the end of the run
  when they never couple).
- *liftoff*: a leg that was on the ground at the previous tick and is in the
  air at this tick (its phase crossed 0), counted inside the window.
- *leg stoppage* [%]: disabled leg updates / all leg updates inside the window
  x 100, where an update is one leg at one tick, and "disabled" means the
  stable-arrangement search switched that leg's oscillator off. Ticks where
  the whole CPG is held for the body to move are not counted as stoppage
  (they are reported as ``held_s``).
- *coupled*: the first destination keyframe, reached by the destination
  gait's clock after the requested transition time has elapsed, at which
  every leg's phase is within ``tol`` of that keyframe's phase (wrapped
  difference). Coupling is judged at keyframes because that is where a
  keyframe gait is defined: between keyframes the CPG's own locked cycle
  departs from straight-line interpolation (constant ground speed warps
  stance, Kuramoto bends swing). ``coupled_after_s`` is that tick's time
  minus the request time, so its resolution is the keyframe spacing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def phase_error(theta: FloatArray, reference: FloatArray) -> float:
    """Largest wrapped phase difference |theta - reference| [rad], in [0, pi]."""
    d = np.angle(np.exp(1j * (np.asarray(theta) - np.asarray(reference))))
    return float(np.max(np.abs(d))) if d.size else 0.0


def count_liftoffs(grounded_before: BoolArray, grounded_after: BoolArray) -> int:
    """Number of legs that left the ground between two ticks."""
    return int(np.count_nonzero(np.asarray(grounded_before) & ~np.asarray(grounded_after)))


def longest_true_run(flags: BoolArray) -> int:
    """Length of the longest stretch of consecutive True entries of ``flags``
    (e.g. ticks in which no oscillator advanced: ``longest_stall_s`` of a
    run is this times the tick)."""
    f = np.asarray(flags, bool).astype(np.int8)
    if not f.any():
        return 0
    edges = np.flatnonzero(np.diff(np.concatenate(([0], f, [0]))))
    return int(np.max(edges[1::2] - edges[::2]))


@dataclass(frozen=True)
class TransitionStatus:
    """What a transition has done so far (immutable; published in snapshots).

    Attributes:
        source: name of the gait the transition started from.
        destination: name of the destination gait.
        start_s: controller time of the request [s].
        requested_s: requested transition duration [s].
        target_kind: "closest-point" or "keyframe".
        target_fraction: destination cycle fraction aimed at, in [0, 1).
        progress: elapsed / requested, clipped to [0, 1].
        liftoffs: liftoffs inside the window so far.
        stoppage_pct: leg stoppage inside the window so far [%].
        held_s: time the CPG was held for body translation in the window [s].
        coupled: True once coupled.
        coupled_after_s: coupling time after the request [s], or None.
        min_margin_m: least stability margin of the controller's stance
            inside the window so far [m] (inf before the first tick).
    """

    source: str
    destination: str
    start_s: float
    requested_s: float
    target_kind: str
    target_fraction: float
    progress: float
    liftoffs: int
    stoppage_pct: float
    held_s: float
    coupled: bool
    coupled_after_s: float | None
    min_margin_m: float = math.inf


class TransitionRecorder:
    """Accumulates one transition's metrics, one tick at a time."""

    def __init__(
        self,
        source: str,
        destination: str,
        start_s: float,
        requested_s: float,
        target_kind: str,
        target_fraction: float,
        tol_rad: float,
    ) -> None:
        self.source = source
        self.destination = destination
        self.start_s = start_s
        self.requested_s = requested_s
        self.target_kind = target_kind
        self.target_fraction = target_fraction
        self.tol_rad = tol_rad
        self.liftoffs = 0
        self.leg_updates = 0
        self.disabled_updates = 0
        self.held_s = 0.0
        self.coupled_after_s: float | None = None
        self.min_margin_m = math.inf
        self._elapsed = 0.0
        self._final: TransitionStatus | None = None  # the status, once coupled

    @property
    def coupled(self) -> bool:
        return self.coupled_after_s is not None

    def update(
        self,
        time_s: float,
        dt: float,
        grounded_before: BoolArray,
        grounded_after: BoolArray,
        enabled: BoolArray,
        held: bool,
        transition_over: bool,
        error_to_destination_rad: float,
        margin_m: float = math.inf,
    ) -> None:
        """Record one tick (a no-op once coupled).

        Args:
            time_s: controller time at the end of the tick [s].
            dt: tick length [s].
            grounded_before, grounded_after: (N,) contact flags around the tick.
            enabled: (N,) oscillators the search let update this tick.
            held: the CPG was held for the body this tick.
            transition_over: the requested duration has elapsed (the CPG now
                follows the destination gait's clock).
            error_to_destination_rad: largest phase error to the destination.
            margin_m: the stance's stability margin after the tick [m].
        """
        if self.coupled:
            return
        self._elapsed = time_s - self.start_s
        self.min_margin_m = min(self.min_margin_m, float(margin_m))
        self.liftoffs += count_liftoffs(grounded_before, grounded_after)
        if held:
            self.held_s += dt
        else:
            self.leg_updates += len(enabled)
            self.disabled_updates += int(np.count_nonzero(~np.asarray(enabled)))
        if transition_over and error_to_destination_rad < self.tol_rad:
            self.coupled_after_s = self._elapsed

    @property
    def stoppage_pct(self) -> float:
        if self.leg_updates == 0:
            return 0.0
        return 100.0 * self.disabled_updates / self.leg_updates

    def status(self) -> TransitionStatus:
        """The transition so far; once coupled nothing changes any more, and
        the same object is returned (the app asks for it every tick)."""
        if self._final is not None:
            return self._final
        progress = 1.0 if self.requested_s <= 0 else min(1.0, self._elapsed / self.requested_s)
        status = TransitionStatus(
            source=self.source,
            destination=self.destination,
            start_s=self.start_s,
            requested_s=self.requested_s,
            target_kind=self.target_kind,
            target_fraction=self.target_fraction,
            progress=max(0.0, progress),
            liftoffs=self.liftoffs,
            stoppage_pct=self.stoppage_pct,
            held_s=self.held_s,
            coupled=self.coupled,
            coupled_after_s=self.coupled_after_s,
            min_margin_m=self.min_margin_m,
        )
        if self.coupled:
            self._final = status
        return status


@dataclass(frozen=True)
class StepTimes:
    """Controller tick wall times [us]: median, 99th percentile, maximum,
    over the ``timed`` ticks the Python controller ran (of ``ticks``; a
    physics run's other ticks ran in compiled batches with their physics,
    :mod:`gaitstudio.sim.physics_batch`)."""

    median: float
    p99: float
    max: float
    timed: int = 0
    ticks: int = 0

    @staticmethod
    def of(samples_s: list[float] | FloatArray) -> StepTimes:
        """Of the finite samples [s] (a tick run in a compiled batch with its
        physics, :mod:`gaitstudio.sim.physics_batch`, is NaN: not timed alone)."""
        all_ = np.asarray(samples_s, float) * 1e6
        a = all_[np.isfinite(all_)]
        if a.size == 0:
            return StepTimes(0.0, 0.0, 0.0, 0, all_.size)
        return StepTimes(
            median=float(np.median(a)), p99=float(np.percentile(a, 99)), max=float(a.max()),
            timed=int(a.size), ticks=int(all_.size),
        )  # fmt: skip
