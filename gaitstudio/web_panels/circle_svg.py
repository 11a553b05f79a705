"""Phase circles like the paper's Fig. 2, drawn as inline SVG.

Pure functions: phases in, an SVG document (a string) out. The panel shows
it with viser's ``add_html``; the browser parses ~2-6 kB of markup where a
Plotly figure cost it a ``Plotly.react`` (tens of ms a redraw with software
rendering, four times a second for the live circle).

Conventions (paper ERRATA): a phase theta is drawn at angle theta on a unit
circle, counter-clockwise, phase 0 (liftoff) at the right, so the upper half
is swing [0, pi] and the lower half stance [pi, 2pi]. SVG's y axis points
down, so a point of the unit circle is drawn at (cx + R cos theta,
cy - R sin theta). Legs at the same phase stack along its spoke so that
every leg shows. Every text (titles, leg names) is escaped: gait and leg
names come from files and browsers, and the markup goes into the page as is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gaitstudio.gait.model import format_phase
from gaitstudio.web_panels import FloatArray
from gaitstudio.web_panels.figures import leg_color
from gaitstudio.web_panels.svg import attr, document, num, text, tooltip

#: Circles per row of the keyframe phase-circle figure.
CIRCLES_PER_ROW: int = 3
#: Gap between the outermost markers of neighbouring phase circles (unit radius).
CIRCLE_GAP: float = 0.55
#: Radial step between legs drawn at the same phase (unit radius; about a
#: marker's width at the panel's usual size).
STACK_STEP: float = 0.4
#: Legs at one phase fill these radii first (inward, on the phase's own
#: spoke, so the circles stay compact), then further out one step each.
_INNER_SLOTS: tuple[float, ...] = (1.0, 0.6, 0.2)
#: Live phases closer than this share a spot and are stacked [rad] (a marker's width).
LIVE_STACK_TOL_RAD: float = 0.2
#: The largest circle radius [px of the SVG's own coordinates]; with fewer
#: circles than fill a row at this size they are drawn this big, else
#: smaller, so that a row fits MIN_WIDTH_PX (the SVG is then scaled to the
#: panel's width, text and markers with it).
UNIT_PX: float = 58.0
#: The live circle's radius [px].
LIVE_UNIT_PX: float = 46.0
_TITLE_PX = 22.0  # band above the circles for the title
_NOTE_PX = 16.0  # band below them for the legend line
_LABEL_PX = 14.0  # circle label ("K1") above each circle
#: The narrowest drawing [px]: room for the title and the legend line.
MIN_WIDTH_PX: float = 300.0
_SWING_FILL = "rgba(255,196,0,0.16)"
_STANCE_FILL = "rgba(80,80,80,0.09)"
_OUTLINE = "rgba(90,90,90,0.6)"
_NOTE_STYLE = "font-size:9px;fill:#666"


def stack_radii(phases: Sequence[float | None], tol_rad: float = 1e-6) -> list[float]:
    """Marker radius per leg, so that legs at the same phase all show: the
    first on the circle (1), the next ones inward on the same spoke (0.6,
    0.2), then outward (1.4, 1.8, ...), counting the earlier legs within
    ``tol_rad`` of its phase (wrapped: 0 and 2pi share a spot). The angle
    stays the phase. None (an invalid cell) gets radius 1 and stacks
    nothing."""
    radii: list[float] = []
    for i, phase in enumerate(phases):
        if phase is None or not math.isfinite(phase):
            radii.append(1.0)
            continue
        same = 0
        for other in phases[:i]:
            if other is None or not math.isfinite(other):
                continue
            gap = abs((float(phase) - float(other) + math.pi) % (2 * math.pi) - math.pi)
            same += gap < tol_rad
        if same < len(_INNER_SLOTS):
            radii.append(_INNER_SLOTS[same])
        else:
            radii.append(1.0 + STACK_STEP * (same - len(_INNER_SLOTS) + 1))
    return radii


def polar_px(
    cx: float, cy: float, radius: float, phase: float, unit_px: float = UNIT_PX
) -> tuple[float, float]:
    """SVG position [px] of ``phase`` [rad] at ``radius`` (circle radii of
    ``unit_px`` [px]) around the centre (cx, cy) [px]: counter-clockwise on
    screen (SVG's y points down)."""
    return cx + unit_px * radius * math.cos(phase), cy - unit_px * radius * math.sin(phase)


def _circle_background(cx: float, cy: float, r: float) -> str:
    """Swing (upper) and stance (lower) half-discs and the outline of a
    circle of radius ``r`` [px]."""
    left, right = num(cx - r), num(cx + r)
    arc = f'A{num(r)},{num(r)} 0 0 {{sweep}} {left},{num(cy)}Z"'
    swing = f'<path d="M{right},{num(cy)} ' + arc.format(sweep=0) + f' fill="{_SWING_FILL}"/>'
    stance = f'<path d="M{right},{num(cy)} ' + arc.format(sweep=1) + f' fill="{_STANCE_FILL}"/>'
    outline = (
        f'<circle cx="{num(cx)}" cy="{num(cy)}" r="{num(r)}" fill="none" '
        f'stroke="{_OUTLINE}" stroke-width="1"/>'
        f'<line x1="{left}" y1="{num(cy)}" x2="{right}" y2="{num(cy)}" '
        f'stroke="{_OUTLINE}" stroke-width="0.5"/>'
    )
    return swing + stance + outline


def _marker(x: float, y: float, color: str, label: str, tip: str, size_px: float) -> str:
    """A filled leg marker of radius ``size_px`` with its name inside and a hover tooltip."""
    font = min(9.0, 1.4 * size_px)
    return (
        f'<g class="leg">{tooltip(tip)}'
        f'<circle cx="{num(x)}" cy="{num(y)}" r="{num(size_px)}" fill="{attr(color)}" '
        f'stroke="white" stroke-width="1"/>'
        + text(x, y + font / 3.0, label, f"font-size:{font:.1f}px;fill:white", "middle")
        + "</g>"
    )


def _document(width: float, height: float, body: list[str], title: str, note: str) -> str:
    return document(width, height, title, [*body, text(6.0, height - 4.0, note, _NOTE_STYLE)])


def _phase_text(phase: float) -> str:
    return format_phase(float(phase) % (2 * math.pi))


def marker_label(index: int, leg: str) -> str:
    """The text inside leg ``index``'s marker: its name when that fits (two
    characters), else its number from 1 (the tooltip names it)."""
    return leg if len(leg) <= 2 else str(index + 1)


def phase_circles_svg(
    keyframes: Sequence[Sequence[float | None]],
    legs: Sequence[str],
    title: str = "Keyframes",
    times: Sequence[float] | None = None,
) -> str:
    """One phase circle per keyframe (paper Fig. 2), each leg a coloured marker.

    Args:
        keyframes: M rows of N phases [rad]; None for a cell that is not a
            valid phase (drawn as nothing).
        legs: the N leg names (marker text and tooltips).
        title: figure title.
        times: optional M cycle fractions, shown in the circle labels.
    """
    m = len(keyframes)
    cols = max(1, min(CIRCLES_PER_ROW, m))
    rows = max(1, math.ceil(m / cols))
    radii = [stack_radii([*row][: len(legs)]) for row in keyframes]
    reach = max([1.0, *(r for row in radii for r in row)])  # outermost marker
    span = 2.0 * reach + CIRCLE_GAP  # stacks of neighbouring circles never meet
    unit = min(UNIT_PX, MIN_WIDTH_PX / (cols * span))
    cell = unit * span
    marker = min(6.5, 0.2 * unit)  # [px]; tall stacks shrink the circles: markers keep apart
    row_h = cell + _LABEL_PX
    width = max(cols * cell, MIN_WIDTH_PX)
    left = 0.5 * (width - cols * cell)  # the circles centred
    height = _TITLE_PX + rows * row_h + _NOTE_PX
    body: list[str] = []
    for k, row in enumerate(keyframes):
        cx = left + (k % cols + 0.5) * cell
        cy = _TITLE_PX + (k // cols) * row_h + _LABEL_PX + 0.5 * cell
        label = f"K{k + 1}"
        if times is not None and k < len(times):
            label += f" (t={float(times[k]):.3g})"
        top = cy - unit * reach - 10.5  # above a marker at the top
        body.append(text(cx, top, label, "font-size:11px;fill:#333", "middle"))
        body.append(_circle_background(cx, cy, unit))
        for i, leg in enumerate(legs):
            phase = row[i] if i < len(row) else None
            if phase is None or not math.isfinite(phase):
                continue
            x, y = polar_px(cx, cy, radii[k][i], float(phase), unit)
            tip = f"keyframe {k + 1}, leg {leg}: {_phase_text(phase)}"
            body.append(_marker(x, y, leg_color(i), marker_label(i, str(leg)), tip, marker))
    note = "upper half: swing, lower: stance; 0 = liftoff at the right, ccw"
    return _document(width, height, body, title, note)


def live_circle_svg(
    phases: FloatArray | None,
    target_phases: FloatArray | None,
    legs: Sequence[str],
    title: str = "Oscillators now",
) -> str:
    """The oscillators' current phases (filled, legs within
    :data:`LIVE_STACK_TOL_RAD` stacked) and their targets (hollow, outside
    the stacks)."""
    reach = 1.0
    radii: list[float] = []
    shown: list[float] = []
    if phases is not None:
        shown = [float(p) for p in np.asarray(phases, dtype=float)[: len(legs)]]
        radii = stack_radii(shown, LIVE_STACK_TOL_RAD)
        reach = max([1.0, *radii])
    out = reach + 0.3
    unit = LIVE_UNIT_PX
    size = unit * 2.0 * (out + 0.3)
    width = max(size, MIN_WIDTH_PX)
    cx, cy = 0.5 * width, _TITLE_PX + 0.5 * size
    body = [_circle_background(cx, cy, unit)]
    if target_phases is not None:
        for i, phase in enumerate(np.asarray(target_phases, dtype=float)[: len(legs)]):
            if not math.isfinite(phase):
                continue
            x, y = polar_px(cx, cy, out, float(phase), unit)
            body.append(
                f'<circle class="target" cx="{num(x)}" cy="{num(y)}" r="4" fill="white" '
                f'stroke="{attr(leg_color(i))}" stroke-width="2"/>'
            )
    for i, (leg, theta, radius) in enumerate(zip(legs, shown, radii, strict=False)):
        if not math.isfinite(theta):
            continue
        x, y = polar_px(cx, cy, radius, theta, unit)
        tip = f"leg {leg}: {theta % (2 * math.pi):.2f} rad"
        body.append(_marker(x, y, leg_color(i), marker_label(i, str(leg)), tip, 7.5))
    note = "filled: oscillator now; hollow: its target keyframe"
    return _document(width, size + _TITLE_PX + _NOTE_PX, body, title, note)


__all__ = [
    "CIRCLES_PER_ROW",
    "CIRCLE_GAP",
    "LIVE_STACK_TOL_RAD",
    "LIVE_UNIT_PX",
    "MIN_WIDTH_PX",
    "STACK_STEP",
    "UNIT_PX",
    "live_circle_svg",
    "marker_label",
    "phase_circles_svg",
    "polar_px",
    "stack_radii",
]
