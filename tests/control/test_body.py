"""Body translation: polygon intersection target and the PD controller."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.body import BodyParams, ground_shift, pd_step, predictive_target
from gaitstudio.errors import ControllerError

SQUARE = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])


def test_target_is_centroid_of_intersection() -> None:
    feet_now = SQUARE.copy()
    feet_next = SQUARE + [1.0, 0.0]  # the next polygon is shifted +x by 1 m
    g = np.ones(4, bool)
    t = predictive_target(feet_now, g, feet_next, g)
    # every foot is grounded at both times and moved +1 in the grasp frame,
    # so in the ground-fixed frame the next polygon coincides with the current one
    np.testing.assert_allclose(t.point, [0.0, 0.0], atol=1e-12)
    # feet 0 and 1 stay grounded and still (no shift); 2 and 3 lift; foot 4
    # lands at (2, 0): next polygon = triangle (1,1), (-1,1), (2,0)
    now5 = np.vstack([SQUARE, [[2.0, 0.0]]])
    g_now = np.array([True, True, True, True, False])
    g_next = np.array([True, True, False, False, True])
    t2 = predictive_target(now5, g_now, now5, g_next)
    # intersection with the square: (-1,1), (1,1), (1,1/3)
    np.testing.assert_allclose(t2.point, [1.0 / 3.0, 7.0 / 9.0], atol=1e-9)
    assert shapely.Polygon(t2.region).area == pytest.approx(2.0 / 3.0)


def test_disjoint_polygons_aim_at_next_centroid() -> None:
    now = SQUARE.copy()
    nxt = SQUARE + [5.0, 0.0]
    t = predictive_target(now, np.ones(4, bool), nxt, np.ones(4, bool))
    # all four feet grounded at both times: shift (5, 0) -> coincide again
    np.testing.assert_allclose(t.point, [0.0, 0.0], atol=1e-12)
    # two polygons with area that do not overlap: feet 0-3 carry the robot
    # now, feet 4-7 at the next keyframe (none at both: no ground shift)
    eight_now = np.vstack([SQUARE, SQUARE + [5.0, 0.0]])
    first = np.array([True] * 4 + [False] * 4)
    apart = predictive_target(eight_now, first, eight_now, ~first)
    np.testing.assert_allclose(apart.point, [5.0, 0.0], atol=1e-12)
    assert len(apart.region) == 0
    g_next = np.ones(4, bool)
    g_now = np.array([True, True, False, False])
    feet_now = np.vstack([now[:2], [[0, 0], [0, 0]]])
    t = predictive_target(feet_now, g_now, nxt, g_next)
    # current "polygon" is 2 feet (no area): the next polygon's centroid
    shift = ground_shift(feet_now, g_now, nxt, g_next)
    np.testing.assert_allclose(t.point, np.mean(nxt - shift, axis=0), atol=1e-12)


def test_ground_shift_sign() -> None:
    now = np.array([[0.0, 0.0], [1.0, 0.0]])
    nxt = now + [-0.1, 0.0]  # stance feet move backward in the grasp frame
    s = ground_shift(now, np.ones(2, bool), nxt, np.ones(2, bool))
    np.testing.assert_allclose(s, [-0.1, 0.0])


def test_pd_converges_without_overshoot_and_respects_bounds() -> None:
    p = BodyParams()
    off, vel = np.zeros(2), np.zeros(2)
    target = np.array([0.2, -0.1])
    xs = []
    for _ in range(3000):
        off, vel = pd_step(off, vel, target, 0.001, p)
        xs.append(off.copy())
        assert np.hypot(*vel) <= p.max_speed_mps + 1e-12
    np.testing.assert_allclose(off, target, atol=1e-4)
    xs_a = np.array(xs)
    assert xs_a[:, 0].max() <= 0.2 + 2e-3  # critically damped: no real overshoot
    far = np.array([5.0, 0.0])
    for _ in range(5000):
        off, vel = pd_step(off, vel, far, 0.001, p)
    assert np.hypot(*off) <= p.max_offset_m + 1e-12


def _clip(v: np.ndarray, bound: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v * (bound / n) if n > bound else v


_vec = st.tuples(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6))


@settings(max_examples=100, deadline=None)
@given(_vec, _vec, _vec, st.sampled_from([0.001, 0.005]))
def test_pd_step_is_semi_implicit_euler_with_norm_bounds(
    offset: tuple, velocity: tuple, target: tuple, dt: float
) -> None:
    """The compiled PD step against the same formula in numpy: a = kp (clip(t)
    - x) - kd v; v' = clip(v + a dt, vmax); x' = clip(x + v' dt, xmax)."""
    p = BodyParams()
    x, v, t = np.array(offset), np.array(velocity), np.array(target)
    a = p.kp * (_clip(t, p.max_offset_m) - x) - p.kd * v
    v_new = _clip(v + a * dt, p.max_speed_mps)
    x_new = _clip(x + v_new * dt, p.max_offset_m)
    off, vel = pd_step(x, v, t, dt, p)
    np.testing.assert_allclose(vel, v_new, rtol=0, atol=1e-12)
    np.testing.assert_allclose(off, x_new, rtol=0, atol=1e-12)
    assert not off.flags.writeable and not vel.flags.writeable


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=3, max_size=6),
)
def test_target_lies_in_the_next_polygon_or_region(points: list) -> None:
    pts = np.array(points, float)
    hull = shapely.MultiPoint(pts).convex_hull
    if hull.geom_type != "Polygon" or hull.area < 1e-3:
        return
    g = np.ones(len(pts), bool)
    t = predictive_target(pts, g, pts, g)
    assert hull.buffer(1e-9).contains(shapely.Point(t.point))


def test_params_validated() -> None:
    with pytest.raises(ControllerError):
        BodyParams(kp=0.0)
    with pytest.raises(ControllerError):
        BodyParams(settle_tol_m=0.1, hold_threshold_m=0.01)


def test_a_held_body_moves_at_the_hold_speed() -> None:
    """``pd_step(..., holding=True)`` bounds the speed by ``hold_speed_mps``
    (0.35 m/s), else by ``max_speed_mps`` (0.25 m/s); far from the target
    both saturate within a few ticks."""
    p = BodyParams()
    target = np.array([-0.3, 0.0])
    speeds = []
    for holding in (False, True):
        off, vel = np.zeros(2), np.zeros(2)
        for _ in range(100):
            off, vel = pd_step(off, vel, target, 0.001, p, holding=holding)
        speeds.append(float(np.hypot(*vel)))
    assert speeds[0] == pytest.approx(p.max_speed_mps)
    assert speeds[1] == pytest.approx(p.hold_speed_mps)
    assert p.hold_speed_mps > p.max_speed_mps
