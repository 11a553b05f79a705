"""Static stability: support polygons, signed margins, the 2^N arrangement search.

Paper Section V.B. The robot is statically stable when its centre of mass
(COM), projected along gravity onto flat level ground, lies inside the
*support polygon*: the convex hull of the grounded feet. The *margin* is the
signed distance [m] of the COM to that hull's boundary, positive inside.

The arrangement search (eq. (9), (10)) decides which oscillators may be
updated this control step: all legs if the predicted state is stable, else the
largest stable subset in the order of :func:`arrangement_masks`, else the
paper's fallback (move the legs in swing so they can land).

Conventions:

- All coordinates are in metres in one horizontal frame (x, y).
- A support set with fewer than 3 distinct feet, or with all feet collinear,
  has no interior: its margin is ``-inf`` (unstable by definition).
- Geometric ties use an absolute tolerance of ``EPS_M`` = 1e-12 m (a foot
  closer than that to a line counts as *on* it).

Pure numpy and plain Python; shapely is only the tests' reference here.
(``EPS_M`` is tighter than :data:`gaitstudio.convex.EPS_M` = 1e-9 m, which
only cleans up clipping round-off in the body target's polygons.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gaitstudio.convex import convex_hull, points
from gaitstudio.errors import GaitstudioError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

EPS_M = 1e-12
"""Distance tolerance [m] below which a point counts as on a line."""

MAX_LEGS = 8
"""Largest leg count the search supports (2^8 = 256 arrangements)."""

__all__ = [
    "EPS_M",
    "MAX_LEGS",
    "SearchResult",
    "SearchStats",
    "StabilityInputError",
    "arrangement_masks",
    "batch_margins",
    "grounded_margin",
    "search_arrangement",
    "stability_margin",
    "support_polygon",
]


class StabilityInputError(GaitstudioError, ValueError):
    """An input to a stability function has the wrong shape or is not finite."""


# ----------------------------------------------------------------------------
# validation helpers


def _as_points(value: Any, name: str, rows: int | None = None) -> FloatArray:
    """Return ``value`` as a finite float (K, 2) array or raise."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2 or (rows is not None and arr.shape[0] != rows):
        want = f"({rows if rows is not None else 'K'}, 2)"
        raise StabilityInputError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise StabilityInputError(f"{name}: coordinates must be finite")
    return arr


def _as_xy(value: Any, name: str) -> tuple[float, float]:
    """Return ``value`` (shape (2,)) as a finite (x, y) tuple [m] or raise."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (2,):
        raise StabilityInputError(f"{name}: expected shape (2,), got {arr.shape}")
    x, y = arr.tolist()
    if not (math.isfinite(x) and math.isfinite(y)):
        raise StabilityInputError(f"{name}: coordinates must be finite")
    return x, y


def _as_mask(value: Any, name: str, shape: tuple[int, ...]) -> BoolArray:
    """Return ``value`` as a bool array of exactly ``shape`` or raise."""
    arr = np.asarray(value)
    if arr.shape != shape:
        raise StabilityInputError(f"{name}: expected shape {shape}, got {arr.shape}")
    if arr.dtype != np.bool_:
        if not np.isin(arr, (0, 1)).all():
            raise StabilityInputError(f"{name}: expected booleans")
        arr = arr.astype(np.bool_)
    return arr


# ----------------------------------------------------------------------------
# single polygon (pure Python on a handful of points: faster than numpy here)


def _hull_list(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Counter-clockwise convex hull of (x, y) tuples (Andrew's monotone chain)."""
    return convex_hull(points, EPS_M)


def _outside_distance(hull: list[tuple[float, float]], cx: float, cy: float) -> float:
    """Euclidean distance [m] of (cx, cy) to the nearest hull edge segment."""
    best = math.inf
    ax, ay = hull[-1]
    for bx, by in hull:
        ex = bx - ax
        ey = by - ay
        px = cx - ax
        py = cy - ay
        length2 = ex * ex + ey * ey
        t = (px * ex + py * ey) / length2 if length2 > 0.0 else 0.0
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        dist = math.hypot(px - t * ex, py - t * ey)
        if dist < best:
            best = dist
        ax, ay = bx, by
    return best


