"""Phase circles as SVG: the errata's geometry, stacking, and escaping."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from svg_markup import NS
from svg_markup import parse as _parse

from gaitstudio.web_panels.circle_svg import (
    MIN_WIDTH_PX,
    UNIT_PX,
    live_circle_svg,
    phase_circles_svg,
    polar_px,
    stack_radii,
)

PI = math.pi


def _markers(svg: str) -> dict[str, tuple[float, float]]:
    """Leg label -> (cx, cy) [px] of every leg marker (the last one per label)."""
    out = {}
    for g in _parse(svg).iter(f"{NS}g"):
        circle, text = g.find(f"{NS}circle"), g.find(f"{NS}text")
        assert circle is not None and text is not None and text.text is not None
        out[text.text] = (float(circle.get("cx", "nan")), float(circle.get("cy", "nan")))
    return out


def _marker_list(svg: str) -> list[tuple[str, float, float]]:
    return [
        (g.find(f"{NS}text").text, float(g.find(f"{NS}circle").get("cx")),  # type: ignore[union-attr, arg-type]
         float(g.find(f"{NS}circle").get("cy")))  # type: ignore[union-attr, arg-type]
        for g in _parse(svg).iter(f"{NS}g")
    ]  # fmt: skip


def _outlines(svg: str) -> list[tuple[float, float, float]]:
    """(cx, cy, r) [px] of the phase circles' outlines (the unfilled circles)."""
    return [
        (float(c.get("cx", "nan")), float(c.get("cy", "nan")), float(c.get("r", "nan")))
        for c in _parse(svg).iter(f"{NS}circle")
        if c.get("fill") == "none"
    ]


def _centres(svg: str) -> list[tuple[float, float]]:
    return [(cx, cy) for cx, cy, _ in _outlines(svg)]


def _unit(svg: str) -> float:
    """The circles' radius [px] (one for all circles of a drawing)."""
    radii = {r for _, _, r in _outlines(svg)}
    assert len(radii) == 1
    return radii.pop()


def test_phases_go_counter_clockwise_from_liftoff_at_the_right() -> None:
    svg = phase_circles_svg([[0.0, PI / 2, PI, 3 * PI / 2]], ["a", "b", "c", "d"])
    ((cx, cy, r),) = _outlines(svg)
    pos = _markers(svg)
    assert pos["a"] == pytest.approx((cx + r, cy), abs=0.06)  # liftoff at the right
    assert pos["b"] == pytest.approx((cx, cy - r), abs=0.06)  # mid-swing on top (SVG y is down)
    assert pos["c"] == pytest.approx((cx - r, cy), abs=0.06)  # touchdown at the left
    assert pos["d"] == pytest.approx((cx, cy + r), abs=0.06)  # mid-stance at the bottom
    # a little past liftoff is above the right end, on its way to the top (ccw)
    x, y = polar_px(cx, cy, 1.0, 0.3, r)
    assert x < cx + r and y < cy


def test_swing_is_the_upper_half_disc() -> None:
    svg = phase_circles_svg([[0.0]], ["a"])
    paths = {p.get("fill", ""): p.get("d", "") for p in _parse(svg).iter(f"{NS}path")}
    swing = next(d for fill, d in paths.items() if "255,196,0" in fill)
    stance = next(d for fill, d in paths.items() if "80,80,80" in fill)
    ((cx, _),) = _centres(svg)
    for d in (swing, stance):  # both from the right end (liftoff) to the left
        start, arc = d.lstrip("M").split("A")
        assert float(start.split(",")[0]) > cx > float(arc.split()[4].split(",")[0])
    # "A rx,ry rotation large-arc sweep x,y": SVG's sweep 0 is counter-clockwise
    # on the screen (y down), i.e. over the top: swing; 1 under the bottom
    assert swing.split("A")[1].split()[3] == "0"
    assert stance.split("A")[1].split()[3] == "1"


def test_legs_at_the_same_phase_stack_on_its_spoke_and_circles_keep_apart() -> None:
    assert stack_radii([0.0, 1.0, 0.0, 2 * PI - 1e-9, None]) == pytest.approx(
        [1.0, 1.0, 0.6, 0.2, 1.0]  # 0 and 2pi share a spot; None stacks nothing
    )
    assert stack_radii([0.0, 0.15], tol_rad=0.2) == pytest.approx([1.0, 0.6])
    assert stack_radii([PI / 2] * 5) == pytest.approx([1.0, 0.6, 0.2, 1.4, 1.8])
    assert stack_radii([PI / 2, -3 * PI / 2]) == pytest.approx([1.0, 0.6])  # same phase
    # tripod: three legs at 0 right of K1's centre, three at pi left of K2's
    svg = phase_circles_svg([[0, PI, PI, 0, 0, PI], [PI, 0, 0, PI, PI, 0]], list("123456"))
    (c1x, c1y), (c2x, _) = _centres(svg)
    marks = _marker_list(svg)
    k1, k2 = marks[:6], marks[6:]
    k1_right = [x for leg, x, y in k1 if leg in "145"]
    assert all(x > c1x for x in k1_right) and len({round(x, 1) for x in k1_right}) == 3
    assert all(y == pytest.approx(c1y) for _, _, y in k1)
    k2_left = [x for leg, x, _ in k2 if leg in "145"]
    assert all(x < c2x for x in k2_left)
    assert min(k2_left) - max(k1_right) > 0.4 * _unit(svg)  # the stacks do not meet


