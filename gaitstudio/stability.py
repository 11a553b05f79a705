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

Pure numpy; no shapely on the hot path (shapely is only used by the tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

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


def _as_xy(value: Any, name: str) -> FloatArray:
    """Return ``value`` as a finite float (2,) array or raise."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (2,):
        raise StabilityInputError(f"{name}: expected shape (2,), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise StabilityInputError(f"{name}: coordinates must be finite")
    return arr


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


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    """z of (a - o) x (b - o) [m^2]; positive when o -> a -> b turns left."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _half_hull(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """One monotone-chain half hull; drops right turns and collinear middles."""
    chain: list[tuple[float, float]] = []
    for p in points:
        while len(chain) >= 2:
            o, a = chain[-2], chain[-1]
            # distance of p from line o->a is cross / |a - o|
            if _cross(o, a, p) <= EPS_M * math.hypot(a[0] - o[0], a[1] - o[1]):
                chain.pop()
            else:
                break
        chain.append(p)
    return chain


def _hull_list(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Counter-clockwise convex hull of (x, y) tuples (Andrew's monotone chain)."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts
    lower = _half_hull(pts)
    upper = _half_hull(pts[::-1])
    hull = lower[:-1] + upper[:-1]
    return hull


def _margin_of_hull(hull: list[tuple[float, float]], cx: float, cy: float) -> float:
    """Signed exact distance [m] of (cx, cy) to a ccw hull boundary; -inf if H < 3."""
    h = len(hull)
    if h < 3:
        return -math.inf
    inside = math.inf  # min distance to the edge lines (exact when inside)
    outside = math.inf  # min distance to the edge segments (exact when outside)
    is_inside = True
    for idx in range(h):
        ax, ay = hull[idx]
        bx, by = hull[(idx + 1) % h]
        ex, ey = bx - ax, by - ay
        px, py = cx - ax, cy - ay
        length = math.hypot(ex, ey)
        signed = (ex * py - ey * px) / length
        inside = min(inside, signed)
        if signed < 0.0:
            is_inside = False
        t = min(1.0, max(0.0, (px * ex + py * ey) / (length * length)))
        outside = min(outside, math.hypot(px - t * ex, py - t * ey))
    return inside if is_inside else -outside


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
    hull = _hull_list([(float(x), float(y)) for x, y in pts.tolist()])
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
    com = _as_xy(com_xy, "com_xy")
    hull = _hull_list([(float(x), float(y)) for x, y in pts.tolist()])
    return _margin_of_hull(hull, float(com[0]), float(com[1]))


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


@lru_cache(maxsize=None)
def arrangement_masks(num_legs: int) -> BoolArray:
    """All 2^N leg-enable masks in the search order of the paper's eq. (9).

    Order: descending number of enabled legs; within one count, descending
    binary value with leg 1 (column 0) as the most significant bit, e.g. for
    N = 6: 111111, 111110, 111101, 111011, ..., 011111, 111100, ..., 000000.

    Args:
        num_legs: N, 1 to ``MAX_LEGS``.

    Returns:
        (2^N, N) read-only bool array (cached per N).
    """
    if isinstance(num_legs, bool) or not isinstance(num_legs, int | np.integer):
        raise StabilityInputError(f"num_legs: expected an integer, got {num_legs!r}")
    n = int(num_legs)
    if not 1 <= n <= MAX_LEGS:
        raise StabilityInputError(f"num_legs: expected 1..{MAX_LEGS}, got {n}")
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
    masks_f: FloatArray  # the same as float, for COM sums
    order_of_value: NDArray[np.intp]  # binary value (leg 1 = MSB) -> order index
    pair_a: NDArray[np.intp]  # (P,) first point of candidate edges (0..2N-1)
    pair_b: NDArray[np.intp]  # (P,) second point, on another leg


@lru_cache(maxsize=None)
def _search_tables(n: int) -> _Tables:
    """Build the search constants for N legs."""
    masks = arrangement_masks(n)
    weights = 1 << np.arange(n - 1, -1, -1)
    values = (masks.astype(np.int64) * weights).sum(axis=1)
    order_of_value = np.empty(2**n, dtype=np.intp)
    order_of_value[values] = np.arange(2**n)
    idx = np.arange(2 * n)
    a, b = np.meshgrid(idx, idx, indexing="ij")
    other_leg = (a % n) != (b % n)
    return _Tables(
        masks=masks,
        masks_f=masks.astype(np.float64),
        order_of_value=order_of_value,
        pair_a=a[other_leg],
        pair_b=b[other_leg],
    )


# ----------------------------------------------------------------------------
# search


@dataclass(frozen=True)
class SearchResult:
    """Outcome of one stable-arrangement search.

    Attributes:
        mask: (N,) True for legs whose oscillator is updated this step.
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
        feet_now_xy: (N, 2) current feet [m].
        feet_next_xy: (N, 2) feet after a full CPG update [m].
        grounded_now: (N,) contacts now.
        grounded_next: (N,) contacts after the update.
        com_now_xy: (2,) current projected COM [m].
        com_delta_xy: (N, 2) COM change [m] caused by updating leg i alone.
        swing_now: (N,) legs currently in swing (the fallback mask).
        margin_m: required margin [m] (default 0: COM inside or on the edge).

    Returns:
        The :class:`SearchResult`.
    """
    now = _as_points(feet_now_xy, "feet_now_xy")
    n = now.shape[0]
    if not 1 <= n <= MAX_LEGS:
        raise StabilityInputError(f"feet_now_xy: expected 1..{MAX_LEGS} legs, got {n}")
    nxt = _as_points(feet_next_xy, "feet_next_xy", n)
    g_now = _as_mask(grounded_now, "grounded_now", (n,))
    g_next = _as_mask(grounded_next, "grounded_next", (n,))
    com = _as_xy(com_now_xy, "com_now_xy")
    delta = _as_points(com_delta_xy, "com_delta_xy", n)
    swing = _as_mask(swing_now, "swing_now", (n,))
    required = float(margin_m)
    if math.isnan(required):
        raise StabilityInputError("margin_m: must not be NaN")

    # fast path: every leg updated
    com_all = com + delta.sum(axis=0)
    hull = _hull_list([(x, y) for (x, y), g in zip(nxt.tolist(), g_next.tolist()) if g])
    margin_all = _margin_of_hull(hull, float(com_all[0]), float(com_all[1]))
    if margin_all >= required:
        return SearchResult(np.ones(n, dtype=np.bool_), 1, False, margin_all)

    tables = _search_tables(n)
    margins = _arrangement_margins(now, nxt, g_now, g_next, com, delta, tables)
    stable = margins >= required
    stable[0] = False  # all-enabled: decided by the fast path above
    stable[-1] = False  # all-disabled does not count (paper's fallback)
    if stable.any():
        k = int(np.argmax(stable))
        return SearchResult(tables.masks[k].copy(), k + 1, False, float(margins[k]))
    value = int((swing.astype(np.int64) << np.arange(n - 1, -1, -1)).sum())
    k = int(tables.order_of_value[value])
    return SearchResult(swing.copy(), 2**n, True, float(margins[k]))


def _arrangement_margins(
    now: FloatArray,
    nxt: FloatArray,
    g_now: BoolArray,
    g_next: BoolArray,
    com: FloatArray,
    delta: FloatArray,
    tables: _Tables,
) -> FloatArray:
    """Margins [m] of all 2^N candidates, in search order.

    Every candidate's feet are drawn from the same 2N points (each leg now or
    next), so the edge geometry is computed once for the 2N points and each
    candidate only selects, with bitsets, which points it contains. Outside
    the hull only the sign is meaningful (as in :func:`batch_margins`).
    """
    n = now.shape[0]
    points = np.concatenate((now, nxt))  # (2N, 2): leg i now = i, next = N + i
    on_ground = np.concatenate((g_now, g_next))
    bit = np.int64(1) << np.arange(2 * n, dtype=np.int64)
    a, b = tables.pair_a, tables.pair_b
    keep = on_ground[a] & on_ground[b]
    a, b = a[keep], b[keep]
    edge = points[b] - points[a]  # (P, 2)
    length = np.hypot(edge[:, 0], edge[:, 1])
    keep = length > EPS_M
    a, b, edge, length = a[keep], b[keep], edge[keep], length[keep]
    normal = np.stack((-edge[:, 1], edge[:, 0]), axis=1) / length[:, None]  # left unit normal
    offset = -(normal * points[a]).sum(axis=1)  # signed distance = normal . q + offset
    dist = points @ normal.T + offset  # (2N, P): distance of each point from each line
    ground_bit = np.where(on_ground, bit, 0)[:, None]
    right_bits = np.where(dist < -EPS_M, ground_bit, 0).sum(axis=0)  # (P,)
    left_bits = np.where(dist > EPS_M, ground_bit, 0).sum(axis=0)
    pair_bits = bit[a] | bit[b]

    masks = tables.masks
    sets = np.where(masks, np.where(g_next, bit[n:], 0), np.where(g_now, bit[:n], 0)).sum(
        axis=1
    )  # (2^N,) grounded points of each candidate
    sets_col = sets[:, None]
    valid = ((sets_col & pair_bits) == pair_bits) & ((sets_col & right_bits) == 0)
    nondegenerate = (valid & ((sets_col & left_bits) != 0)).any(axis=1)
    coms = com + tables.masks_f @ delta  # (2^N, 2)
    d_com = coms @ normal.T + offset  # (2^N, P)
    margins = np.where(valid, d_com, np.inf).min(axis=1, initial=np.inf)
    result: FloatArray = np.where(nondegenerate, margins, -np.inf)
    return result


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
