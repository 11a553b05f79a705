"""Leg phases [rad]: wrapping, forward distance, stance test, the phase grammar.

Conventions (paper ERRATA): the phase increases with time; swing is
[0, pi], stance [pi, 2pi]; phase 0 = liftoff, pi = touchdown. Text phases
(``pi``, ``3pi/2``, ``1.5pi``, ``-pi/2``, ``0.25``) are read by a small
regular grammar, never evaluated.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from fractions import Fraction

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

TWO_PI = 2.0 * math.pi
STANCE_SIN_TOL = 1e-9
"""Exact stance test of :func:`in_stance` (gait files, footfall, editor
checks): sin(phase) at most this is stance, so touchdown and liftoff count."""
GROUND_SIN_TOL = 1e-3
"""The controller's contact rule, :func:`on_ground`: sin(phase) at most this
is on the ground, so that a leg the integration lands a rounding error past
pi counts as landed (~0.1 mm above the ground for an 8 cm clearance)."""
FORMAT_MAX_DENOMINATOR = 12
"""Largest q for which :func:`format_phase` writes ``k pi/q``."""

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


def wrap_phases(values: FloatArray) -> FloatArray:
    """Wrap phases [rad] into [0, 2pi) (an array, or a 0-d one for a scalar)."""
    wrapped = np.mod(np.asarray(values, dtype=float), TWO_PI)
    return np.where(wrapped >= TWO_PI, 0.0, wrapped) + 0.0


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
    unwrapped = _read_phase_text(value)
    if isinstance(unwrapped, Fraction):
        return _pi_fraction_value(unwrapped)
    return wrap_phase_value(unwrapped)


def _read_phase_text(value: str) -> Fraction | float:
    """A phase text before wrapping: the multiple of pi (a Fraction) for a
    text with ``pi``, else radians (a float).

    Raises:
        ValueError: as :func:`parse_phase`.
    """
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
        return sign * Fraction(coef_text) / div
    number = sign * float(coef_text) / div
    if not math.isfinite(number):
        raise ValueError(f"a phase must be finite, got {value!r}")
    return number


def pi_multiple(text: str) -> Fraction | None:
    """The multiple of pi a phase text says, before wrapping (``"7pi"`` ->
    7, ``"-pi/2"`` -> -1/2); None for plain radians or text that is not a
    phase. For telling the user that a phase was wrapped."""
    if not isinstance(text, str):
        return None
    try:
        unwrapped = _read_phase_text(text)
    except ValueError:
        return None
    return unwrapped if isinstance(unwrapped, Fraction) else None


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


def on_ground(theta: FloatArray) -> BoolArray:
    """Feet on the ground: stance (sin theta <= 0) or within GROUND_SIN_TOL of
    it, i.e. less than ~0.1 mm above the ground for an 8 cm clearance. A leg
    that lands exactly at a keyframe's pi must count as landed even when the
    integration overshoots it by a rounding error (the controller's test;
    :func:`in_stance` is the exact one)."""
    return np.asarray(np.sin(theta) <= GROUND_SIN_TOL)


def forward_phase_distance(start: FloatArray, end: FloatArray) -> FloatArray:
    """Forward (increasing) distance [rad] from ``start`` to ``end`` in [0, 2pi)."""
    return wrap_phases(np.asarray(end, dtype=float) - np.asarray(start, dtype=float))
