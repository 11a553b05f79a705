"""Convex polygons in the plane, in pure Python, for the controller's hot path.

The predictive body target intersects two support polygons, shrinks the
result by a margin and finds its point nearest to the centred body, about 50
times a second. With shapely each of those is a GEOS call of 10-15 us plus
array conversions (~200 us per target on this machine); on a handful of
vertices plain Python does the same in a few microseconds. shapely stays the
reference in the tests (``tests/geometry/test_convex.py``).

Polygons are lists of (x, y) tuples [m], counter-clockwise, without a
closing repeat. Degenerate polygons (fewer than 3 vertices, or no area) are
allowed everywhere and behave as documented.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
import numpy.typing as npt

Point = tuple[float, float]
Polygon = list[Point]

#: Points closer than this to an edge line count as on it [m].
EPS_M: float = 1e-9


def points(xy: npt.ArrayLike) -> Polygon:
    """(x, y) tuples [m] of a (K, 2) array (the edge from numpy arrays)."""
    return [(x, y) for x, y in np.asarray(xy, dtype=float).reshape(-1, 2).tolist()]


def _half_hull(points: Sequence[Point], eps: float) -> Polygon:
    """One monotone-chain half hull (counter-clockwise), without collinear middles.

    The middle point a of o -> a -> p is dropped when the turn is not to the
    left, or when a lies within ``eps`` of the segment o -> p (so a point
    nearly on the chord's line but beyond its ends is kept).
    """
    chain: Polygon = []
    for p in points:
        px, py = p
        while len(chain) >= 2:
            ox, oy = chain[-2]
            ax, ay = chain[-1]
            ux, uy = px - ox, py - oy
            vx, vy = ax - ox, ay - oy
            cross = vx * uy - vy * ux  # |p - o| * distance of a right of o -> p
            if cross > eps * math.hypot(ux, uy):
                break
            if cross > 0.0 and not 0.0 <= vx * ux + vy * uy <= ux * ux + uy * uy:
                break  # near the line but outside the segment: a real vertex
            chain.pop()
        chain.append(p)
    return chain


def convex_hull(points: Iterable[Point], eps: float = EPS_M) -> Polygon:
    """Counter-clockwise convex hull (Andrew's monotone chain), starting at
    the lowest-x (then lowest-y) point; 0, 1 or 2 points when degenerate."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts
    lower = _half_hull(pts, eps)
    upper = _half_hull(pts[::-1], eps)
    return lower[:-1] + upper[:-1]


def area(poly: Sequence[Point]) -> float:
    """Signed area [m^2] (shoelace): positive for counter-clockwise."""
    total = 0.0
    n = len(poly)
    for i in range(n):
        x0, y0 = poly[i - 1]
        x1, y1 = poly[i]
        total += x0 * y1 - x1 * y0
    return 0.5 * total


def centroid(poly: Sequence[Point]) -> Point:
    """Area centroid [m]; the mean of the vertices when there is no area
    (and (0, 0) for no vertices)."""
    n = len(poly)
    if n == 0:
        return (0.0, 0.0)
    a = area(poly)
    if abs(a) <= 1e-15:
        return (sum(p[0] for p in poly) / n, sum(p[1] for p in poly) / n)
    cx = cy = 0.0
    for i in range(n):
        x0, y0 = poly[i - 1]
        x1, y1 = poly[i]
        w = x0 * y1 - x1 * y0
        cx += (x0 + x1) * w
        cy += (y0 + y1) * w
    return (cx / (6.0 * a), cy / (6.0 * a))


def _clip_half_plane(
    poly: Polygon, ax: float, ay: float, bx: float, by: float, d: float
) -> Polygon:
    """Part of ``poly`` at least ``d`` [m] left of the line a -> b (Sutherland-Hodgman)."""
    ex, ey = bx - ax, by - ay
    length = math.hypot(ex, ey)
    if length == 0.0:
        return poly
    out: Polygon = []
    n = len(poly)
    if n == 0:
        return out

    def dist(p: Point) -> float:
        return (ex * (p[1] - ay) - ey * (p[0] - ax)) / length - d

    prev = poly[-1]
    dprev = dist(prev)
    for cur in poly:
        dcur = dist(cur)
        if dcur >= 0.0:
            if dprev < 0.0:
                t = dprev / (dprev - dcur)
                out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
            out.append(cur)
        elif dprev >= 0.0:
            t = dprev / (dprev - dcur)
            out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
        prev, dprev = cur, dcur
    return out


def _clean(poly: Polygon) -> Polygon:
    """Drop repeated and collinear vertices (clipping leaves some)."""
    return convex_hull(poly) if len(poly) >= 3 else poly


def intersection(a: Sequence[Point], b: Sequence[Point]) -> Polygon:
    """Intersection of two convex ccw polygons (empty when they do not
    overlap or either has no area)."""
    if len(a) < 3 or len(b) < 3 or area(a) <= 0.0 or area(b) <= 0.0:
        return []
    out = list(a)
    n = len(b)
    for i in range(n):
        ax, ay = b[i - 1]
        bx, by = b[i]
        out = _clip_half_plane(out, ax, ay, bx, by, 0.0)
        if not out:
            return []
    return _clean(out)


def inset(poly: Sequence[Point], d: float) -> Polygon:
    """The convex ccw polygon shrunk by ``d`` >= 0 [m]: the points at least
    ``d`` inside every edge (empty when nothing is left). For a convex
    polygon this equals a negative buffer."""
    if len(poly) < 3 or area(poly) <= 0.0:
        return []
    if d <= 0.0:
        return list(poly)
    out = list(poly)
    n = len(poly)
    for i in range(n):
        ax, ay = poly[i - 1]
        bx, by = poly[i]
        out = _clip_half_plane(out, ax, ay, bx, by, d)
        if not out:
            return []
    return _clean(out)


def contains(poly: Sequence[Point], p: Point) -> bool:
    """``p`` inside the convex ccw polygon or on its boundary (within EPS_M)."""
    if len(poly) < 3:
        return False
    px, py = p
    ax, ay = poly[-1]
    for bx, by in poly:
        ex, ey = bx - ax, by - ay
        if ex * (py - ay) - ey * (px - ax) < -EPS_M * math.hypot(ex, ey):
            return False
        ax, ay = bx, by
    return True


def nearest_inside(poly: Sequence[Point], p: Point, margin: float) -> Point | None:
    """The point of the polygon shrunk by ``margin`` >= 0 [m] nearest to
    ``p``; None when nothing with an area is left."""
    safe = inset(poly, margin) if margin > 0 else list(poly)
    if len(safe) < 3 or area(safe) <= 0:
        return None
    return nearest_point(safe, p)


def nearest_point(poly: Sequence[Point], p: Point) -> Point:
    """The point of the convex polygon (boundary included) nearest to ``p``
    (``p`` itself when inside)."""
    if not poly:
        return p
    if contains(poly, p):
        return p
    px, py = p
    best = math.inf
    near = poly[0]
    ax, ay = poly[-1]
    for bx, by in poly:
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        t = ((px - ax) * ex + (py - ay) * ey) / length2 if length2 > 0.0 else 0.0
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        qx, qy = ax + t * ex, ay + t * ey
        dist2 = (px - qx) ** 2 + (py - qy) ** 2
        if dist2 < best:
            best, near = dist2, (qx, qy)
        ax, ay = bx, by
    return near


__all__ = [
    "EPS_M",
    "Point",
    "Polygon",
    "area",
    "centroid",
    "contains",
    "convex_hull",
    "inset",
    "intersection",
    "nearest_inside",
    "nearest_point",
    "points",
]
