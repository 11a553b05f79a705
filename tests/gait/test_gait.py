"""Tests of gaitstudio.gait.model and gaitstudio.gait.files: phase grammar,
interpolation, footfalls, files."""

from __future__ import annotations

import math
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.errors import FileFormatError, GaitError, GaitstudioError
from gaitstudio.gait.files import (
    builtin_gaits_dir,
    gait_to_yaml,
    library_dir,
    library_dirs,
    load_gait,
    load_gait_text,
    load_library,
    resolve_gait,
    save_gait,
    user_gaits_dir,
)
from gaitstudio.gait.model import (
    TWO_PI,
    Gait,
    format_phase,
    forward_phase_distance,
    in_stance,
    parse_phase,
)

PI = math.pi
LIBRARY = ("hind", "pentapod", "quadruped", "tetrapod", "tripod", "wave")


# --- phase grammar ---------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("pi", PI),
        ("3pi/2", 3 * PI / 2),
        ("1.5pi", 3 * PI / 2),
        ("-pi/2", 3 * PI / 2),
        ("pi/2", PI / 2),
        ("7pi/5", 7 * PI / 5),
        ("3*pi/4", 3 * PI / 4),
        (" 2 pi ", 0.0),
        ("2pi", 0.0),
        ("7pi/2", 3 * PI / 2),
        ("-3pi", PI),
        ("0.25", 0.25),
        ("-0.25", TWO_PI - 0.25),
        ("1/2", 0.5),
        ("1e-3", 1e-3),
        ("π/3", PI / 3),
        (0, 0.0),
        (3, 3.0),
        (0.25, 0.25),
        (-1.0, TWO_PI - 1.0),
        (7.0, 7.0 - TWO_PI),
    ],
)
def test_parse_phase_good(text: str | float, expected: float) -> None:
    value = parse_phase(text)
    assert 0.0 <= value < TWO_PI
    assert value == pytest.approx(expected, abs=1e-12)


def test_equal_multiples_of_pi_parse_to_the_same_float() -> None:
    # Reduced as fractions first: these must be bit-identical, not just close.
    assert parse_phase("1.5pi") == parse_phase("3pi/2") == parse_phase("-pi/2")
    assert parse_phase("0.2pi") == parse_phase("pi/5") == parse_phase("11pi/5")


@pytest.mark.parametrize(
    "bad",
    [
        "",
        "abc",
        "pi pi",
        "pi/",
        "/2",
        "*pi",
        "3*",
        "2pi/0",
        "1/0",
        "nan",
        "inf",
        "1e999",
        "__import__('os')",
        "3pi/2; import os",
        "pi**2",
        True,
        None,
        [1.0],
        float("nan"),
        float("inf"),
        "9" * 80,
    ],
)
def test_parse_phase_bad(bad: object) -> None:
    with pytest.raises(ValueError):
        parse_phase(bad)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (0.0, "0"),
        (PI, "pi"),
        (3 * PI / 2, "3pi/2"),
        (PI / 2, "pi/2"),
        (7 * PI / 5, "7pi/5"),
        (11 * PI / 12, "11pi/12"),
        (2 * PI / 3, "2pi/3"),
        (-PI / 2, "3pi/2"),
    ],
)
def test_format_phase_prefers_pi_fractions(value: float, text: str) -> None:
    assert format_phase(value) == text


def test_format_phase_falls_back_to_float_text() -> None:
    assert format_phase(0.25) == "0.25"
    assert format_phase(PI / 13) == repr(PI / 13)  # q > 12


@given(st.floats(min_value=0.0, max_value=TWO_PI, exclude_max=True))
def test_format_parse_round_trip_any_float(x: float) -> None:
    assert parse_phase(format_phase(x)) == x


@given(st.integers(-50, 50), st.integers(1, 12))
def test_format_parse_round_trip_pi_fractions(k: int, q: int) -> None:
    value = parse_phase(f"{k}pi/{q}")
    text = format_phase(value)
    assert "pi" in text or text == "0"
    assert parse_phase(text) == value


# --- interpolation -----------------------------------------------------------


def _one_leg(phases: list[float], times: list[float] | None = None) -> Gait:
    rows = np.array(phases, dtype=float).reshape(-1, 1)
    return Gait("g", rows, 1.0, np.array(times or [], dtype=float))


