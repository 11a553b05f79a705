"""Tests of gaitstudio.geometry.stability: hulls and signed margins."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from gaitstudio.errors import GaitstudioError
from gaitstudio.geometry.stability import (
    StabilityInputError,
    batch_margins,
    grounded_margin,
    stability_margin,
    support_polygon,
)

TRIANGLE = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
FAST = settings(
    max_examples=int(os.environ.get("GAITSTUDIO_HYPOTHESIS_EXAMPLES", "60")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


# ---------------------------------------------------------------- support polygon


def test_hull_is_ccw_without_interior_collinear_or_repeated_points() -> None:
    pts = np.array(
        [[0, 0], [2, 0], [2, 2], [0, 2], [1, 1], [1, 0], [2, 2], [0, 0], [0, 1.0]], dtype=float
    )
    hull = support_polygon(pts)
    assert hull.shape == (4, 2)
    assert _signed_area(hull) == pytest.approx(4.0)  # positive: counter-clockwise
    assert {tuple(p) for p in hull.tolist()} == {(0, 0), (2, 0), (2, 2), (0, 2)}


def test_hull_degenerate_cases() -> None:
    assert support_polygon(np.zeros((0, 2))).shape == (0, 2)
    np.testing.assert_array_equal(support_polygon([[1.0, 2.0], [1.0, 2.0]]), [[1.0, 2.0]])
    line = support_polygon([[0, 0], [2, 2], [1, 1], [3, 3.0]])
    np.testing.assert_array_equal(line, [[0, 0], [3, 3]])


def test_hull_rejects_bad_input() -> None:
    with pytest.raises(StabilityInputError):
        support_polygon(np.zeros((3, 3)))
    with pytest.raises(GaitstudioError):
        support_polygon([[0, 0], [1, np.nan], [0, 1]])


# ---------------------------------------------------------------- margins


def test_triangle_margin_inside_is_exact_distance() -> None:
    # (0.2, 0.3): distances 0.3 to y=0, 0.2 to x=0, (1-0.5)/sqrt 2 to x+y=1
    assert stability_margin(TRIANGLE, [0.2, 0.3]) == pytest.approx(0.2, abs=1e-15)
    # incentre of the right unit triangle: r = (a + b - c) / 2
    r = (2 - math.sqrt(2)) / 2
    assert stability_margin(TRIANGLE, [r, r]) == pytest.approx(r, abs=1e-15)
    assert stability_margin(TRIANGLE, [0.45, 0.45]) == pytest.approx(0.1 / math.sqrt(2))


def test_triangle_margin_outside_is_negative_exact_distance() -> None:
    assert stability_margin(TRIANGLE, [0.5, -0.25]) == pytest.approx(-0.25)
    # beyond a vertex the nearest boundary point is the vertex itself
    assert stability_margin(TRIANGLE, [-3.0, -4.0]) == pytest.approx(-5.0)
    assert stability_margin(TRIANGLE, [1.0, 1.0]) == pytest.approx(-1 / math.sqrt(2))


def test_margin_on_edge_and_vertex_is_zero() -> None:
    assert stability_margin(TRIANGLE, [0.5, 0.0]) == 0.0
    assert stability_margin(TRIANGLE, [0.5, 0.5]) == pytest.approx(0.0, abs=1e-15)
    assert stability_margin(TRIANGLE, [1.0, 0.0]) == 0.0


def test_margin_unstable_cases_are_minus_inf() -> None:
    assert stability_margin(np.zeros((0, 2)), [0, 0]) == -math.inf
    assert stability_margin([[0, 0], [1, 0]], [0.5, 0]) == -math.inf
    assert stability_margin([[0, 0], [1, 1], [2, 2]], [1, 1]) == -math.inf
    assert stability_margin([[0, 0], [0, 0], [0, 0]], [0, 0]) == -math.inf
    assert stability_margin([[0, 0], [1, 0], [1, 0], [0, 0]], [0.5, 0]) == -math.inf


def test_duplicates_do_not_change_margin() -> None:
    dup = np.vstack([TRIANGLE, TRIANGLE, [[0.0, 0.0]]])
    assert stability_margin(dup, [0.2, 0.3]) == stability_margin(TRIANGLE, [0.2, 0.3])
    assert stability_margin(dup, [2.0, 0.0]) == pytest.approx(-1.0)


def test_margin_translation_and_ccw_independent() -> None:
    shift = np.array([10.0, -3.0])
    a = stability_margin(TRIANGLE[::-1] + shift, np.array([0.2, 0.3]) + shift)
    assert a == pytest.approx(0.2, abs=1e-12)


def test_margin_rejects_bad_com() -> None:
    with pytest.raises(StabilityInputError):
        stability_margin(TRIANGLE, [0.0, 0.0, 0.0])
    with pytest.raises(StabilityInputError):
        stability_margin(TRIANGLE, [np.inf, 0.0])


# a 0.1 mm grid: exact ties (duplicates, collinear feet) are frequent, while
# subnormal coordinates, on which GEOS's own hull is wrong, are avoided
_coord = st.integers(-10_000, 10_000).map(lambda v: v / 10_000)


@FAST
@given(
    pts=arrays(np.float64, st.tuples(st.integers(3, 8), st.just(2)), elements=_coord),
    com=arrays(np.float64, (2,), elements=st.floats(-1.5, 1.5, allow_subnormal=False)),
)
def test_margin_matches_shapely(pts: np.ndarray, com: np.ndarray) -> None:
    hull_geom = shapely.MultiPoint(pts).convex_hull
    margin = stability_margin(pts, com)
    if not isinstance(hull_geom, shapely.Polygon) or hull_geom.area < 1e-6:
        assume(False)
    point = shapely.Point(com)
    boundary_dist = hull_geom.exterior.distance(point)
    assume(boundary_dist > 1e-9)
    assert (margin > 0) == hull_geom.contains(point)
    assert abs(margin) == pytest.approx(boundary_dist, abs=1e-9)
    ours = shapely.Polygon(support_polygon(pts))
    assert ours.symmetric_difference(hull_geom).area < 1e-12


# ---------------------------------------------------------------- batch


def _random_batch(rng: np.random.Generator, b: int, n: int) -> tuple[np.ndarray, ...]:
    feet = rng.uniform(-1, 1, (b, n, 2))
    if n >= 2:
        feet[: b // 4, 1] = feet[: b // 4, 0]  # duplicate feet
    grounded = rng.random((b, n)) < 0.7
    com = feet.mean(axis=1) + rng.normal(0.0, 0.2, (b, 2))
    return feet, grounded, com


@pytest.mark.parametrize("n", [1, 3, 6, 8])
def test_batch_matches_single_row_by_row(n: int) -> None:
    rng = np.random.default_rng(n)
    feet, grounded, com = _random_batch(rng, 200, n)
    got = batch_margins(feet, grounded, com)
    want = np.array(
        [stability_margin(f[g], c) for f, g, c in zip(feet, grounded, com, strict=True)]
    )
    assert got.shape == (200,)
    assert np.array_equal(np.isneginf(got), np.isneginf(want))
    finite = np.isfinite(want)
    assert np.array_equal(np.sign(got[finite]), np.sign(want[finite]))
    inside = finite & (want > 0)
    assert inside.sum() > 10 or n < 3
    np.testing.assert_allclose(got[inside], want[inside], atol=1e-12)


def test_batch_collinear_and_few_points_are_minus_inf() -> None:
    feet = np.array(
        [
            [[0, 0], [1, 1], [2, 2], [5, 0]],  # collinear once the last is lifted
            [[0, 0], [1, 0], [0, 1], [0, 1]],  # duplicate, still a triangle
            [[0, 0], [1, 0], [0, 1], [1, 1]],  # only two grounded
        ],
        dtype=float,
    )
    grounded = np.array([[1, 1, 1, 0], [1, 1, 1, 1], [1, 0, 0, 1]], dtype=bool)
    com = np.array([[1, 1], [0.2, 0.3], [0.5, 0.5]], dtype=float)
    got = batch_margins(feet, grounded, com)
    assert got[0] == -math.inf
    assert got[1] == pytest.approx(0.2)
    assert got[2] == -math.inf


def test_batch_outside_sign_and_edge_zero() -> None:
    feet = np.repeat(TRIANGLE[None], 3, axis=0)
    grounded = np.ones((3, 3), dtype=bool)
    com = np.array([[0.5, -0.1], [0.5, 0.0], [-2.0, -2.0]])
    got = batch_margins(feet, grounded, com)
    assert got[0] < 0 and got[2] < 0
    assert got[1] == 0.0


def test_batch_rejects_bad_shapes() -> None:
    with pytest.raises(StabilityInputError):
        batch_margins(np.zeros((2, 3, 2)), np.ones((2, 4), bool), np.zeros((2, 2)))
    with pytest.raises(StabilityInputError):
        batch_margins(np.zeros((2, 3, 2)), np.ones((2, 3), bool), np.zeros((3, 2)))


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.booleans()), min_size=1, max_size=8),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
)
def test_grounded_margin_equals_the_validated_margin(rows: list, com: tuple) -> None:
    feet = np.array([[x, y, -0.2] for x, y, _ in rows])
    grounded = np.array([g for _, _, g in rows])
    expected = stability_margin(feet[grounded, :2], np.array(com))
    # the same hull and distances, compiled: numba's hypot (libm) and CPython's
    # math.hypot differ in the last bit for ~0.6 % of inputs, nothing more
    assert grounded_margin(feet, grounded, np.array(com)) == pytest.approx(
        expected, rel=1e-12, abs=1e-15
    )
