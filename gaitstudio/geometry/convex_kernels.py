"""Compiled convex geometry for the body target (private to :mod:`gaitstudio.control.body`).

:mod:`gaitstudio.geometry.convex` is the readable reference (tested against shapely);
this module is the same maths as loops over float64 arrays, compiled by
:mod:`gaitstudio.jit`, because the predictive body target runs on the
controller's tick (every keyframe change and every ``update_period_s``) and
120 times per stability preview of the editor. In pure Python one target
took ~0.2 ms under the profiler, most of the stability preview's time; here
it is one call (``benchmarks/bench_body.py``).

A polygon is two coordinate arrays ``xs``, ``ys`` [m] and a vertex count
``n`` (the arrays may be longer); counter-clockwise, no closing repeat,
exactly as :mod:`gaitstudio.geometry.convex`'s lists, and the same rules for
degenerate polygons. ``tests/geometry/test_convex_kernels.py`` checks every kernel
against its :mod:`gaitstudio.geometry.convex` counterpart with hypothesis.
"""

from __future__ import annotations

import math

import numpy as np

from gaitstudio.jit import B1R, F1R, F1W, F2R, I1R, b1, f8, i8, kernel

EPS_M = 1e-9
"""Points closer than this to an edge line count as on it [m] (= ``convex.EPS_M``)."""

_MIN_REGION_AREA_M2 = 1e-8
"""An intersection with less area than this [m^2] counts as none."""


@kernel(F1R, F1R, I1R, f8, F1W, F1W)
def half_hull(xs, ys, order, eps, hx, hy):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.geometry.convex._half_hull` of the points ``order`` indexes,
    written into ``hx``, ``hy``; returns the chain's length."""
    m = 0
    for idx in order:
        px, py = xs[idx], ys[idx]
        while m >= 2:
            ox, oy = hx[m - 2], hy[m - 2]
            ax, ay = hx[m - 1], hy[m - 1]
            ux, uy = px - ox, py - oy
            vx, vy = ax - ox, ay - oy
            cross = vx * uy - vy * ux
            if cross > eps * math.hypot(ux, uy):
                break
            if cross > 0.0 and not 0.0 <= vx * ux + vy * uy <= ux * ux + uy * uy:
                break
            m -= 1
        hx[m], hy[m] = px, py
        m += 1
    return m


@kernel(F1R, F1R, B1R, f8, f8)
def sorted_distinct(xs, ys, mask, sx, sy):  # type: ignore[no-untyped-def]
    """The points (xs - sx, ys - sy) where ``mask``, sorted by (x, y) without
    exact duplicates (``sorted(set(...))``): (xs, ys, count)."""
    n = xs.shape[0]
    ox = np.empty(n)
    oy = np.empty(n)
    m = 0
    for i in range(n):  # insertion sort: a handful of feet
        if not mask[i]:
            continue
        x, y = xs[i] - sx, ys[i] - sy
        j = m
        while j > 0 and (ox[j - 1] > x or (ox[j - 1] == x and oy[j - 1] > y)):
            j -= 1
        if j > 0 and ox[j - 1] == x and oy[j - 1] == y:
            continue
        for k in range(m, j, -1):
            ox[k], oy[k] = ox[k - 1], oy[k - 1]
        ox[j], oy[j] = x, y
        m += 1
    return ox, oy, m


@kernel(F1R, F1R, i8, f8)
def hull_of_sorted(xs, ys, m, eps):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.geometry.convex.convex_hull` of ``m`` sorted distinct points:
    (hx, hy, count); the points themselves when ``m`` <= 2."""
    hx = np.empty(max(2 * m, 1))
    hy = np.empty(max(2 * m, 1))
    if m <= 2:
        for i in range(m):
            hx[i], hy[i] = xs[i], ys[i]
        return hx, hy, m
    lx, ly = np.empty(m), np.empty(m)
    nl = half_hull(xs, ys, np.arange(m), eps, lx, ly)
    ux, uy = np.empty(m), np.empty(m)
    nu = half_hull(xs, ys, np.arange(m - 1, -1, -1), eps, ux, uy)
    h = 0
    for i in range(nl - 1):
        hx[h], hy[h] = lx[i], ly[i]
        h += 1
    for i in range(nu - 1):
        hx[h], hy[h] = ux[i], uy[i]
        h += 1
    return hx, hy, h


@kernel(F1R, F1R, i8)
def area(xs, ys, n):  # type: ignore[no-untyped-def]
    """Signed shoelace area [m^2] (positive counter-clockwise)."""
    total = 0.0
    for i in range(n):
        j = i - 1 if i > 0 else n - 1
        total += xs[j] * ys[i] - xs[i] * ys[j]
    return 0.5 * total


@kernel(F1R, F1R, i8)
def centroid(xs, ys, n):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.geometry.convex.centroid`: area centroid, else the vertex mean."""
    if n == 0:
        return 0.0, 0.0
    a = area(xs, ys, n)
    if abs(a) <= 1e-15:
        sx = sy = 0.0
        for i in range(n):
            sx += xs[i]
            sy += ys[i]
        return sx / n, sy / n
    cx = cy = 0.0
    for i in range(n):
        j = i - 1 if i > 0 else n - 1
        w = xs[j] * ys[i] - xs[i] * ys[j]
        cx += (xs[j] + xs[i]) * w
        cy += (ys[j] + ys[i]) * w
    return cx / (6.0 * a), cy / (6.0 * a)