def test_phases_at_crosses_the_wrap_forward() -> None:
    gait = _one_leg([7 * PI / 4, PI / 4])  # forward through 0, distance pi/2
    assert gait.phases_at(0.125)[0] == pytest.approx(15 * PI / 8)
    assert gait.phases_at(0.25)[0] == pytest.approx(0.0, abs=1e-12) or gait.phases_at(0.25)[
        0
    ] == pytest.approx(TWO_PI)
    assert gait.phases_at(0.375)[0] == pytest.approx(PI / 8)
    # second segment: pi/4 -> 7pi/4 forward (3pi/2), not backward (-pi/2)
    assert gait.phases_at(0.75)[0] == pytest.approx(PI)


def test_phases_at_never_goes_backward() -> None:
    gait = _one_leg([7 * PI / 4, PI / 4, PI])
    fractions = np.linspace(0.0, 1.0, 601)
    phases = np.array([gait.phases_at(f)[0] for f in fractions])
    steps = forward_phase_distance(phases[:-1], phases[1:])
    assert np.all(steps < PI / 4)  # only small forward steps, never ~2pi - small
    assert steps.sum() == pytest.approx(TWO_PI)


def test_phases_at_non_uniform_times() -> None:
    gait = _one_leg([0.0, PI], times=[0.0, 0.2])
    assert gait.phases_at(0.1)[0] == pytest.approx(PI / 2)
    assert gait.phases_at(0.2)[0] == pytest.approx(PI)
    assert gait.phases_at(0.6)[0] == pytest.approx(3 * PI / 2)  # halfway through [0.2, 1)
    assert gait.segment_at(0.6) == (1, 0, pytest.approx(0.5))


def test_segment_at_takes_fraction_modulo_one() -> None:
    gait = _one_leg([0.0, PI / 2, PI, 3 * PI / 2])
    assert gait.segment_at(0.3) == (1, 2, pytest.approx(0.2))
    assert gait.segment_at(1.3) == (1, 2, pytest.approx(0.2))
    assert gait.segment_at(-0.1) == (3, 0, pytest.approx(0.6))
    assert gait.segment_at(0.25) == (1, 2, 0.0)


def test_equal_phases_stand_still() -> None:
    gait = Gait("g", np.array([[PI / 2, 0.0], [PI / 2, PI]]), 1.0)
    assert gait.phases_at(0.3)[0] == pytest.approx(PI / 2)
    assert gait.raised_legs.tolist() == [True, False]


def test_in_stance_boundaries() -> None:
    phases = np.array([0.0, 1e-6, PI / 2, PI - 1e-6, PI, 3 * PI / 2, TWO_PI - 1e-6])
    assert in_stance(phases).tolist() == [True, False, False, False, True, True, True]


def test_keyframe_times_s() -> None:
    gait = Gait("g", np.zeros((4, 1)), 2.0)
    assert gait.keyframe_times_s.tolist() == [0.0, 0.5, 1.0, 1.5]


# --- library -------------------------------------------------------------------


def test_library_has_the_paper_gaits(library: dict[str, Gait]) -> None:
    assert tuple(library) == LIBRARY
    assert library["tripod"].period_s == 1.2
    assert library["wave"].period_s == 2.4
    assert library["tetrapod"].period_s == 1.5
    assert library["quadruped"].period_s == 2.0
    assert library["hind"].period_s == 2.4


def test_library_matrices_match_the_paper(library: dict[str, Gait]) -> None:
    k_t = np.array([[0, PI, PI, 0, 0, PI], [PI, 0, 0, PI, PI, 0]])
    np.testing.assert_allclose(library["tripod"].keyframes, k_t, atol=1e-12)
    wave_row1 = np.array([0, 7, 6, 9, 8, 5]) * PI / 5  # ERRATA row 1
    np.testing.assert_allclose(library["wave"].keyframes[0], wave_row1, atol=1e-12)
    assert library["quadruped"].raised_legs.tolist() == [False, False, True, True, False, False]
    assert library["hind"].raised_legs.tolist() == [True, True, False, False, False, False]


