"""The preview charts: convergence lines never cross the chart at a wrap, the
stability chart shades the unstable moments."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np
import pytest
from svg_markup import NS, plot_area
from svg_markup import path_pieces as _pieces

from gaitstudio.studio.preview import convergence_preview
from gaitstudio.studio.stability_preview import stability_preview
from gaitstudio.web_panels.charts import (
    CONVERGENCE_TITLE,
    STABILITY_TITLE,
    convergence_svg,
    stability_svg,
    wrapped_line,
)


def _paths(svg: str, cls: str) -> list[ET.Element]:
    return [p for p in ET.fromstring(svg).iter(f"{NS}path") if p.get("class") == cls]


def test_wrapped_line_breaks_only_at_wraps() -> None:
    t = np.arange(6.0)
    phase = np.array([5.5, 6.0, 0.2, 0.8, 6.1, 6.2])  # wraps forward, then backward
    x, y = wrapped_line(t, phase)
    assert np.flatnonzero(np.isnan(y)).tolist() == [2, 5]
    assert np.nanmax(np.abs(np.diff(y))) < math.pi  # no jump inside a piece
    assert x[np.isfinite(x)].tolist() == t.tolist()


def test_convergence_chart_has_a_line_and_targets_per_leg(library: Any) -> None:
    gait = library["tetrapod"]
    preview = convergence_preview(gait, seeds=(0,), cycles=2)
    svg = convergence_svg(preview, gait.legs)
    assert ET.fromstring(svg).get("aria-label") == CONVERGENCE_TITLE
    lines = _paths(svg, "series")
    assert [line.find(f"{NS}title").text for line in lines] == [f"leg {g}" for g in gait.legs]  # type: ignore[union-attr]
    assert len(_paths(svg, "markers")) == gait.num_legs
    plot_h = max(y for line in lines for p in _pieces(line.get("d", "")) for _, y in p)
    for line in lines:  # phases wrap 2pi -> 0: a gap, never a line down the chart
        for piece in _pieces(line.get("d", "")):
            ys = np.array([y for _, y in piece])
            assert len(ys) < 2 or np.abs(np.diff(ys)).max() < 0.5 * plot_h
    rules = [r for r in ET.fromstring(svg).iter(f"{NS}line") if r.get("class") == "rule"]
    coupled = preview.coupling_time_s[0]
    assert len(rules) == (coupled is not None)  # the time to couple, dotted
    # the targets: diamond k of leg i at (target time k, target phase k of leg i)
    left, top, width, height = plot_area(svg)
    first = _paths(svg, "markers")[1]  # leg 2
    top_x, top_y = (
        float(v) for v in re.match(r"M(-?[\d.]+),(-?[\d.]+)", first.get("d", "")).groups()
    )  # type: ignore[union-attr]
    t_end = float(preview.time_s[-1])
    y_lo, y_hi = -0.1, 2 * math.pi + 0.1
    assert (top_x - left) / width * t_end == pytest.approx(preview.target_times_s[0], abs=0.01)
    phase = y_hi - (top_y + 3.5 - top) / height * (y_hi - y_lo)  # the diamond's top is 3.5 px up
    assert phase == pytest.approx(preview.target_phases[0][1], abs=0.03)


def test_stability_chart_shades_unstable_moments(robot: Any, library: Any) -> None:
    from gaitstudio.gait.model import Gait

    # every left leg (1, 3, 5) swinging at once
    side = Gait(
        "side", np.array([[0.0, math.pi] * 3, [math.pi, 0.0] * 3]), 1.2, legs=robot.leg_names
    )
    bad = stability_preview(robot, side, samples=40, method="fast")  # no search: unstable
    kept = stability_preview(robot, side, samples=40)  # the controller keeps legs back
    assert bad.unstable_intervals and kept.kept_back_intervals and not kept.unstable_intervals
    kept_svg = stability_svg(kept)
    kept_bands = [r for r in ET.fromstring(kept_svg).iter(f"{NS}rect") if r.get("class") == "band"]
    assert len(kept_bands) == len(kept.kept_back_intervals)
    svg = stability_svg(bad)
    assert ET.fromstring(svg).get("aria-label") == STABILITY_TITLE
    root = ET.fromstring(svg)
    bands = [r for r in root.iter(f"{NS}rect") if r.get("class") == "band"]
    assert len(bands) == len(bad.unstable_intervals)
    left, _, width, _ = plot_area(svg)
    for band, (a, b) in zip(bands, bad.unstable_intervals, strict=True):  # x: % of the cycle
        x0 = (float(band.get("x", 0)) - left) / width
        assert x0 == pytest.approx(a, abs=0.005)
        assert float(band.get("width", 0)) / width == pytest.approx(b - a, abs=0.005)
    assert len(_paths(svg, "series")) == 2
    good = stability_preview(robot, library["wave"], samples=40)
    assert not good.unstable_intervals
    assert 'class="band"' not in stability_svg(good)


def test_a_zero_margin_rule_is_drawn_inside_the_range(robot: Any, library: Any) -> None:
    svg = stability_svg(stability_preview(robot, library["wave"], samples=24))
    root = ET.fromstring(svg)
    (rule,) = [r for r in root.iter(f"{NS}line") if r.get("class") == "rule"]
    _, top, _, height = plot_area(svg)
    # the range takes in 0 with a margin: the rule is strictly inside
    assert top < float(rule.get("y1", 0)) < top + height


def test_footfall_bars_are_the_stance_intervals_first_leg_on_top() -> None:
    from gaitstudio.gait.footfall import footfall_from_trace
    from gaitstudio.web_panels.charts import footfall_svg

    t = np.linspace(0.0, 2.0, 201)
    grounded = np.stack([t < 1.0, t >= 0.5], axis=1)  # a: down then up; b: up then down
    foot = footfall_from_trace(t, grounded, legs=("a", "b"), window=(0.8, 1.2))
    svg = footfall_svg(foot, "run <x>")
    root = ET.fromstring(svg)
    assert root.get("aria-label") == "run <x>"
    left, top, width, height = plot_area(svg)
    bars = [r for r in root.iter(f"{NS}rect") if r.get("class") == "bar"]
    assert len(bars) == 2
    start, span = foot.start_s, foot.duration_s

    def extent(bar: ET.Element) -> tuple[float, float, float]:
        x0 = (float(bar.get("x", 0)) - left) / width * span + start
        x1 = x0 + float(bar.get("width", 0)) / width * span
        return x0, x1, float(bar.get("y", 0)) - top

    (a0, a1, ya), (b0, b1, yb) = sorted((extent(b) for b in bars), key=lambda e: e[2])
    assert ya < yb < height  # leg a (first) drawn above leg b
    assert (a0, a1) == pytest.approx(foot.intervals_s[0][0], abs=0.02)
    assert (b0, b1) == pytest.approx(foot.intervals_s[1][0], abs=0.02)
    (band,) = [r for r in root.iter(f"{NS}rect") if r.get("class") == "band"]
    bx = (float(band.get("x", 0)) - left) / width * span + start
    assert bx == pytest.approx(0.8, abs=0.02) and band.get("stroke")  # the window, outlined
    texts = [e.text for e in root.iter(f"{NS}text")]
    assert "transition" in texts and "leg a" in texts and "leg b" in texts


def test_footfall_edge_cases_draw_without_errors() -> None:
    from gaitstudio.gait.footfall import Footfall
    from gaitstudio.web_panels.charts import footfall_svg

    same = Footfall(("a", "a"), (((0.0, 0.5),), ((0.5, 1.0),)), duration_s=1.0)
    root = ET.fromstring(footfall_svg(same, "dup"))
    ys = sorted({float(r.get("y", 0)) for r in root.iter(f"{NS}rect") if r.get("class") == "bar"})
    assert len(ys) == 2  # one row per leg, even with the same name
    empty = Footfall(("a",), ((),), duration_s=0.0, start_s=3.0, window=(3.0, 3.0))
    assert ET.fromstring(footfall_svg(empty, "empty")).get("aria-label") == "empty"
    odd = Footfall(
        ("a",), (((math.nan, 0.5),),), duration_s=math.inf, start_s=math.nan,
        window=(math.nan, 1.0),
    )  # fmt: skip
    svg = footfall_svg(odd, "odd")
    assert "nan" not in svg.lower() and ET.fromstring(svg) is not None


def test_a_convergence_without_targets_still_draws(library: Any) -> None:
    import dataclasses

    gait = library["wave"]
    preview = convergence_preview(gait, seeds=(0,), cycles=1)
    bare = dataclasses.replace(
        preview, target_times_s=np.zeros(0), target_phases=np.zeros((0, gait.num_legs)),
        target_keyframes=np.zeros(0, int),
    )  # fmt: skip
    svg = convergence_svg(bare, gait.legs)
    assert len(_paths(svg, "series")) == gait.num_legs


def test_the_switch_strip_has_a_bar_per_moment_coloured_by_safety_and_marks_now() -> None:
    from test_web_prediction import _strip

    from gaitstudio.web_panels.charts import STRIP_BEST, STRIP_SAFE, STRIP_UNSAFE, strip_svg

    strip = _strip()
    svg = strip_svg(strip, present_s=0.6 + 2 * strip.period_s)  # (wrapped into the cycle)
    fills = [r.get("fill") for r in ET.fromstring(svg).iter(f"{NS}rect")]
    assert fills.count(STRIP_BEST) == 1 and fills.count(STRIP_UNSAFE) == 1
    assert fills.count(STRIP_SAFE) == 22
    left, _top, width, _height = plot_area(svg)
    dotted = [
        float(line.get("x1", "nan"))
        for line in ET.fromstring(svg).iter(f"{NS}line")
        if line.get("stroke-dasharray") == "2,2"
    ]
    assert dotted == [pytest.approx(left + width * 0.6 / strip.period_s, abs=0.2)]
    assert "1/24 unsafe" in svg
