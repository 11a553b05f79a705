"""Tests of gaitstudio.control.arrangement: the search order and the stable-arrangement search."""

from __future__ import annotations

import math
import os
from itertools import product

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaitstudio.control.arrangement import SearchResult, arrangement_masks, search_arrangement
from gaitstudio.geometry.stability import StabilityInputError, stability_margin

FAST = settings(
    max_examples=int(os.environ.get("GAITSTUDIO_HYPOTHESIS_EXAMPLES", "60")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def _hexagon(radius: float = 0.4) -> np.ndarray:
    """Six feet on a circle, ccw from +x [m]."""
    ang = np.arange(6) * np.pi / 3
    return np.c_[np.cos(ang), np.sin(ang)] * radius


# ---------------------------------------------------------------- arrangement order


def test_arrangement_order_n3_written_out() -> None:
    want = [
        [1, 1, 1],
        [1, 1, 0],
        [1, 0, 1],
        [0, 1, 1],
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [0, 0, 0],
    ]
    np.testing.assert_array_equal(arrangement_masks(3).astype(int), want)


@pytest.mark.parametrize("n", range(1, 9))
def test_arrangement_order_invariants(n: int) -> None:
    masks = arrangement_masks(n)
    assert masks.shape == (2**n, n) and masks.dtype == np.bool_
    assert not masks.flags.writeable
    assert arrangement_masks(n) is masks  # cached
    counts = masks.sum(axis=1)
    assert np.all(np.diff(counts) <= 0)
    values = masks.astype(int) @ (1 << np.arange(n - 1, -1, -1))
    assert len(set(values.tolist())) == 2**n
    for c in range(n + 1):
        block = values[counts == c]
        assert np.all(np.diff(block) < 0)  # descending binary value, leg 1 = MSB


def test_arrangement_order_n6_starts_like_eq9() -> None:
    head = ["".join("1" if b else "0" for b in row) for row in arrangement_masks(6)[:5]]
    assert head == ["111111", "111110", "111101", "111011", "110111"]


def test_arrangement_rejects_bad_counts() -> None:
    for bad in (0, 9, -1, 2.5, True):
        with pytest.raises(StabilityInputError):
            arrangement_masks(bad)  # type: ignore[arg-type]


# ---------------------------------------------------------------- search


def _brute_force(
    now: np.ndarray,
    nxt: np.ndarray,
    g_now: np.ndarray,
    g_next: np.ndarray,
    com: np.ndarray,
    delta: np.ndarray,
    margin: float,
    frozen: np.ndarray | None = None,
) -> int | None:
    """Order index of the first stable mask (excluding all-disabled) that
    updates no ``frozen`` leg, by loops; after the all-enabled one, a mask
    whose legs all move nothing (foot, contact and COM unchanged) is "no leg
    moves" and is skipped too."""
    masks = arrangement_masks(now.shape[0])
    still = np.all(nxt == now, axis=1) & (g_next == g_now) & np.all(delta == 0.0, axis=1)
    for k, m in enumerate(masks[:-1]):
        if frozen is not None and (m & frozen).any():
            continue
        if k > 0 and not (m & ~still).any():
            continue
        feet = np.where(m[:, None], nxt, now)
        grounded = np.where(m, g_next, g_now)
        c = com + (m[:, None] * delta).sum(axis=0)
        if stability_margin(feet[grounded], c) >= margin:
            return k
    return None


def test_search_all_stable_is_checked_one() -> None:
    feet = _hexagon()
    g = np.ones(6, dtype=bool)
    res = search_arrangement(
        feet,
        feet + np.array([0.01, 0.0]),
        g,
        g,
        np.zeros(2),
        np.full((6, 2), 1e-3),
        np.zeros(6, bool),
    )
    assert isinstance(res, SearchResult)
    assert res.mask.all() and res.checked == 1 and not res.fallback
    # exact margin of the predicted state: hexagon apothem minus the COM shift
    hexagon_next = feet + np.array([0.01, 0.0])
    assert res.margin_m == pytest.approx(stability_margin(hexagon_next, [6e-3, 6e-3]))


def test_search_disables_the_leg_that_would_lift() -> None:
    # Square of four feet; the COM sits near the left edge. Leg 3 (index 2)
    # at the front right would lift; the rest of the support is then the
    # triangle 0-1-3 which does not contain the COM.
    now = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    nxt = now + np.array([0.01, 0.0])
    g_now = np.ones(4, dtype=bool)
    g_next = np.array([True, True, False, True])
    com = np.array([0.5, 0.5])
    delta = np.zeros((4, 2))
    res = search_arrangement(now, nxt, g_now, g_next, com, delta, np.zeros(4, bool))
    np.testing.assert_array_equal(res.mask, [True, True, False, True])
    assert res.checked == 3  # 1111, 1110, 1101
    assert not res.fallback
    kept = np.array([nxt[0], nxt[1], now[2], nxt[3]])
    assert res.margin_m == pytest.approx(stability_margin(kept, com))
    assert res.margin_m == pytest.approx(0.5)  # the top edge y = 1 is the closest
    # the same with a COM change that the other legs cause: exact sums
    delta = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.2, 0.0]])
    res = search_arrangement(now, nxt, g_now, g_next, com, delta, np.zeros(4, bool))
    np.testing.assert_array_equal(res.mask, [True, True, False, True])
    assert res.margin_m == pytest.approx(stability_margin(kept, [0.7, 0.5]))
    assert res.margin_m < 0.31  # the right edge, slanted from x = 1.01 to 1, is now closest