@pytest.mark.parametrize("name", LIBRARY)
def test_library_gait_is_well_formed(library: dict[str, Gait], name: str) -> None:
    """Each walking leg, between keyframes, swings exactly 0 -> pi or stays in stance,
    and completes exactly one cycle (2pi of forward travel) per gait cycle."""
    gait = library[name]
    walking = ~gait.raised_legs
    assert walking.sum() >= 4
    np.testing.assert_allclose(gait.cycle_travel()[walking], TWO_PI, atol=1e-9)
    np.testing.assert_allclose(gait.cycle_travel()[~walking], 0.0, atol=1e-12)
    for k in range(gait.num_keyframes):
        start = gait.keyframes[k]
        end = gait.keyframes[(k + 1) % gait.num_keyframes]
        distance = forward_phase_distance(start, end)
        for leg in np.flatnonzero(walking):
            swings = abs(start[leg]) < 1e-12 and abs(end[leg] - PI) < 1e-12
            stays_in_stance = start[leg] >= PI - 1e-12 and start[leg] + distance[leg] <= (
                TWO_PI + 1e-12
            )
            assert swings or stays_in_stance, (name, k, leg)


def test_footfall_tripod_half_and_wave_five_sixths(library: dict[str, Gait]) -> None:
    tripod = library["tripod"].footfall()
    assert tripod[0] == [(0.5, 1.0)]  # leg 1 swings first
    assert tripod[1] == [(0.0, 0.5)]
    np.testing.assert_allclose(library["tripod"].duty_factors(), 0.5)
    wave = library["wave"]
    np.testing.assert_allclose(wave.duty_factors(), 5 / 6, atol=1e-9)
    assert wave.footfall()[0] == [(pytest.approx(1 / 6), 1.0)]
    assert wave.footfall()[3] == [(0.0, pytest.approx(1 / 6)), (pytest.approx(2 / 6), 1.0)]


@pytest.mark.parametrize("name", LIBRARY)
def test_library_gait_round_trips_exactly(library: dict[str, Gait], name: str) -> None:
    gait = library[name]
    text = gait_to_yaml(gait)
    assert load_gait_text(text, "export.yaml") == gait
    assert "pi" in text and "np." not in text


def test_saves_go_to_the_users_folder_never_the_built_in_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert (builtin_gaits_dir() / "tripod.yaml").is_file()
    monkeypatch.delenv("GAITSTUDIO_GAITS", raising=False)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert library_dir() == user_gaits_dir() == tmp_path / "data" / "gaitstudio" / "gaits"
    assert library_dirs() == (builtin_gaits_dir(), library_dir())
    assert not library_dir().exists() and list(load_library()) == list(LIBRARY)
    library_dir().mkdir(parents=True)  # as the Files panel's Save does
    mine = Gait("mine", np.array([[0.0, PI], [PI, 0.0]]), 1.0)
    save_gait(mine, library_dir() / "mine.yaml")
    assert list(load_library()) == [*LIBRARY, "mine"] and resolve_gait("mine") == mine
    # the XDG default: ~/.local/share when the variable is unset or relative
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for xdg in (None, "", "relative/data"):
        if xdg is None:
            monkeypatch.delenv("XDG_DATA_HOME")
        else:
            monkeypatch.setenv("XDG_DATA_HOME", xdg)
        expected = tmp_path / "home" / ".local" / "share" / "gaitstudio" / "gaits"
        assert library_dir() == expected and library_dirs()[1] == expected
    assert list(load_library()) == list(LIBRARY)  # that folder does not exist


