"""Small line charts as inline SVG, for the editor's previews.

Pure functions: series in, an SVG document (a string) out, shown with
viser's ``add_html``. Written here rather than taken from a plotting
library because of the two that viser offers,

- Plotly costs the page's main thread hundreds of ms per redraw with
  software rendering (``Plotly.react`` of a 12-trace figure), on every edit;
- uPlot gets its data as typed arrays, which cannot hold its gap marker
  (``null``; a NaN is bridged, uPlot issues #996 and #1045), and the phase
  lines need a gap wherever a phase wraps from 2pi to 0.

What is drawn: an x and a y axis with ticks and grid lines, rectangles
(bars), lines (a non-finite x or y starts a new piece), open diamond
markers, vertical bands (optionally labelled, under or over the data),
horizontal and vertical rules, a legend row and a note at the bottom
right. Values outside the axis ranges are clamped to the plot's edge.
Every text is escaped.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitstudio.web_panels import FloatArray
from gaitstudio.web_panels.svg import attr, document, num, shortened, text, tooltip

_LEFT, _RIGHT, _TOP, _BOTTOM = 44.0, 10.0, 26.0, 30.0  # plot margins [px]
_LEGEND_PX = 16.0  # legend row height [px]
_GRID = "#e6e6e6"
_AXIS = "#888"


@dataclass(frozen=True)
class Axis:
    """An axis from ``lo`` to ``hi`` (``hi > lo``); ``ticks`` as (value,
    label) pairs, or None for about five round ones."""

    lo: float
    hi: float
    title: str = ""
    ticks: tuple[tuple[float, str], ...] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.hi > self.lo):
            raise ValueError(f"axis range must be finite with hi > lo, got {self.lo}, {self.hi}")


@dataclass(frozen=True)
class Line:
    """A polyline; a non-finite x or y breaks it. ``dash``: SVG dash array."""

    x: FloatArray
    y: FloatArray
    color: str
    width: float = 1.5
    dash: str | None = None
    label: str = ""


@dataclass(frozen=True)
class Markers:
    """Open diamonds at (x, y) (non-finite points skipped)."""

    x: FloatArray
    y: FloatArray
    color: str
    label: str = ""
    size_px: float = 3.5


@dataclass(frozen=True)
class Band:
    """A vertical band over the plot's height, from x0 to x1; ``above``:
    drawn over the data (with an outline), else under it; ``label`` at its
    top left."""

    x0: float
    x1: float
    fill: str
    label: str = ""
    above: bool = False
    stroke: str | None = None


@dataclass(frozen=True)
class Rect:
    """A filled rectangle in data coordinates (a bar)."""

    x0: float
    x1: float
    y0: float
    y1: float
    fill: str


@dataclass(frozen=True)
class Rule:
    """A horizontal (y = value) or vertical (x = value) line across the plot."""

    value: float
    horizontal: bool
    color: str
    dash: str | None = None
    width: float = 1.0


@dataclass(frozen=True)
class LegendEntry:
    """A legend swatch: a short line of ``color`` (dashed if ``dash``)."""

    label: str
    color: str
    dash: str | None = None


#: Tick steps are these times a power of ten.
_NICE = (1.0, 2.0, 2.5, 5.0)


def _tick_count(lo: float, hi: float, step: float) -> int:
    return math.floor(hi / step + 1e-9) - math.ceil(lo / step - 1e-9) + 1


def nice_ticks(lo: float, hi: float, count: int = 5) -> tuple[tuple[float, str], ...]:
    """Round ticks within [lo, hi]: the finest step of 1, 2, 2.5 or 5 times a
    power of ten that gives at most ``count + 1`` of them (so about
    ``count``, never fewer than 2 for a step that fits twice), labelled with
    the decimals the step needs, all alike. A range too narrow or too wide
    for round numbers (span < 1e-12 of its size, or not finite) gets its
    two ends."""
    span = hi - lo
    size = max(abs(lo), abs(hi), 1e-300)
    if not (math.isfinite(span) and span > 1e-12 * size and span > 1e-300):
        return ((lo, f"{lo:.3g}"), (hi, f"{hi:.3g}"))
    power = 10.0 ** (math.floor(math.log10(span / max(1, count))) - 1)
    steps = (m * power * 10.0**e for e in range(4) for m in _NICE)
    step = next(st for st in steps if _tick_count(lo, hi, st) <= count + 1)
    decimals = max(0, -math.floor(math.log10(step) + 1e-9))
    if round(step * 10.0**decimals, 6) % 1:  # 2.5 x 10^k needs one more
        decimals += 1
    first = math.ceil(lo / step - 1e-9)
    return tuple(
        ((first + j) * step, f"{(first + j) * step:.{decimals}f}")
        for j in range(_tick_count(lo, hi, step))
    )


def _dash(dash: str | None) -> str:
    return f' stroke-dasharray="{attr(dash)}"' if dash else ""


class _Frame:
    """The plot area [px] and the data -> px maps."""

    def __init__(self, x: Axis, y: Axis, width: float, height: float) -> None:
        self.x, self.y = x, y
        self.x_ticks = x.ticks if x.ticks is not None else nice_ticks(x.lo, x.hi)
        self.y_ticks = y.ticks if y.ticks is not None else nice_ticks(y.lo, y.hi)
        # room for the longest y tick label (~5 px a character at 9 px), capped
        longest = max((len(label) for _, label in self.y_ticks), default=0)
        left = _LEFT + max(0.0, 5.0 * longest - 24.0)
        self.left, self.right = min(left, 0.4 * width), width - _RIGHT
        self.top, self.bottom = _TOP, height - _BOTTOM

    def px(self, x: FloatArray) -> FloatArray:
        v = np.clip(np.asarray(x, float), self.x.lo, self.x.hi)
        return self.left + (v - self.x.lo) / (self.x.hi - self.x.lo) * (self.right - self.left)

    def py(self, y: FloatArray) -> FloatArray:
        v = np.clip(np.asarray(y, float), self.y.lo, self.y.hi)
        return self.bottom - (v - self.y.lo) / (self.y.hi - self.y.lo) * (self.bottom - self.top)


def _path_data(frame: _Frame, x: FloatArray, y: FloatArray) -> str:
    """SVG path data of a polyline, a new piece after every non-finite point."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.shape != y.shape:
        raise ValueError(f"x and y differ in shape: {x.shape} != {y.shape}")
    ok = np.isfinite(x) & np.isfinite(y)
    idx = np.flatnonzero(ok)
    starts = np.ones(len(idx), bool)  # a point after a gap (or the first) moves the pen
    starts[1:] = np.diff(idx) > 1
    xs, ys = frame.px(x[idx]).tolist(), frame.py(y[idx]).tolist()
    return "".join(
        f"{'M' if first else 'L'}{px:.1f},{py:.1f}"
        for first, px, py in zip(starts.tolist(), xs, ys, strict=True)
    )


