"""Static stability: support polygons and signed margins.

Paper Section V.B. The robot is statically stable when its centre of mass
(COM), projected along gravity onto flat level ground, lies inside the
*support polygon*: the convex hull of the grounded feet. The *margin* is the
signed distance [m] of the COM to that hull's boundary, positive inside.

The arrangement search built on these margins (eq. (9), (10)) is in
:mod:`gaitstudio.control.arrangement`.

Conventions:

- All coordinates are in metres in one horizontal frame (x, y).
- A support set with fewer than 3 distinct feet, or with all feet collinear,
  has no interior: its margin is ``-inf`` (unstable by definition).
- Geometric ties use an absolute tolerance of ``EPS_M`` = 1e-12 m (a foot
  closer than that to a line counts as *on* it).

Pure numpy and plain Python, and one compiled kernel for the controller's
hot path (:func:`grounded_margin`); shapely is only the tests' reference here.
(``EPS_M`` is tighter than :data:`gaitstudio.geometry.convex.EPS_M` = 1e-9 m, which
only cleans up clipping round-off in the body target's polygons.)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gaitstudio.errors import StabilityInputError
from gaitstudio.geometry import convex_kernels
from gaitstudio.geometry.convex import convex_hull, points
from gaitstudio.jit import B1R, F2R, f8, kernel

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

EPS_M = 1e-12
"""Distance tolerance [m] below which a point counts as on a line."""

MAX_LEGS = 8
"""Largest leg count the search supports (2^8 = 256 arrangements)."""

__all__ = [
    "EPS_M",
    "MAX_LEGS",
    "StabilityInputError",
    "batch_margins",
    "grounded_margin",
    "stability_margin",
    "support_polygon",
]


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
    finite arrays on its hot path (validation is most of the cost at N = 6).

    One compiled call (:mod:`gaitstudio.jit`): the same monotone chain and
    distances as :func:`stability_margin`; the results are equal up to the
    last bit (numba's ``hypot`` is libm's, not CPython's).
    """
    feet = np.asarray(feet, np.float64)
    grounded = np.asarray(grounded, np.bool_)
    if grounded.shape != feet.shape[:1] or feet.ndim != 2 or feet.shape[1] < 2:
        # the kernel indexes without bounds checks
        raise StabilityInputError(f"feet {feet.shape} and grounded {grounded.shape} do not match")
    return float(_grounded_margin_kernel(feet, grounded, com[0], com[1], EPS_M))


@kernel(F2R, B1R, f8, f8, f8)
def _grounded_margin_kernel(feet, grounded, cx, cy, eps):  # type: ignore[no-untyped-def]
    """The margin of :func:`grounded_margin`: sorted distinct grounded points,
    Andrew's monotone chain (:mod:`gaitstudio.geometry.convex_kernels`), then the
    signed distance of (cx, cy)."""
    xs, ys, m = convex_kernels.sorted_distinct(feet[:, 0], feet[:, 1], grounded, 0.0, 0.0)
    if m < 3:
        return -math.inf
    hx, hy, h = convex_kernels.hull_of_sorted(xs, ys, m, eps)
    if h < 3:
        return -math.inf
    best = math.inf
    ax, ay = hx[h - 1], hy[h - 1]
    for i in range(h):
        bx, by = hx[i], hy[i]
        ex, ey = bx - ax, by - ay
        signed = (ex * (cy - ay) - ey * (cx - ax)) / math.hypot(ex, ey)
        if signed < best:
            best = signed
        ax, ay = bx, by
    if best >= 0.0:
        return best
    best = math.inf  # outside: the distance to the nearest edge segment
    ax, ay = hx[h - 1], hy[h - 1]
    for i in range(h):
        bx, by = hx[i], hy[i]
        ex, ey = bx - ax, by - ay
        px, py = cx - ax, cy - ay
        length2 = ex * ex + ey * ey
        t = (px * ex + py * ey) / length2 if length2 > 0.0 else 0.0
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        dist = math.hypot(px - t * ex, py - t * ey)
        if dist < best:
            best = dist
        ax, ay = bx, by
    return -best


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