def _margin_of_hull(hull: list[tuple[float, float]], cx: float, cy: float) -> float:
    """Signed exact distance [m] of (cx, cy) to a ccw hull boundary; -inf if H < 3.

    Inside a convex polygon the distance to the boundary is the minimum
    distance to the edge lines; outside it is the distance to the nearest
    edge segment.
    """
    if len(hull) < 3:
        return -math.inf
    best = math.inf
    ax, ay = hull[-1]
    for bx, by in hull:
        ex = bx - ax
        ey = by - ay
        signed = (ex * (cy - ay) - ey * (cx - ax)) / math.hypot(ex, ey)
        if signed < best:
            best = signed
        ax, ay = bx, by
    if best >= 0.0:
        return best
    return -_outside_distance(hull, cx, cy)


def support_polygon(points_xy: FloatArray) -> FloatArray:
    """Convex hull of ground contact points, counter-clockwise.

    Args:
        points_xy: (K, 2) contact points [m], any order, duplicates allowed.

    Returns:
        (H, 2) hull vertices [m], counter-clockwise, starting at the
        lowest-x (then lowest-y) vertex, with no repeated vertices and no
        collinear middle vertices (within ``EPS_M``). Degenerate inputs give
        a degenerate hull: (0, 2) for no points, (1, 2) when all points
        coincide, (2, 2) (the two extreme points) when all are collinear.
    """
    pts = _as_points(points_xy, "points_xy")
    hull = _hull_list(points(pts))
    return np.array(hull, dtype=np.float64).reshape(-1, 2)


def stability_margin(points_xy: FloatArray, com_xy: FloatArray) -> float:
    """Signed distance [m] of the COM to the support polygon's boundary.

    Args:
        points_xy: (K, 2) grounded contact points [m].
        com_xy: (2,) projected centre of mass [m].

    Returns:
        Inside the hull: the exact Euclidean distance to the boundary (> 0);
        on the boundary: 0; outside: minus the exact Euclidean distance to
        the hull (distance to the nearest edge segment). ``-inf`` when the
        hull has no interior (fewer than 3 distinct points, or collinear).
    """
    pts = _as_points(points_xy, "points_xy")
    cx, cy = _as_xy(com_xy, "com_xy")
    hull = _hull_list(points(pts))
    return _margin_of_hull(hull, cx, cy)


def grounded_margin(feet: FloatArray, grounded: BoolArray, com: FloatArray) -> float:
    """:func:`stability_margin` of the grounded rows of ``feet`` (N, >= 2)
    for ``com`` (>= 2,), without input validation: for the controller's own
    finite arrays on its hot path (validation is most of the cost at N = 6)."""
    pts = [(r[0], r[1]) for r, g in zip(feet.tolist(), grounded.tolist(), strict=True) if g]
    return _margin_of_hull(_hull_list(pts), float(com[0]), float(com[1]))


# ----------------------------------------------------------------------------
# batches


def batch_margins(feet_xy: FloatArray, grounded: BoolArray, com_xy: FloatArray) -> FloatArray:
    """Margins [m] of B candidate configurations at once (no loop over B).

    For each ordered pair (i, j) of grounded feet, the line i -> j is a hull
    edge (or a supporting line along one) iff every other grounded foot lies
    on its left or on it (within ``EPS_M``). The margin is the minimum over
    those lines of the COM's signed distance to the line.

    Args:
        feet_xy: (B, N, 2) foot positions [m].
        grounded: (B, N) True where the foot is on the ground.
        com_xy: (B, 2) projected centre of mass per configuration [m].

    Returns:
        (B,) margins [m]. Inside: exact Euclidean distance to the hull
        boundary (equal to :func:`stability_margin`). Outside: negative, but
        only the sign is meaningful (it is the distance to the farthest
        violated edge line, which is <= the Euclidean distance). ``-inf`` for
        fewer than 3 grounded feet or collinear grounded feet.
    """
    feet = np.asarray(feet_xy, dtype=np.float64)
    if feet.ndim != 3 or feet.shape[2] != 2:
        raise StabilityInputError(f"feet_xy: expected shape (B, N, 2), got {feet.shape}")
    b, n = feet.shape[:2]
    ground = _as_mask(grounded, "grounded", (b, n))
    com = np.asarray(com_xy, dtype=np.float64)
    if com.shape != (b, 2):
        raise StabilityInputError(f"com_xy: expected shape ({b}, 2), got {com.shape}")
    if not (np.isfinite(feet).all() and np.isfinite(com).all()):
        raise StabilityInputError("feet_xy/com_xy: coordinates must be finite")
    return _batch_margins(feet, ground, com)


