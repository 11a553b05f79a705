"""Validation of editor drafts: per-cell and per-field messages, warnings."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaitstudio.studio.editor import GaitDraft
from gaitstudio.studio.editor_check import validate

LEGS = ("1", "2", "3", "4", "5", "6")


@pytest.fixture()
def tripod(library: dict) -> GaitDraft:
    return GaitDraft.from_gait(library["tripod"])


def test_cell_messages(tripod: GaitDraft) -> None:
    check = validate(tripod.set_cell(0, 1, "3p/2").set_cell(1, 0, "").set_cell(1, 1, "pi/0"))
    assert check.gait is None
    assert check.cell_errors[(0, 1)] == "not a phase: '3p/2'"
    assert check.cell_errors[(1, 0)].startswith("empty")
    assert "division by zero" in check.cell_errors[(1, 1)]


def test_field_messages(tripod: GaitDraft) -> None:
    bad = tripod.set_period("-1").set_name("no spaces")
    check = validate(bad)
    assert check.gait is None
    assert "> 0" in check.field_errors["period"]
    assert "letters" in check.field_errors["name"]
    for text in ("", "nan", "inf", "1e999", "abc", "1" * 100):
        assert "period" in validate(tripod.set_period(text)).field_errors, text
    assert "empty" in validate(tripod.set_name("")).field_errors["name"]
    times = validate(tripod.set_time(0, "0.1"))
    assert "must be 0" in times.field_errors["times[0]"]
    assert "times" in times.field_errors
    times = validate(tripod.set_time(1, "1.5"))
    assert "[0, 1)" in times.field_errors["times[1]"]
    three = tripod.add_keyframe().set_time(2, "0.3")
    assert "later than" in validate(three).field_errors["times[2]"]
    assert validate(tripod.set_time(1, "1/3")).gait.times[1] == pytest.approx(1 / 3)
    assert "times[1]" in validate(tripod.set_time(1, "1/0")).field_errors


def test_warnings(tripod: GaitDraft) -> None:
    two_cycles = tripod.set_cell(1, 0, "0")  # leg 1 goes 0 -> 0: stands still
    assert any("leg 1 never moves" in w for w in validate(two_cycles).warnings)
    extra = tripod.add_keyframe().set_cell(2, 0, "0").set_cell(1, 0, "pi")
    # leg 1: 0 -> pi -> 0 -> 0: one cycle; fine. Make it two cycles:
    twice = GaitDraft.from_gait(tripod_gait_4()).set_cell(2, 0, "0").set_cell(3, 0, "pi")
    assert validate(extra).ok
    assert any("leg 1 travels 2 cycles" in w for w in validate(twice).warnings)
    few = tripod.set_cell(0, 0, "pi/2").set_cell(0, 3, "pi/2").set_cell(0, 4, "pi/2")
    few = few.set_cell(0, 1, "pi/2")
    warnings = validate(few).warnings
    assert any(w.startswith("keyframe 1: only 2 legs on the ground") for w in warnings)


def test_a_very_long_period_is_valid_but_warned(tripod: GaitDraft) -> None:
    long = validate(tripod.set_period("1e6"))
    assert long.ok  # not an error: a slow gait is still a gait
    assert any(w.startswith("period 1e+06 s: over 60 s") for w in long.warnings)
    assert not any("period" in w for w in validate(tripod.set_period("60")).warnings)


def test_plain_radians_outside_one_turn_are_read_wrapped_and_said_so(tripod: GaitDraft) -> None:
    check = validate(tripod.set_cell(0, 0, "7").set_cell(1, 2, "-1"))
    assert check.ok and check.gait is not None
    assert check.gait.keyframes[0, 0] == pytest.approx(7 - 2 * math.pi)
    assert check.warnings[0] == (
        "keyframe 1, leg 1: 7 rad is outside [0, 2pi), read as 0.717 rad (0.228pi)"
    )
    assert check.warnings[1].startswith("keyframe 2, leg 3: -1 rad is outside")
    inside = validate(tripod.set_cell(0, 0, "6.2").set_cell(1, 2, "3pi/2"))
    assert not any("outside [0, 2pi)" in w for w in inside.warnings)


def test_multiples_of_pi_outside_one_turn_are_said_wrapped_too(tripod: GaitDraft) -> None:
    """7pi and 2pi were read as pi and 0 without a word (a browser review)."""
    check = validate(tripod.set_cell(0, 0, "7pi").set_cell(1, 2, "2pi").set_cell(1, 3, "-pi/2"))
    assert check.ok and check.gait is not None
    assert check.gait.keyframes[0, 0] == pytest.approx(math.pi)
    assert check.warnings[:3] == (
        "keyframe 1, leg 1: 7pi is outside [0, 2pi), read as pi",
        "keyframe 2, leg 3: 2pi is outside [0, 2pi), read as 0",
        "keyframe 2, leg 4: -pi/2 is outside [0, 2pi), read as 3pi/2",
    )
    inside = validate(tripod.set_cell(0, 0, "3pi/2").set_cell(1, 2, "1.5pi").set_cell(1, 3, "0pi"))
    assert not any("outside [0, 2pi)" in w for w in inside.warnings)


def test_pi_multiple_reads_the_text_before_wrapping() -> None:
    from fractions import Fraction

    from gaitstudio.gait.phase import pi_multiple

    assert pi_multiple("7pi") == 7 and pi_multiple("-pi/2") == Fraction(-1, 2)
    assert pi_multiple("1.5pi") == Fraction(3, 2) and pi_multiple(" 3*pi/4 ") == Fraction(3, 4)
    assert pi_multiple("3.5") is None and pi_multiple("abc") is None and pi_multiple("pi/0") is None


def tripod_gait_4():
    from gaitstudio.gait.model import Gait, parse_phase

    rows = [["0", "pi", "pi", "0", "0", "pi"], ["pi", "0", "0", "pi", "pi", "0"]] * 2
    return Gait("t4", [[parse_phase(c) for c in r] for r in rows], 2.4)


def test_identical_rows_warning(tripod: GaitDraft) -> None:
    d = tripod.add_keyframe(after=0)
    assert any("identical" in w for w in validate(d).warnings)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    text=st.text(max_size=80)
    | st.sampled_from(["nan", "inf", "1e400", "-0", "pi/", "3pi/2/2", "1e-99999pi", "π/2"]),
    row=st.integers(0, 1),
    col=st.integers(0, 5),
    field=st.sampled_from(["cell", "period", "name", "time"]),
)
def test_random_text_never_raises(text: str, row: int, col: int, field: str) -> None:
    draft = GaitDraft.blank(LEGS)
    if field == "cell":
        draft = draft.set_cell(row, col, text)
    elif field == "period":
        draft = draft.set_period(text)
    elif field == "name":
        draft = draft.set_name(text)
    else:
        draft = draft.set_time(row, text)
    check = validate(draft)
    assert (check.gait is None) == bool(check.cell_errors or check.field_errors)
    draft.is_raised(col)
    draft.set_raised(col, True).set_raised(col, False)


def test_too_few_feet_down_at_a_keyframe_or_between(library: dict) -> None:
    from gaitstudio.studio.editor_check import too_few_feet_down

    for name, gait in library.items():
        assert not too_few_feet_down(gait), name  # the paper's gaits all stand
    tripod = library["tripod"]
    raised = tripod.keyframes.copy()
    raised[:, [1, 2]] = math.pi / 2  # legs 2, 3 up: one foot down while 1, 4, 5 swing
    assert too_few_feet_down(tripod.replace(name="r", keyframes=raised))
    swinging = tripod.keyframes.copy()
    swinging[0, :4] = math.pi / 2  # a keyframe with two feet down
    assert too_few_feet_down(tripod.replace(name="s", keyframes=swinging))
