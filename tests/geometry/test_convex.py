"""Pure-Python convex geometry against shapely (the reference)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.ops
from hypothesis import example, given, settings
from hypothesis import strategies as st

from gaitstudio.geometry import convex

coord = st.floats(-1.0, 1.0, allow_nan=False).map(lambda v: round(v, 4))
points = st.lists(st.tuples(coord, coord), min_size=3, max_size=8)


def _poly(pts: list[tuple[float, float]]) -> shapely.Polygon:
    return shapely.Polygon(pts) if len(pts) >= 3 else shapely.Polygon()


def test_square_area_centroid_and_orientation() -> None:
    sq = convex.convex_hull([(0, 0), (2, 0), (2, 1), (0, 1), (1, 0.5)])
    assert len(sq) == 4  # the interior point is dropped
    assert convex.area(sq) == pytest.approx(2.0)  # counter-clockwise: positive
    assert convex.area(sq[::-1]) == pytest.approx(-2.0)
    assert convex.centroid(sq) == pytest.approx((1.0, 0.5))


def test_inset_of_a_square_and_what_vanishes() -> None:
    sq = convex.convex_hull([(0, 0), (2, 0), (2, 2), (0, 2)])
    inner = convex.inset(sq, 0.5)
    assert convex.area(inner) == pytest.approx(1.0)
    assert convex.inset(sq, 1.0 + 1e-6) == []
    assert convex.inset([(0, 0), (1, 0)], 0.1) == []  # no area


def test_nearest_point_outside_inside_and_at_a_corner() -> None:
    sq = convex.convex_hull([(0, 0), (1, 0), (1, 1), (0, 1)])
    assert convex.nearest_point(sq, (0.5, 0.5)) == (0.5, 0.5)
    assert convex.nearest_point(sq, (0.5, -2.0)) == pytest.approx((0.5, 0.0))
    assert convex.nearest_point(sq, (3.0, 3.0)) == pytest.approx((1.0, 1.0))


def test_disjoint_and_degenerate_intersections_are_empty() -> None:
    a = convex.convex_hull([(0, 0), (1, 0), (0, 1)])
    b = convex.convex_hull([(2, 2), (3, 2), (2, 3)])
    assert convex.intersection(a, b) == []
    assert convex.intersection(a, [(0, 0), (1, 1)]) == []


@settings(max_examples=200, deadline=None)
@given(points)
def test_hull_matches_shapely(pts: list[tuple[float, float]]) -> None:
    hull = convex.convex_hull(pts)
    ref = shapely.MultiPoint(pts).convex_hull
    assert convex.area(hull) == pytest.approx(ref.area, abs=1e-9)
    assert convex.area(hull) >= 0.0  # counter-clockwise
    if ref.area > 1e-9:
        c = convex.centroid(hull)
        assert c == pytest.approx(tuple(ref.centroid.coords[0]), abs=1e-7)


@settings(max_examples=200, deadline=None)
@given(points, points)
def test_intersection_matches_shapely(p: list, q: list) -> None:
    a, b = convex.convex_hull(p), convex.convex_hull(q)
    ours = convex.intersection(a, b)
    ref = _poly(a).intersection(_poly(b)) if len(a) >= 3 and len(b) >= 3 else shapely.Point()
    ref_area = ref.area if ref.geom_type == "Polygon" else 0.0
    assert convex.area(ours) == pytest.approx(ref_area, abs=1e-8)
    if len(ours) >= 3:
        assert convex.area(convex.convex_hull(ours)) == pytest.approx(convex.area(ours))


@settings(max_examples=200, deadline=None)
@given(points, st.one_of(st.just(0.0), st.floats(1e-6, 0.5)))  # GEOS drops tiny buffers
@example(p=[(0.0, 0.0), (0.0, -1.0), (1.0, -1.0), (0.002, 0.0)], d=0.25)  # GEOS 0.7 mm off
@example(p=[(0.0, 0.0), (-0.8594, 0.5), (-0.8262, 0.75)], d=0.0)  # the reference gave 0 once
def test_inset_matches_a_negative_buffer(p: list, d: float) -> None:
    hull = convex.convex_hull(p)
    ours = convex.inset(hull, d)
    if len(hull) < 3:
        assert ours == []
        return
    exact = _eroded(hull, d)  # shapely intersecting the offset half-planes: exact
    assert convex.area(ours) == pytest.approx(exact, abs=1e-8)
    # GEOS's negative buffer approximates: a 2 mm edge and a 25 cm inset put
    # its boundary 0.7 mm off (hypothesis found it), so it is a loose check
    ref = _poly(hull).buffer(-d) if d > 0 else _poly(hull)
    assert convex.area(ours) == pytest.approx(ref.area if not ref.is_empty else 0.0, abs=1e-3)


def _eroded(hull: list, d: float) -> float:
    """Area of the convex ccw ``hull`` shrunk by ``d``: the hull intersected
    with each edge's half-plane moved ``d`` inward (for a convex polygon,
    exactly its erosion by a disc of radius ``d``)."""
    region = _poly(hull)
    if d == 0.0:
        # (intersecting with half-planes whose edges lie on the hull's own
        # edges can come out empty in GEOS: a 0.116 m^2 triangle gave 0)
        return float(region.area)
    big = 100.0
    for (ax, ay), (bx, by) in zip(hull, hull[1:] + hull[:1], strict=True):
        length = math.hypot(bx - ax, by - ay)
        if length == 0.0:
            continue
        ux, uy = (bx - ax) / length, (by - ay) / length
        nx, ny = -uy, ux  # inward for a ccw polygon
        ox, oy = ax + d * nx, ay + d * ny
        half = shapely.Polygon(
            [
                (ox - big * ux, oy - big * uy),
                (ox + big * ux, oy + big * uy),
                (ox + big * ux + big * nx, oy + big * uy + big * ny),
                (ox - big * ux + big * nx, oy - big * uy + big * ny),
            ]
        )
        region = region.intersection(half)
        if region.is_empty:
            return 0.0
    return float(region.area)


@settings(max_examples=200, deadline=None)
@given(points, st.tuples(st.floats(-2, 2), st.floats(-2, 2)))
def test_nearest_point_matches_shapely(p: list, x: tuple[float, float]) -> None:
    hull = convex.convex_hull(p)
    if len(hull) < 3 or convex.area(hull) < 1e-9:
        return
    ours = convex.nearest_point(hull, x)
    ref_poly = _poly(hull)
    if ref_poly.covers(shapely.Point(x)):
        assert math.dist(ours, x) < 1e-7
    else:
        _, ref = shapely.ops.nearest_points(shapely.Point(x), ref_poly)
        assert math.dist(ours, x) == pytest.approx(ref.distance(shapely.Point(x)), abs=1e-9)
        assert np.allclose(ours, ref.coords[0], atol=1e-6)


def test_points_and_nearest_inside() -> None:
    assert convex.points(np.array([[1, 2], [3, 4]])) == [(1.0, 2.0), (3.0, 4.0)]
    sq = convex.convex_hull([(0, 0), (2, 0), (2, 2), (0, 2)])
    assert convex.nearest_inside(sq, (5.0, 1.0), 0.5) == pytest.approx((1.5, 1.0))
    assert convex.nearest_inside(sq, (1.0, 1.0), 0.5) == (1.0, 1.0)
    assert convex.nearest_inside(sq, (5.0, 1.0), 0.0) == pytest.approx((2.0, 1.0))
    assert convex.nearest_inside(sq, (5.0, 1.0), 1.5) is None  # nothing left
