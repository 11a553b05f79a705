"""The SVG line charts: ticks, gaps, clamping, escaping, well-formed output."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.web_panels.chart_svg import (
    Axis,
    Band,
    LegendEntry,
    Line,
    Markers,
    Rule,
    chart_svg,
    nice_ticks,
    placeholder_svg,
)

NS = "{http://www.w3.org/2000/svg}"


def _parse(svg: str) -> ET.Element:
    root = ET.fromstring(svg)
    assert root.tag == f"{NS}svg"
    return root


def _pieces(d: str) -> list[list[tuple[float, float]]]:
    """A path's data as its pieces of (x, y) points (each starts at an M)."""
    out: list[list[tuple[float, float]]] = []
    for cmd, x, y in re.findall(r"([ML])(-?[\d.]+),(-?[\d.]+)", d):
        if cmd == "M":
            out.append([])
        out[-1].append((float(x), float(y)))
    return out


def _frame(svg: str) -> tuple[float, float, float, float]:
    """(left, top, right, bottom) [px] of the plot area (its outline rect)."""
    rect = next(r for r in _parse(svg).iter(f"{NS}rect") if r.get("fill") == "none")
    x, y = float(rect.get("x", 0)), float(rect.get("y", 0))
    return x, y, x + float(rect.get("width", 0)), y + float(rect.get("height", 0))


def test_nice_ticks_are_round_and_inside() -> None:
    assert [v for v, _ in nice_ticks(0.0, 100.0)] == [0, 20, 40, 60, 80, 100]
    assert [t for _, t in nice_ticks(0.0, 3.6)] == ["0", "1", "2", "3"]
    ticks = nice_ticks(-0.031, 0.52)
    assert ticks[0][0] >= -0.031 and ticks[-1][0] <= 0.52
    assert ("0", "0") not in ticks and any(label == "0" for _, label in ticks)  # no "-0.0"
    assert [t for _, t in nice_ticks(0.0, 0.01)][:3] == ["0", "0.002", "0.004"]
    assert [t for _, t in nice_ticks(0.0, 1.0, count=4)] == ["0", "0.25", "0.50", "0.75", "1.00"]


def test_an_axis_needs_a_finite_increasing_range() -> None:
    for lo, hi in ((1.0, 1.0), (2.0, 1.0), (0.0, math.inf), (math.nan, 1.0)):
        with pytest.raises(ValueError, match="axis range"):
            Axis(lo, hi)


def test_a_non_finite_point_breaks_the_line_and_y_grows_upward() -> None:
    x = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    y = np.array([0.0, 1.0, math.nan, 1.0, 0.0])
    svg = chart_svg("t", Axis(0.0, 4.0), Axis(0.0, 1.0), lines=[Line(x, y, "#123", label="a")])
    (path,) = [p for p in _parse(svg).iter(f"{NS}path") if p.get("class") == "series"]
    pieces = _pieces(path.get("d", ""))
    assert [len(p) for p in pieces] == [2, 2]
    left, top, right, bottom = _frame(svg)
    (x0, y0), (x1, y1) = pieces[0]
    assert (x0, y0) == pytest.approx((left, bottom), abs=0.06)  # (0, 0) at bottom left
    assert (x1, y1) == pytest.approx((left + 0.25 * (right - left), top), abs=0.06)
    assert pieces[1][1] == pytest.approx((right, bottom), abs=0.06)


def test_values_outside_the_axes_are_clamped_to_the_plot() -> None:
    line = Line(np.array([-5.0, 0.5, 9.0]), np.array([-3.0, 0.5, 7.0]), "#000")
    svg = chart_svg("t", Axis(0.0, 1.0), Axis(0.0, 1.0), lines=[line])
    left, top, right, bottom = _frame(svg)
    d = next(p.get("d", "") for p in _parse(svg).iter(f"{NS}path") if p.get("class") == "series")
    for px, py in _pieces(d)[0]:
        assert left - 0.06 <= px <= right + 0.06 and top - 0.06 <= py <= bottom + 0.06


def test_markers_bands_rules_and_legend() -> None:
    svg = chart_svg(
        "t", Axis(0.0, 10.0), Axis(-1.0, 1.0),
        markers=[Markers(np.array([1.0, math.nan, 3.0]), np.array([0.0, 0.0, math.inf]), "#f00")],
        bands=[Band(2.0, 4.0, "rgba(220,40,40,0.2)")],
        rules=[Rule(0.0, True, "#c33"), Rule(5.0, False, "#444", dash="2,3")],
        legend=[LegendEntry("leg a", "#f00"), LegendEntry("dashed", "#999", "4,3")],
    )  # fmt: skip
    root = _parse(svg)
    (marks,) = [p for p in root.iter(f"{NS}path") if p.get("class") == "markers"]
    assert marks.get("d", "").count("M") == 1  # only the finite point
    left, top, right, bottom = _frame(svg)
    (band,) = [r for r in root.iter(f"{NS}rect") if r.get("class") == "band"]
    assert float(band.get("width", 0)) == pytest.approx(0.2 * (right - left), abs=0.1)
    rules = [r for r in root.iter(f"{NS}line") if r.get("class") == "rule"]
    assert float(rules[0].get("y1", 0)) == pytest.approx(0.5 * (top + bottom), abs=0.06)
    assert float(rules[1].get("x1", 0)) == pytest.approx(0.5 * (left + right), abs=0.06)
    assert rules[1].get("stroke-dasharray") == "2,3"
    texts = [t.text for t in root.iter(f"{NS}text")]
    assert "leg a" in texts and "dashed" in texts


def test_text_is_escaped() -> None:
    evil = '<img src=x onerror="alert(1)">'
    svg = chart_svg(
        evil, Axis(0.0, 1.0, evil), Axis(0.0, 1.0, evil),
        lines=[Line(np.zeros(2), np.zeros(2), '"/><script>', label=evil)],
        legend=[LegendEntry(evil, "#000")],
    )  # fmt: skip
    root = _parse(svg)
    assert {e.tag.removeprefix(NS) for e in root.iter()} <= {
        "svg", "text", "path", "line", "rect", "title"
    }  # fmt: skip
    assert root.get("aria-label") == evil
    assert "<img" not in svg and "<script" not in svg
    assert _parse(placeholder_svg(evil)).get("aria-label") == evil


@settings(max_examples=60, deadline=None)
@given(
    ys=st.lists(
        st.one_of(st.floats(-1e6, 1e6), st.just(math.nan), st.just(math.inf)),
        min_size=1, max_size=40,
    ),
    lo=st.floats(-100.0, 100.0),
    span=st.floats(1e-3, 1e3),
)  # fmt: skip
def test_any_series_gives_well_formed_svg_inside_the_plot(
    ys: list[float], lo: float, span: float
) -> None:
    y = np.array(ys)
    x = np.arange(len(ys), dtype=float)
    svg = chart_svg(
        "t", Axis(0.0, max(1.0, len(ys) - 1.0)), Axis(lo, lo + span), lines=[Line(x, y, "#000")]
    )
    left, top, right, bottom = _frame(svg)
    d = next(p.get("d", "") for p in _parse(svg).iter(f"{NS}path") if p.get("class") == "series")
    points = [pt for piece in _pieces(d) for pt in piece]
    assert len(points) == int(np.isfinite(y).sum())
    assert all(left - 0.06 <= px <= right + 0.06 and top - 0.06 <= py <= bottom + 0.06
               for px, py in points)  # fmt: skip
