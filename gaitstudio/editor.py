"""The gait editor's model: a keyframe-matrix grid of user text, and its validation.

No GUI code lives here (the browser panel in ``gaitstudio.web_panels`` draws
this model). A :class:`GaitDraft` is what the user has typed: one text cell per
(keyframe, leg), the period, optional keyframe times, the name. Every edit
returns a *new* draft (drafts are frozen), so undo is keeping the old one.
:func:`validate` turns a draft into a :class:`~gaitstudio.gait.Gait` or into
per-cell and per-field messages; it never raises on anything the user typed.

Conventions (paper ERRATA): phases increase with time; swing is [0, pi],
stance [pi, 2pi]; 0 = liftoff, pi = touchdown; a leg at pi/2 in every
keyframe is *raised* (unused). Row and column indices of the API are
0-based; messages meant for the user number keyframes from 1 and name legs
by their names.

Phases are read with :func:`gaitstudio.gait.parse_phase` (a small regular
grammar; nothing is evaluated).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np

from gaitstudio.errors import GaitError, GaitstudioError
from gaitstudio.gait import (
    LEG_NAME_PATTERN,
    NAME_PATTERN,
    TWO_PI,
    Gait,
    format_phase,
    forward_phase_distance,
    in_stance,
    parse_phase,
)

RAISED_TEXT = "pi/2"
"""Cell text of a raised leg (phase pi/2 in every keyframe)."""
BLANK_CELL = "3pi/2"
"""Cell text of a new blank draft: mid-stance (the CPG's start phase)."""
BLANK_NAME = "new_gait"
"""Name of a new blank draft."""
BLANK_PERIOD = "1.2"
"""Period text [s] of a new blank draft (the tripod's)."""
MAX_TEXT = 64
"""Longest cell, period or time text read [characters]; longer is an error."""
MIN_GROUND_LEGS = 3
"""Fewer legs on the ground than this cannot hold the robot up statically."""
_RAISED_PHASE = math.pi / 2.0
_TOL = 1e-9
_MAX_EXPONENT = 300
"""Larger decimal exponents in phase text are refused before parsing (a
``1e9999999pi`` would otherwise make the exact fraction arithmetic of
``parse_phase`` run for many seconds)."""
_EXPONENT_RE = re.compile(r"[eE]\s*[+-]?\s*(\d+)")
_TIME_RE = re.compile(r"^\s*(?P<num>\d+)\s*/\s*(?P<den>\d+)\s*$")
_FOOTFALL_SAMPLES = 360


class EditorError(GaitstudioError):
    """Programming misuse of the editor API (bad row/column index, wrong type).

    Never raised for what the user typed: that becomes a message in
    :class:`DraftCheck`.
    """


# ---------------------------------------------------------------- the draft


@dataclass(frozen=True)
class GaitDraft:
    """A gait as the user is typing it (all text; nothing validated yet).

    Attributes:
        name: gait name text.
        period_text: period [s] text, e.g. ``"1.2"``.
        cells: M rows (keyframes) x N columns (legs) of phase text, e.g.
            ``"3pi/2"`` or ``"4.71"`` [rad].
        times_text: M cycle-fraction texts (``"0"``, ``"0.25"``, ``"1/3"``),
            or None for uniform times ``k / M``.
        legs: leg (column) names, in the robot's order.
        description: free text.
        raised_memory: per raised column, the cells it had before
            :meth:`set_raised` raised it, so un-raising can restore them.
            Not compared (two drafts showing the same text are equal).

    Raises:
        EditorError: for shapes that do not fit (ragged rows, no rows, a
            column count other than ``len(legs)``, times of another length,
            non-text fields).
    """

    name: str
    period_text: str
    cells: tuple[tuple[str, ...], ...]
    times_text: tuple[str, ...] | None
    legs: tuple[str, ...]
    description: str = ""
    raised_memory: tuple[tuple[int, tuple[str, ...]], ...] = field(
        default=(), compare=False, repr=False
    )

    def __post_init__(self) -> None:
        cells = tuple(tuple(row) for row in self.cells)
        legs = tuple(self.legs)
        if not cells:
            raise EditorError("a draft needs at least one keyframe row")
        if not legs:
            raise EditorError("a draft needs at least one leg")
        for k, row in enumerate(cells):
            if len(row) != len(legs):
                raise EditorError(f"row {k} has {len(row)} cells for {len(legs)} legs")
            for text in row:
                _require_text(text, "cell")
        for leg in legs:
            _require_text(leg, "leg name")
        _require_text(self.name, "name")
        _require_text(self.period_text, "period_text")
        _require_text(self.description, "description")
        times = None if self.times_text is None else tuple(self.times_text)
        if times is not None:
            if len(times) != len(cells):
                raise EditorError(f"{len(times)} times for {len(cells)} keyframe rows")
            for text in times:
                _require_text(text, "time")
        memory = tuple(
            (col, saved)
            for col, saved in self.raised_memory
            if 0 <= col < len(legs) and len(saved) == len(cells)
        )
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "legs", legs)
        object.__setattr__(self, "times_text", times)
        object.__setattr__(self, "raised_memory", memory)

    # ------------------------------------------------------------ constructors

    @classmethod
    def from_gait(cls, gait: Gait) -> GaitDraft:
        """The draft showing ``gait``: phases as :func:`format_phase` writes
        them (``"3pi/2"``, as in the YAML export), the period and explicit
        times as the float's repr (so :func:`validate` gives back an equal
        gait), ``times_text`` None when the gait's times are uniform."""
        cells = tuple(tuple(format_phase(float(p)) for p in row) for row in gait.keyframes)
        times = None if gait.uniform_times else tuple(repr(float(t)) for t in gait.times)
        return cls(
            name=gait.name,
            period_text=repr(float(gait.period_s)),
            cells=cells,
            times_text=times,
            legs=tuple(gait.legs),
            description=gait.description,
        )

    @classmethod
    def blank(cls, legs: Sequence[str], keyframes: int = 2) -> GaitDraft:
        """A new draft: every cell ``"3pi/2"`` (all feet down, mid-stance: a
        valid gait that stands still), name ``new_gait``, period 1.2 s,
        uniform times.

        Raises:
            EditorError: no legs, or ``keyframes`` < 1.
        """
        if isinstance(keyframes, bool) or not isinstance(keyframes, int) or keyframes < 1:
            raise EditorError(f"keyframes must be an int >= 1, got {keyframes!r}")
        names = tuple(str(leg) for leg in legs)
        row = tuple(BLANK_CELL for _ in names)
        return cls(BLANK_NAME, BLANK_PERIOD, tuple(row for _ in range(keyframes)), None, names)

    # ------------------------------------------------------------ shape

    @property
    def num_keyframes(self) -> int:
        """M, the number of rows."""
        return len(self.cells)

    @property
    def num_legs(self) -> int:
        """N, the number of columns."""
        return len(self.legs)

    def _row(self, row: int) -> int:
        return _index(row, self.num_keyframes, "row")

    def _col(self, col: int) -> int:
        return _index(col, self.num_legs, "column")

    def _memory_dict(self) -> dict[int, tuple[str, ...]]:
        return dict(self.raised_memory)

    # ------------------------------------------------------------ edits

    def set_cell(self, row: int, col: int, text: str) -> GaitDraft:
        """Set one phase cell (any text; :func:`validate` judges it).

        Editing a raised leg's cell forgets the cells remembered for it.
        """
        row, col = self._row(row), self._col(col)
        _require_text(text, "cell text")
        cells = [list(r) for r in self.cells]
        cells[row][col] = text
        memory = self._memory_dict()
        memory.pop(col, None)
        return self._with(cells=cells, memory=memory)

    def set_period(self, text: str) -> GaitDraft:
        """Set the period text [s]."""
        return replace(self, period_text=_require_text(text, "period text"))

    def set_name(self, text: str) -> GaitDraft:
        """Set the gait name text."""
        return replace(self, name=_require_text(text, "name"))

    def set_description(self, text: str) -> GaitDraft:
        """Set the description."""
        return replace(self, description=_require_text(text, "description"))

    def set_time(self, row: int, text: str) -> GaitDraft:
        """Set keyframe ``row``'s time text (cycle fraction). Uniform times
        are first written out (``repr(k / M)``) so the others stay put."""
        row = self._row(row)
        _require_text(text, "time text")
        times = list(self._explicit_times())
        times[row] = text
        return replace(self, times_text=tuple(times))

    def use_uniform_times(self) -> GaitDraft:
        """Forget explicit times: keyframe k at ``k / M`` of the cycle."""
        return replace(self, times_text=None)

    def add_keyframe(self, after: int | None = None) -> GaitDraft:
        """Insert a copy of row ``after`` right after it (default: the last row).

        With explicit times the new row's time is halfway between its
        neighbours (the end of the cycle counting as 1); it is left empty
        (flagged by :func:`validate`) when a neighbour's time is not a number.
        Uniform times stay uniform.
        """
        src = self.num_keyframes - 1 if after is None else self._row(after)
        cells = list(self.cells)
        cells.insert(src + 1, self.cells[src])
        times = self.times_text
        if times is not None:
            lo = _read_time(times[src])
            hi = 1.0 if src + 1 >= len(times) else _read_time(times[src + 1])
            mid = "" if lo is None or hi is None else _time_text((lo + hi) / 2.0)
            times = (*times[: src + 1], mid, *times[src + 1 :])
        memory = {
            col: (*saved[: src + 1], saved[src], *saved[src + 1 :])
            for col, saved in self.raised_memory
        }
        return self._with(cells=cells, times=times, memory=memory)

    def duplicate_keyframe(self, row: int) -> GaitDraft:
        """Insert a copy of ``row`` right after it (same as ``add_keyframe(row)``)."""
        return self.add_keyframe(after=row)

    def remove_keyframe(self, row: int) -> GaitDraft:
        """Delete a row. With explicit times its time goes too; removing row 0
        makes the new first row's time ``"0"`` (the cycle starts there).

        Raises:
            EditorError: bad index, or it is the only row left.
        """
        row = self._row(row)
        if self.num_keyframes == 1:
            raise EditorError("cannot remove the last keyframe: a gait needs at least one")
        cells = [r for k, r in enumerate(self.cells) if k != row]
        times = self.times_text
        if times is not None:
            times = tuple(t for k, t in enumerate(times) if k != row)
            if row == 0:
                times = ("0", *times[1:])
        memory = {
            col: tuple(t for k, t in enumerate(saved) if k != row)
            for col, saved in self.raised_memory
        }
        return self._with(cells=cells, times=times, memory=memory)

    def move_keyframe(self, row: int, delta: int) -> GaitDraft:
        """Move a row ``delta`` places (negative: up). The times stay attached
        to the *positions*: the moved row takes the time of the place it
        moves to, and the rows in between shift.

        Raises:
            EditorError: bad index, or the destination is outside the grid.
        """
        row = self._row(row)
        if isinstance(delta, bool) or not isinstance(delta, int):
            raise EditorError(f"delta must be an int, got {delta!r}")
        dest = row + delta
        if not 0 <= dest < self.num_keyframes:
            raise EditorError(
                f"cannot move row {row} by {delta}: rows are 0..{self.num_keyframes - 1}"
            )
        cells = list(self.cells)
        cells.insert(dest, cells.pop(row))
        memory = {}
        for col, saved in self.raised_memory:
            moved = list(saved)
            moved.insert(dest, moved.pop(row))
            memory[col] = tuple(moved)
        return self._with(cells=cells, memory=memory)

    def set_raised(self, col: int, raised: bool) -> GaitDraft:
        """Raise a leg (``"pi/2"`` in every row) or put it back to walking.

        Raising remembers the column's cells (in ``raised_memory``).
        Un-raising restores them when remembered (the rows may have been
        reordered, added or removed since: the memory follows those edits);
        otherwise it writes a one-cycle pattern: the leg swings during the
        last segment (liftoff ``0`` at the last row, touchdown ``pi`` at row
        0) and advances evenly through stance in between, i.e. row k has
        phase pi + k pi / (M - 1) for k < M, the last row 0 (duty factor
        (M - 1) / M). With a single row it writes ``"3pi/2"`` (standing).
        A leg already in the requested state is left unchanged.
        """
        col = self._col(col)
        if bool(raised) == self.is_raised(col):
            return self
        memory = self._memory_dict()
        cells = [list(r) for r in self.cells]
        if raised:
            memory[col] = tuple(r[col] for r in self.cells)
            for r in cells:
                r[col] = RAISED_TEXT
        else:
            saved = memory.pop(col, None)
            if saved is None or all(_is_raised_text(t) for t in saved):
                saved = default_walking_column(self.num_keyframes)
            for r, text in zip(cells, saved, strict=True):
                r[col] = text
        return self._with(cells=cells, memory=memory)

    def is_raised(self, col: int) -> bool:
        """True when every cell of the column reads as pi/2 (unreadable cells: False)."""
        col = self._col(col)
        return all(_is_raised_text(r[col]) for r in self.cells)

    # ------------------------------------------------------------ helpers

    def _explicit_times(self) -> tuple[str, ...]:
        if self.times_text is not None:
            return self.times_text
        m = self.num_keyframes
        return tuple(_time_text(k / m) for k in range(m))

    def _with(
        self,
        cells: Sequence[Sequence[str]],
        memory: dict[int, tuple[str, ...]],
        times: tuple[str, ...] | str | None = "keep",
    ) -> GaitDraft:
        return replace(
            self,
            cells=tuple(tuple(r) for r in cells),
            times_text=self.times_text if isinstance(times, str) else times,
            raised_memory=tuple(sorted(memory.items())),
        )


