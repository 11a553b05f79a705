"""Reading what the user typed into the gait editor, safely; and writing it.

Phases are read with :func:`gaitstudio.gait.model.parse_phase` (a small regular
grammar; nothing is evaluated), numbers with ``float`` or as ``a/b``. Every
reader returns None (or a message) for bad text and never raises; text
longer than :data:`MAX_TEXT` and huge decimal exponents are refused before
any parsing.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

from gaitstudio.gait.model import parse_phase

RAISED_TEXT = "pi/2"
"""Cell text of a raised leg (phase pi/2 in every keyframe)."""
RAISED_PHASE = math.pi / 2.0
"""Phase of a raised leg [rad]."""
PHASE_TOL = 1e-9
"""Phases closer than this are equal [rad]."""
MAX_TEXT = 64
"""Longest cell, period or time text read [characters]; longer is an error."""
_MAX_EXPONENT = 300
"""Larger decimal exponents in phase text are refused before parsing (a
``1e9999999pi`` would otherwise make the exact fraction arithmetic of
``parse_phase`` run for many seconds)."""
_EXPONENT_RE = re.compile(r"[eE]\s*[+-]?\s*(\d+)")
_TIME_RE = re.compile(r"^\s*(?P<num>\d+)\s*/\s*(?P<den>\d+)\s*$")


def fraction_text(fraction: float) -> str:
    """Short text of a cycle fraction (6 decimals at most)."""
    return repr(round(float(fraction), 6) + 0.0)


def quote_text(text: str, limit: int = 24) -> str:
    """``repr`` of user text, shortened for messages."""
    return repr(text if len(text) <= limit else text[:limit] + "…")


def read_phase_text(text: str) -> tuple[float | None, str | None]:
    """(phase [rad] in [0, 2pi), None) or (None, message) for a cell's text.

    Never raises. Messages: ``"empty: enter a phase such as 'pi' or
    '3pi/2'"``, ``"not a phase: '3p/2'"`` (plus the reason when it helps).
    """
    if not isinstance(text, str):
        return None, "not text"
    if not text.strip():
        return None, "empty: enter a phase such as 'pi' or '3pi/2'"
    if len(text) > MAX_TEXT:
        return None, f"not a phase: too long ({len(text)} characters, at most {MAX_TEXT})"
    for match in _EXPONENT_RE.finditer(text):
        if len(match.group(1)) > 4 or int(match.group(1)) > _MAX_EXPONENT:
            return None, f"not a phase: {quote_text(text)} (exponent out of range)"
    try:
        value = parse_phase(text)
    except (ValueError, ArithmeticError, TypeError) as exc:
        reason = str(exc)
        hint = " (division by zero)" if "division by zero" in reason else ""
        return None, f"not a phase: {quote_text(text)}{hint}"
    if not math.isfinite(value):
        return None, f"not a phase: {quote_text(text)}"
    return value, None


def is_raised_text(text: str) -> bool:
    """True when the text reads as the raised phase pi/2 (within 1e-9 rad)."""
    value, _ = read_phase_text(text)
    return value is not None and abs(value - RAISED_PHASE) <= PHASE_TOL


def read_number(text: str) -> float | None:
    """A finite float from short text (``"1.2"``, ``"1e-1"``, ``"1/3"``), else None."""
    if not isinstance(text, str) or len(text) > MAX_TEXT or not text.strip():
        return None
    frac = _TIME_RE.match(text)
    if frac is not None:
        if len(frac["num"]) > 18 or len(frac["den"]) > 18 or int(frac["den"]) == 0:
            return None
        return float(Fraction(int(frac["num"]), int(frac["den"])))
    stripped = text.strip()
    if "_" in stripped:
        return None
    try:
        value = float(stripped)
    except (ValueError, OverflowError):
        return None
    return value if math.isfinite(value) else None


def read_time(text: str) -> float | None:
    """A keyframe time (cycle fraction) from text, as :func:`read_number`."""
    return read_number(text)


__all__ = [
    "MAX_TEXT",
    "PHASE_TOL",
    "RAISED_PHASE",
    "RAISED_TEXT",
    "fraction_text",
    "is_raised_text",
    "quote_text",
    "read_number",
    "read_phase_text",
    "read_time",
]
