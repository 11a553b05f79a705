"""The gait editor's model: a keyframe-matrix grid of user text.

No GUI code lives here (the browser panel in ``gaitstudio.web_panels`` draws
this model). A :class:`GaitDraft` is what the user has typed: one text cell per
(keyframe, leg), the period, optional keyframe times, the name. Every edit
returns a *new* draft (drafts are frozen), so undo is keeping the old one.
:func:`gaitstudio.studio.editor_check.validate` turns a draft into a
:class:`~gaitstudio.gait.model.Gait` or into per-cell and per-field messages; it
never raises on anything the user typed. The text itself is read by
:mod:`gaitstudio.studio.editor_text`.

Conventions (paper ERRATA): phases increase with time; swing is [0, pi],
stance [pi, 2pi]; 0 = liftoff, pi = touchdown; a leg at pi/2 in every
keyframe is *raised* (unused). Row and column indices of the API are
0-based; messages meant for the user number keyframes from 1 and name legs
by their names.

Phases are read with :func:`gaitstudio.gait.model.parse_phase` (a small regular
grammar; nothing is evaluated).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from gaitstudio.errors import EditorError
from gaitstudio.gait.model import (
    Gait,
    format_phase,
    parse_phase,
)
from gaitstudio.studio.editor_text import RAISED_TEXT, fraction_text, is_raised_text, read_time

BLANK_CELL = "3pi/2"
"""Cell text of a new blank draft: mid-stance (the CPG's start phase)."""
BLANK_NAME = "new_gait"
"""Name of a new blank draft."""
BLANK_PERIOD = "1.2"
"""Period text [s] of a new blank draft (the tripod's)."""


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
            lo = read_time(times[src])
            hi = 1.0 if src + 1 >= len(times) else read_time(times[src + 1])
            mid = "" if lo is None or hi is None else fraction_text((lo + hi) / 2.0)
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
            if saved is None or all(is_raised_text(t) for t in saved):
                saved = default_walking_column(self.num_keyframes)
            for r, text in zip(cells, saved, strict=True):
                r[col] = text
        return self._with(cells=cells, memory=memory)

    def is_raised(self, col: int) -> bool:
        """True when every cell of the column reads as pi/2 (unreadable cells: False)."""
        col = self._col(col)
        return all(is_raised_text(r[col]) for r in self.cells)

    # ------------------------------------------------------------ helpers

    def _explicit_times(self) -> tuple[str, ...]:
        if self.times_text is not None:
            return self.times_text
        m = self.num_keyframes
        return tuple(fraction_text(k / m) for k in range(m))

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


__all__ = [
    "BLANK_CELL",
    "EditorError",
    "GaitDraft",
    "default_walking_column",
]