def test_circles_are_as_big_as_a_row_allows() -> None:
    def width(svg: str) -> float:
        return float(_parse(svg).get("viewBox", "").split()[2])

    one, two = phase_circles_svg([[0.0]], ["a"]), phase_circles_svg([[0.0], [PI]], ["a"])
    six = phase_circles_svg([[0.0]] * 6, ["a"])
    assert _unit(one) == _unit(two) == UNIT_PX  # few circles: the largest size
    assert _unit(six) < UNIT_PX  # a full row of 3 fits the width
    assert width(six) == pytest.approx(MIN_WIDTH_PX)
    for svg in (one, two, six):
        assert width(svg) >= MIN_WIDTH_PX
        assert max(cx + r for cx, _, r in _outlines(svg)) <= width(svg)


def test_invalid_cells_are_left_out_and_rows_wrap() -> None:
    svg = phase_circles_svg(
        [[0.0, None, math.nan], [PI, PI, PI], [0.0, 0.0, 0.0], [1.0, 2.0, 3.0]],
        ["a", "b", "c"], times=[0.0, 0.25, 0.5, 0.75],
    )  # fmt: skip
    assert len(_marker_list(svg)) == 1 + 3 + 3 + 3
    centres = _centres(svg)
    assert len(centres) == 4 and centres[3][1] > centres[0][1]  # the 4th circle on row 2
    texts = [t.text for t in _parse(svg).iter(f"{NS}text")]
    assert "K4 (t=0.75)" in texts


def test_names_are_escaped_never_markup() -> None:
    evil = '<img src=x onerror="alert(1)">&'
    svg = phase_circles_svg([[0.0, 1.0]], [evil, "</svg><script>x</script>"], title=evil)
    root = _parse(svg)
    tags = {e.tag for e in root.iter()}
    assert tags <= {f"{NS}{t}" for t in ("svg", "text", "path", "circle", "line", "g", "title")}
    assert not any(k.lower().startswith("on") for e in root.iter() for k in e.attrib)
    texts = [t.text for t in root.iter(f"{NS}text")]
    tips = [t.text for t in root.iter(f"{NS}title")]
    assert evil in texts  # the title, as text
    assert texts.count("1") == 1 and texts.count("2") == 1  # long names: numbers in the markers
    assert any(evil in (tip or "") for tip in tips)  # ... and whole in the tooltips
    assert any("</svg><script>x</script>" in (tip or "") for tip in tips)
    assert root.get("aria-label") == evil
    live = live_circle_svg(np.array([0.0]), None, [evil], title=evil)
    assert "<img" not in live and _parse(live).get("aria-label") == evil
    short = _markers(phase_circles_svg([[0.0, 1.0]], ["L1", "R1"]))
    assert set(short) == {"L1", "R1"}  # names that fit are shown


def test_live_circle_stacks_close_legs_and_draws_targets_outside() -> None:
    svg = live_circle_svg(np.array([0.0, 0.05, 3.0]), np.zeros(3), ["a", "b", "c"])
    ((cx, cy, unit),) = _outlines(svg)
    r = {leg: math.hypot(x - cx, y - cy) / unit for leg, (x, y) in _markers(svg).items()}
    assert r == pytest.approx({"a": 1.0, "b": 0.6, "c": 1.0}, abs=0.01)
    targets = [c for c in _parse(svg).iter(f"{NS}circle") if c.get("class") == "target"]
    assert len(targets) == 3
    for t in targets:
        dist = math.hypot(float(t.get("cx", 0)) - cx, float(t.get("cy", 0)) - cy)
        assert dist / unit > 1.0 + 0.2
    assert _marker_list(live_circle_svg(None, None, ["a"])) == []
    assert len(_marker_list(live_circle_svg(np.array([0.0, math.nan]), None, ["a", "b"]))) == 1


_PHASE = st.one_of(st.none(), st.floats(-10.0, 10.0), st.just(math.nan))


@settings(max_examples=60, deadline=None)
@given(
    rows=st.lists(st.lists(_PHASE, min_size=1, max_size=6), min_size=1, max_size=7),
    names=st.lists(st.text(min_size=1, max_size=8), min_size=6, max_size=6),
)
def test_any_draft_gives_well_formed_svg_with_one_marker_per_phase(
    rows: list[list[float | None]], names: list[str]
) -> None:
    # XML 1.0 cannot carry most control characters at all, escaped or not
    names = ["".join(ch for ch in n if ch.isprintable()) or "?" for n in names]
    svg = phase_circles_svg(rows, names, title=names[0])
    marks = _marker_list(svg)
    expected = sum(
        1 for row in rows for p in row[: len(names)] if p is not None and math.isfinite(p)
    )
    assert len(marks) == expected
    assert len(_centres(svg)) == len(rows)
