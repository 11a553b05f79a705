"""The gait editor's model: drafts and their edits (no GUI)."""

from __future__ import annotations

import pytest

from gaitstudio.errors import GaitstudioError
from gaitstudio.studio.editor import EditorError, GaitDraft, default_walking_column
from gaitstudio.studio.editor_check import DraftCheck, validate

LEGS = ("1", "2", "3", "4", "5", "6")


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


def test_draft_is_frozen(tripod: GaitDraft) -> None:
    with pytest.raises(AttributeError):
        tripod.name = "x"  # type: ignore[misc]
    with pytest.raises(AttributeError):
        validate(tripod).gait = None  # type: ignore[misc]
    assert isinstance(validate(tripod), DraftCheck)