def _batch_margins(feet: FloatArray, ground: BoolArray, com: FloatArray) -> FloatArray:
    """Unvalidated core of :func:`batch_margins`."""
    if feet.shape[0] == 0:
        return np.zeros(0, dtype=np.float64)
    edge = feet[:, None, :, :] - feet[:, :, None, :]  # (B, i, j, 2): p_j - p_i
    length = np.hypot(edge[..., 0], edge[..., 1])  # (B, i, j)
    long_enough = length > EPS_M
    safe_len = np.where(long_enough, length, 1.0)
    rel = feet[:, None, :, :] - feet[:, :, None, :]  # (B, i, k, 2): p_k - p_i
    # dist[b, i, j, k]: signed distance of foot k from line i -> j
    cross = (
        edge[:, :, :, None, 0] * rel[:, :, None, :, 1]
        - edge[:, :, :, None, 1] * rel[:, :, None, :, 0]
    )
    dist = cross / safe_len[..., None]
    gk = ground[:, None, None, :]
    right = (dist < -EPS_M) & gk
    left = (dist > EPS_M) & gk
    pair = ground[:, :, None] & ground[:, None, :] & long_enough
    valid = pair & ~right.any(axis=3)
    nondegenerate = (valid & left.any(axis=3)).any(axis=(1, 2))
    rel_com = com[:, None, :] - feet  # (B, i, 2)
    d_com = (
        edge[..., 0] * rel_com[:, :, None, 1] - edge[..., 1] * rel_com[:, :, None, 0]
    ) / safe_len
    margins = np.where(valid, d_com, np.inf).min(axis=(1, 2))
    return np.where(nondegenerate, margins, -np.inf)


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
    hull = _hull_list([(p[0], p[1]) for p, g in zip(nxt_list, g_next.tolist(), strict=True) if g])
    margin_all = _margin_of_hull(hull, cx, cy)
    tables = _search_tables(n)
    if margin_all >= required:
        return SearchResult(tables.all_enabled, 1, False, margin_all)

    g_now_list = g_now.tolist()
    g_next_list = g_next.tolist()
    margins = _arrangement_margins(now, nxt, g_now_list + g_next_list, com, delta, tables)
    candidates = np.flatnonzero(margins[1:-1] >= required) + 1  # skip all-on / all-off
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
    meaningful (as in :func:`batch_margins`).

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


# ----------------------------------------------------------------------------
# statistics


@dataclass
class SearchStats:
    """Running statistics of search results (paper Section VI.B numbers).

    Attributes:
        steps: searches added.
        first_count: searches solved by the first arrangement (checked == 1).
        within_5_count: searches with checked <= 5.
        within_10_count: searches with checked <= 10.
        max_checked: largest ``checked`` seen (0 before any search).
        fallback_count: searches that used the fallback.
    """

    steps: int = 0
    first_count: int = 0
    within_5_count: int = 0
    within_10_count: int = 0
    max_checked: int = 0
    fallback_count: int = 0

    def add(self, result: SearchResult) -> None:
        """Count one search result."""
        self.steps += 1
        self.first_count += result.checked == 1
        self.within_5_count += result.checked <= 5
        self.within_10_count += result.checked <= 10
        self.max_checked = max(self.max_checked, result.checked)
        self.fallback_count += bool(result.fallback)

    def _pct(self, count: int) -> float:
        """``count`` as a percentage of ``steps`` (0.0 before any search)."""
        return 100.0 * count / self.steps if self.steps else 0.0

    @property
    def first_arrangement_pct(self) -> float:
        """Percentage [%] of searches solved by the all-enabled arrangement."""
        return self._pct(self.first_count)

    @property
    def within_5_pct(self) -> float:
        """Percentage [%] of searches that checked 5 or fewer arrangements."""
        return self._pct(self.within_5_count)

    @property
    def within_10_pct(self) -> float:
        """Percentage [%] of searches that checked 10 or fewer arrangements."""
        return self._pct(self.within_10_count)

    def as_dict(self) -> dict[str, float | int]:
        """The summary as in the run JSON's ``search`` object."""
        return {
            "steps": self.steps,
            "first_arrangement_pct": self.first_arrangement_pct,
            "within_5_pct": self.within_5_pct,
            "within_10_pct": self.within_10_pct,
            "max_checked": self.max_checked,
            "fallback_count": self.fallback_count,
        }