def test_search_fallback_when_only_all_disabled_is_stable() -> None:
    # Tripod on the ground now, COM well inside; every leg update moves the
    # COM out (large per-leg COM shifts), so only "no leg moves" is stable.
    now = np.array([[1.0, 0.0], [-0.5, 0.9], [-0.5, -0.9], [0.3, 0.3]])
    g_now = np.array([True, True, True, False])
    g_next = g_now.copy()
    delta = np.full((4, 2), 5.0)
    swing = np.array([False, False, False, True])
    res = search_arrangement(now, now, g_now, g_next, np.zeros(2), delta, swing)
    assert res.fallback and res.checked == 16
    np.testing.assert_array_equal(res.mask, swing)
    assert res.margin_m < 0  # the swing leg's own COM shift leaves the polygon


def test_search_fallback_when_nothing_is_stable() -> None:
    now = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])  # all on y = 0: never stable
    g = np.ones(3, dtype=bool)
    swing = np.array([True, False, False])
    res = search_arrangement(
        now, now + np.array([0.1, 0.0]), g, g, np.zeros(2), np.zeros((3, 2)), swing
    )
    assert res.fallback and res.checked == 8
    np.testing.assert_array_equal(res.mask, swing)


def test_search_margin_threshold_applies() -> None:
    feet = _hexagon(0.4)
    g = np.ones(6, dtype=bool)
    apothem = 0.4 * math.sqrt(3) / 2
    args = (feet, feet, g, g, np.zeros(2), np.zeros((6, 2)), np.zeros(6, bool))
    assert search_arrangement(*args, margin_m=apothem - 1e-9).checked == 1
    assert search_arrangement(*args, margin_m=apothem + 1e-9).fallback


def test_search_negative_threshold_uses_exact_outside_distance() -> None:
    # COM beyond the corner (1, 1) of the unit square: 0.1 outside both edge
    # lines, but sqrt(2) * 0.1 from the polygon; every mask has this state.
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    g = np.ones(4, dtype=bool)
    args = (square, square, g, g, np.array([1.1, 1.1]), np.zeros((4, 2)), np.zeros(4, bool))
    res = search_arrangement(*args, margin_m=-0.12)
    assert res.fallback and res.margin_m == pytest.approx(-0.1 * math.sqrt(2))
    res = search_arrangement(*args, margin_m=-0.15)
    assert res.checked == 1 and res.margin_m == pytest.approx(-0.1 * math.sqrt(2))


