"""The compiled convex geometry against gaitstudio.geometry.convex (itself checked
against shapely in test_convex.py), and the body target built on it against
the same target composed from gaitstudio.geometry.convex."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.body import (
    _lookahead_target_reference,
    _predictive_target_reference,
    ground_shift,
    lookahead_target,
    predictive_target,
)
from gaitstudio.errors import ControllerError
from gaitstudio.geometry import convex, convex_kernels

# a coarse grid gives duplicates and collinear feet; a fine one general positions
coarse = st.sampled_from([-0.5, -0.25, 0.0, 0.25, 0.5])
fine = st.floats(-1.0, 1.0, allow_nan=False).map(lambda v: round(v, 4))
coord = st.one_of(coarse, fine)


def _xy(poly: list[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray, int]:
    a = np.array(poly, float).reshape(-1, 2) if poly else np.zeros((0, 2))
    return a[:, 0].copy(), a[:, 1].copy(), len(poly)


def _list(xs: np.ndarray, ys: np.ndarray, n: int) -> list[tuple[float, float]]:
    return list(zip(xs[:n].tolist(), ys[:n].tolist(), strict=True))


def _hull(pts: list[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray, int]:
    xs, ys, n = _xy(pts)
    sx, sy, m = convex_kernels.sorted_distinct(xs, ys, np.ones(n, bool), 0.0, 0.0)
    return convex_kernels.hull_of_sorted(sx, sy, m, convex.EPS_M)


polygon_points = st.lists(st.tuples(coord, coord), min_size=0, max_size=8)


@settings(max_examples=300, deadline=None)
@given(polygon_points)
def test_hull_area_centroid_match_convex(pts: list[tuple[float, float]]) -> None:
    ref = convex.convex_hull(pts)
    hx, hy, h = _hull(pts)
    assert _list(hx, hy, h) == ref
    assert convex_kernels.area(hx, hy, h) == convex.area(ref)
    assert convex_kernels.centroid(hx, hy, h) == pytest.approx(convex.centroid(ref), abs=1e-15)


@settings(max_examples=300, deadline=None)
@given(polygon_points, polygon_points)
def test_intersection_matches_convex(p: list, q: list) -> None:
    a, b = convex.convex_hull(p), convex.convex_hull(q)
    ref = convex.intersection(a, b)
    ax, ay, na = _xy(a)
    bx, by, nb = _xy(b)
    if na < 3 or nb < 3 or convex.area(a) <= 0 or convex.area(b) <= 0:
        assert ref == []
        return
    rx, ry, nr = convex_kernels.clip_by(ax, ay, na, bx, by, nb, 0.0, convex.EPS_M)
    np.testing.assert_allclose(_xy(_list(rx, ry, nr))[:2], _xy(ref)[:2], atol=1e-15)


@settings(max_examples=300, deadline=None)
@given(polygon_points, st.tuples(coord, coord), st.sampled_from([0.0, 0.01, 0.1, 0.3]))
def test_nearest_inside_matches_convex(p: list, point: tuple, margin: float) -> None:
    poly = convex.convex_hull(p)
    xs, ys, n = _xy(poly)
    ref = convex.nearest_inside(poly, point, margin)
    found, qx, qy = convex_kernels.nearest_inside(xs, ys, n, *point, margin, convex.EPS_M)
    assert found == (ref is not None)
    if ref is not None:
        assert (qx, qy) == pytest.approx(ref, abs=1e-15)
        assert convex.contains(convex.inset(poly, margin) if margin else poly, (qx, qy))


@st.composite
def _stances(draw: st.DrawFn) -> tuple:
    n = draw(st.integers(1, 7))
    feet = st.lists(st.tuples(coord, coord), min_size=n, max_size=n)
    flags = st.lists(st.booleans(), min_size=n, max_size=n)
    preferred = draw(st.one_of(st.none(), st.tuples(coord, coord)))
    margin = draw(st.sampled_from([0.0, 0.02, 0.2]))
    return (
        np.array(draw(feet), float),
        np.array(draw(flags), bool),
        np.array(draw(feet), float),
        np.array(draw(flags), bool),
        preferred,
        margin,
    )


@settings(max_examples=400, deadline=None)
@given(_stances())
def test_predictive_target_matches_the_convex_composition(stance: tuple) -> None:
    now, g_now, nxt, g_next, preferred, margin = stance
    pref = None if preferred is None else np.array(preferred)
    ref = _predictive_target_reference(now, g_now, nxt, g_next, pref, margin)
    target = predictive_target(now, g_now, nxt, g_next, preferred_xy=pref, margin_m=margin)
    np.testing.assert_allclose(target.point, ref.point, atol=1e-14)
    np.testing.assert_allclose(target.polygon_now, ref.polygon_now, atol=0)
    np.testing.assert_allclose(target.polygon_next, ref.polygon_next, atol=1e-15)
    np.testing.assert_allclose(target.region, ref.region, atol=1e-14)


_small = st.floats(-0.5, 0.5, allow_nan=False)


@settings(max_examples=400, deadline=None)
@given(_stances(), st.tuples(_small, _small), st.tuples(coord, coord), st.booleans())
def test_lookahead_target_matches_the_convex_composition(
    stance: tuple, shift: tuple, preferred: tuple, own: bool
) -> None:
    """The region of a random stance cut by a third support (the feet down
    now, shifted: they overlap the region often; or the next feet with the
    flags reversed), nearest a random point: the compiled kernel against the
    composition of gaitstudio.geometry.convex, and the point inside the cut
    shrunk."""
    now, g_now, nxt, g_next, _, margin = stance
    region = predictive_target(now, g_now, nxt, g_next).region
    after, g_after = (now, g_now) if own else (nxt, g_now[::-1].copy())
    args = (region, after, g_after, np.array(shift), np.array(preferred), margin)
    ref = _lookahead_target_reference(*args)
    got = lookahead_target(*args)
    assert (got is None) == (ref is None)
    if got is not None and ref is not None:
        np.testing.assert_allclose(got, ref, atol=1e-14)
        ring = [(float(x), float(y)) for x, y in region]
        hull = convex.convex_hull(convex.points(after[g_after] - np.array(shift)))
        cut = convex.intersection(ring, hull)
        inside = convex.inset(cut, margin) if margin else cut
        assert convex.contains(inside, (float(got[0]), float(got[1])))


@settings(max_examples=200, deadline=None)
@given(_stances())
def test_mean_shift_is_the_ground_shift(stance: tuple) -> None:
    """The planner's compiled shift equals ``body.ground_shift`` (numpy)."""
    now, g_now, nxt, g_next, _, _ = stance
    shift = convex_kernels.mean_shift(now, g_now, nxt, g_next)
    np.testing.assert_allclose(shift, ground_shift(now, g_now, nxt, g_next), rtol=0, atol=1e-15)