@kernel(F1R, F1R, i8, f8, f8, f8, f8, f8, F1W, F1W)
def _clip(xs, ys, n, ax, ay, bx, by, d, out_x, out_y):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.geometry.convex._clip_half_plane` into ``out_x``, ``out_y``
    (room for n + 1 vertices); returns the count."""
    ex, ey = bx - ax, by - ay
    length = math.hypot(ex, ey)
    if length == 0.0:
        for i in range(n):
            out_x[i], out_y[i] = xs[i], ys[i]
        return n
    k = 0
    if n == 0:
        return k
    prev_x, prev_y = xs[n - 1], ys[n - 1]
    dprev = (ex * (prev_y - ay) - ey * (prev_x - ax)) / length - d
    for i in range(n):
        cur_x, cur_y = xs[i], ys[i]
        dcur = (ex * (cur_y - ay) - ey * (cur_x - ax)) / length - d
        if dcur >= 0.0:
            if dprev < 0.0:
                t = dprev / (dprev - dcur)
                out_x[k], out_y[k] = prev_x + t * (cur_x - prev_x), prev_y + t * (cur_y - prev_y)
                k += 1
            out_x[k], out_y[k] = cur_x, cur_y
            k += 1
        elif dprev >= 0.0:
            t = dprev / (dprev - dcur)
            out_x[k], out_y[k] = prev_x + t * (cur_x - prev_x), prev_y + t * (cur_y - prev_y)
            k += 1
        prev_x, prev_y, dprev = cur_x, cur_y, dcur
    return k


@kernel(F1R, F1R, i8, F1R, F1R, i8, f8, f8)
def clip_by(xs, ys, n, cx, cy, nc, d, eps):  # type: ignore[no-untyped-def]
    """The polygon ``xs, ys`` (n) cut by every edge of the convex ``cx, cy``
    (nc), keeping the part at least ``d`` [m] inside each, then cleaned
    (re-hulled): :func:`gaitstudio.geometry.convex.intersection` (d = 0, after its
    area tests) and :func:`~gaitstudio.geometry.convex.inset` (the polygon by its own
    edges). Returns (xs, ys, count); count 0 when nothing is left."""
    cap = n + nc + 1
    ax_, ay_ = np.empty(cap), np.empty(cap)
    bx_, by_ = np.empty(cap), np.empty(cap)
    for i in range(n):
        ax_[i], ay_[i] = xs[i], ys[i]
    k = n
    for i in range(nc):
        j = i - 1 if i > 0 else nc - 1
        k = _clip(ax_, ay_, k, cx[j], cy[j], cx[i], cy[i], d, bx_, by_)
        if k == 0:
            return ax_, ay_, 0
        ax_, bx_ = bx_, ax_
        ay_, by_ = by_, ay_
    if k < 3:
        return ax_, ay_, k
    sx, sy, m = sorted_distinct(ax_[:k], ay_[:k], np.ones(k, np.bool_), 0.0, 0.0)
    return hull_of_sorted(sx, sy, m, eps)


@kernel(F1R, F1R, i8, f8, f8, f8)
def contains(xs, ys, n, px, py, eps):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.geometry.convex.contains` (boundary within ``eps`` included)."""
    if n < 3:
        return False
    ax, ay = xs[n - 1], ys[n - 1]
    for i in range(n):
        bx, by = xs[i], ys[i]
        ex, ey = bx - ax, by - ay
        if ex * (py - ay) - ey * (px - ax) < -eps * math.hypot(ex, ey):
            return False
        ax, ay = bx, by
    return True


@kernel(F1R, F1R, i8, f8, f8, f8)
def nearest_point(xs, ys, n, px, py, eps):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.geometry.convex.nearest_point`: (x, y) of the polygon nearest (px, py)."""
    if n == 0 or contains(xs, ys, n, px, py, eps):
        return px, py
    best = math.inf
    qx_best, qy_best = xs[0], ys[0]
    ax, ay = xs[n - 1], ys[n - 1]
    for i in range(n):
        bx, by = xs[i], ys[i]
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        t = ((px - ax) * ex + (py - ay) * ey) / length2 if length2 > 0.0 else 0.0
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        qx, qy = ax + t * ex, ay + t * ey
        dist2 = (px - qx) ** 2 + (py - qy) ** 2
        if dist2 < best:
            best, qx_best, qy_best = dist2, qx, qy
        ax, ay = bx, by
    return qx_best, qy_best


