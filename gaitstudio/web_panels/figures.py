"""Plotly figures of the gait editor: previews and footfall diagrams.

The phase circles are in :mod:`gaitstudio.web_panels.circle_figures`.

Pure functions: data in, a :class:`Figure` out; no GUI handles. A
:class:`Figure` is the plain trace and layout dicts of a Plotly figure and
its JSON; viser's ``add_plotly`` and ``GuiPlotlyHandle.figure`` only call
``figure.to_json()`` (viser 1.1), so :func:`for_viser` hands it over as is.
plotly's own ``go.Figure`` is not used: even unvalidated it deep-copies the
spec twice (build and ``to_json``) and embeds the whole default template,
~10-20 ms a figure here against ~1-3 ms for ``json.dumps`` (measured with
``benchmarks/bench_figures.py``), and the render thread rebuilds the live
phase circle 4 times a second while sharing the GIL with the simulation.
The layout carries the 2-D part of plotly's default template, so the
figures look as they did.

Phases on the y axes are in radians, 0 to 2pi (paper ERRATA: 0 = liftoff,
pi = touchdown); times in seconds; margins in metres.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import plotly.graph_objects as go
import plotly.io as pio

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
#: Where an undefined stability margin (< 3 feet down) is drawn [m].
MARGIN_FLOOR_M: float = -0.05
#: The figures' default font.
FONT: dict[str, int] = {"size": 11}


def leg_color(index: int) -> str:
    """Colour of leg ``index`` (0-based)."""
    return LEG_COLORS[index % len(LEG_COLORS)]


#: The 2-D part of plotly's default template ("plotly"), which ``go.Figure``
#: embedded in every figure: its layout defaults and those of the trace
#: types the editor draws (scatter, bar), not the other trace types'.
_TEMPLATE_KEYS = (
    "annotationdefaults", "autotypenumbers", "colorway", "font", "hoverlabel",
    "hovermode", "paper_bgcolor", "plot_bgcolor", "shapedefaults", "title", "xaxis", "yaxis",
)  # fmt: skip
_TEMPLATE_TRACES = ("bar", "scatter")
_TEMPLATE: dict[str, Any] = {
    "data": {
        k: v
        for k, v in pio.templates["plotly"].data.to_plotly_json().items()
        if k in _TEMPLATE_TRACES
    },
    "layout": {
        k: v
        for k, v in pio.templates["plotly"].layout.to_plotly_json().items()
        if k in _TEMPLATE_KEYS
    },
}


@dataclass(frozen=True, eq=False)
class Figure:
    """A Plotly figure as plain JSON-ready dicts.

    Attributes:
        data: the traces (dicts with ``type``, ``x``, ``y``, ...).
        layout: the layout dict.
    """

    data: tuple[dict[str, Any], ...]
    layout: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """``{"data": [...], "layout": {...}}``."""
        return {"data": list(self.data), "layout": self.layout}

    def to_json(self) -> str:
        """The figure as Plotly JSON; non-finite numbers become null (gaps)."""
        spec = self.to_dict()
        try:
            return json.dumps(spec, allow_nan=False, separators=(",", ":"), default=_plain)
        except ValueError:  # a NaN or inf somewhere: JSON has no such numbers
            spec = _finite(json.loads(json.dumps(spec, default=_plain)))
            return json.dumps(spec, allow_nan=False, separators=(",", ":"))


def _plain(value: Any) -> Any:
    """numpy arrays and scalars as JSON values (``json.dumps``' ``default``)."""
    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _finite(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (recursively)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def make_figure(data: list[dict[str, Any]], layout: dict[str, Any]) -> Figure:
    """A figure from plain trace and layout dicts (the panel's look added)."""
    base = {
        "margin": {"l": 8, "r": 8, "t": 28, "b": 8},
        "font": FONT,
        "paper_bgcolor": "rgba(0,0,0,0)",
        "plot_bgcolor": "rgba(0,0,0,0)",
        "template": _TEMPLATE,
    }
    return Figure(tuple(data), {**base, **layout})


def empty_figure(title: str, height: int = 200) -> Figure:
    """A figure with only a title: a plot panel before its first data."""
    return make_figure([], {"title": {"text": title, "font": {"size": 12}}, "height": height})


def for_viser(figure: Figure) -> go.Figure:
    """``figure`` typed for viser's ``add_plotly`` / ``GuiPlotlyHandle.figure``,
    which only call ``figure.to_json()`` on it (viser 1.1)."""
    return cast(go.Figure, figure)


def _wrapped_line(t: FloatArray, phase: FloatArray) -> tuple[list[float | None], ...]:
    """x, y lists with a gap where the phase wraps 2pi -> 0 (no vertical jump)."""
    jumps = np.flatnonzero(np.abs(np.diff(phase)) > math.pi) + 1
    xs = np.insert(t.astype(float), jumps, np.nan)
    ys = np.insert(phase.astype(float), jumps, np.nan)
    as_list = lambda a: [None if not math.isfinite(v) else round(v, 4) for v in a.tolist()]  # noqa: E731
    return as_list(xs), as_list(ys)


def convergence_figure(preview: Any, legs: Sequence[str], seed_index: int = 0) -> Figure:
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


def stability_figure(preview: Any) -> Figure:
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


def footfall_figure(footfall: Any, title: str, *, cycle_axis: bool = False) -> Figure:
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
    "FONT",
    "LEG_COLORS",
    "Figure",
    "convergence_figure",
    "coupling_caption",
    "empty_figure",
    "footfall_figure",
    "for_viser",
    "leg_color",
    "make_figure",
    "stability_caption",
    "stability_figure",
]
