"""Gaits as keyframe matrices: phases, timing, leg names.

A gait is a keyframe matrix K (M keyframes x N legs) of desired leg phases
[rad], the cycle fraction at which each keyframe is reached, the period [s]
of one cycle and the leg (column) names. Conventions (paper ERRATA): phase
increases with time; swing is [0, pi], stance [pi, 2pi]; phase 0 = liftoff,
pi = touchdown. Between two keyframes every leg moves *forward* from one
phase to the next.

It re-exports the phase maths of :mod:`gaitstudio.gait.phase`. The file
layer (YAML load/save, the library; format in ``docs/formats.md``) is
:mod:`gaitstudio.gait.files`, which imports this module (never the other
way round).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gaitstudio.arrays import read_only
from gaitstudio.errors import GaitError
from gaitstudio.gait.names import LEG_NAME_PATTERN, NAME_PATTERN
from gaitstudio.gait.phase import (
    TWO_PI,
    BoolArray,
    FloatArray,
    format_phase,
    forward_phase_distance,
    in_stance,
    parse_phase,
    wrap_phase_value,
    wrap_phases,
)
from gaitstudio.geometry.intervals import true_runs

RAISED_PHASE = math.pi / 2.0
"""[rad] a leg held at this phase in every keyframe is raised (unused)."""
RAISED_TOL = 1e-9
"""[rad] tolerance of the raised-leg test."""


def _uniform_times(count: int) -> FloatArray:
    """Uniform keyframe times: ``k / count`` for k = 0..count-1 (cycle fractions)."""
    return np.arange(count, dtype=float) / count


def _default_legs(count: int) -> tuple[str, ...]:
    """Default leg names "1".."N" (the robot's own leg order)."""
    return tuple(str(i + 1) for i in range(count))


@dataclass(frozen=True, eq=False)
class Gait:
    """A keyframe gait.

    Attributes:
        name: letters, digits, '_' and '-'.
        keyframes: (M, N) desired phases [rad], wrapped into [0, 2pi);
            read-only. Row k is reached at cycle fraction ``times[k]``.
        period_s: duration of one gait cycle [s], > 0.
        times: (M,) cycle fractions of the keyframes: first 0, strictly
            increasing, < 1. Default (empty array): uniform ``k / M``.
        legs: leg (column) names. Default (empty): "1".."N", meaning the
            robot's own leg order.
        description: free text.

    Raises:
        GaitError: on any invalid field.
    """

    name: str
    keyframes: FloatArray
    period_s: float
    times: FloatArray = field(default_factory=lambda: np.zeros(0))
    legs: tuple[str, ...] = ()
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not NAME_PATTERN.match(self.name):
            raise GaitError(f"gait name {self.name!r}: expected 1-64 letters, digits, '_' or '-'")
        try:
            keyframes = np.array(self.keyframes, dtype=float)
        except (TypeError, ValueError) as exc:
            raise GaitError(f"gait {self.name}: keyframes must be an (M, N) number array") from exc
        if keyframes.ndim != 2 or keyframes.shape[0] < 1 or keyframes.shape[1] < 1:
            raise GaitError(
                f"gait {self.name}: keyframes must be (M, N) with M, N >= 1, "
                f"got shape {keyframes.shape}"
            )
        if not np.all(np.isfinite(keyframes)):
            raise GaitError(f"gait {self.name}: keyframes must be finite")
        num_keyframes, num_legs = keyframes.shape
        object.__setattr__(self, "keyframes", read_only(wrap_phases(keyframes)))
        self._set_period()
        self._set_times(num_keyframes)
        self._set_legs(num_legs)
        if not isinstance(self.description, str):
            raise GaitError(f"gait {self.name}: description must be text")

    def _set_period(self) -> None:
        """Validate ``period_s`` [s] (finite, > 0) and store it as float."""
        if isinstance(self.period_s, bool) or not isinstance(
            self.period_s, (int, float, np.integer, np.floating)
        ):
            raise GaitError(f"gait {self.name}: period_s must be a number [s]")
        period = float(self.period_s)
        if not math.isfinite(period) or period <= 0.0:
            raise GaitError(f"gait {self.name}: period_s must be finite and > 0, got {period}")
        object.__setattr__(self, "period_s", period)

    def _set_times(self, num_keyframes: int) -> None:
        """Validate the keyframe times (cycle fractions) or fill in uniform ones."""
        times = np.array(self.times, dtype=float).reshape(-1)
        if times.size == 0:
            times = _uniform_times(num_keyframes)
        if times.size != num_keyframes:
            raise GaitError(f"gait {self.name}: {times.size} times for {num_keyframes} keyframes")
        if not np.all(np.isfinite(times)):
            raise GaitError(f"gait {self.name}: times must be finite")
        if times[0] != 0.0:
            raise GaitError(f"gait {self.name}: the first keyframe time must be 0")
        if np.any(np.diff(times) <= 0.0) or times[-1] >= 1.0:
            raise GaitError(
                f"gait {self.name}: times must be strictly increasing cycle fractions < 1"
            )
        object.__setattr__(self, "times", read_only(times + 0.0))

    def _set_legs(self, num_legs: int) -> None:
        """Validate the leg names or fill in "1".."N"."""
        legs = tuple(self.legs) if self.legs else _default_legs(num_legs)
        if len(legs) != num_legs:
            raise GaitError(
                f"gait {self.name}: {len(legs)} leg names for {num_legs} keyframe columns"
            )
        for leg in legs:
            if not isinstance(leg, str) or not LEG_NAME_PATTERN.match(leg):
                raise GaitError(f"gait {self.name}: bad leg name {leg!r}")
        duplicates = sorted({leg for leg in legs if legs.count(leg) > 1})
        if duplicates:
            raise GaitError(f"gait {self.name}: duplicate legs {', '.join(duplicates)}")
        object.__setattr__(self, "legs", legs)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Gait):
            return NotImplemented
        return (
            self.name == other.name
            and self.period_s == other.period_s
            and self.legs == other.legs
            and self.description == other.description
            and np.array_equal(self.keyframes, other.keyframes)
            and np.array_equal(self.times, other.times)
        )

    def __hash__(self) -> int:
        return hash(
            (self.name, self.period_s, self.legs, self.description, self.keyframes.tobytes())
        )

    def __repr__(self) -> str:
        rows = "; ".join(" ".join(format_phase(p) for p in row) for row in self.keyframes)
        return (
            f"Gait(name={self.name!r}, period_s={self.period_s}, legs={self.legs}, "
            f"times={self.times.tolist()}, keyframes=[{rows}])"
        )

    @property
    def num_keyframes(self) -> int:
        """M, the number of keyframes (rows)."""
        return int(self.keyframes.shape[0])

    @property
    def num_legs(self) -> int:
        """N, the number of legs (columns)."""
        return int(self.keyframes.shape[1])

    @property
    def raised_legs(self) -> BoolArray:
        """(N,) True for legs held at pi/2 in every keyframe (raised, unused)."""
        return np.asarray(np.all(np.abs(self.keyframes - RAISED_PHASE) <= RAISED_TOL, axis=0))

    @property
    def keyframe_times_s(self) -> FloatArray:
        """(M,) time of each keyframe within the cycle [s]."""
        return self.times * self.period_s

    @property
    def uniform_times(self) -> bool:
        """True when the keyframe times are the default ``k / M``."""
        return bool(np.array_equal(self.times, _uniform_times(self.num_keyframes)))

    def segment_at(self, fraction: float) -> tuple[int, int, float]:
        """Keyframe segment at a cycle fraction (taken modulo 1).

        Returns:
            (index of the keyframe at or before, index of the next keyframe
            (wrapping to 0), fraction of the way between them in [0, 1)).
        """
        f = float(fraction) % 1.0
        if f >= 1.0:
            f = 0.0
        k = int(np.searchsorted(self.times, f, side="right")) - 1
        k = max(k, 0)
        nxt = (k + 1) % self.num_keyframes
        t0 = float(self.times[k])
        t1 = float(self.times[k + 1]) if k + 1 < self.num_keyframes else 1.0
        s = (f - t0) / (t1 - t0)
        return k, nxt, min(max(s, 0.0), math.nextafter(1.0, 0.0))

    def phases_at(self, fraction: float) -> FloatArray:
        """(N,) nominal phases [rad] in [0, 2pi) at a cycle fraction.

        Each leg advances forward (phase increasing) from keyframe k's phase
        to keyframe k+1's phase, linearly in time; equal phases mean the leg
        stands still.
        """
        k, nxt, s = self.segment_at(fraction)
        start = self.keyframes[k]
        distance = forward_phase_distance(start, self.keyframes[nxt])
        return wrap_phases(start + s * distance)

    def phases_at_many(self, fractions: FloatArray) -> FloatArray:
        """(S, N) :meth:`phases_at` of S cycle fractions at once (the same
        arithmetic, element by element)."""
        f = np.mod(np.asarray(fractions, dtype=float), 1.0)
        f = np.where(f >= 1.0, 0.0, f)
        times = self.times
        k = np.maximum(np.searchsorted(times, f, side="right") - 1, 0)
        nxt = (k + 1) % self.num_keyframes
        t1 = np.append(times[1:], 1.0)[k]
        s = np.clip((f - times[k]) / (t1 - times[k]), 0.0, math.nextafter(1.0, 0.0))
        start = self.keyframes[k]
        return wrap_phases(start + s[:, None] * forward_phase_distance(start, self.keyframes[nxt]))

    def in_stance_at(self, fraction: float) -> BoolArray:
        """(N,) True for legs on the ground at a cycle fraction."""
        return in_stance(self.phases_at(fraction))

    def cycle_travel(self) -> FloatArray:
        """(N,) total forward phase travel [rad] of each leg over one cycle.

        A walking leg of a well-formed gait travels exactly 2pi (one cycle);
        a raised or standing leg travels 0.
        """
        rolled = np.roll(self.keyframes, -1, axis=0)
        return np.asarray(np.sum(forward_phase_distance(self.keyframes, rolled), axis=0))

    def footfall(self, samples: int = 720) -> list[list[tuple[float, float]]]:
        """Per leg, the ground-contact intervals as (start, end) cycle fractions.

        The cycle is sampled at the midpoints of ``samples`` equal bins
        (resolution 1/samples); intervals lie in [0, 1] and one that wraps
        past the end of the cycle is split at 1 -> 0.
        """
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise GaitError(f"footfall samples must be a positive integer, got {samples!r}")
        mids = (np.arange(samples) + 0.5) / samples
        contact = in_stance(self.phases_at_many(mids))
        intervals: list[list[tuple[float, float]]] = []
        for leg in range(self.num_legs):
            runs = true_runs(contact[:, leg])
            intervals.append([(start / samples, end / samples) for start, end in runs])
        return intervals

    def duty_factors(self, samples: int = 720) -> FloatArray:
        """(N,) fraction of the cycle each leg is on the ground."""
        return np.array([sum(b - a for a, b in leg) for leg in self.footfall(samples)])

    def replace(self, **changes: Any) -> Gait:
        """A copy with some fields changed (validated again).

        When ``keyframes`` changes its row count and ``times`` is not given,
        uniform times are used if the old ones were uniform; likewise default
        leg names follow a change of column count.
        """
        if "keyframes" in changes:
            new_shape = np.shape(changes["keyframes"])
            if (
                "times" not in changes
                and self.uniform_times
                and len(new_shape) == 2
                and new_shape[0] != self.num_keyframes
            ):
                changes["times"] = np.zeros(0)
            if (
                "legs" not in changes
                and self.legs == _default_legs(self.num_legs)
                and len(new_shape) == 2
                and new_shape[1] != self.num_legs
            ):
                changes["legs"] = ()
        return dataclasses.replace(self, **changes)

    def for_robot(self, leg_names: Sequence[str]) -> Gait:
        """This gait with its columns in a robot's leg order.

        Columns are matched by leg name and reordered to ``leg_names``. A
        gait whose legs are the defaults "1".."N" and has as many columns as
        the robot has legs is taken in the robot's own order.

        Raises:
            GaitError: naming the unknown or missing legs.
        """
        robot_legs = tuple(str(leg) for leg in leg_names)
        if self.legs == robot_legs:
            return self
        if set(self.legs) == set(robot_legs) and len(self.legs) == len(robot_legs):
            order = [self.legs.index(leg) for leg in robot_legs]
            return self.replace(keyframes=self.keyframes[:, order], legs=robot_legs)
        if self.legs == _default_legs(self.num_legs) and self.num_legs == len(robot_legs):
            return self.replace(legs=robot_legs)
        unknown = [leg for leg in self.legs if leg not in robot_legs]
        missing = [leg for leg in robot_legs if leg not in self.legs]
        parts = []
        if unknown:
            parts.append(f"unknown leg{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}")
        if missing:
            parts.append(f"no column for leg{'s' if len(missing) > 1 else ''} {', '.join(missing)}")
        raise GaitError(
            f"gait {self.name} does not fit the robot's legs ({', '.join(robot_legs)}): "
            + "; ".join(parts)
        )


__all__ = [
    "LEG_NAME_PATTERN",
    "NAME_PATTERN",
    "TWO_PI",
    "BoolArray",
    "FloatArray",
    "Gait",
    "format_phase",
    "forward_phase_distance",
    "in_stance",
    "parse_phase",
    "wrap_phase_value",
    "wrap_phases",
]