def _x_anchor(frame: _Frame, px: float, label: str) -> str:
    """Centre an x tick label on its tick, unless that would cut it at the
    chart's edge (~5 px a character at 9 px): then align it inward."""
    half = 2.5 * len(label)
    if px + half > frame.right + _RIGHT:
        return "end"
    if px - half < 0.0:
        return "start"
    return "middle"


def _axes(frame: _Frame) -> list[str]:
    out: list[str] = []
    x, y = frame.x, frame.y
    for value, label in frame.x_ticks:
        if not x.lo - 1e-12 <= value <= x.hi + 1e-12:
            continue
        px = float(frame.px(np.array(value)))
        out.append(
            f'<line x1="{num(px)}" y1="{num(frame.top)}" x2="{num(px)}" y2="{num(frame.bottom)}" '
            f'stroke="{_GRID}" stroke-width="1"/>'
        )
        anchor = _x_anchor(frame, px, label)
        out.append(text(px, frame.bottom + 11.0, label, "font-size:9px;fill:#444", anchor))
    for value, label in frame.y_ticks:
        if not y.lo - 1e-12 <= value <= y.hi + 1e-12:
            continue
        py = float(frame.py(np.array(value)))
        out.append(
            f'<line x1="{num(frame.left)}" y1="{num(py)}" x2="{num(frame.right)}" y2="{num(py)}" '
            f'stroke="{_GRID}" stroke-width="1"/>'
        )
        short = shortened(label, frame.left - 6.0, 5.0)
        tip = label if short != label else ""
        out.append(text(frame.left - 4.0, py + 3.0, short, "font-size:9px;fill:#444", "end", tip))
    out.append(
        f'<rect x="{num(frame.left)}" y="{num(frame.top)}" width="{num(frame.right - frame.left)}" '
        f'height="{num(frame.bottom - frame.top)}" fill="none" stroke="{_AXIS}" stroke-width="1"/>'
    )
    if x.title:
        mid = 0.5 * (frame.left + frame.right)
        out.append(text(mid, frame.bottom + 23.0, x.title, "font-size:10px;fill:#333", "middle"))
    if y.title:
        cy = 0.5 * (frame.top + frame.bottom)
        rotated = f"translate(10,{num(cy)}) rotate(-90)"
        out.append(text(0.0, 0.0, y.title, "font-size:10px;fill:#333", "middle", transform=rotated))
    return out


