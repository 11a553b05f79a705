"""The SVG line charts: ticks, gaps, clamping, escaping, well-formed output."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from svg_markup import NS, plot_area
from svg_markup import parse as _parse
from svg_markup import path_pieces as _pieces

from gaitstudio.web_panels.chart_svg import (
    Axis,
    Band,
    LegendEntry,
    Line,
    Markers,
    Rect,
    Rule,
    chart_svg,
    nice_ticks,
    placeholder_svg,
)


def _frame(svg: str) -> tuple[float, float, float, float]:
    """(left, top, right, bottom) [px] of the plot area."""
    left, top, width, height = plot_area(svg)
    return left, top, left + width, top + height


def test_nice_ticks_are_round_and_inside() -> None:
    assert [v for v, _ in nice_ticks(0.0, 100.0)] == [0, 20, 40, 60, 80, 100]
    assert [t for _, t in nice_ticks(0.0, 3.6)] == ["0", "1", "2", "3"]
    assert [t for _, t in nice_ticks(-0.031, 0.52)] == ["0.0", "0.1", "0.2", "0.3", "0.4", "0.5"]
    assert [t for _, t in nice_ticks(0.0, 0.01)][:3] == ["0.000", "0.002", "0.004"]
    labels = [t for _, t in nice_ticks(0.0, 1.0, count=4)]
    assert labels == ["0.00", "0.25", "0.50", "0.75", "1.00"]  # 2.5 x 10^k: one more decimal
    assert [t for _, t in nice_ticks(0.0233, 2.88)] == ["0.5", "1.0", "1.5", "2.0", "2.5"]
    assert [t for _, t in nice_ticks(-7.0, -3.0)] == ["-7", "-6", "-5", "-4", "-3"]
    assert len(nice_ticks(0.0, 2.5e-5)) == 6  # 5 x 1e-6 steps, not missed by rounding
    assert len(nice_ticks(-1e308, 1e308)) == 2 and len(nice_ticks(0.0, 5e-324)) == 2  # the ends


@settings(max_examples=300, deadline=None)
@given(
    lo=st.floats(-1e6, 1e6),
    span=st.floats(1e-6, 1e6),
    count=st.integers(2, 8),
)
def test_nice_ticks_property(lo: float, span: float, count: int) -> None:
    hi = lo + span
    assume(hi > lo)
    ticks = nice_ticks(lo, hi, count)
    values = [v for v, _ in ticks]
    assert 2 <= len(ticks) <= count + 1
    tol = 1e-9 * max(span, abs(lo), abs(hi))
    assert all(lo - tol <= v <= hi + tol for v in values)
    steps = np.diff(values)
    rounding = 1e-12 * max(abs(lo), abs(hi), 1.0) / steps[0]  # float spacing at this size
    assert np.allclose(steps, steps[0], rtol=1e-6 + rounding)  # evenly spaced
    mantissa = steps[0] / 10.0 ** math.floor(math.log10(steps[0]) + 1e-9)
    assert any(
        math.isclose(mantissa, m, rel_tol=1e-6 + rounding) for m in (1.0, 2.0, 2.5, 5.0, 10.0)
    )
    labels = [t for _, t in ticks]
    assert len({len(t.split(".")[-1]) if "." in t else 0 for t in labels}) == 1  # alike
    assert all(
        float(t) == pytest.approx(v, abs=0.5 * steps[0])
        for t, v in zip(labels, values, strict=True)
    )
    assert not any(t.startswith("-0") and float(t) == 0.0 for t in labels)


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


_EVIL = '"/><img src=x onerror="alert(1)"><script>x</script>'


def _assert_inert(svg: str) -> ET.Element:
    """Only drawing elements, no event-handler attributes, nothing unescaped."""
    root = _parse(svg)
    allowed = {"svg", "text", "path", "line", "rect", "title"}
    assert {e.tag.removeprefix(NS) for e in root.iter()} <= allowed
    assert not any(k.lower().startswith("on") for e in root.iter() for k in e.attrib)
    assert "<img" not in svg and "<script" not in svg
    return root


def test_every_text_and_colour_is_escaped() -> None:
    svg = chart_svg(
        _EVIL, Axis(0.0, 1.0, _EVIL, ((0.5, _EVIL),)), Axis(0.0, 1.0, _EVIL, ((0.5, _EVIL),)),
        rects=[Rect(0.1, 0.2, 0.1, 0.2, _EVIL)],
        lines=[Line(np.zeros(2), np.zeros(2), _EVIL, dash=_EVIL, label=_EVIL)],
        markers=[Markers(np.zeros(1), np.zeros(1), _EVIL, label=_EVIL)],
        bands=[Band(0.1, 0.3, _EVIL, label=_EVIL, stroke=_EVIL),
               Band(0.4, 0.5, _EVIL, above=True, stroke=_EVIL)],
        rules=[Rule(0.5, True, _EVIL, dash=_EVIL)],
        legend=[LegendEntry(_EVIL, _EVIL, _EVIL)], note=_EVIL,
    )  # fmt: skip
    root = _assert_inert(svg)
    assert root.get("aria-label") == _EVIL
    texts = [t.text for t in root.iter(f"{NS}text")] + [t.text for t in root.iter(f"{NS}title")]
    assert texts.count(_EVIL) >= 6  # axis titles, labels, tooltips, note: as text
    assert _parse(placeholder_svg(_EVIL)).get("aria-label") == _EVIL
    _assert_inert(placeholder_svg(_EVIL, _EVIL))


def test_non_finite_shapes_are_left_out() -> None:
    svg = chart_svg(
        "t", Axis(0.0, 1.0), Axis(0.0, 1.0),
        rects=[Rect(math.nan, 0.2, 0.0, 1.0, "#000"), Rect(0.1, 0.2, 0.0, 1.0, "#000")],
        bands=[Band(0.1, math.inf, "#f00")], rules=[Rule(math.nan, True, "#000")],
    )  # fmt: skip
    assert "nan" not in svg.lower() and "inf" not in svg.lower()
    root = _parse(svg)
    assert len([r for r in root.iter(f"{NS}rect") if r.get("class") == "bar"]) == 1
    assert not [r for r in root.iter(f"{NS}rect") if r.get("class") == "band"]
    assert not [r for r in root.iter(f"{NS}line") if r.get("class") == "rule"]


def test_long_titles_and_labels_are_shortened_with_the_whole_as_tooltip() -> None:
    long = "x" * 120
    svg = chart_svg(long, Axis(0.0, 1.0), Axis(0.0, 1.0, ticks=((0.5, "leg " + long),)))
    root = _parse(svg)
    texts = [t for t in root.iter(f"{NS}text")]
    heading = next(t for t in texts if t.get("y") == "15.0")
    tip = heading.find(f"{NS}title")
    assert tip is not None and tip.text == long  # the whole title as the tooltip
    shown = tip.tail or ""  # the text after the tooltip element
    assert shown.endswith("…") and len(shown) < 60
    left, _, _, _ = _frame(svg)
    assert left <= 0.4 * 320.0 + 1e-9  # the labels' margin is capped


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


def test_tick_labels_at_the_edges_stay_inside_the_chart() -> None:
    """A long label on the last (or first) x tick is aligned inward, not cut."""
    svg = chart_svg("t", Axis(0.0, 3e5), Axis(0.0, 1.0), width_px=320.0)
    _left, _top, _right, bottom = _frame(svg)
    labels = [  # the x tick labels: the row just under the plot area
        t
        for t in _parse(svg).iter(f"{NS}text")
        if t.text and bottom + 6 < float(t.get("y", 0)) < bottom + 15
    ]
    anchors = {t.text: t.get("text-anchor", "start") for t in labels}
    assert anchors["300000"] == "end"  # centred, it would overrun the right edge
    assert all(a == "middle" for k, a in anchors.items() if k != "300000")
    narrow = chart_svg("t", Axis(-1e5, 0.0), Axis(0.0, 1.0), width_px=320.0)
    first = next(t for t in _parse(narrow).iter(f"{NS}text") if t.text == "-100000")
    assert first.get("text-anchor") == "middle"  # the left margin has room for it
    # a label longer than the left margin, on the first tick: aligned to start
    wide = chart_svg(
        "t", Axis(0.0, 1.0, ticks=((0.0, "a long first label"), (1.0, "1"))), Axis(0.0, 1.0)
    )
    label = next(t for t in _parse(wide).iter(f"{NS}text") if t.text == "a long first label")
    assert label.get("text-anchor") == "start"
