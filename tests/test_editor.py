"""The gait editor's model: drafts, edits, validation (no GUI)."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaitstudio.editor import (
    DraftCheck,
    EditorError,
    GaitDraft,
    default_walking_column,
    read_phase_text,
    validate,
)
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait import load_library

LEGS = ("1", "2", "3", "4", "5", "6")


@pytest.fixture(scope="module")
def library() -> dict:
    return load_library()


@pytest.fixture()
def tripod(library: dict) -> GaitDraft:
    return GaitDraft.from_gait(library["tripod"])


def test_every_library_gait_round_trips(library: dict) -> None:
    for name, gait in library.items():
        draft = GaitDraft.from_gait(gait)
        check = validate(draft)
        assert check.ok, (name, check)
        assert check.gait == gait, name
        assert not check.cell_errors and not check.field_errors
        assert check.warnings == (), (name, check.warnings)


def test_from_gait_shows_pi_fractions(library: dict) -> None:
    draft = GaitDraft.from_gait(library["quadruped"])
    assert draft.cells[0] == ("0", "4pi/3", "pi/2", "pi/2", "pi", "5pi/3")
    assert draft.times_text is None
    assert draft.period_text == "2.0"


def test_blank() -> None:
    draft = GaitDraft.blank(LEGS, keyframes=3)
    assert draft.num_keyframes == 3 and draft.num_legs == 6
    check = validate(draft)
    assert check.ok
    assert any("never move" in w for w in check.warnings)
    with pytest.raises(EditorError):
        GaitDraft.blank(LEGS, keyframes=0)
    with pytest.raises(EditorError):
        GaitDraft.blank((), keyframes=2)


def test_set_cell_period_name_time(tripod: GaitDraft) -> None:
    d = tripod.set_cell(1, 2, "4.71")
    assert d.cells[1][2] == "4.71" and tripod.cells[1][2] == "0"
    assert d.set_period("2").period_text == "2"
    assert d.set_name("mine").name == "mine"
    timed = tripod.set_time(1, "0.4")
    assert timed.times_text == ("0.0", "0.4")
    assert validate(timed).gait is not None
    assert validate(timed).gait.times.tolist() == [0.0, 0.4]
    assert timed.use_uniform_times().times_text is None
    assert isinstance(EditorError("x"), GaitstudioError)


def test_bad_indices_raise(tripod: GaitDraft) -> None:
    for call in (
        lambda: tripod.set_cell(2, 0, "pi"),
        lambda: tripod.set_cell(0, 6, "pi"),
        lambda: tripod.set_cell(-1, 0, "pi"),
        lambda: tripod.set_time(5, "0"),
        lambda: tripod.remove_keyframe(3),
        lambda: tripod.move_keyframe(0, 2),
        lambda: tripod.move_keyframe(1, -2),
        lambda: tripod.set_raised(9, True),
        lambda: tripod.is_raised(6),
        lambda: tripod.add_keyframe(after=7),
        lambda: tripod.set_cell(0, 0, 3.14),  # type: ignore[arg-type]
    ):
        with pytest.raises(EditorError):
            call()


def test_add_duplicate_remove(tripod: GaitDraft) -> None:
    d = tripod.add_keyframe()
    assert d.num_keyframes == 3 and d.cells[2] == tripod.cells[1]
    d = tripod.add_keyframe(after=0)
    assert d.cells == (tripod.cells[0], tripod.cells[0], tripod.cells[1])
    assert tripod.duplicate_keyframe(0) == d
    assert d.remove_keyframe(1) == tripod
    single = tripod.remove_keyframe(0)
    assert single.cells == (tripod.cells[1],)
    with pytest.raises(EditorError, match="last keyframe"):
        single.remove_keyframe(0)


def test_add_and_remove_with_explicit_times(tripod: GaitDraft) -> None:
    d = tripod.set_time(1, "0.4").add_keyframe()
    assert d.times_text == ("0.0", "0.4", "0.7")
    d = tripod.set_time(1, "0.4").add_keyframe(after=0)
    assert d.times_text == ("0.0", "0.2", "0.4")
    assert validate(d).ok
    removed = d.remove_keyframe(0)
    assert removed.times_text == ("0", "0.4")
    assert validate(removed).ok


def test_move_keyframe_keeps_times_at_positions(library: dict) -> None:
    draft = GaitDraft.from_gait(library["wave"]).set_time(1, "0.1")
    moved = draft.move_keyframe(0, 2)
    assert moved.cells[2] == draft.cells[0]
    assert moved.cells[0] == draft.cells[1] and moved.cells[1] == draft.cells[2]
    assert moved.times_text == draft.times_text
    assert moved.move_keyframe(2, -2) == draft
    assert draft.move_keyframe(3, 0) == draft


def test_raise_round_trip(library: dict) -> None:
    draft = GaitDraft.from_gait(library["tetrapod"])
    assert not draft.is_raised(2)
    raised = draft.set_raised(2, True)
    assert raised.is_raised(2)
    assert all(row[2] == "pi/2" for row in raised.cells)
    assert raised.set_raised(2, True) == raised
    back = raised.set_raised(2, False)
    assert back == draft and not back.is_raised(2)
    # the memory follows reordering
    moved = raised.move_keyframe(0, 1).set_raised(2, False)
    assert moved == draft.move_keyframe(0, 1)
    # a library gait's raised legs have no memory: the default pattern
    quad = GaitDraft.from_gait(library["quadruped"])
    assert quad.is_raised(2) and quad.is_raised(3)
    walking = quad.set_raised(2, False)
    assert tuple(r[2] for r in walking.cells) == default_walking_column(4)
    assert validate(walking).ok
    assert not any("leg 3 " in w for w in validate(walking).warnings)


def test_default_walking_column_is_one_cycle() -> None:
    assert default_walking_column(1) == ("3pi/2",)
    assert default_walking_column(2) == ("pi", "0")
    assert default_walking_column(4) == ("pi", "4pi/3", "5pi/3", "0")


def test_cell_messages(tripod: GaitDraft) -> None:
    check = validate(tripod.set_cell(0, 1, "3p/2").set_cell(1, 0, "").set_cell(1, 1, "pi/0"))
    assert check.gait is None
    assert check.cell_errors[(0, 1)] == "not a phase: '3p/2'"
    assert check.cell_errors[(1, 0)].startswith("empty")
    assert "division by zero" in check.cell_errors[(1, 1)]
    for text in ("nan", "inf", "-inf", "1e9999999pi", "1e-99999pi", "x" * 10_000, "__import__"):
        value, message = read_phase_text(text)
        assert value is None and message, text
    assert read_phase_text("1.5pi") == (pytest.approx(1.5 * math.pi), None)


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


def tripod_gait_4():
    from gaitstudio.gait import Gait, parse_phase

    rows = [["0", "pi", "pi", "0", "0", "pi"], ["pi", "0", "0", "pi", "pi", "0"]] * 2
    return Gait("t4", [[parse_phase(c) for c in r] for r in rows], 2.4)


def test_identical_rows_warning(tripod: GaitDraft) -> None:
    d = tripod.add_keyframe(after=0)
    assert any("identical" in w for w in validate(d).warnings)


def test_draft_is_frozen(tripod: GaitDraft) -> None:
    with pytest.raises(AttributeError):
        tripod.name = "x"  # type: ignore[misc]
    with pytest.raises(AttributeError):
        validate(tripod).gait = None  # type: ignore[misc]
    assert isinstance(validate(tripod), DraftCheck)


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
