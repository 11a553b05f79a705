"""Validation of the gait editor's drafts: a :class:`GaitDraft` becomes a
:class:`~gaitstudio.gait.model.Gait`, or messages placed where the user typed.

:func:`validate` never raises on what the user typed: every problem is a
message naming the cell (row, column; 0-based in the API, keyframes numbered
from 1 and legs named in the text) or the field. :func:`gait_warnings`
flags valid but suspicious gaits (a walking leg that does not complete one
cycle per gait cycle, fewer than :data:`MIN_GROUND_LEGS` feet down, a move
too fast for the CPG).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitstudio.errors import GaitError
from gaitstudio.gait.model import (
    LEG_NAME_PATTERN,
    NAME_PATTERN,
    TWO_PI,
    Gait,
    forward_phase_distance,
    in_stance,
)
from gaitstudio.gait.phase import format_phase, pi_multiple
from gaitstudio.geometry.intervals import true_runs
from gaitstudio.studio.editor import GaitDraft
from gaitstudio.studio.editor_text import (
    PHASE_TOL,
    quote_text,
    read_number,
    read_phase_text,
    read_time,
)

MIN_GROUND_LEGS = 3
"""Fewer legs on the ground than this cannot hold the robot up statically."""
_FOOTFALL_SAMPLES = 360
#: a cycle longer than this [s] gets a warning: the robot would barely move
#: (the paper's gaits take 1-5 s; a typo such as 1e6 is the likelier cause)
LONG_PERIOD_S = 60.0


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
    CPG's angular-speed bound (default :class:`~gaitstudio.cpg.generator.CpgParams`'s)
    for the "too fast" warning.
    """
    cell_errors: dict[tuple[int, int], str] = {}
    field_errors: dict[str, str] = {}
    m, n = draft.num_keyframes, draft.num_legs

    if not NAME_PATTERN.match(draft.name):
        field_errors["name"] = (
            "empty: enter a name"
            if not draft.name.strip()
            else f"{quote_text(draft.name)}: use 1-64 letters, digits, '_' or '-'"
        )

    period = read_number(draft.period_text)
    if not draft.period_text.strip():
        field_errors["period"] = "empty: enter the period in seconds, e.g. 1.2"
    elif period is None:
        field_errors["period"] = f"not a number of seconds: {quote_text(draft.period_text)}"
    elif period <= 0.0:
        field_errors["period"] = f"must be > 0 s, got {period:g}"

    bad_legs = [leg for leg in draft.legs if not LEG_NAME_PATTERN.match(leg)]
    dup_legs = sorted({leg for leg in draft.legs if draft.legs.count(leg) > 1})
    if bad_legs:
        field_errors["legs"] = f"bad leg name {quote_text(bad_legs[0])}"
    elif dup_legs:
        field_errors["legs"] = f"duplicate leg names {', '.join(dup_legs)}"

    matrix = np.zeros((m, n))
    wrapped: list[str] = []
    for k, row in enumerate(draft.cells):
        for i, text in enumerate(row):
            value, message = read_phase_text(text)
            if message is not None:
                cell_errors[(k, i)] = message
                continue
            assert value is not None  # no message: a phase
            matrix[k, i] = value
            if len(wrapped) >= 3:
                continue
            plain = read_number(text)  # radians as typed, before wrapping
            ratio = pi_multiple(text)  # or a multiple of pi, before wrapping
            where = f"keyframe {k + 1}, leg {draft.legs[i]}: {text.strip()}"
            if plain is not None and not 0.0 <= plain < TWO_PI:
                wrapped.append(
                    f"{where} rad is outside [0, 2pi), read as {value:.3f} rad "
                    f"({value / math.pi:.3g}pi)"
                )
            elif ratio is not None and not 0 <= ratio < 2:
                wrapped.append(f"{where} is outside [0, 2pi), read as {format_phase(value)}")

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
    warnings = (*wrapped, *gait_warnings(gait, omega_max))
    return DraftCheck(gait, cell_errors, field_errors, warnings)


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
        value = read_time(text)
        if value is None:
            field_errors[key] = (
                "empty: enter a cycle fraction in [0, 1)"
                if not text.strip()
                else f"not a cycle fraction: {quote_text(text)}"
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
    if gait.period_s > LONG_PERIOD_S:
        out.append(
            f"period {gait.period_s:g} s: over {LONG_PERIOD_S:g} s per cycle, "
            "the robot would barely move (the paper's gaits take 1-5 s)"
        )
    raised = gait.raised_legs
    travel = gait.cycle_travel()
    still = [leg for i, leg in enumerate(gait.legs) if not raised[i] and travel[i] <= PHASE_TOL]
    if still:
        out.append(
            f"leg{'s' if len(still) > 1 else ''} {', '.join(still)} never move"
            f"{'s' if len(still) == 1 else ''}: raise (pi/2) or give one cycle"
        )
    for i, leg in enumerate(gait.legs):
        cycles = travel[i] / TWO_PI
        if not raised[i] and travel[i] > PHASE_TOL and abs(cycles - 1.0) > 1e-6:
            out.append(
                f"leg {leg} travels {cycles:.3g} cycles per gait cycle: a walking leg "
                "should complete exactly one (0 -> pi -> 2pi)"
            )
    for k, down in enumerate(_feet_down_per_keyframe(gait).tolist()):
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


def too_few_feet_down(gait: Gait) -> bool:
    """True when a keyframe, or a part of the cycle between keyframes, has
    fewer than :data:`MIN_GROUND_LEGS` feet on the ground: the robot cannot
    stand statically there (the warnings of :func:`gait_warnings` say where)."""
    per_keyframe = _feet_down_per_keyframe(gait)
    return bool((per_keyframe < MIN_GROUND_LEGS).any()) or bool(_ground_count_warnings(gait))


def _feet_down_per_keyframe(gait: Gait) -> np.ndarray:
    """(K,) number of legs in stance at each keyframe."""
    return np.count_nonzero(in_stance(gait.keyframes), axis=1)


def _ground_count_warnings(gait: Gait) -> list[str]:
    """Parts of the cycle (between keyframes) with fewer than 3 feet down."""
    from gaitstudio.cpg.maths import phases_at_many  # (not via cpg: no kernels to load)

    samples = _FOOTFALL_SAMPLES
    mids = (np.arange(samples) + 0.5) / samples
    down = np.count_nonzero(in_stance(phases_at_many(gait, mids)), axis=1)
    low = down < MIN_GROUND_LEGS
    out: list[str] = []
    for start, end in true_runs(low):
        fewest = int(down[start:end].min())
        out.append(
            f"from {100 * start / samples:.0f}% to {100 * end / samples:.0f}% of the cycle "
            f"only {fewest} leg{'s' if fewest != 1 else ''} on the ground"
        )
    return out


__all__ = [
    "LONG_PERIOD_S",
    "MIN_GROUND_LEGS",
    "DraftCheck",
    "gait_warnings",
    "too_few_feet_down",
    "validate",
]