@kernel(F1R, F1R, i8, f8, f8, f8, f8)
def nearest_inside(xs, ys, n, px, py, margin, eps):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.geometry.convex.nearest_inside`: (found, x, y) of the polygon
    shrunk by ``margin`` [m] nearest (px, py); found is False when nothing
    with an area is left."""
    if n < 3 or area(xs, ys, n) <= 0.0:
        return False, px, py
    if margin <= 0.0:
        qx, qy = nearest_point(xs, ys, n, px, py, eps)
        return True, qx, qy
    sx, sy, m = clip_by(xs, ys, n, xs, ys, n, margin, eps)
    if m < 3 or area(sx, sy, m) <= 0.0:
        return False, px, py
    qx, qy = nearest_point(sx, sy, m, px, py, eps)
    return True, qx, qy


@kernel(F1R, F1R, i8)
def _ring(xs, ys, n):  # type: ignore[no-untyped-def]
    """The first ``n`` vertices as a new (n, 2) array."""
    out = np.empty((n, 2))
    for i in range(n):
        out[i, 0], out[i, 1] = xs[i], ys[i]
    return out


@kernel(F2R, B1R, F2R, B1R)
def mean_shift(now, grounded_now, nxt, grounded_next):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.control.body.ground_shift`: the mean (x, y) move [m] of
    the feet down at both times, (0, 0) when none is (the shift
    :func:`predictive_target` applies to the next polygon)."""
    sx = sy = 0.0
    both = 0
    for i in range(now.shape[0]):
        if grounded_now[i] and grounded_next[i]:
            sx += nxt[i, 0] - now[i, 0]
            sy += nxt[i, 1] - now[i, 1]
            both += 1
    if both > 0:
        return sx / both, sy / both
    return 0.0, 0.0


@kernel(F2R, B1R, F2R, B1R, b1, f8, f8, f8)
def predictive_target(now, grounded_now, nxt, grounded_next, preferred, px, py, margin):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.control.body.predictive_target` on (N, >= 2) feet: (point (2,),
    polygon now (H, 2), next polygon shifted into the current frame (H, 2),
    their intersection (H, 2), empty below 3 vertices)."""
    sx, sy = mean_shift(now, grounded_now, nxt, grounded_next)
    ax, ay, na = sorted_distinct(now[:, 0], now[:, 1], grounded_now, 0.0, 0.0)
    ax, ay, na = hull_of_sorted(ax, ay, na, EPS_M)
    bx, by, nb = sorted_distinct(nxt[:, 0], nxt[:, 1], grounded_next, sx, sy)
    bx, by, nb = hull_of_sorted(bx, by, nb, EPS_M)
    rx, ry, nr = ax, ay, 0
    if na >= 3 and nb >= 3 and area(ax, ay, na) > 0.0 and area(bx, by, nb) > 0.0:
        rx, ry, nr = clip_by(ax, ay, na, bx, by, nb, 0.0, EPS_M)
    point = np.zeros(2)
    if nr >= 3 and area(rx, ry, nr) > _MIN_REGION_AREA_M2:
        point[0], point[1] = centroid(rx, ry, nr)
        if preferred:
            found, qx, qy = nearest_inside(rx, ry, nr, px, py, margin, EPS_M)
            if found:
                point[0], point[1] = qx, qy
    elif nb >= 3 and area(bx, by, nb) > 0.0:
        point[0], point[1] = centroid(bx, by, nb)
    elif na >= 3 and area(ax, ay, na) > 0.0:
        point[0], point[1] = centroid(ax, ay, na)
    region = _ring(rx, ry, nr if nr >= 3 else 0)
    return point, _ring(ax, ay, na), _ring(bx, by, nb), region


@kernel(F2R, F2R, B1R, f8, f8, f8, f8, f8)
def lookahead_point(region, after, mask, sx, sy, px, py, margin):  # type: ignore[no-untyped-def]
    """:func:`gaitstudio.control.body.lookahead_target`: (found, x, y), the point
    of ``region`` (H, 2, ccw) cut by the hull of the feet ``after`` (N, >= 2)
    where ``mask``, shifted by -(sx, sy), shrunk by ``margin`` [m], nearest
    (px, py); found is False when that leaves nothing with an area."""
    h = region.shape[0]
    if h < 3:
        return False, px, py
    rx, ry = region[:, 0].copy(), region[:, 1].copy()
    if area(rx, ry, h) <= _MIN_REGION_AREA_M2:
        return False, px, py
    bx, by, nb = sorted_distinct(after[:, 0], after[:, 1], mask, sx, sy)
    bx, by, nb = hull_of_sorted(bx, by, nb, EPS_M)
    if nb < 3 or area(bx, by, nb) <= 0.0:
        return False, px, py
    cx, cy, nc = clip_by(rx, ry, h, bx, by, nb, 0.0, EPS_M)
    if nc < 3 or area(cx, cy, nc) <= _MIN_REGION_AREA_M2:
        return False, px, py
    return nearest_inside(cx, cy, nc, px, py, margin, EPS_M)


__all__ = [
    "EPS_M", "area", "centroid", "clip_by", "contains", "half_hull", "hull_of_sorted",
    "lookahead_point", "mean_shift", "nearest_inside", "nearest_point", "predictive_target",
    "sorted_distinct",
]  # fmt: skip
