"""Gaits as keyframe matrices: phases, timing, leg names, YAML files.

A gait is a keyframe matrix K (M keyframes x N legs) of desired leg phases
[rad], the cycle fraction at which each keyframe is reached, the period [s]
of one cycle and the leg (column) names. Conventions (paper ERRATA): phase
increases with time; swing is [0, pi], stance [pi, 2pi]; phase 0 = liftoff,
pi = touchdown. Between two keyframes every leg moves *forward* from one
phase to the next.

The YAML format (``gaits/*.yaml``, format version 1) is in
``docs/formats.md``; the safe YAML layer (size and alias limits, line
numbers) is :mod:`gaitstudio.yaml_safe`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import re
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from gaitstudio.errors import FileFormatError, GaitError
from gaitstudio.yaml_safe import (
    DOCUMENT_FIELD,
    YamlDocument,
    check_keys,
    parse_yaml,
    read_limited,
)

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

TWO_PI = 2.0 * math.pi
STANCE_SIN_TOL = 1e-9
"""|sin(phase)| below this counts as on the ground (touchdown/liftoff)."""
RAISED_PHASE = math.pi / 2.0
"""[rad] a leg held at this phase in every keyframe is raised (unused)."""
RAISED_TOL = 1e-9
"""[rad] tolerance of the raised-leg test."""
FORMAT_MAX_DENOMINATOR = 12
"""Largest q for which :func:`format_phase` writes ``k pi/q``."""

NAME_PATTERN = re.compile(r"^[A-Za-z0-9_-]{1,64}$")
"""Gait names: letters, digits, '_' and '-' (1 to 64 characters)."""
LEG_NAME_PATTERN = re.compile(r"^[A-Za-z0-9_.-]{1,32}$")
"""Leg names: letters, digits, '_', '.' and '-' (1 to 32 characters)."""

_PHASE_RE = re.compile(
    r"""^\s*
    (?P<sign>[+-])?\s*
    (?P<coef>(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)?\s*
    (?P<star>\*)?\s*
    (?P<pi>pi|π)?\s*
    (?:/\s*(?P<div>\d+))?
    \s*$""",
    re.VERBOSE,
)


def wrap_phase_value(value: float) -> float:
    """Wrap one phase [rad] into [0, 2pi) (never returns 2pi or -0.0)."""
    wrapped = float(value) % TWO_PI
    if wrapped >= TWO_PI:
        wrapped = 0.0
    return wrapped + 0.0


def _wrap_array(values: FloatArray) -> FloatArray:
    """Wrap an array of phases [rad] into [0, 2pi)."""
    wrapped = np.mod(values, TWO_PI)
    wrapped[wrapped >= TWO_PI] = 0.0
    return wrapped + 0.0


def _pi_fraction_value(ratio: Fraction) -> float:
    """Phase [rad] of ``ratio * pi`` with ratio reduced modulo 2 first."""
    reduced = ratio % 2
    return wrap_phase_value(reduced.numerator * math.pi / reduced.denominator)


def parse_phase(value: str | float | int) -> float:
    """Parse a phase into radians in [0, 2pi).

    Numbers are radians. Strings follow ``[sign][number]["pi"]["/" integer]``
    (``pi``, ``3pi/2``, ``1.5pi``, ``-pi/2``, ``0.25``, ``3*pi/4``); multiples
    of pi are reduced exactly (as fractions) before conversion, so ``-pi/2``,
    ``3pi/2`` and ``1.5pi`` give the same float. Nothing is evaluated.

    Raises:
        ValueError: with a short reason, for anything else (bools, NaN, inf,
            division by zero, unknown text).
    """
    if isinstance(value, bool):
        raise ValueError("a phase must be a number or text such as '3pi/2', not a boolean")
    if isinstance(value, (int, float, np.integer, np.floating)):
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"a phase must be finite, got {number!r}")
        return wrap_phase_value(number)
    if not isinstance(value, str):
        raise ValueError(f"a phase must be a number or text, got {type(value).__name__}")
    if len(value) > 64:
        raise ValueError("phase text too long (at most 64 characters)")
    match = _PHASE_RE.match(value)
    if match is None or (match["coef"] is None and match["pi"] is None):
        raise ValueError(f"cannot read phase {value!r}: expected e.g. 'pi', '3pi/2', '0.25'")
    if match["star"] and not (match["coef"] and match["pi"]):
        raise ValueError(f"cannot read phase {value!r}: '*' must join a number and 'pi'")
    sign = -1 if match["sign"] == "-" else 1
    div = int(match["div"]) if match["div"] else 1
    if div == 0:
        raise ValueError(f"cannot read phase {value!r}: division by zero")
    coef_text = match["coef"] or "1"
    if match["pi"]:
        return _pi_fraction_value(sign * Fraction(coef_text) / div)
    number = sign * float(coef_text) / div
    if not math.isfinite(number):
        raise ValueError(f"a phase must be finite, got {value!r}")
    return wrap_phase_value(number)


def _pi_fraction_text(k: int, q: int) -> str:
    """Text ``k pi/q`` in lowest terms (``"0"``, ``"pi"``, ``"3pi/2"``)."""
    if k == 0:
        return "0"
    g = math.gcd(k, q)
    k, q = k // g, q // g
    head = "pi" if k == 1 else f"{k}pi"
    return head if q == 1 else f"{head}/{q}"


def format_phase(value: float) -> str:
    """Text for a phase [rad]: ``k pi/q`` (q <= 12) or the float's repr.

    The value is wrapped into [0, 2pi) first. A ``k pi/q`` form is used
    when it is within 1e-12 of the value *and* parses back to exactly the
    same float, so ``parse_phase(format_phase(x)) == x`` for every x in
    [0, 2pi).
    """
    x = wrap_phase_value(value)
    for q in range(1, FORMAT_MAX_DENOMINATOR + 1):
        k = round(x * q / math.pi)
        if abs(k * math.pi / q - x) <= 1e-12:
            text = _pi_fraction_text(k % (2 * q), q)
            if parse_phase(text) == x:
                return text
    return repr(x)


def in_stance(phases: FloatArray | Sequence[float] | float) -> BoolArray:
    """True where a phase [rad] is in stance: [pi, 2pi] including 0 and pi.

    Uses ``sin(phase) <= 1e-9``, so touchdown (pi) and liftoff (0) count as
    on the ground.
    """
    return np.asarray(np.sin(np.asarray(phases, dtype=float)) <= STANCE_SIN_TOL)


def forward_phase_distance(start: FloatArray, end: FloatArray) -> FloatArray:
    """Forward (increasing) distance [rad] from ``start`` to ``end`` in [0, 2pi)."""
    return _wrap_array(np.asarray(end, dtype=float) - np.asarray(start, dtype=float))


def _uniform_times(count: int) -> FloatArray:
    """Uniform keyframe times: ``k / count`` for k = 0..count-1 (cycle fractions)."""
    return np.arange(count, dtype=float) / count


def _default_legs(count: int) -> tuple[str, ...]:
    """Default leg names "1".."N" (the robot's own leg order)."""
    return tuple(str(i + 1) for i in range(count))


def _readonly(array: FloatArray) -> FloatArray:
    """A read-only float copy of ``array``."""
    out = np.array(array, dtype=float, copy=True)
    out.flags.writeable = False
    return out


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
        object.__setattr__(self, "keyframes", _readonly(_wrap_array(keyframes)))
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
        object.__setattr__(self, "times", _readonly(times + 0.0))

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
        return _wrap_array(start + s * distance)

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
        contact = np.array([self.in_stance_at(float(f)) for f in mids])
        intervals: list[list[tuple[float, float]]] = []
        for leg in range(self.num_legs):
            leg_intervals: list[tuple[float, float]] = []
            column = contact[:, leg]
            start: int | None = None
            for i, grounded in enumerate(column):
                if grounded and start is None:
                    start = i
                elif not grounded and start is not None:
                    leg_intervals.append((start / samples, i / samples))
                    start = None
            if start is not None:
                leg_intervals.append((start / samples, 1.0))
            intervals.append(leg_intervals)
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
            parts.append(f"unknown legs {', '.join(unknown)}")
        if missing:
            parts.append(f"no column for legs {', '.join(missing)}")
        raise GaitError(
            f"gait {self.name} does not fit the robot's legs ({', '.join(robot_legs)}): "
            + "; ".join(parts)
        )


# --------------------------------------------------------------------------
# Gait files (format version 1): see docs/formats.md.

GAIT_KEYS = ("name", "description", "period", "legs", "keyframes", "times")
"""Every key a gait file may have."""
GAIT_REQUIRED_KEYS = ("name", "period", "keyframes")
"""Keys a gait file must have."""
GAITS_ENV = "GAITSTUDIO_GAITS"
"""Environment variable overriding :func:`library_dir`."""


def _is_number(value: object) -> bool:
    """True for int/float YAML values (not booleans)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _fail(source: str, doc: YamlDocument, path: str, expected: str) -> FileFormatError:
    """A FileFormatError for ``path`` with its line."""
    return FileFormatError(source, path, expected, doc.line(path))


def _read_name(data: Mapping[str, Any], source: str, doc: YamlDocument) -> str:
    """The gait name (validated)."""
    name = data["name"]
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise _fail(source, doc, "name", f"1-64 letters, digits, '_' or '-', got {name!r}")
    return name


def _read_period(data: Mapping[str, Any], source: str, doc: YamlDocument) -> float:
    """The period [s] (a finite number > 0)."""
    period = data["period"]
    if not _is_number(period) or not math.isfinite(period) or period <= 0:
        raise _fail(source, doc, "period", f"a number of seconds > 0, got {period!r}")
    return float(period)


def _read_keyframes(data: Mapping[str, Any], source: str, doc: YamlDocument) -> FloatArray:
    """The (M, N) keyframe matrix [rad], each phase parsed and wrapped."""
    rows = data["keyframes"]
    if not isinstance(rows, list) or not rows:
        raise _fail(
            source,
            doc,
            "keyframes",
            "a non-empty list of keyframes (lists of phases), "
            f"got {type(rows).__name__ if rows != [] else 'an empty list'}",
        )
    width: int | None = None
    matrix: list[list[float]] = []
    for k, row in enumerate(rows):
        path = f"keyframes[{k}]"
        if not isinstance(row, list) or not row:
            raise _fail(source, doc, path, "a non-empty list of phases, one per leg")
        if width is None:
            width = len(row)
        elif len(row) != width:
            raise _fail(source, doc, path, f"{width} phases like keyframes[0], got {len(row)}")
        parsed = []
        for i, value in enumerate(row):
            try:
                parsed.append(parse_phase(value))
            except ValueError as exc:
                raise _fail(source, doc, f"{path}[{i}]", f"a phase: {exc}") from None
        matrix.append(parsed)
    return np.array(matrix, dtype=float)


def _read_legs(
    data: Mapping[str, Any], source: str, doc: YamlDocument, num_legs: int
) -> tuple[str, ...]:
    """Leg names (numbers become text), unique, one per keyframe column."""
    if "legs" not in data:
        return ()
    legs = data["legs"]
    if not isinstance(legs, list):
        raise _fail(source, doc, "legs", "a list of leg names")
    names: list[str] = []
    for i, leg in enumerate(legs):
        text = str(leg) if isinstance(leg, (int, str)) and not isinstance(leg, bool) else None
        if text is None or not LEG_NAME_PATTERN.match(text):
            raise _fail(
                source,
                doc,
                f"legs[{i}]",
                f"a leg name (letters, digits, '_', '.', '-'), got {leg!r}",
            )
        if text in names:
            raise _fail(source, doc, f"legs[{i}]", f"each leg once; {text!r} is repeated")
        names.append(text)
    if len(names) != num_legs:
        raise _fail(
            source, doc, "legs", f"{num_legs} leg names (one per keyframe column), got {len(names)}"
        )
    return tuple(names)


def _read_times(
    data: Mapping[str, Any], source: str, doc: YamlDocument, num_keyframes: int
) -> FloatArray:
    """Keyframe times (cycle fractions): first 0, strictly increasing, < 1."""
    if "times" not in data:
        return np.zeros(0)
    times = data["times"]
    if not isinstance(times, list) or len(times) != num_keyframes:
        count = len(times) if isinstance(times, list) else type(times).__name__
        raise _fail(source, doc, "times", f"a list of {num_keyframes} cycle fractions, got {count}")
    previous = -1.0
    for i, value in enumerate(times):
        path = f"times[{i}]"
        if not _is_number(value) or not math.isfinite(value):
            raise _fail(source, doc, path, f"a number (cycle fraction), got {value!r}")
        if i == 0 and value != 0:
            raise _fail(source, doc, path, f"0 (the first keyframe starts the cycle), got {value}")
        if value <= previous or value >= 1:
            raise _fail(source, doc, path, f"a fraction > times[{i - 1}] and < 1, got {value}")
        previous = float(value)
    return np.array(times, dtype=float)


def gait_from_mapping(
    data: Any,
    source: str,
    legs: Sequence[str] | None = None,
    doc: YamlDocument | None = None,
) -> Gait:
    """Build a gait from parsed YAML data, validating every field.

    Args:
        data: the file's top-level mapping.
        source: file name used in error messages.
        legs: a robot's leg names; when given the gait is checked and
            reordered with :meth:`Gait.for_robot`.
        doc: the parsed document, for line numbers (optional).

    Raises:
        FileFormatError: naming ``source``, the field and what was expected.
    """
    doc = doc if doc is not None else YamlDocument(data)
    if not isinstance(data, dict):
        found = "an empty file" if data is None else type(data).__name__
        raise _fail(
            source, doc, DOCUMENT_FIELD, f"a mapping with keys name, period, keyframes; got {found}"
        )
    check_keys(data, GAIT_KEYS, GAIT_REQUIRED_KEYS, source, doc)
    name = _read_name(data, source, doc)
    description = data.get("description", "")
    if description is None:
        description = ""
    if not isinstance(description, str):
        raise _fail(source, doc, "description", "text")
    period = _read_period(data, source, doc)
    keyframes = _read_keyframes(data, source, doc)
    leg_names = _read_legs(data, source, doc, keyframes.shape[1])
    times = _read_times(data, source, doc, keyframes.shape[0])
    try:
        gait = Gait(name, keyframes, period, times, leg_names, description)
    except GaitError as exc:  # pragma: no cover - the readers check everything first
        raise _fail(source, doc, DOCUMENT_FIELD, str(exc)) from None
    if legs is not None:
        try:
            gait = gait.for_robot(legs)
        except GaitError as exc:
            raise _fail(source, doc, "legs", f"the robot's legs: {exc}") from None
    return gait


def load_gait_text(
    text: str | bytes, source: str = "<text>", legs: Sequence[str] | None = None
) -> Gait:
    """Parse a gait from YAML text or bytes (e.g. an upload).

    Raises:
        FileFormatError: naming ``source``.
    """
    doc = parse_yaml(text, source)
    return gait_from_mapping(doc.data, source, legs=legs, doc=doc)


def load_gait(path: str | Path, legs: Sequence[str] | None = None) -> Gait:
    """Load a gait file (format version 1).

    Raises:
        FileFormatError: naming the file, field, line and what was expected.
    """
    source = str(path)
    return load_gait_text(read_limited(path, source), source, legs=legs)


def _yaml_number(value: float) -> str:
    """A float as YAML text that PyYAML reads back as the same float."""
    text = repr(float(value))
    mantissa, sep, exponent = text.partition("e")
    if sep and "." not in mantissa:
        text = f"{mantissa}.0e{exponent}"
    return text


def gait_to_yaml(gait: Gait) -> str:
    """YAML text of a gait (format version 1); loading it gives ``gait`` exactly.

    Phases are written as ``k pi/q`` strings where that is exact, else as
    floats [rad]; times are written only when not uniform.
    """
    lines = [f"name: {gait.name}"]
    if gait.description:
        lines.append(
            yaml.safe_dump(
                {"description": gait.description}, allow_unicode=True, width=1 << 30
            ).rstrip("\n")
        )
    lines.append(f"period: {_yaml_number(gait.period_s)}  # [s] per gait cycle")
    lines.append("legs: [" + ", ".join(json.dumps(leg) for leg in gait.legs) + "]")
    lines.append("keyframes:  # phases [rad]; 0 = liftoff, pi = touchdown")
    for row in gait.keyframes:
        lines.append("  - [" + ", ".join(format_phase(float(p)) for p in row) + "]")
    if not gait.uniform_times:
        lines.append("times: [" + ", ".join(_yaml_number(t) for t in gait.times) + "]")
    return "\n".join(lines) + "\n"


def save_gait(gait: Gait, path: str | Path, overwrite: bool = False) -> Path:
    """Write a gait file atomically (temp file in the same folder + rename).

    Returns:
        The path written.

    Raises:
        FileExistsError: when ``path`` exists and ``overwrite`` is False.
    """
    target = Path(path)
    if target.exists() and not overwrite:
        raise FileExistsError(f"{target} exists; pass overwrite=True to replace it")
    text = gait_to_yaml(gait)
    fd, temp_name = tempfile.mkstemp(
        prefix=f".{target.name}.", suffix=".tmp", dir=target.parent or Path(".")
    )
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temp_name, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temp_name)
        raise
    return target


def library_dir() -> Path:
    """The gait library folder: ``$GAITSTUDIO_GAITS`` or the repository's ``gaits/``."""
    override = os.environ.get(GAITS_ENV)
    if override:
        return Path(override)
    return Path(__file__).resolve().parent.parent / "gaits"


def _library_files(directory: Path) -> list[Path]:
    """The ``*.yaml`` files of a folder in file-name order."""
    return sorted(p for p in directory.glob("*.yaml") if p.is_file())


def load_library(
    directory: str | Path | None = None, legs: Sequence[str] | None = None
) -> dict[str, Gait]:
    """All gaits of a folder (default :func:`library_dir`), by name, in file-name order.

    Raises:
        FileFormatError: for a bad file or two files with the same gait name.
    """
    folder = Path(directory) if directory is not None else library_dir()
    gaits: dict[str, Gait] = {}
    for path in _library_files(folder):
        gait = load_gait(path, legs=legs)
        if gait.name in gaits:
            raise FileFormatError(
                str(path), "name", f"a name not used by another file ({gait.name!r} is)", None
            )
        gaits[gait.name] = gait
    return gaits


def resolve_gait(name_or_path: str | Path, legs: Sequence[str] | None = None) -> Gait:
    """A gait from a library name (``tripod``) or a path to a YAML file.

    Raises:
        GaitError: unknown library name (listing the known ones).
        FileFormatError: a bad file.
    """
    text = str(name_or_path)
    looks_like_path = (
        isinstance(name_or_path, Path)
        or text.endswith((".yaml", ".yml"))
        or os.sep in text
        or "/" in text
    )
    if looks_like_path:
        return load_gait(text, legs=legs)
    folder = library_dir()
    if NAME_PATTERN.match(text):
        candidate = folder / f"{text}.yaml"
        if candidate.is_file():
            return load_gait(candidate, legs=legs)
        for path in _library_files(folder):
            gait = load_gait(path, legs=legs)
            if gait.name == text:
                return gait
    known = ", ".join(p.stem for p in _library_files(folder)) or "none"
    raise GaitError(f"unknown gait {text!r}: not a file, and the library ({folder}) has: {known}")
