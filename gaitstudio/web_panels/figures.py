"""Plotly figures of the gait editor: phase circles, previews, footfall diagrams.

Pure functions: data in, a ``plotly.graph_objects.Figure`` out; no GUI handles.
Figures are built from plain dicts with plotly's validation switched off
(``go.Figure(spec, _validate=False)``): a validated figure of a few traces
costs ~17-25 ms to build here, an unvalidated one ~5 ms (measured, plotly 6),
and the editor rebuilds some of them on every edit.

Conventions (paper ERRATA, Fig. 2): a phase theta is drawn at angle theta on
a unit circle, counter-clockwise, phase 0 (liftoff) at the right, so the
upper half is swing [0, pi] and the lower half stance [pi, 2pi].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go

from gaitstudio.web_panels import FloatArray

#: One colour per leg (cycled for robots with more legs).
LEG_COLORS: tuple[str, ...] = (
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#ff7f0e",
    "#9467bd",
    "#17becf",
    "#8c564b",
    "#e377c2",
)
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
#: Where an undefined stability margin (< 3 feet down) is drawn [m].
MARGIN_FLOOR_M: float = -0.05
_SWING_FILL = "rgba(255, 196, 0, 0.13)"
_STANCE_FILL = "rgba(80, 80, 80, 0.07)"
_FONT = {"size": 11}


def leg_color(index: int) -> str:
    """Colour of leg ``index`` (0-based)."""
    return LEG_COLORS[index % len(LEG_COLORS)]


def make_figure(data: list[dict[str, Any]], layout: dict[str, Any]) -> go.Figure:
    """An unvalidated plotly figure from plain trace and layout dicts."""
    base = {
        "margin": {"l": 8, "r": 8, "t": 28, "b": 8},
        "font": _FONT,
        "paper_bgcolor": "rgba(0,0,0,0)",
        "plot_bgcolor": "rgba(0,0,0,0)",
    }
    return go.Figure({"data": data, "layout": {**base, **layout}}, _validate=False)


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


def figure_aspect(figure: go.Figure, extra_px: float = 40.0, width_px: float = 320.0) -> float:
    """Height / width for a figure whose axes are locked 1:1 (the phase
    circles), from its axis ranges, plus ``extra_px`` of title and margins
    at a panel ``width_px`` wide (viser sizes a plot by this ratio)."""
    layout = figure.layout
    x0, x1 = layout.xaxis.range
    y0, y1 = layout.yaxis.range
    return float((y1 - y0) / (x1 - x0) + extra_px / width_px)


def _phase_text(phase: float) -> str:
    from gaitstudio.gait import format_phase

    return format_phase(float(phase) % (2 * math.pi))


def phase_circles_figure(
    keyframes: Sequence[Sequence[float | None]],
    legs: Sequence[str],
    title: str = "Keyframes",
    times: Sequence[float] | None = None,
) -> go.Figure:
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
            {"x": cx, "y": cy + reach + 0.4, "text": label, "showarrow": False, "font": _FONT}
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
) -> go.Figure:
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


def _wrapped_line(t: FloatArray, phase: FloatArray) -> tuple[list[float | None], ...]:
    """x, y lists with a gap where the phase wraps 2pi -> 0 (no vertical jump)."""
    jumps = np.flatnonzero(np.abs(np.diff(phase)) > math.pi) + 1
    xs = np.insert(t.astype(float), jumps, np.nan)
    ys = np.insert(phase.astype(float), jumps, np.nan)
    as_list = lambda a: [None if not math.isfinite(v) else round(v, 4) for v in a.tolist()]  # noqa: E731
    return as_list(xs), as_list(ys)


def convergence_figure(preview: Any, legs: Sequence[str], seed_index: int = 0) -> go.Figure:
    """Phases vs time of one seeded run (lines) with the keyframe targets (dots).

    ``preview`` is a :class:`gaitstudio.preview.ConvergencePreview`.
    """
    t = np.asarray(preview.time_s, dtype=float)
    phases = np.asarray(preview.phases, dtype=float)[seed_index]
    stride = max(1, len(t) // 300)
    data: list[dict[str, Any]] = []
    for i, leg in enumerate(legs):
        x, y = _wrapped_line(t[::stride], phases[::stride, i])
        data.append(
            {
                "type": "scatter", "x": x, "y": y, "mode": "lines", "name": f"leg {leg}",
                "line": {"color": leg_color(i), "width": 1.5}, "hoverinfo": "skip",
            }
        )  # fmt: skip
    tt = np.asarray(preview.target_times_s, dtype=float)
    tp = np.asarray(preview.target_phases, dtype=float)
    for i, _leg in enumerate(legs):
        data.append(
            {
                "type": "scatter", "x": tt.round(4).tolist(), "y": tp[:, i].round(4).tolist(),
                "mode": "markers", "showlegend": False, "hoverinfo": "skip",
                "marker": {"size": 6, "symbol": "diamond-open", "color": leg_color(i)},
            }
        )  # fmt: skip
    coupled = preview.coupling_time_s[seed_index]
    shapes = []
    if coupled is not None:
        shapes.append(
            {
                "type": "line", "x0": coupled, "x1": coupled, "y0": 0, "y1": 2 * math.pi,
                "line": {"color": "#444", "dash": "dot", "width": 1},
            }
        )  # fmt: skip
    layout = {
        "title": {"text": "Convergence from random phases", "font": {"size": 12}, "x": 0.02},
        "height": 250,
        "shapes": shapes,
        "legend": {"orientation": "h", "y": -0.25, "font": {"size": 9}},
        "xaxis": {"title": {"text": "time [s]"}, "fixedrange": True},
        "yaxis": {
            "range": [-0.1, 2 * math.pi + 0.1], "fixedrange": True,
            "tickvals": [0, math.pi / 2, math.pi, 3 * math.pi / 2, 2 * math.pi],
            "ticktext": ["0", "pi/2", "pi", "3pi/2", "2pi"],
        },
        "margin": {"l": 40, "r": 8, "t": 28, "b": 30},
    }  # fmt: skip
    return make_figure(data, layout)


def coupling_caption(preview: Any) -> str:
    """Markdown: the time to couple per seed, or that a run did not couple."""
    times = preview.coupling_time_s
    seeds = preview.seeds
    parts = [
        f"seed {s}: {t:.2f} s" if t is not None else f"seed {s}: not coupled"
        for s, t in zip(seeds, times, strict=True)
    ]
    done = [t for t in times if t is not None]
    if len(done) == len(times):
        head = f"Time to couple: **{max(done):.2f} s** (worst of {len(times)} random starts)"
    else:
        head = (
            f"**Did not couple** within {float(preview.time_s[-1]):.1f} s "
            f"for {len(times) - len(done)} of {len(times)} random starts"
        )
    return f"{head}  \n{'; '.join(parts)} (tolerance {preview.tol_rad:g} rad)"


def stability_figure(preview: Any) -> go.Figure:
    """Predicted margin over one cycle (with body translation; body-free dashed).

    ``preview`` is a :class:`gaitstudio.stability_preview.StabilityPreview`.
    """
    frac = np.asarray(preview.fraction, dtype=float)
    pct = (100.0 * frac).round(2).tolist()

    def clip(values: Any) -> list[float]:
        v = np.asarray(values, dtype=float)
        v = np.where(np.isfinite(v), v, MARGIN_FLOOR_M)
        return np.maximum(v, MARGIN_FLOOR_M).round(4).tolist()  # type: ignore[no-any-return]

    margin = clip(preview.margin_m)
    data = [
        {
            "type": "scatter", "x": pct, "y": clip(preview.body_free_margin_m), "mode": "lines",
            "name": "body centred", "line": {"color": "#999", "dash": "dash", "width": 1},
        },
        {
            "type": "scatter", "x": pct, "y": margin, "mode": "lines", "name": "with body shift",
            "line": {"color": "#2a7", "width": 2},
        },
    ]  # fmt: skip
    bad = [(100 * a, 100 * b) for a, b in preview.unstable_intervals]
    shapes: list[dict[str, Any]] = [
        {
            "type": "rect", "x0": a, "x1": b, "y0": 0, "y1": 1, "yref": "paper",
            "fillcolor": "rgba(220,40,40,0.18)", "line": {"width": 0},
        }
        for a, b in bad
    ]  # fmt: skip
    shapes.append(
        {
            "type": "line",
            "x0": 0,
            "x1": 100,
            "y0": 0,
            "y1": 0,
            "line": {"color": "#c33", "width": 1},
        }
    )
    layout = {
        "title": {"text": "Predicted stability margin over one cycle", "font": {"size": 12},
                  "x": 0.02},
        "height": 220, "shapes": shapes,
        "legend": {"orientation": "h", "y": -0.3, "font": {"size": 9}},
        "xaxis": {"title": {"text": "% of cycle"}, "range": [0, 100], "fixedrange": True},
        "yaxis": {"title": {"text": "margin [m]"}, "fixedrange": True},
        "margin": {"l": 48, "r": 8, "t": 28, "b": 34},
    }  # fmt: skip
    return make_figure(data, layout)


def stability_caption(preview: Any) -> str:
    """Markdown: min margin, and a warning naming every unstable moment."""
    low = preview.min_margin_m
    low_text = f"{low:.3f} m" if math.isfinite(low) else "none: fewer than 3 feet down at times"
    if not preview.warnings:
        return f"Statically stable over the cycle: min margin **{low_text}**"
    lines = "\n".join(f"- {w}" for w in preview.warnings)
    return f"**Warning: unstable** (min margin {low_text}):\n{lines}"


def footfall_figure(footfall: Any, title: str, *, cycle_axis: bool = False) -> go.Figure:
    """Horizontal bars per leg (paper Fig. 6): dark where the foot is down.

    ``footfall`` is a :class:`gaitstudio.footfall.Footfall`; its ``window``
    (e.g. a transition) is shaded. ``cycle_axis`` labels the x axis as one
    gait cycle [s] instead of controller time.
    """
    legs = list(footfall.legs)
    ys: list[str] = []
    bases: list[float] = []
    widths: list[float] = []
    for leg, intervals in zip(legs, footfall.intervals_s, strict=True):
        for a, b in intervals:
            ys.append(f"leg {leg}")
            bases.append(round(float(a), 4))
            widths.append(round(float(b - a), 4))
    data = [
        {
            "type": "bar", "orientation": "h", "y": ys, "x": widths, "base": bases,
            "marker": {"color": "#333"}, "hoverinfo": "skip", "showlegend": False,
        }
    ]  # fmt: skip
    shapes: list[dict[str, Any]] = []
    annotations: list[dict[str, Any]] = []
    if footfall.window is not None:
        a, b = footfall.window
        shapes.append(
            {
                "type": "rect", "x0": a, "x1": max(b, a + 1e-3), "y0": 0, "y1": 1, "yref": "paper",
                "fillcolor": "rgba(40,120,220,0.22)", "line": {"color": "#2878dc", "width": 1},
                "layer": "above",
            }
        )  # fmt: skip
        annotations.append(
            {"x": a, "y": 1.0, "yref": "paper", "text": "transition", "showarrow": False,
             "xanchor": "left", "yanchor": "bottom", "font": {"size": 9, "color": "#2878dc"}}
        )  # fmt: skip
    annotations.append(
        {"x": 1.0, "y": 1.0, "xref": "paper", "yref": "paper", "text": "dark: foot down",
         "showarrow": False, "xanchor": "right", "yanchor": "bottom",
         "font": {"size": 9, "color": "#666"}}
    )  # fmt: skip
    start = float(footfall.start_s)
    layout = {
        "title": {"text": title, "font": {"size": 12}, "x": 0.02},
        "height": 60 + 22 * max(1, len(legs)), "bargap": 0.25, "shapes": shapes,
        "annotations": annotations,
        "xaxis": {"title": {"text": "time in cycle [s]" if cycle_axis else "time [s]"},
                  "range": [start, start + max(float(footfall.duration_s), 1e-3)],
                  "fixedrange": True},
        "yaxis": {"categoryorder": "array", "categoryarray": [f"leg {g}" for g in legs][::-1],
                  "fixedrange": True},
        "margin": {"l": 44, "r": 8, "t": 28, "b": 34},
    }  # fmt: skip
    return make_figure(data, layout)


__all__ = [
    "LEG_COLORS",
    "convergence_figure",
    "coupling_caption",
    "figure_aspect",
    "footfall_figure",
    "leg_color",
    "live_circle_figure",
    "make_figure",
    "phase_circles_figure",
    "stability_caption",
    "stability_figure",
    "stack_radii",
]
