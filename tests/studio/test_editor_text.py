"""Reading the editor's text safely: phases, numbers, the raised phase."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitstudio.studio.editor_text import (
    MAX_TEXT,
    RAISED_TEXT,
    fraction_text,
    is_raised_text,
    quote_text,
    read_number,
    read_phase_text,
)


def test_phase_text_in_the_paper_style_and_radians() -> None:
    assert read_phase_text("3pi/2") == (pytest.approx(1.5 * math.pi), None)
    assert read_phase_text("1.5pi") == (pytest.approx(1.5 * math.pi), None)
    assert read_phase_text("-pi/2") == (pytest.approx(1.5 * math.pi), None)  # wrapped
    assert read_phase_text("2pi") == (0.0, None)
    assert read_phase_text("0.25") == (pytest.approx(0.25), None)  # radians


def test_bad_phase_text_is_a_message_never_an_exception() -> None:
    for text in ("nan", "inf", "-inf", "1e9999999pi", "1e-99999pi", "x" * 10_000, "__import__"):
        value, message = read_phase_text(text)
        assert value is None and message, text
    assert read_phase_text("")[1].startswith("empty")
    assert read_phase_text("3p/2") == (None, "not a phase: '3p/2'")
    assert "too long" in read_phase_text("1" * (MAX_TEXT + 1))[1]
    assert "exponent" in read_phase_text("1e301pi")[1]
    assert read_phase_text(3.0)[1] == "not text"  # type: ignore[arg-type]


def test_raised_text_is_exactly_pi_over_2() -> None:
    assert is_raised_text(RAISED_TEXT) and is_raised_text("0.5pi") and is_raised_text("pi / 2")
    assert not is_raised_text("pi") and not is_raised_text("1.5708") and not is_raised_text("x")


def test_numbers_decimal_and_fractions() -> None:
    assert read_number("1.2") == 1.2
    assert read_number(" 1/3 ") == pytest.approx(1 / 3)
    assert read_number("1e-1") == pytest.approx(0.1)
    for bad in ("", " ", "1/0", "nan", "inf", "1e999", "1_000", "abc", "1" * (MAX_TEXT + 1)):
        assert read_number(bad) is None, bad


def test_quote_and_fraction_text() -> None:
    assert quote_text("abc") == "'abc'"
    assert quote_text("x" * 30) == repr("x" * 24 + "…")
    assert fraction_text(1 / 3) == "0.333333"
    assert fraction_text(0.5) == "0.5"
    assert fraction_text(-0.0) == "0.0"


@given(st.text(max_size=80))
def test_readers_never_raise(text: str) -> None:
    value, message = read_phase_text(text)
    assert (value is None) != (message is None)
    if value is not None:
        assert 0.0 <= value < 2 * math.pi
    number = read_number(text)
    assert number is None or math.isfinite(number)
