"""The editor's charts as SVG: convergence and predicted stability previews,
footfall diagrams (paper Fig. 6).

Pure functions: a result in, an SVG document out (drawn by
:func:`gaitstudio.web_panels.chart_svg.chart_svg`). Phases in radians on
[0, 2pi] (paper ERRATA: 0 = liftoff, pi = touchdown), times in seconds,
margins in metres, cycle positions in percent.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from gaitstudio.web_panels import FloatArray
from gaitstudio.web_panels.chart_svg import (
    Axis,
    Band,
    LegendEntry,
    Line,
    Markers,
    Rect,
    Rule,
    chart_svg,
)
from gaitstudio.web_panels.figures import MARGIN_FLOOR_M, leg_color

CONVERGENCE_TITLE = "Convergence from random phases"
STABILITY_TITLE = "Predicted stability margin over one cycle"
#: Most points drawn per line (the preview samples every few ms).
MAX_POINTS: int = 300
#: Half the height of a footfall bar (rows 1 apart) [-].
BAR_HALF: float = 0.36
_PHASE_TICKS = ((0.0, "0"), (math.pi / 2, "π/2"), (math.pi, "π"), (1.5 * math.pi, "3π/2"),
                (2 * math.pi, "2π"))  # fmt: skip


def wrapped_line(t: FloatArray, phase: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(x, y) with a NaN (a gap) where the phase wraps between 2pi and 0, so
    that no line crosses the chart vertically."""
    t, phase = np.asarray(t, float), np.asarray(phase, float)
    jumps = np.flatnonzero(np.abs(np.diff(phase)) > math.pi) + 1
    return np.insert(t, jumps, np.nan), np.insert(phase, jumps, np.nan)


def convergence_svg(preview: Any, legs: Sequence[str], seed_index: int = 0) -> str:
    """Phases vs time of one seeded run (lines), the keyframe targets
    (diamonds) and the time it coupled (dotted). ``preview`` is a
    :class:`gaitstudio.preview.ConvergencePreview`."""
    t = np.asarray(preview.time_s, dtype=float)
    phases = np.asarray(preview.phases, dtype=float)[seed_index]
    stride = max(1, math.ceil(len(t) / MAX_POINTS))
    tt = np.asarray(preview.target_times_s, dtype=float)
    tp = np.asarray(preview.target_phases, dtype=float).reshape(len(tt), -1 if len(tt) else 0)
    lines, markers, legend = [], [], []
    for i, leg in enumerate(legs):
        x, y = wrapped_line(t[::stride], phases[::stride, i])
        lines.append(Line(x, y, leg_color(i), 1.5, label=f"leg {leg}"))
        if i < tp.shape[1]:
            markers.append(
                Markers(tt, tp[:, i], leg_color(i), label=f"leg {leg}: keyframe targets")
            )
        legend.append(LegendEntry(f"leg {leg}", leg_color(i)))
    rules = []
    coupled = preview.coupling_time_s[seed_index]
    if coupled is not None:
        rules.append(Rule(float(coupled), False, "#444", dash="2,3"))
    end = float(t[-1]) if len(t) and math.isfinite(t[-1]) and t[-1] > 0 else 1.0
    return chart_svg(
        CONVERGENCE_TITLE,
        Axis(0.0, end, "time [s]"),
        Axis(-0.1, 2 * math.pi + 0.1, "phase [rad]", _PHASE_TICKS),
        lines=lines, markers=markers, rules=rules, legend=legend, height_px=220.0,
    )  # fmt: skip


def _clipped(values: Any) -> FloatArray:
    """Margins [m] with undefined ones (fewer than 3 feet down) drawn at the floor."""
    v = np.asarray(values, dtype=float)
    return np.maximum(np.where(np.isfinite(v), v, MARGIN_FLOOR_M), MARGIN_FLOOR_M)


def stability_svg(preview: Any) -> str:
    """Predicted margin over one cycle with body translation (green) and
    with the body centred (dashed), the unstable moments shaded, zero in red.
    ``preview`` is a :class:`gaitstudio.stability_preview.StabilityPreview`."""
    pct = 100.0 * np.asarray(preview.fraction, dtype=float)
    margin, free = _clipped(preview.margin_m), _clipped(preview.body_free_margin_m)
    both = np.concatenate((margin, free, [0.0]))
    lo, hi = float(both.min()), float(both.max())
    pad = max(0.1 * (hi - lo), 0.002)
    bands = [
        Band(100.0 * a, 100.0 * b, "rgba(220,40,40,0.18)") for a, b in preview.unstable_intervals
    ]
    return chart_svg(
        STABILITY_TITLE,
        Axis(0.0, 100.0, "% of cycle"),
        Axis(lo - pad, hi + pad, "margin [m]"),
        lines=[
            Line(pct, free, "#999", 1.0, dash="4,3", label="body centred"),
            Line(pct, margin, "#2a7", 2.0, label="with body shift"),
        ],
        bands=bands,
        rules=[Rule(0.0, True, "#c33")],
        legend=[LegendEntry("body centred", "#999", "4,3"), LegendEntry("with body shift", "#2a7")],
        height_px=200.0,
    )


def footfall_svg(footfall: Any, title: str, *, cycle_axis: bool = False) -> str:
    """Horizontal bars per leg (paper Fig. 6), dark where the foot is down,
    the first leg on top; the footfall's ``window`` (a transition) shaded.

    ``footfall`` is a :class:`gaitstudio.footfall.Footfall`. ``cycle_axis``
    labels the x axis as one gait cycle [s] instead of controller time.
    """
    legs = list(footfall.legs)
    n = max(1, len(legs))
    rows = [n - 1 - i for i in range(len(legs))]  # the first leg on top
    rects = [
        Rect(float(a), float(b), row - BAR_HALF, row + BAR_HALF, "#333")
        for row, intervals in zip(rows, footfall.intervals_s, strict=True)
        for a, b in intervals
    ]
    bands = []
    if footfall.window is not None:
        a, b = footfall.window
        bands.append(
            Band(float(a), max(float(b), float(a) + 1e-3), "rgba(40,120,220,0.22)",
                 label="transition", above=True, stroke="#2878dc")
        )  # fmt: skip
    start, duration = float(footfall.start_s), float(footfall.duration_s)
    if not (math.isfinite(start) and math.isfinite(duration)):
        start, duration = 0.0, 1.0
    end = max(start + duration, start + 1e-3 * max(1.0, abs(start)))  # a range, even if empty
    ticks = tuple((float(row), f"leg {leg}") for leg, row in zip(legs, rows, strict=True))
    return chart_svg(
        title,
        Axis(start, end, "time in cycle [s]" if cycle_axis else "time [s]"),
        Axis(-0.5, n - 0.5, ticks=ticks),
        rects=rects, bands=bands, note="dark: foot down", height_px=64.0 + 20.0 * n,
    )  # fmt: skip


__all__ = [
    "BAR_HALF",
    "CONVERGENCE_TITLE",
    "MAX_POINTS",
    "STABILITY_TITLE",
    "convergence_svg",
    "footfall_svg",
    "stability_svg",
    "wrapped_line",
]
