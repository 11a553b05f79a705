"""The stable-arrangement search: which oscillators may update this tick.

Paper Section V.B, eq. (9), (10). All legs update when the predicted state
is stable; else the largest stable subset in the order of
:func:`arrangement_masks`; else the paper's fallback (move the legs in swing
so they can land). Margins and support polygons are
:mod:`gaitstudio.geometry.stability`'s (same frames, metres, ``EPS_M`` tolerance);
this module uses its scalar hull helpers, package-internal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gaitstudio.geometry.stability import (
    EPS_M,
    MAX_LEGS,
    BoolArray,
    FloatArray,
    StabilityInputError,
    _as_mask,
    _as_xy,
    _grounded_margin_kernel,
    _hull_list,
    _margin_of_hull,
)

__all__ = ["SearchResult", "arrangement_masks", "search_arrangement"]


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
    """Per-N constants of the vectorised search (cached)."""

    masks: BoolArray  # (2^N, N) in search order
    masks_f: FloatArray  # (2^N, N) masks as float, for COM sums
    select_bits: NDArray[np.uint16]  # (2^N, 1) points each mask picks (now i / next N+i)
    all_enabled: BoolArray  # (N,) read-only all-True mask


@cache
def _search_tables(n: int) -> _Tables:
    """Build the search constants for N legs."""
    masks = arrangement_masks(n)
    legs = np.arange(n)
    select = np.where(masks, 1 << (n + legs), 1 << legs).sum(axis=1).astype(np.uint16)
    all_enabled = np.ones(n, dtype=np.bool_)
    all_enabled.setflags(write=False)
    return _Tables(
        masks=masks,
        masks_f=masks.astype(np.float64),
        select_bits=select[:, None],
        all_enabled=all_enabled,
    )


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
    margin); then all masks are evaluated in one vectorised batch and the
    first stable one in :func:`arrangement_masks` order is taken. If only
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
        the chosen candidate (batch values below 0 are re-checked exactly,
        so negative ``margin_m`` thresholds are exact too).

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

    # fast path: every leg updated (pure Python on N points)
    nxt_list = nxt.tolist()
    delta_list = delta.tolist()
    now_list = now.tolist()
    # a NaN or an infinity anywhere makes this sum non-finite
    check = sum(map(sum, nxt_list)) + sum(map(sum, delta_list)) + sum(map(sum, now_list))
    if not math.isfinite(check):
        raise StabilityInputError("feet_now/feet_next/com_delta: coordinates must be finite")
    cx = com[0] + sum([d[0] for d in delta_list])
    cy = com[1] + sum([d[1] for d in delta_list])
    # the controller's own margin kernel, so both agree to the bit at a tie
    margin_all = float(_grounded_margin_kernel(nxt, g_next, cx, cy, EPS_M))
    tables = _search_tables(n)
    if margin_all >= required and held is None:
        return SearchResult(tables.all_enabled, 1, False, margin_all)

    g_now_list = g_now.tolist()
    g_next_list = g_next.tolist()
    margins = _arrangement_margins(now, nxt, g_now_list + g_next_list, com, delta, tables)
    stable = margins[1:-1] >= required  # skip all-on / all-off
    if held is not None:
        stable &= ~(tables.masks[1:-1] & held).any(axis=1)
    candidates = np.flatnonzero(stable) + 1
    for k in candidates.tolist():
        margin = float(margins[k])
        if margin < 0.0:  # outside: the batch value is only a bound, refine
            row = tables.masks[k].tolist()
            margin = _candidate_margin(
                row, now_list, nxt_list, g_now_list, g_next_list, com, delta_list
            )
            if margin < required:
                continue
        return SearchResult(tables.masks[k], k + 1, False, margin)
    if held is not None:
        swing = swing & ~held
    swing_list = swing.tolist()
    return SearchResult(
        swing.copy(),
        2**n,
        True,
        _candidate_margin(swing_list, now_list, nxt_list, g_now_list, g_next_list, com, delta_list),
    )


def _candidate_margin(
    mask: list[bool],
    now_list: list[list[float]],
    nxt_list: list[list[float]],
    g_now: list[bool],
    g_next: list[bool],
    com: tuple[float, float],
    delta_list: list[list[float]],
) -> float:
    """Exact margin [m] of one candidate (see :func:`search_arrangement`)."""
    feet = []
    cx, cy = com
    for m, p_now, p_next, gn, gx, d in zip(
        mask, now_list, nxt_list, g_now, g_next, delta_list, strict=True
    ):
        if m:
            cx += d[0]
            cy += d[1]
            if gx:
                feet.append((p_next[0], p_next[1]))
        elif gn:
            feet.append((p_now[0], p_now[1]))
    return _margin_of_hull(_hull_list(feet), cx, cy)


_BIG_M = 1e30
"""Penalty distance [m] added to edges a candidate does not have."""


@dataclass(frozen=True)
class _PairTable:
    """Candidate edge lines among the 2N points for one grounded pattern.

    Point i < N is leg i now, point N + i is leg i next.
    """

    diff_rot: FloatArray  # (2P, 4N): left normals (unnormalised) = diff_rot @ points.ravel()
    flat_a: NDArray[np.intp]  # (P,) index of (a_p, p) in a flattened (2N, P) array
    pair_bits: NDArray[np.uint16]  # (P,) bits of a_p and b_p
    weights: FloatArray  # (2N,) 2^k for grounded point k, else 0
    both_bits: np.uint16  # bit i set when leg i is grounded both now and next
    sets: NDArray[np.uint16]  # (2^N, 1) grounded points of each mask (search order)


@lru_cache(maxsize=4096)
def _pair_table(n: int, ground_bits: int) -> _PairTable:
    """Ordered pairs (a, b) of grounded points on different legs, and masks' point sets.

    ``ground_bits`` has bit k set when point k is grounded.
    """
    grounded = [k for k in range(2 * n) if ground_bits >> k & 1]
    pairs = [(a, b) for a in grounded for b in grounded if a % n != b % n]
    count = len(pairs)
    # left normal of b - a is (-(yb - ya), xb - xa), linear in the flattened points
    diff_rot = np.zeros((2 * count, 4 * n))
    for row, (a, b) in enumerate(pairs):
        diff_rot[2 * row, 2 * b + 1] = -1.0
        diff_rot[2 * row, 2 * a + 1] = 1.0
        diff_rot[2 * row + 1, 2 * b] = 1.0
        diff_rot[2 * row + 1, 2 * a] = -1.0
    first = np.array([a for a, _ in pairs], dtype=np.intp)
    weights = np.array([float(1 << k) if ground_bits >> k & 1 else 0.0 for k in range(2 * n)])
    both = ground_bits & (ground_bits >> n) & ((1 << n) - 1)
    return _PairTable(
        diff_rot=diff_rot,
        flat_a=first * count + np.arange(count),
        pair_bits=np.array([(1 << a) | (1 << b) for a, b in pairs], dtype=np.uint16),
        weights=weights,
        both_bits=np.uint16(both),
        sets=_search_tables(n).select_bits & np.uint16(ground_bits),
    )


def _arrangement_margins(
    now: FloatArray,
    nxt: FloatArray,
    ground_list: list[bool],
    com: tuple[float, float],
    delta: FloatArray,
    tables: _Tables,
) -> FloatArray:
    """Margins [m] of all 2^N candidates, in search order.

    Every candidate's feet are drawn from the same 2N points (leg i now is
    point i, next is point N + i), so the candidate edge lines are computed
    once for those points; each candidate selects its points as a bitset.
    Line a -> b is an edge of candidate S iff a, b in S, no point of S is
    strictly right of it and some point of S is strictly left of it (the
    last condition also rejects collinear sets, which get -inf). Lines that
    no candidate can have (another leg is right of it whichever point it
    uses) are dropped first. Outside the hull only the sign of the margin is
    meaningful (as in :func:`~gaitstudio.geometry.stability.batch_margins`).

    Args:
        now, nxt: (N, 2) feet now and after the update [m].
        ground_list: 2N contact flags (now, then next).
        com: current COM (x, y) [m].
        delta: (N, 2) per-leg COM change [m].
        tables: the per-N constants.
    """
    n = now.shape[0]
    ground_bits = 0
    for k, g in enumerate(ground_list):
        if g:
            ground_bits |= 1 << k
    pt = _pair_table(n, ground_bits)
    if pt.pair_bits.shape[0] == 0:
        return np.full(tables.masks.shape[0], -np.inf)
    points = np.concatenate((now, nxt))  # (2N, 2)
    normal = (pt.diff_rot @ points.ravel()).reshape(-1, 2)  # (P, 2)
    length = np.hypot(normal[:, 0], normal[:, 1])
    normal /= np.maximum(length, EPS_M)[:, None]
    proj = points @ normal.T  # (2N, P)
    offset = proj.take(pt.flat_a)  # normal_p . point a_p
    proj -= offset  # signed distance of each point from each line
    right = (pt.weights @ (proj < -EPS_M)).astype(np.uint16)  # bits of points right
    blocked = (right & (right >> np.uint16(n)) & pt.both_bits) != 0
    keep = np.flatnonzero(~blocked)
    if keep.size == 0:
        return np.full(tables.masks.shape[0], -np.inf)
    left = (pt.weights @ (proj[:, keep] > EPS_M)).astype(np.uint16)
    right = right[keep]
    pair = pt.pair_bits[keep]
    normal = normal[keep]
    offset = offset[keep]

    x = pt.sets & (pair | right | left)
    valid = ((x | left) == (pair | left)) & (x > pair)
    coms = tables.masks_f @ delta
    coms += com  # (2^N, 2)
    d_com = coms @ normal.T
    d_com -= offset
    d_com += (~valid) * _BIG_M
    margins = d_com.min(axis=1)
    margins[margins > 0.5 * _BIG_M] = -np.inf
    return margins
