"""The 3D scene holds still while the user edits (web_panels.edit_priority)."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from gaitstudio.web_panels.edit_priority import HOLD_S, MAX_WAIT_S, EditClock, scene_waits


def test_waits_for_the_hold_after_an_edit_even_with_previews_done() -> None:
    assert scene_waits(10.0 + 0.99 * HOLD_S, 10.0, 3, 3)
    assert not scene_waits(10.0 + HOLD_S, 10.0, 3, 3)


def test_waits_on_while_previews_are_pending_but_not_past_the_cap() -> None:
    assert scene_waits(10.0 + HOLD_S + 0.01, 10.0, 4, 3)
    assert not scene_waits(10.0 + MAX_WAIT_S, 10.0, 4, 3)


def test_never_waits_before_any_edit_or_with_both_times_zero() -> None:
    assert not scene_waits(0.0, -math.inf, 0, -1)
    assert not scene_waits(10.0, 10.0, 4, 3, hold_s=0.0, max_wait_s=0.0)


@given(
    since=st.floats(0.0, 10.0),
    hold=st.floats(0.0, 3.0),
    cap=st.floats(0.0, 3.0),
    pending=st.booleans(),
)
def test_waits_exactly_within_the_hold_or_while_pending_under_the_cap(
    since: float, hold: float, cap: float, pending: bool
) -> None:
    edited = 100.0
    now = edited + since
    waits = scene_waits(now, edited, 5, 4 if pending else 5, hold_s=hold, max_wait_s=cap)
    elapsed = now - edited  # as the function sees it (rounding included)
    assert waits == (elapsed < hold or (pending and elapsed < cap))


def test_edit_clock_records_the_last_edit() -> None:
    clock = EditClock()
    assert clock.edited_at_s == -math.inf
    clock.edited()
    first = clock.edited_at_s
    clock.edited()
    assert clock.edited_at_s >= first > -math.inf