def test_own_gaits_folder_joins_the_built_in_library(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    mine = Gait("mine", np.array([[0.0, PI], [PI, 0.0]]), 1.0)
    save_gait(mine, tmp_path / "mine.yaml")
    monkeypatch.setenv("GAITSTUDIO_GAITS", str(tmp_path))
    assert library_dir() == tmp_path  # where Save writes
    assert library_dirs() == (builtin_gaits_dir(), tmp_path)
    assert list(load_library()) == [*LIBRARY, "mine"]  # the paper's gaits stay
    assert resolve_gait("mine") == mine and resolve_gait("wave").name == "wave"
    assert list(load_library(tmp_path)) == ["mine"]  # one folder when asked
    # an own gait of a built-in's name replaces it, in the library and by name
    own_tripod = Gait("tripod", np.array([[0.0, PI], [PI, 0.0]]), 2.0)
    save_gait(own_tripod, tmp_path / "tripod.yaml")
    assert load_library()["tripod"] == own_tripod and list(load_library()) == [*LIBRARY, "mine"]
    assert resolve_gait("tripod") == own_tripod
    assert load_library(builtin_gaits_dir())["tripod"].period_s == 1.2  # what tables use
    # a folder that does not exist yet (Save creates it) adds nothing
    monkeypatch.setenv("GAITSTUDIO_GAITS", str(tmp_path / "new"))
    assert list(load_library()) == list(LIBRARY)
    with pytest.raises(GaitError, match=r"has: hind.*wave") as refused:
        resolve_gait("no_such_gait")
    assert str(builtin_gaits_dir()) in str(refused.value)
    assert str(tmp_path / "new") in str(refused.value)
    # by gait name, as in the library: a file named tripod.yaml holding "wave"
    monkeypatch.setenv("GAITSTUDIO_GAITS", str(tmp_path / "odd"))
    odd_wave = Gait("wave", np.array([[0.0, PI], [PI, 0.0]]), 3.0)
    (tmp_path / "odd").mkdir()
    save_gait(odd_wave, tmp_path / "odd" / "tripod.yaml")
    assert resolve_gait("tripod") == load_library()["tripod"]  # the built-in tripod
    assert resolve_gait("wave") == load_library()["wave"] == odd_wave
    monkeypatch.setenv("GAITSTUDIO_GAITS", "~")
    assert library_dir() == Path.home()  # ~ is expanded


def test_resolve_gait(tmp_path: Path) -> None:
    assert resolve_gait("wave").name == "wave"
    assert resolve_gait(str(builtin_gaits_dir() / "tripod.yaml")).name == "tripod"
    with pytest.raises(GaitError, match="tripod"):
        resolve_gait("no_such_gait")
    with pytest.raises(FileFormatError):
        resolve_gait(tmp_path / "missing.yaml")


# --- round trips of arbitrary gaits --------------------------------------------

_phase = st.one_of(
    st.floats(min_value=0.0, max_value=TWO_PI, exclude_max=True),
    st.builds(lambda k, q: parse_phase(f"{k}pi/{q}"), st.integers(0, 23), st.integers(1, 12)),
)


@st.composite
def _gaits(draw: st.DrawFn) -> Gait:
    m = draw(st.integers(1, 6))
    n = draw(st.integers(1, 8))
    rows = draw(st.lists(st.lists(_phase, min_size=n, max_size=n), min_size=m, max_size=m))
    cuts = draw(
        st.lists(
            st.floats(min_value=1e-6, max_value=1.0, exclude_max=True),
            min_size=m - 1,
            max_size=m - 1,
            unique=True,
        )
    )
    times = np.array([0.0, *sorted(cuts)]) if draw(st.booleans()) else np.zeros(0)
    legs = draw(
        st.lists(st.from_regex(r"[A-Za-z0-9_.-]{1,6}", fullmatch=True), min_size=n, max_size=n)
        .filter(lambda names: len(set(names)) == n)
        .map(tuple)
    )
    text = st.characters(blacklist_categories=("Cs",))
    return Gait(
        name=draw(st.from_regex(r"[A-Za-z0-9_-]{1,20}", fullmatch=True)),
        keyframes=np.array(rows),
        period_s=draw(st.floats(min_value=1e-3, max_value=1e4)),
        times=times,
        legs=legs,
        description=draw(st.text(text, max_size=40) | st.sampled_from(["x\x85y", "a\u2028b"])),
    )


@settings(max_examples=60, deadline=None)
@given(_gaits())
def test_any_valid_gait_round_trips_exactly(gait: Gait) -> None:
    assert load_gait_text(gait_to_yaml(gait), "g.yaml") == gait


def test_save_gait_atomic_and_refuses_overwrite(tmp_path: Path) -> None:
    gait = Gait("g", np.array([[0.0, PI], [PI, 0.0]]), 1.0, description="two legs")
    path = save_gait(gait, tmp_path / "g.yaml")
    assert load_gait(path) == gait
    with pytest.raises(FileExistsError):
        save_gait(gait.replace(period_s=2.0), path)
    assert load_gait(path).period_s == 1.0
    save_gait(gait.replace(period_s=2.0), path, overwrite=True)
    assert load_gait(path).period_s == 2.0
    assert [p.name for p in tmp_path.iterdir()] == ["g.yaml"]  # no temp files left
    assert path.stat().st_mode & 0o777 == 0o644  # like the library's files, not mkstemp's 0600
    path.chmod(0o600)
    save_gait(gait, path, overwrite=True)
    assert path.stat().st_mode & 0o777 == 0o600  # a replaced file keeps its mode


# --- the Gait object -----------------------------------------------------------


def test_gait_validates_and_wraps() -> None:
    gait = Gait("g", np.array([[-PI / 2, 5 * PI]]), 1.0)
    np.testing.assert_allclose(gait.keyframes, [[3 * PI / 2, PI]])
    assert gait.legs == ("1", "2")
    assert not gait.keyframes.flags.writeable
    for kwargs in (
        {"name": "bad name"},
        {"period_s": 0.0},
        {"period_s": float("nan")},
        {"times": np.array([0.0, 0.5])},
        {"legs": ("1", "1")},
        {"keyframes": np.zeros((0, 2))},
        {"keyframes": np.array([[np.inf, 0.0]])},
    ):
        base = {"name": "g", "keyframes": np.zeros((1, 2)), "period_s": 1.0}
        with pytest.raises(GaitError):
            Gait(**{**base, **kwargs})


def test_replace_keeps_uniform_times_and_default_legs() -> None:
    gait = Gait("g", np.zeros((2, 3)), 1.0)
    bigger = gait.replace(keyframes=np.zeros((4, 2)))
    assert bigger.times.tolist() == [0.0, 0.25, 0.5, 0.75]
    assert bigger.legs == ("1", "2")
    assert gait != bigger


def test_for_robot_reorders_and_refuses_unknown_legs() -> None:
    gait = Gait("g", np.array([[0.0, PI, PI / 2]]), 1.0, legs=("b", "a", "c"))
    ordered = gait.for_robot(["a", "b", "c"])
    np.testing.assert_allclose(ordered.keyframes, [[PI, 0.0, PI / 2]])
    assert ordered.legs == ("a", "b", "c")
    with pytest.raises(GaitError, match="unknown leg b"):
        gait.for_robot(["a", "x", "c"])
    default = Gait("g", np.zeros((1, 2)), 1.0)
    assert default.for_robot(["L", "R"]).legs == ("L", "R")


# --- bad files -------------------------------------------------------------------

GOOD = """name: ok
period: 1.2
legs: [1, 2]
keyframes:
  - [0, pi]
  - [pi, 0]
"""


@pytest.mark.parametrize(
    ("text", "field", "line"),
    [
        (GOOD.replace("[pi, 0]", "[pi, 0, 0]"), "keyframes[1]", 6),
        (GOOD.replace("[pi, 0]", "[pi, .nan]"), "keyframes[1][1]", 6),
        (GOOD.replace("[pi, 0]", "[pi, .inf]"), "keyframes[1][1]", 6),
        (GOOD.replace("[pi, 0]", "[pi, 3pie]"), "keyframes[1][1]", 6),
        (GOOD.replace("[pi, 0]", "[pi, \"__import__('os')\"]"), "keyframes[1][1]", 6),
        (GOOD.replace("[pi, 0]", "[pi, !!python/object:os.system x]"), "keyframes[1][1]", 6),
        (GOOD.replace("[pi, 0]", "[pi, true]"), "keyframes[1][1]", 6),
        ("name: ok\nperiod: 1\nkeyframes: []\n", "keyframes", 3),
        ("name: ok\nperiod: 1\nkeyframes: {a: 1}\n", "keyframes", 3),
        (GOOD.replace("period: 1.2", "period: 0"), "period", 2),
        (GOOD.replace("period: 1.2", "period: -1"), "period", 2),
        (GOOD.replace("period: 1.2", "period: fast"), "period", 2),
        (GOOD.replace("period: 1.2", "period: .nan"), "period", 2),
        (GOOD + "times: [0, 0]\n", "times[1]", 7),
        (GOOD + "times: [0.1, 0.5]\n", "times[0]", 7),
        (GOOD + "times: [0, 1.0]\n", "times[1]", 7),
        (GOOD + "times: [0]\n", "times", 7),
        (GOOD.replace("name: ok", "description: x"), "name", None),
        (GOOD.replace("name: ok", "name: 'a b'"), "name", 1),
        (GOOD.replace("name: ok", "name: ../etc"), "name", 1),
        (GOOD.replace("period", "peroid"), "peroid", 2),
        (GOOD.replace("legs: [1, 2]", "legs: [1, 1]"), "legs[1]", 3),
        (GOOD.replace("legs: [1, 2]", "legs: [1, 2, 3]"), "legs", 3),
        (GOOD.replace("legs: [1, 2]", "legs: [1, 'a b']"), "legs[1]", 3),
        (GOOD + "name: again\n", "name", 7),
        ("name: ok\nperiod: [1\n", "<document>", None),
        ("- just\n- a list\n", "<document>", None),
        ("", "<document>", None),
        ("!!python/object/apply:os.system ['echo hi']\n", "<document>", 1),
        (GOOD + "extra: &a 1\nmore: *a\n", "extra", 7),
    ],
)
def test_bad_file_refused_naming_file_field_line(
    tmp_path: Path, text: str, field: str, line: int | None
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(FileFormatError) as info:
        load_gait(path)
    error = info.value
    assert error.file == str(path)
    assert str(path) in str(error)
    assert error.field == field
    if line is not None:
        assert error.line == line
        assert f"line {line}" in str(error)


def test_tags_and_syntax_errors_are_worded_for_people(tmp_path: Path) -> None:
    path = tmp_path / "tag.yaml"
    path.write_text(
        GOOD.replace("period: ", "period: !!python/object/apply:os.system ['true'] # "), "utf-8"
    )
    with pytest.raises(FileFormatError) as info:
        load_gait(path)
    assert info.value.field == "period"
    assert "no tags" in str(info.value) and "!!python/object/apply:os.system" in str(info.value)
    path.write_text("name: ok\nperiod: [1\n", "utf-8")
    with pytest.raises(FileFormatError, match="YAML syntax error: "):
        load_gait(path)
    # a bracket left open: the message names the line it was opened on too
    path.write_text("name: ok\nperiod: 1\nkeyframes:\n  - [0, pi\n  - [pi, 0]\n", "utf-8")
    with pytest.raises(FileFormatError) as info:
        load_gait(path)
    text = str(info.value)
    assert "line 5: YAML syntax error: expected ','" in text
    assert "while parsing a flow sequence started on line 4" in text
    # a bad phase: the field as in the file (from 0) and the editor's numbers (from 1)
    path.write_text("name: ok\nperiod: 1\nkeyframes:\n  - [0, pi]\n  - [pi, abc]\n", "utf-8")
    with pytest.raises(FileFormatError) as info:
        load_gait(path)
    assert "field 'keyframes[1][1]': a phase (keyframe 2, column 2, counting from 1)" in str(
        info.value
    )


def test_unknown_key_suggests_the_right_one(tmp_path: Path) -> None:
    path = tmp_path / "typo.yaml"
    path.write_text(GOOD.replace("period", "peroid"), encoding="utf-8")
    with pytest.raises(FileFormatError, match="did you mean 'period'"):
        load_gait(path)


def test_unknown_leg_for_robot_refused(tmp_path: Path) -> None:
    path = tmp_path / "legs.yaml"
    path.write_text(GOOD.replace("legs: [1, 2]", "legs: [1, 7]"), encoding="utf-8")
    assert load_gait(path).legs == ("1", "7")
    with pytest.raises(FileFormatError, match="unknown leg 7") as info:
        load_gait(path, legs=["1", "2"])
    assert info.value.field == "legs"
    assert info.value.line == 3


@pytest.mark.parametrize(
    "raw",
    [
        b"\x00\x01\x02\x03garbage",
        b"name: ok\nperiod: \xff\xfe\n",
        bytes(range(256)) * 4,
        b"\x89PNG\r\n\x1a\n" + b"\x00" * 64,
    ],
)
def test_binary_garbage_refused(tmp_path: Path, raw: bytes) -> None:
    path = tmp_path / "garbage.yaml"
    path.write_bytes(raw)
    with pytest.raises(FileFormatError, match=r"garbage\.yaml"):
        load_gait(path)


def _billion_laughs(levels: int = 12, width: int = 10) -> str:
    lines = ['a0: &a0 ["lol"]']
    for i in range(1, levels):
        refs = ", ".join(f"*a{i - 1}" for _ in range(width))
        lines.append(f"a{i}: &a{i} [{refs}]")
    lines.append(f"keyframes: [*a{levels - 1}]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "text",
    [
        _billion_laughs(),  # many aliases
        _billion_laughs(levels=60, width=2),  # few aliases, 2^60 values
        "name: x\nkeyframes: " + "[" * 400_000 + "]" * 400_000 + "\n",  # deep flow nesting
        "keyframes:\n" + "- " * 300_000 + "x\n",  # deep block nesting
    ],
)
def test_alias_bombs_refused_fast_and_small(tmp_path: Path, text: str) -> None:
    path = tmp_path / "bomb.yaml"
    path.write_text(text, encoding="utf-8")
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(FileFormatError, match=r"bomb\.yaml"):
            load_gait(path)
        elapsed = time.perf_counter() - start
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert elapsed < 2.0
    assert peak < 200e6


def test_huge_file_refused_before_parsing(tmp_path: Path) -> None:
    path = tmp_path / "huge.yaml"
    path.write_text(GOOD + "# " + "x" * 1_100_000 + "\n", encoding="utf-8")
    start = time.perf_counter()
    with pytest.raises(FileFormatError, match="at most"):
        load_gait(path)
    assert time.perf_counter() - start < 0.5


def test_missing_file_and_directory_refused(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="not found"):
        load_gait(tmp_path / "nope.yaml")
    with pytest.raises(GaitstudioError, match="directory"):
        load_gait(tmp_path)


def test_the_file_errors_say_what_a_user_can_fix(tmp_path: Path) -> None:
    """No '<document>' field, and a missing legs list named as such."""
    path = tmp_path / "five.yaml"
    path.write_text("name: f\nperiod: 1\nkeyframes:\n  - [0, pi, pi, 0, 0]\n", encoding="utf-8")
    with pytest.raises(FileFormatError) as info:
        load_gait(path, legs=["1", "2", "3", "4", "5", "6"])
    assert info.value.field == "keyframes" and "give each column's leg" in str(info.value)
    assert "5 columns for the robot's 6 legs" in str(info.value)
    path.write_text("- just\n- a list\n", encoding="utf-8")
    with pytest.raises(FileFormatError) as info:
        load_gait(path)
    assert info.value.field == "<document>" and "field '<document>'" not in str(info.value)
    assert str(info.value).startswith(f"{path}: a mapping")


def _hostile_gaits() -> list[tuple[str, str, str, int]]:
    """(file text, refused field, words of the message, line) of files that
    took 10-20 s or crashed the reader before the limits (issue 22)."""
    six = "[pi, 3pi/2, 0, pi/2, 1, 2]"
    wide = "[" + ", ".join(["pi"] * 10_000) + "]"
    legs = "[" + ", ".join(str(i) for i in range(30)) + "]"
    return [
        (f"name: x\nperiod: 1\nkeyframes:\n  - [{'7' * 5000}, 0, 0, 0, 0, 0]\n",
         "keyframes[0][0]", "a number of at most 100 characters", 4),
        (f"name: x\nperiod: {'9' * 5000}\nkeyframes:\n  - {six}\n", "period", "at most 100", 2),
        ("name: x\nperiod: 1\nkeyframes:\n" + f"  - {six}\n" * 1000,
         "keyframes", "at most 100 keyframes, got 1000", 3),
        (f"name: x\nperiod: 1\nkeyframes:\n  - [{', '.join(['pi'] * 30)}]\n",
         "keyframes[0]", "at most 24 phases (legs), got 30", 4),
        (f"name: x\nperiod: 1\nkeyframes:\n  - {wide}\n  - {wide}\n",
         "<document>", "found more than 10000 YAML values", 4),
        (f"name: x\nperiod: 1\nlegs: {legs}\nkeyframes:\n  - {six}\n",
         "legs", "at most 24 leg names, got 30", 3),
    ]  # fmt: skip


@pytest.mark.parametrize(("text", "field", "words", "line"), _hostile_gaits())
def test_hostile_gaits_refused_fast_naming_field_and_line(
    tmp_path: Path, text: str, field: str, words: str, line: int
) -> None:
    path = tmp_path / "hostile.yaml"
    path.write_text(text, encoding="utf-8")
    legs = [str(i + 1) for i in range(6)]
    start = time.perf_counter()
    with pytest.raises(FileFormatError) as info:
        load_gait(path, legs=legs)
    elapsed = time.perf_counter() - start
    assert (info.value.field, info.value.line) == (field, line)
    assert words in str(info.value) and str(info.value).startswith(f"{path}, line {line}: ")
    tracemalloc.start()  # memory apart: tracemalloc slows Python down ~3 times
    try:
        with pytest.raises(FileFormatError):
            load_gait(path, legs=legs)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert elapsed < 2.0 and peak < 200e6
