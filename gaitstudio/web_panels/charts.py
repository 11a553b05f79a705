"""The editor's charts as SVG: convergence and predicted stability previews,
footfall diagrams (paper Fig. 6), the Transitions panel's safe-switch strip.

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
STRIP_TITLE = "When to switch: requests over the next cycle"
#: Bar colours of the strip: safe, unsafe, the best moment.
STRIP_SAFE, STRIP_UNSAFE, STRIP_BEST = "#2a7", "#d62728", "#1f5fa8"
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
    :class:`gaitstudio.studio.preview.ConvergencePreview`."""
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
    with the body centred (dashed), the unstable moments shaded (red), the
    moments the controller keeps legs back shaded (orange), zero in red.
    ``preview`` is a :class:`gaitstudio.studio.stability_preview.StabilityPreview`."""
    pct = 100.0 * np.asarray(preview.fraction, dtype=float)
    margin, free = _clipped(preview.margin_m), _clipped(preview.body_free_margin_m)
    both = np.concatenate((margin, free, [0.0]))
    lo, hi = float(both.min()), float(both.max())
    pad = max(0.1 * (hi - lo), 0.002)
    bands = [
        Band(100.0 * a, 100.0 * b, "rgba(220,40,40,0.18)") for a, b in preview.unstable_intervals
    ] + [
        Band(100.0 * a, 100.0 * b, "rgba(230,140,20,0.20)") for a, b in preview.kept_back_intervals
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


def strip_svg(strip: Any, present_s: float | None = None) -> str:
    """The predicted least margin [cm] of a transition requested at each
    moment of the next cycle (bars: green safe, red unsafe, blue the best)
    and its leg stoppage [%] (line); the present moment dotted. ``strip``
    is a :class:`gaitstudio.studio.switch_strip.SwitchStrip`, ``present_s`` the
    present's offset into the strip's cycle [s]."""
    period = float(strip.period_s)
    times = np.asarray(strip.moments_s, dtype=float)
    width = period / max(1, len(times))
    cm = np.array([100.0 * _clipped([p.min_margin_m])[0] for p in strip.predictions])
    stop = np.array([float(p.stoppage_pct) for p in strip.predictions])
    best = int(strip.best())
    rects = [
        Rect(float(t) + 0.1 * width, float(t) + 0.9 * width, 0.0, float(v),
             STRIP_BEST if i == best else STRIP_SAFE if strip.safe(i) else STRIP_UNSAFE)
        for i, (t, v) in enumerate(zip(times, cm, strict=True))
    ]  # fmt: skip
    both = np.concatenate((cm, stop, [0.0]))
    lo, hi = float(both.min()), float(both.max())
    pad = max(0.08 * (hi - lo), 0.2)
    rules = [Rule(0.0, True, "#888")]
    if present_s is not None and math.isfinite(present_s):
        rules.append(Rule(float(present_s) % period, False, "#111", dash="2,2", width=1.5))
    unsafe = sum(not strip.safe(i) for i in range(len(times)))
    return chart_svg(
        STRIP_TITLE,
        Axis(0.0, period, "request at [s]"),
        Axis(lo - pad, hi + pad, "cm / %"),
        rects=rects,
        lines=[Line(times + 0.5 * width, stop, "#e08a00", 1.5, label="stoppage [%]")],
        rules=rules,
        legend=[
            LegendEntry("least margin [cm]", STRIP_SAFE),
            LegendEntry("best", STRIP_BEST),
            LegendEntry("unsafe", STRIP_UNSAFE),
            LegendEntry("stoppage [%]", "#e08a00"),
        ],
        note=f"{unsafe}/{len(times)} unsafe, dotted: now",
        height_px=170.0,
    )


def footfall_svg(footfall: Any, title: str, *, cycle_axis: bool = False) -> str:
    """Horizontal bars per leg (paper Fig. 6), dark where the foot is down,
    the first leg on top; the footfall's ``window`` (a transition) shaded.

    ``footfall`` is a :class:`gaitstudio.gait.footfall.Footfall`. ``cycle_axis``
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
    "STRIP_BEST",
    "STRIP_SAFE",
    "STRIP_TITLE",
    "STRIP_UNSAFE",
    "convergence_svg",
    "footfall_svg",
    "stability_svg",
    "strip_svg",
    "wrapped_line",
]