def default_walking_column(num_keyframes: int) -> tuple[str, ...]:
    """The one-cycle pattern :meth:`GaitDraft.set_raised` writes when it has
    nothing to restore: row k = pi + k pi / (M - 1) for k < M - 1, last row
    ``0`` (liftoff), so the leg swings 0 -> pi in the last segment; a single
    row gives ``("3pi/2",)``."""
    m = num_keyframes
    if m == 1:
        return (BLANK_CELL,)
    return tuple(
        format_phase(parse_phase(f"{m - 1 + k}pi/{m - 1}")) if k < m - 1 else "0" for k in range(m)
    )


def _index(value: int, size: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise EditorError(f"{what} index must be an int, got {value!r}")
    if not 0 <= int(value) < size:
        raise EditorError(f"{what} index {value} out of range 0..{size - 1}")
    return int(value)


def _require_text(value: object, what: str) -> str:
    if not isinstance(value, str):
        raise EditorError(f"{what} must be a str, got {type(value).__name__}")
    return value


def _time_text(fraction: float) -> str:
    """Short text of a cycle fraction (6 decimals at most)."""
    return repr(round(float(fraction), 6) + 0.0)


# ---------------------------------------------------------------- parsing user text


def _shown(text: str, limit: int = 24) -> str:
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
            return None, f"not a phase: {_shown(text)} (exponent out of range)"
    try:
        value = parse_phase(text)
    except (ValueError, ArithmeticError, TypeError) as exc:
        reason = str(exc)
        hint = " (division by zero)" if "division by zero" in reason else ""
        return None, f"not a phase: {_shown(text)}{hint}"
    if not math.isfinite(value):
        return None, f"not a phase: {_shown(text)}"
    return value, None


def _is_raised_text(text: str) -> bool:
    value, _ = read_phase_text(text)
    return value is not None and abs(value - _RAISED_PHASE) <= _TOL


def _read_number(text: str) -> float | None:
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


def _read_time(text: str) -> float | None:
    return _read_number(text)


# ---------------------------------------------------------------- validation


@dataclass(frozen=True)
class DraftCheck:
    """What :func:`validate` found.

    Attributes:
        gait: the gait the draft describes, or None when anything is invalid.
        cell_errors: (row, col) -> message, e.g. ``"not a phase: '3p/2'"``.
        field_errors: field -> message; fields ``"name"``, ``"period"``,
            ``"times"`` (the list as a whole), ``"times[i]"``, ``"legs"``,
            ``"description"``.
        warnings: valid but suspicious (a walking leg that does not complete
            exactly one cycle per gait cycle, a keyframe or a part of the
            cycle with fewer than 3 feet on the ground, identical consecutive
            keyframes, a move too fast for the CPG's omega bound). Keyframes
            are numbered from 1, legs named.
    """

    gait: Gait | None
    cell_errors: dict[tuple[int, int], str]
    field_errors: dict[str, str]
    warnings: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """True when the draft is a valid gait (warnings allowed)."""
        return self.gait is not None


def validate(draft: GaitDraft, omega_max: float = 10.0 * math.pi) -> DraftCheck:
    """Check a draft and build its :class:`Gait`.

    Never raises on what the user typed (any text, NaN, inf, empty, very long
    strings): each problem becomes a message. ``omega_max`` [rad/s] is the
    CPG's angular-speed bound (default :class:`~gaitstudio.cpg.CpgParams`'s)
    for the "too fast" warning.
    """
    cell_errors: dict[tuple[int, int], str] = {}
    field_errors: dict[str, str] = {}
    m, n = draft.num_keyframes, draft.num_legs

    if not NAME_PATTERN.match(draft.name):
        field_errors["name"] = (
            "empty: enter a name"
            if not draft.name.strip()
            else f"{_shown(draft.name)}: use 1-64 letters, digits, '_' or '-'"
        )

    period = _read_number(draft.period_text)
    if not draft.period_text.strip():
        field_errors["period"] = "empty: enter the period in seconds, e.g. 1.2"
    elif period is None:
        field_errors["period"] = f"not a number of seconds: {_shown(draft.period_text)}"
    elif period <= 0.0:
        field_errors["period"] = f"must be > 0 s, got {period:g}"

    bad_legs = [leg for leg in draft.legs if not LEG_NAME_PATTERN.match(leg)]
    dup_legs = sorted({leg for leg in draft.legs if draft.legs.count(leg) > 1})
    if bad_legs:
        field_errors["legs"] = f"bad leg name {_shown(bad_legs[0])}"
    elif dup_legs:
        field_errors["legs"] = f"duplicate leg names {', '.join(dup_legs)}"

    matrix = np.zeros((m, n))
    for k, row in enumerate(draft.cells):
        for i, text in enumerate(row):
            value, message = read_phase_text(text)
            if message is not None:
                cell_errors[(k, i)] = message
            else:
                matrix[k, i] = value

    times = _check_times(draft.times_text, m, field_errors)

    if cell_errors or field_errors or period is None:
        return DraftCheck(None, cell_errors, field_errors, ())
    try:
        gait = Gait(
            draft.name,
            matrix,
            period,
            np.zeros(0) if times is None else times,
            draft.legs,
            draft.description,
        )
    except GaitError as exc:  # the checks above should have caught everything
        field_errors["gait"] = str(exc)
        return DraftCheck(None, cell_errors, field_errors, ())
    return DraftCheck(gait, cell_errors, field_errors, gait_warnings(gait, omega_max))


def _check_times(
    texts: tuple[str, ...] | None, m: int, field_errors: dict[str, str]
) -> np.ndarray | None:
    """Parsed explicit times (first 0, increasing, < 1), errors into ``field_errors``."""
    if texts is None:
        return None
    if len(texts) != m:  # pragma: no cover - GaitDraft refuses this shape
        field_errors["times"] = f"{len(texts)} times for {m} keyframes"
        return None
    values: list[float] = []
    previous: float | None = None
    for i, text in enumerate(texts):
        key = f"times[{i}]"
        value = _read_time(text)
        if value is None:
            field_errors[key] = (
                "empty: enter a cycle fraction in [0, 1)"
                if not text.strip()
                else f"not a cycle fraction: {_shown(text)}"
            )
            previous = None
            values.append(math.nan)
            continue
        if i == 0 and value != 0.0:
            field_errors[key] = f"the first keyframe starts the cycle: must be 0, got {value:g}"
        elif not 0.0 <= value < 1.0:
            field_errors[key] = f"must be a cycle fraction in [0, 1), got {value:g}"
        elif previous is not None and value <= previous:
            field_errors[key] = f"must be later than keyframe {i}'s time {previous:g}"
        previous = value
        values.append(value)
    if any(key.startswith("times[") for key in field_errors):
        field_errors.setdefault("times", "keyframe times: first 0, increasing, each < 1")
        return None
    return np.array(values, dtype=float)


def gait_warnings(gait: Gait, omega_max: float = 10.0 * math.pi) -> tuple[str, ...]:
    """Warnings about a valid gait (see :class:`DraftCheck`). Never raises."""
    out: list[str] = []
    raised = gait.raised_legs
    travel = gait.cycle_travel()
    still = [leg for i, leg in enumerate(gait.legs) if not raised[i] and travel[i] <= _TOL]
    if still:
        out.append(
            f"leg{'s' if len(still) > 1 else ''} {', '.join(still)} never move"
            f"{'s' if len(still) == 1 else ''}: raise (pi/2) or give one cycle"
        )
    for i, leg in enumerate(gait.legs):
        cycles = travel[i] / TWO_PI
        if not raised[i] and travel[i] > _TOL and abs(cycles - 1.0) > 1e-6:
            out.append(
                f"leg {leg} travels {cycles:.3g} cycles per gait cycle: a walking leg "
                "should complete exactly one (0 -> pi -> 2pi)"
            )
    for k, row in enumerate(gait.keyframes):
        down = int(np.count_nonzero(in_stance(row)))
        if down < MIN_GROUND_LEGS:
            out.append(
                f"keyframe {k + 1}: only {down} leg{'s' if down != 1 else ''} on the ground "
                f"(at least {MIN_GROUND_LEGS} needed to stand)"
            )
    out.extend(_ground_count_warnings(gait))
    m = gait.num_keyframes
    if m > 1 and np.all(gait.keyframes == gait.keyframes[0]):
        out.append("all keyframes are identical: the gait stands still")
    elif m > 1:
        for k in range(m):
            nxt = (k + 1) % m
            if np.array_equal(gait.keyframes[k], gait.keyframes[nxt]):
                out.append(
                    f"keyframes {k + 1} and {nxt + 1} are identical: every leg stands "
                    "still between them"
                )
    durations = np.diff(np.append(gait.times, 1.0)) * gait.period_s
    for k in range(m):
        nxt = (k + 1) % m
        dist = forward_phase_distance(gait.keyframes[k], gait.keyframes[nxt])
        needed = float(dist.max()) / float(durations[k])
        if needed > omega_max:
            i = int(np.argmax(dist))
            out.append(
                f"keyframe {k + 1} -> {nxt + 1}: leg {gait.legs[i]} must move "
                f"{float(dist[i]):.2f} rad in {float(durations[k]):.3g} s, faster than the "
                f"CPG's bound {omega_max:.3g} rad/s (lengthen the period)"
            )
    return tuple(out)


def _ground_count_warnings(gait: Gait) -> list[str]:
    """Parts of the cycle (between keyframes) with fewer than 3 feet down."""
    from gaitstudio.cpg import phases_at_many

    samples = _FOOTFALL_SAMPLES
    mids = (np.arange(samples) + 0.5) / samples
    down = np.count_nonzero(in_stance(phases_at_many(gait, mids)), axis=1)
    low = down < MIN_GROUND_LEGS
    out: list[str] = []
    start: int | None = None
    for j in range(samples + 1):
        flag = bool(low[j]) if j < samples else False
        if flag and start is None:
            start = j
        elif not flag and start is not None:
            fewest = int(down[start:j].min())
            out.append(
                f"from {100 * start / samples:.0f}% to {100 * j / samples:.0f}% of the cycle "
                f"only {fewest} leg{'s' if fewest != 1 else ''} on the ground"
            )
            start = None
    return out


__all__ = [
    "BLANK_CELL",
    "RAISED_TEXT",
    "DraftCheck",
    "EditorError",
    "GaitDraft",
    "default_walking_column",
    "gait_warnings",
    "read_phase_text",
    "validate",
]