@FAST
@given(
    n=st.integers(1, 6),
    seed=st.integers(0, 2**32 - 1),
    margin=st.sampled_from([0.0, 0.05, -0.05]),
    freeze=st.booleans(),
    parked=st.booleans(),
)
def test_search_matches_brute_force(
    n: int, seed: int, margin: float, freeze: bool, parked: bool
) -> None:
    """The search is the brute force over the masks in order; with ``frozen``
    legs (the controller's legs waiting for reach) it is the brute force over
    the masks that update none of them, and no candidate, the all-enabled
    one and the fallback included, updates one."""
    rng = np.random.default_rng(seed)
    now = rng.uniform(-1, 1, (n, 2))
    nxt = now + rng.normal(0, 0.3, (n, 2))
    g_now = rng.random(n) < 0.8
    g_next = rng.random(n) < 0.6
    com = rng.uniform(-0.5, 0.5, 2)
    delta = rng.normal(0, 0.2, (n, 2))
    if parked:  # some legs whose update moves nothing (a raised leg at its target)
        still = rng.random(n) < 0.5
        nxt[still], delta[still], g_next[still] = now[still], 0.0, g_now[still]
    swing = ~g_now
    frozen = rng.random(n) < 0.4 if freeze else None
    res = search_arrangement(
        now, nxt, g_now, g_next, com, delta, swing, margin_m=margin, frozen=frozen
    )
    want = _brute_force(now, nxt, g_now, g_next, com, delta, margin, frozen)
    masks = arrangement_masks(n)
    held = np.zeros(n, bool) if frozen is None else frozen
    assert not (res.mask & held).any()
    if want is None:
        assert res.fallback and res.checked == 2**n
        np.testing.assert_array_equal(res.mask, swing & ~held)
    else:
        assert not res.fallback
        assert res.checked == want + 1
        np.testing.assert_array_equal(res.mask, masks[want])
        m = masks[want]
        feet = np.where(m[:, None], nxt, now)[np.where(m, g_next, g_now)]
        exact = stability_margin(feet, com + (m[:, None] * delta).sum(axis=0))
        assert res.margin_m == pytest.approx(exact, abs=1e-9)
    if frozen is not None and not frozen.any():  # an all-False mask is no mask
        plain = search_arrangement(now, nxt, g_now, g_next, com, delta, swing, margin_m=margin)
        np.testing.assert_array_equal(res.mask, plain.mask)
        assert (res.checked, res.margin_m) == (plain.checked, plain.margin_m)


def test_search_never_takes_a_candidate_that_moves_nothing() -> None:
    """Physics hind -> pentapod at 1/3 with a 2 cm margin (2026-12-25): the
    margin pinned at the search's, every moving leg's update a hair below
    it, and the search took the mask of leg 1 alone, raised and parked at
    its target, so nothing ever moved. Such a candidate is "no leg moves":
    the search goes on to the fallback, which moves the swing legs."""
    now = np.array([[1.0, 0.0], [-0.5, 0.9], [-0.5, -0.9], [0.6, 0.6], [0.6, -0.6]])
    g_now = np.array([True, True, True, False, False])
    nxt = now.copy()
    nxt[4] += (0.01, 0.0)  # leg 5 swings on; leg 4 is parked (raised at its target)
    g_next = g_now.copy()
    delta = np.zeros((5, 2))
    delta[4] = (0.5, 0.0)  # its swing carries the COM past the margin
    swing = ~g_now
    res = search_arrangement(now, nxt, g_now, g_next, np.zeros(2), delta, swing, margin_m=0.3)
    assert res.fallback and res.checked == 32
    np.testing.assert_array_equal(res.mask, swing)
    # a leg that does move is taken as before
    nxt[3] += (0.01, 0.0)
    res = search_arrangement(now, nxt, g_now, g_next, np.zeros(2), delta, swing, margin_m=0.3)
    assert not res.fallback and res.mask[3] and not res.mask[4]


def test_search_works_for_eight_legs() -> None:
    ang = np.arange(8) * np.pi / 4
    now = np.c_[np.cos(ang), np.sin(ang)]
    g_now = np.ones(8, dtype=bool)
    g_next = g_now.copy()
    g_next[[0, 1, 2, 3]] = False  # the whole +y/+x half would lift
    com = np.array([0.6, 0.3])
    res = search_arrangement(now, now, g_now, g_next, com, np.zeros((8, 2)), np.zeros(8, bool))
    want = _brute_force(now, now, g_now, g_next, com, np.zeros((8, 2)), 0.0)
    assert want is not None and res.checked == want + 1
    assert not res.mask[[0, 1, 2, 3]].all()


def test_search_rejects_bad_inputs() -> None:
    f = np.zeros((3, 2))
    g = np.ones(3, dtype=bool)
    ok = (f, f, g, g, np.zeros(2), f, g)
    with pytest.raises(StabilityInputError):
        search_arrangement(np.zeros((9, 2)), *ok[1:])
    with pytest.raises(StabilityInputError):
        search_arrangement(f, np.zeros((4, 2)), *ok[2:])
    with pytest.raises(StabilityInputError):
        search_arrangement(*ok[:2], np.ones(4, bool), *ok[3:])
    with pytest.raises(StabilityInputError):
        search_arrangement(*ok[:4], np.array([0.0, np.nan]), *ok[5:])
    bad = f.copy()
    bad[1, 0] = np.inf
    with pytest.raises(StabilityInputError):
        search_arrangement(*ok[:5], bad, g)
    with pytest.raises(StabilityInputError):
        search_arrangement(*ok, margin_m=math.nan)


def test_all_binary_masks_once_small_n() -> None:
    for n in (1, 2, 4):
        rows = {tuple(r) for r in arrangement_masks(n).astype(int).tolist()}
        assert rows == set(product((0, 1), repeat=n))