def _legend(entries: Sequence[LegendEntry], y: float, width: float) -> list[str]:
    out: list[str] = []
    x = 8.0
    for entry in entries:
        if x + 20.0 + 5.0 * len(entry.label) > width:
            break  # no room: the tooltips still name every line
        out.append(
            f'<line x1="{num(x)}" y1="{num(y - 3)}" x2="{num(x + 14)}" y2="{num(y - 3)}" '
            f'stroke="{attr(entry.color)}" stroke-width="2"{_dash(entry.dash)}/>'
        )
        out.append(text(x + 17.0, y, entry.label, "font-size:9px;fill:#333"))
        x += 22.0 + 5.0 * len(entry.label)
    return out


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _band(frame: _Frame, band: Band) -> str:
    if not _finite(band.x0, band.x1):
        return ""
    x0, x1 = frame.px(np.array([band.x0, band.x1])).tolist()
    stroke = f' stroke="{attr(band.stroke)}" stroke-width="1"' if band.stroke else ""
    out = (
        f'<rect class="band" x="{num(min(x0, x1))}" y="{num(frame.top)}" '
        f'width="{num(abs(x1 - x0))}" height="{num(frame.bottom - frame.top)}" '
        f'fill="{attr(band.fill)}"{stroke}/>'
    )
    if band.label:
        color = band.stroke or "#444"
        out += text(min(x0, x1) + 2.0, frame.top - 3.0, band.label, f"font-size:9px;fill:{color}")
    return out


def chart_svg(
    title: str,
    x: Axis,
    y: Axis,
    *,
    rects: Sequence[Rect] = (),
    lines: Sequence[Line] = (),
    markers: Sequence[Markers] = (),
    bands: Sequence[Band] = (),
    rules: Sequence[Rule] = (),
    legend: Sequence[LegendEntry] = (),
    note: str = "",
    width_px: float = 320.0,
    height_px: float = 200.0,
) -> str:
    """A line chart as an SVG document, scaled to the panel's width.

    ``height_px`` is the chart's height without the legend row; the plot
    area is what is left inside fixed margins. Lines get class ``series``
    (and a tooltip with their label), markers ``markers``, rectangles
    ``bar``, bands ``band``.
    """
    height = height_px + (_LEGEND_PX if legend else 0.0)
    frame = _Frame(x, y, width_px, height_px)
    body = [_band(frame, band) for band in bands if not band.above]
    body += _axes(frame)
    for rect in rects:
        if not _finite(rect.x0, rect.x1, rect.y0, rect.y1):
            continue
        x0, x1 = frame.px(np.array([rect.x0, rect.x1])).tolist()
        y0, y1 = frame.py(np.array([rect.y0, rect.y1])).tolist()
        body.append(
            f'<rect class="bar" x="{num(min(x0, x1))}" y="{num(min(y0, y1))}" '
            f'width="{num(abs(x1 - x0))}" height="{num(abs(y1 - y0))}" '
            f'fill="{attr(rect.fill)}"/>'
        )
    for rule in rules:
        if not _finite(rule.value):
            continue
        if rule.horizontal:
            p = float(frame.py(np.array(rule.value)))
            coords = (frame.left, p, frame.right, p)
        else:
            p = float(frame.px(np.array(rule.value)))
            coords = (p, frame.top, p, frame.bottom)
        x1, y1, x2, y2 = (num(c) for c in coords)
        body.append(
            f'<line class="rule" x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}" '
            f'stroke="{attr(rule.color)}" stroke-width="{rule.width:g}"{_dash(rule.dash)}/>'
        )
    for line in lines:
        d = _path_data(frame, line.x, line.y)
        tip = tooltip(line.label)
        body.append(
            f'<path class="series" d="{d}" fill="none" stroke="{attr(line.color)}" '
            f'stroke-width="{line.width:g}" stroke-linejoin="round"{_dash(line.dash)}>{tip}</path>'
        )
    for group in markers:
        mx, my = np.asarray(group.x, float), np.asarray(group.y, float)
        ok = np.isfinite(mx) & np.isfinite(my)
        s = group.size_px
        d = "".join(
            f"M{px:.1f},{py - s:.1f}l{s:.1f},{s:.1f}l{-s:.1f},{s:.1f}l{-s:.1f},{-s:.1f}Z"
            for px, py in zip(frame.px(mx[ok]).tolist(), frame.py(my[ok]).tolist(), strict=True)
        )
        tip = tooltip(group.label)
        body.append(
            f'<path class="markers" d="{d}" fill="white" stroke="{attr(group.color)}" '
            f'stroke-width="1.2">{tip}</path>'
        )
    body += [_band(frame, band) for band in bands if band.above]
    if legend:
        body += _legend(legend, height - 5.0, width_px)
    if note:  # bottom right, beside the x axis title (the title fills the top)
        body.append(text(frame.right, frame.bottom + 23.0, note, "font-size:9px;fill:#666", "end"))
    return document(width_px, height, title, body)


def placeholder_svg(title: str, note: str = "computing...", height_px: float = 120.0) -> str:
    """A chart's place before its first data: the title and a note."""
    body = [text(160.0, 0.5 * height_px + 8.0, note, "font-size:10px;fill:#888", "middle")]
    return document(320.0, height_px, title, body)


__all__ = [
    "Axis",
    "Band",
    "LegendEntry",
    "Line",
    "Markers",
    "Rect",
    "Rule",
    "chart_svg",
    "nice_ticks",
    "placeholder_svg",
]
