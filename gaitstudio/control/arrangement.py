"""The stable-arrangement search: which oscillators may update this tick.

Paper Section V.B, eq. (9), (10). All legs update when the predicted state
is stable; else the largest stable subset in the order of
:func:`arrangement_masks`; else the paper's fallback (move the legs in swing
so they can land). Margins and support polygons are
:mod:`gaitstudio.geometry.stability`'s (same frames, metres, ``EPS_M`` tolerance);
this module uses its compiled margin kernel (the controller's), package-internal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from gaitstudio.geometry.stability import (
    EPS_M,
    MAX_LEGS,
    BoolArray,
    FloatArray,
    StabilityInputError,
    _as_mask,
    _as_xy,
    _grounded_margin_kernel,
)
from gaitstudio.jit import B1R, B1W, B2R, F2R, F2W, f8, kernel

__all__ = ["SearchResult", "arrangement_masks", "search_arrangement", "search_kernel"]


# ----------------------------------------------------------------------------
# arrangement order


def arrangement_masks(num_legs: int) -> BoolArray:
    """All 2^N leg-enable masks in the search order of the paper's eq. (9).

    Order: descending number of enabled legs; within one count, descending
    binary value with leg 1 (column 0) as the most significant bit, e.g. for
    N = 6: 111111, 111110, 111101, 111011, ..., 011111, 111100, ..., 000000.

    Args:
        num_legs: N, 1 to ``MAX_LEGS``.

    Returns:
        (2^N, N) read-only bool array (cached per N: the same object each call).

    Raises:
        StabilityInputError: ``num_legs`` is not an integer in 1..``MAX_LEGS``.
    """
    if isinstance(num_legs, bool) or not isinstance(num_legs, int | np.integer):
        raise StabilityInputError(f"num_legs: expected an integer, got {num_legs!r}")
    if not 1 <= int(num_legs) <= MAX_LEGS:
        raise StabilityInputError(f"num_legs: expected 1..{MAX_LEGS}, got {num_legs}")
    return _arrangement_masks(int(num_legs))


@cache
def _arrangement_masks(n: int) -> BoolArray:
    """Cached body of :func:`arrangement_masks` (n already validated)."""
    values = np.arange(2**n)[::-1]  # descending binary value
    bits = ((values[:, None] >> np.arange(n - 1, -1, -1)[None, :]) & 1).astype(np.bool_)
    order = np.argsort(-bits.sum(axis=1), kind="stable")
    masks = bits[order]
    masks.setflags(write=False)
    return masks


@dataclass(frozen=True)
class _Tables:
    """Per-N constants of the search (cached)."""

    masks: BoolArray  # (2^N, N) in search order
    all_enabled: BoolArray  # (N,) read-only all-True mask
    no_legs: BoolArray  # (N,) read-only all-False mask (no leg frozen)


@cache
def _search_tables(n: int) -> _Tables:
    """Build the search constants for N legs."""
    all_enabled = np.ones(n, dtype=np.bool_)
    all_enabled.setflags(write=False)
    no_legs = np.zeros(n, dtype=np.bool_)
    no_legs.setflags(write=False)
    return _Tables(masks=arrangement_masks(n), all_enabled=all_enabled, no_legs=no_legs)


# ----------------------------------------------------------------------------
# search


@dataclass(frozen=True)
class SearchResult:
    """Outcome of one stable-arrangement search.

    Attributes:
        mask: (N,) True for legs whose oscillator is updated this step
            (may be a read-only array).
        checked: 1-based position of ``mask`` in the search order (1 when
            all-enabled is stable); 2^N for the fallback.
        fallback: True when no arrangement other than "no leg moves" was
            stable and the legs in swing are moved instead (paper V.B).
        margin_m: margin [m] of the chosen arrangement's predicted state
            (may be negative or -inf for the fallback).
    """

    mask: BoolArray
    checked: int
    fallback: bool
    margin_m: float


def _rows(value: Any, name: str, n: int) -> FloatArray:
    """Cheap (n, 2) float64 check for the hot path (finiteness checked later)."""
    arr = value if type(value) is np.ndarray else np.asarray(value, dtype=np.float64)
    if arr.shape != (n, 2):
        raise StabilityInputError(f"{name}: expected shape ({n}, 2), got {arr.shape}")
    if arr.dtype != np.float64:
        arr = arr.astype(np.float64)
    return arr


def _flags(value: Any, name: str, n: int) -> BoolArray:
    """Cheap (n,) bool check for the hot path."""
    arr = value if type(value) is np.ndarray else np.asarray(value)
    if arr.shape != (n,):
        raise StabilityInputError(f"{name}: expected shape ({n},), got {arr.shape}")
    if arr.dtype != np.bool_:
        return _as_mask(arr, name, (n,))
    return arr


def search_arrangement(
    feet_now_xy: FloatArray,
    feet_next_xy: FloatArray,
    grounded_now: BoolArray,
    grounded_next: BoolArray,
    com_now_xy: FloatArray,
    com_delta_xy: FloatArray,
    swing_now: BoolArray,
    margin_m: float = 0.0,
    frozen: BoolArray | None = None,
) -> SearchResult:
    """Choose which legs to update so the predicted state stays stable.

    Candidate for mask m: foot i is at ``feet_next_xy[i]`` (grounded per
    ``grounded_next``) if m_i, else at ``feet_now_xy[i]`` (``grounded_now``);
    the COM is ``com_now_xy + sum_i m_i * com_delta_xy[i]``. A candidate is
    stable iff its margin >= ``margin_m``. All-enabled is tried first (one
    margin); then the masks in :func:`arrangement_masks` order, one exact
    margin each in one compiled loop, until the first stable one. If only
    all-disabled (or nothing) is stable, the fallback moves the swing legs.

    Args:
        feet_now_xy: (N, 2) current feet [m], 1 <= N <= ``MAX_LEGS``.
        feet_next_xy: (N, 2) feet after a full CPG update [m].
        grounded_now: (N,) contacts now.
        grounded_next: (N,) contacts after the update.
        com_now_xy: (2,) current projected COM [m].
        com_delta_xy: (N, 2) COM change [m] caused by updating leg i alone.
        swing_now: (N,) legs currently in swing (the fallback mask).
        margin_m: required margin [m] (default 0: COM inside or on the edge).
        frozen: (N,) legs that must not update this tick (None: none); no
            candidate, the fallback included, updates one of them.

    Returns:
        The :class:`SearchResult`; its ``margin_m`` is the exact margin of
        the chosen candidate (the controller's margin kernel: inside, the
        distance to the nearest edge line; outside, minus the distance to
        the polygon, so negative ``margin_m`` thresholds are exact too).

    Raises:
        StabilityInputError: wrong shapes, N outside 1..``MAX_LEGS``,
            non-finite coordinates, NaN ``margin_m``.
    """
    now = np.asarray(feet_now_xy, dtype=np.float64)
    n = now.shape[0] if now.ndim == 2 else -1
    if not 1 <= n <= MAX_LEGS:
        raise StabilityInputError(
            f"feet_now_xy: expected shape (N, 2) with 1 <= N <= {MAX_LEGS}, got {now.shape}"
        )
    now = _rows(now, "feet_now_xy", n)
    nxt = _rows(feet_next_xy, "feet_next_xy", n)
    delta = _rows(com_delta_xy, "com_delta_xy", n)
    g_now = _flags(grounded_now, "grounded_now", n)
    g_next = _flags(grounded_next, "grounded_next", n)
    swing = _flags(swing_now, "swing_now", n)
    held = _flags(frozen, "frozen", n) if frozen is not None else None
    if held is not None and not held.any():
        held = None
    com = _as_xy(com_now_xy, "com_now_xy")
    required = float(margin_m)
    if math.isnan(required):
        raise StabilityInputError("margin_m: must not be NaN")

    check = float(nxt.sum() + delta.sum() + now.sum())  # a NaN or an infinity: not finite
    if not math.isfinite(check):
        raise StabilityInputError("feet_now/feet_next/com_delta: coordinates must be finite")
    tables = _search_tables(n)
    kept = held if held is not None else tables.no_legs
    row, margin = search_kernel(
        now, nxt, g_now, g_next, float(com[0]), float(com[1]), delta, swing, kept, tables.masks,
        required, EPS_M,
    )  # fmt: skip
    if row == 0:
        return SearchResult(tables.all_enabled, 1, False, margin)
    if row > 0:
        return SearchResult(tables.masks[row], row + 1, False, margin)
    return SearchResult(swing & ~kept, 2**n, True, margin)


#: A leg whose update moves its foot and the COM by no more than this [m]
#: moves nothing (:func:`_first_stable_kernel`).
_STILL_M = 1e-12


@kernel(F2R, F2R, B1R, B1R, f8, f8, F2R, B1R, F2W, B1W)
def _candidate_feet(now, nxt, g_now, g_next, cx, cy, delta, mask, feet, grounded):  # type: ignore[no-untyped-def]
    """One candidate's feet and contacts, written into ``feet`` (N, 2) and
    ``grounded`` (N,): leg i's from ``nxt`` / ``g_next`` if ``mask[i]``,
    else from ``now`` / ``g_now``; returns its COM, (cx, cy) plus the
    ``delta`` rows of the legs it updates [m]."""
    x, y = cx, cy
    for i in range(now.shape[0]):
        if mask[i]:
            feet[i, 0], feet[i, 1], grounded[i] = nxt[i, 0], nxt[i, 1], g_next[i]
            x += delta[i, 0]
            y += delta[i, 1]
        else:
            feet[i, 0], feet[i, 1], grounded[i] = now[i, 0], now[i, 1], g_now[i]
    return x, y


@kernel(F2R, F2R, B1R, B1R, f8, f8, F2R, B1R, f8)
def _candidate_kernel(now, nxt, g_now, g_next, cx, cy, delta, mask, eps):  # type: ignore[no-untyped-def]
    """Exact margin [m] of one candidate (see :func:`search_arrangement`),
    by the controller's own margin kernel: a search and the controller's
    margin agree to the bit."""
    n = now.shape[0]
    feet = np.empty((n, 2))
    grounded = np.empty(n, np.bool_)
    x, y = _candidate_feet(now, nxt, g_now, g_next, cx, cy, delta, mask, feet, grounded)
    return _grounded_margin_kernel(feet, grounded, x, y, eps)


@kernel(F2R, F2R, B1R, B1R, f8, f8, F2R, B2R, B1R, f8, f8)
def _first_stable_kernel(now, nxt, g_now, g_next, cx, cy, delta, masks, frozen, required, eps):  # type: ignore[no-untyped-def]
    """The first candidate in ``masks``' order (all-enabled and all-disabled,
    the first and last rows, left out) that updates no ``frozen`` leg, moves
    some leg (a candidate whose legs' updates move no foot and no COM, e.g.
    only a raised leg parked at its target, is "no leg moves": taking it
    deadlocked physics hind -> pentapod at 1/3 with a 2 cm search margin,
    the swing legs that could land refused for good) and keeps ``required``
    [m]: (its row, its margin), or (-1, nan). A loop
    that stops at the first stable candidate (hind's transitions search
    nearly every tick; the vectorised margins of all 2^N candidates it
    replaced took ~60 us a call, 2026-12-24)."""
    n = now.shape[0]
    feet = np.empty((n, 2))
    grounded = np.empty(n, np.bool_)
    still = np.empty(n, np.bool_)  # legs whose update moves nothing
    for i in range(n):
        still[i] = (
            abs(nxt[i, 0] - now[i, 0]) <= _STILL_M
            and abs(nxt[i, 1] - now[i, 1]) <= _STILL_M
            and g_next[i] == g_now[i]
            and abs(delta[i, 0]) <= _STILL_M
            and abs(delta[i, 1]) <= _STILL_M
        )
    for k in range(1, masks.shape[0] - 1):
        mask = masks[k]
        skip = False
        moves = False
        for i in range(n):
            skip = skip or (mask[i] and frozen[i])
            moves = moves or (mask[i] and not still[i])
        if skip or not moves:  # (a candidate that moves nothing is "no leg moves")
            continue
        x, y = _candidate_feet(now, nxt, g_now, g_next, cx, cy, delta, mask, feet, grounded)
        margin = _grounded_margin_kernel(feet, grounded, x, y, eps)
        if margin >= required:
            return k, margin
    return -1, math.nan


@kernel(F2R, F2R, B1R, B1R, f8, f8, F2R, B1R, B1R, B2R, f8, f8)
def search_kernel(now, nxt, g_now, g_next, cx, cy, delta, swing, frozen, masks, required, eps):  # type: ignore[no-untyped-def]
    """The search of :func:`search_arrangement`, compiled (it and the
    compiled control tick call it): (row, margin [m]) of the chosen
    candidate: row 0 every leg updated (when that keeps ``required`` [m] and
    no leg is ``frozen``), row k > 0 the mask ``masks[k]`` (the first stable
    one that updates no frozen leg), -1 the fallback (the ``swing`` legs
    that are not frozen). ``now`` / ``nxt``: (N, 2+) feet [m] (x, y used),
    ``delta``: (N, 2+) COM change per leg [m], ``cx``, ``cy`` the COM now [m]."""
    n = now.shape[0]
    held = False
    sx, sy = 0.0, 0.0
    for i in range(n):  # (summed in order, as the Python sum of a list was)
        held = held or frozen[i]
        sx += delta[i, 0]
        sy += delta[i, 1]
    margin_all = _grounded_margin_kernel(nxt, g_next, cx + sx, cy + sy, eps)
    if margin_all >= required and not held:
        return 0, margin_all
    k, margin = _first_stable_kernel(
        now, nxt, g_now, g_next, cx, cy, delta, masks, frozen, required, eps
    )
    if k >= 0:
        return k, margin
    fallback = np.empty(n, np.bool_)
    for i in range(n):
        fallback[i] = swing[i] and not frozen[i]
    return -1, _candidate_kernel(now, nxt, g_now, g_next, cx, cy, delta, fallback, eps)
