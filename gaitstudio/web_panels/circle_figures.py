"""Phase circles like the paper's Fig. 2: one per keyframe, and a live one.

Pure functions: phases in, a plain :class:`~gaitstudio.web_panels.figures.Figure` out (built by
:func:`~gaitstudio.web_panels.figures.make_figure`). Conventions (paper
ERRATA): a phase theta is drawn at angle theta on a unit circle,
counter-clockwise, phase 0 (liftoff) at the right, so the upper half is
swing [0, pi] and the lower half stance [pi, 2pi]. Legs at the same phase
stack along its spoke so that every leg shows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from gaitstudio.web_panels import FloatArray
from gaitstudio.web_panels.figures import FONT, Figure, leg_color, make_figure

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
_SWING_FILL = "rgba(255, 196, 0, 0.13)"
_STANCE_FILL = "rgba(80, 80, 80, 0.07)"


def _half_disc(cx: float, cy: float, upper: bool, samples: int = 25) -> tuple[list[float], ...]:
    a = np.linspace(0.0, math.pi, samples) if upper else np.linspace(math.pi, 2 * math.pi, samples)
    return (cx + np.cos(a)).tolist(), (cy + np.sin(a)).tolist()


def _circle_background(centres: Sequence[tuple[float, float]]) -> list[dict[str, Any]]:
    """Swing (upper) and stance (lower) half-discs and the outline of each circle."""
    traces: list[dict[str, Any]] = []
    for upper, fill in ((True, _SWING_FILL), (False, _STANCE_FILL)):
        xs: list[float | None] = []
        ys: list[float | None] = []
        for cx, cy in centres:
            x, y = _half_disc(cx, cy, upper)
            xs += [*x, x[0], None]
            ys += [*y, y[0], None]
        traces.append(
            {
                "type": "scatter", "x": xs, "y": ys, "mode": "lines", "fill": "toself",
                "fillcolor": fill, "line": {"color": "rgba(90,90,90,0.6)", "width": 1},
                "hoverinfo": "skip", "showlegend": False,
            }
        )  # fmt: skip
    return traces


def _axes(xs: tuple[float, float], ys: tuple[float, float]) -> dict[str, Any]:
    # constrain="domain": keep 1:1 by shrinking the plot area, never by
    # widening the ranges (Plotly writes a widened range back into the
    # layout, and viser's constant uirevision then keeps it across redraws,
    # so the circles shrank a little more at every resize)
    hidden = {"visible": False, "fixedrange": True, "constrain": "domain"}
    return {
        "xaxis": {**hidden, "range": list(xs)},
        "yaxis": {**hidden, "range": list(ys), "scaleanchor": "x", "scaleratio": 1},
    }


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


def figure_aspect(figure: Figure, extra_px: float = 40.0, width_px: float = 320.0) -> float:
    """Height / width for a figure whose axes are locked 1:1 (the phase
    circles), from its axis ranges, plus ``extra_px`` of title and margins
    at a panel ``width_px`` wide (viser sizes a plot by this ratio)."""
    layout = figure.layout
    x0, x1 = layout["xaxis"]["range"]
    y0, y1 = layout["yaxis"]["range"]
    return float((y1 - y0) / (x1 - x0) + extra_px / width_px)


def _phase_text(phase: float) -> str:
    from gaitstudio.gait import format_phase

    return format_phase(float(phase) % (2 * math.pi))


def phase_circles_figure(
    keyframes: Sequence[Sequence[float | None]],
    legs: Sequence[str],
    title: str = "Keyframes",
    times: Sequence[float] | None = None,
) -> Figure:
    """One phase circle per keyframe (paper Fig. 2), each leg a coloured marker.

    Args:
        keyframes: M rows of N phases [rad]; None for a cell that is not a
            valid phase (drawn as nothing).
        legs: the N leg names (marker text and legend).
        title: figure title.
        times: optional M cycle fractions, shown under the circle titles.
    """
    m = len(keyframes)
    cols = max(1, min(CIRCLES_PER_ROW, m))
    rows = max(1, math.ceil(m / cols))
    radii = [stack_radii([*row][: len(legs)]) for row in keyframes]
    reach = max([1.0, *(r for row in radii for r in row)])  # outermost marker
    s = 2.0 * reach + CIRCLE_GAP  # stacks of neighbouring circles never meet
    centres = [((k % cols) * s, -(k // cols) * (s + 0.45)) for k in range(m)]
    data = _circle_background(centres)
    # one marker trace for every leg of every circle (fewer traces: a faster redraw)
    xs: list[float] = []
    ys: list[float] = []
    colors: list[str] = []
    labels: list[str] = []
    hover: list[str] = []
    for k, row in enumerate(keyframes):
        cx, cy = centres[k]
        for i, leg in enumerate(legs):
            phase = row[i] if i < len(row) else None
            if phase is None or not math.isfinite(phase):
                continue
            radius = radii[k][i]  # legs at the same phase stack outward
            xs.append(round(cx + radius * math.cos(phase), 5))
            ys.append(round(cy + radius * math.sin(phase), 5))
            colors.append(leg_color(i))
            labels.append(str(leg))
            hover.append(f"keyframe {k + 1}, leg {leg}: {_phase_text(phase)}")
    data.append(
        {
            "type": "scatter", "x": xs, "y": ys, "mode": "markers+text", "name": "legs",
            "text": labels, "textfont": {"color": "white", "size": 9},
            "marker": {"size": 13, "color": colors, "line": {"color": "white", "width": 1}},
            "hovertext": hover, "hoverinfo": "text", "showlegend": False,
        }
    )  # fmt: skip
    annotations = []
    for k, (cx, cy) in enumerate(centres):
        label = f"K{k + 1}"
        if times is not None and k < len(times):
            label += f" (t={float(times[k]):.3g})"
        annotations.append(
            {"x": cx, "y": cy + reach + 0.4, "text": label, "showarrow": False, "font": FONT}
        )
    annotations.append(
        {
            "x": 0.0, "y": 0.0, "xref": "paper", "yref": "paper", "xanchor": "left",
            "yanchor": "bottom", "showarrow": False, "font": {"size": 9, "color": "#666"},
            "text": "upper half: swing, lower: stance; 0 = liftoff at the right, ccw",
        }
    )  # fmt: skip
    width = (cols - 1) * s
    height_units = (rows - 1) * (s + 0.45)
    pad = reach + 0.3
    layout = {
        "title": {"text": title, "font": {"size": 12}, "x": 0.02},
        "height": 70 + round(125 * rows * s / 2.7),
        "annotations": annotations,
        **_axes((-pad, width + pad), (-height_units - pad - 0.3, pad + 0.5)),
    }
    return make_figure(data, layout)


def live_circle_figure(
    phases: FloatArray | None,
    target_phases: FloatArray | None,
    legs: Sequence[str],
    title: str = "Oscillators now",
) -> Figure:
    """The oscillators' current phases (filled, legs within
    :data:`LIVE_STACK_TOL_RAD` stacked outward) and their targets (hollow,
    outside the stacks)."""
    data = _circle_background([(0.0, 0.0)])
    reach = 1.0
    if phases is not None:
        shown = [float(p) for p in phases[: len(legs)]]
        radii = stack_radii(shown, LIVE_STACK_TOL_RAD)
        reach = max([1.0, *radii])
        for i, (leg, theta, radius) in enumerate(zip(legs, shown, radii, strict=False)):
            data.append(
                {
                    "type": "scatter", "x": [radius * math.cos(theta)],
                    "y": [radius * math.sin(theta)],
                    "mode": "markers+text", "text": [str(leg)], "name": f"leg {leg}",
                    "textfont": {"color": "white", "size": 9}, "showlegend": False,
                    "marker": {"size": 15, "color": leg_color(i)},
                    "hovertext": [f"leg {leg}: {theta:.2f} rad"], "hoverinfo": "text",
                }
            )  # fmt: skip
    if target_phases is not None and len(target_phases):
        tp = np.asarray(target_phases, dtype=float)
        out = reach + 0.28
        data.append(
            {
                "type": "scatter", "x": (out * np.cos(tp)).tolist(),
                "y": (out * np.sin(tp)).tolist(), "mode": "markers", "name": "target",
                "marker": {"size": 8, "symbol": "circle-open",
                           "color": [leg_color(i) for i in range(len(tp))]},
                "hoverinfo": "skip", "showlegend": False,
            }
        )  # fmt: skip
    pad = reach + 0.5
    layout = {
        "title": {"text": title, "font": {"size": 12}, "x": 0.02},
        "height": 190,
        "annotations": [
            {
                "x": 0.0, "y": 0.0, "xref": "paper", "yref": "paper", "xanchor": "left",
                "yanchor": "bottom", "showarrow": False, "font": {"size": 9, "color": "#666"},
                "text": "filled: oscillator now; hollow: its target keyframe",
            }
        ],
        **_axes((-pad, pad), (-pad, pad)),
    }  # fmt: skip
    return make_figure(data, layout)


__all__ = [
    "CIRCLES_PER_ROW",
    "LIVE_STACK_TOL_RAD",
    "STACK_STEP",
    "figure_aspect",
    "live_circle_figure",
    "phase_circles_figure",
    "stack_radii",
]