def test_lookahead_target_cuts_by_the_shifted_support() -> None:
    """The unit square cut by the left half (x in [0, 0.5]) of the next
    support, which the ground shift (0.1, 0) moves to x in [-0.1, 0.4]:
    shrunk by 0.1, the cut is x in [0.1, 0.3]; nearest (0.9, 0.5) is
    (0.3, 0.5). (Shifted the wrong way it would be (0.5, 0.5); unshifted
    (0.4, 0.5).) A support that only shares the square's edge leaves no
    room: None."""
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    half = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 1.0], [0.0, 1.0], [9.0, 9.0]])
    down = np.array([True, True, True, True, False])
    point = lookahead_target(square, half, down, np.array([0.1, 0.0]), np.array([0.9, 0.5]), 0.1)
    assert point is not None
    np.testing.assert_allclose(point, [0.3, 0.5], atol=1e-12)
    beside = half[:4] + [1.0, 0.0]
    assert lookahead_target(square, beside, down[:4], np.zeros(2), np.zeros(2), 0.0) is None
    with pytest.raises(ControllerError, match="lookahead_target"):
        lookahead_target(square, half, down[:3], np.zeros(2), np.zeros(2), 0.0)


def test_predictive_target_names_mismatched_shapes() -> None:
    feet = np.zeros((4, 2))
    with pytest.raises(ControllerError, match="do not match"):
        predictive_target(feet, np.ones(3, bool), feet, np.ones(4, bool))
    with pytest.raises(ControllerError, match="do not match"):
        predictive_target(feet, np.ones(4, bool), np.zeros((5, 2)), np.ones(4, bool))


def test_the_kernels_are_compiled() -> None:
    # numba dispatchers carry their Python as py_func; NUMBA_DISABLE_JIT would not
    assert hasattr(convex_kernels.predictive_target, "py_func")


def test_a_sliver_of_overlap_counts_as_none() -> None:
    # squares overlapping in a 5e-9 m strip (area 5e-9 < 1e-8 m^2); no foot
    # is down at both times, so there is no ground shift: the next centroid
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    feet = np.vstack([square, square + [1.0 - 5e-9, 0.0]])
    g_now = np.arange(8) < 4
    target = predictive_target(feet, g_now, feet, ~g_now)
    assert len(target.region) >= 3  # the strip is there ...
    np.testing.assert_allclose(target.point, [1.5 - 5e-9, 0.5], atol=1e-12)  # ... but ignored
