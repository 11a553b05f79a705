"""Plain Plotly figures (gaitstudio.web_panels.figures.Figure) against plotly's own JSON."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import plotly.graph_objects as go
import plotly.io as pio

from gaitstudio.footfall import footfall_from_trace
from gaitstudio.preview import convergence_preview
from gaitstudio.stability_preview import stability_preview
from gaitstudio.web_panels.figures import (
    Figure,
    convergence_figure,
    footfall_figure,
    make_figure,
    stability_figure,
)


def _plotly_json(figure: Figure) -> dict[str, Any]:
    """What go.Figure (plotly's default template) made of the same spec, its
    template cut to the 2-D layout part that Figure keeps."""
    layout = {k: v for k, v in figure.layout.items() if k != "template"}
    out = json.loads(
        go.Figure({"data": list(figure.data), "layout": layout}, _validate=False).to_json()
    )
    template = out["layout"].pop("template")
    ours = figure.layout["template"]
    out["layout"]["template"] = {
        part: {k: v for k, v in template[part].items() if k in ours[part]}
        for part in ("data", "layout")
    }
    return out


def _figures(robot: Any, library: Any) -> list[Figure]:
    tripod = library["tripod"].for_robot(robot.leg_names)
    conv = convergence_preview(tripod, seeds=(0,), cycles=1)
    stab = stability_preview(robot, tripod, samples=16)
    t = np.linspace(0.0, 2.0, 41)
    grounded = np.sin(2 * np.pi * t)[:, None] * np.array([1, -1]) < 0
    foot = footfall_from_trace(t, grounded, legs=("a", "b"))
    return [
        convergence_figure(conv, tripod.legs),
        stability_figure(stab),
        footfall_figure(foot, "run"),
        make_figure([], {"title": {"text": "empty"}}),
    ]


def test_figures_serialise_like_plotly(robot: Any, library: Any) -> None:
    for figure in _figures(robot, library):
        ours = json.loads(figure.to_json())
        assert ours == _plotly_json(figure)


def test_the_template_keeps_plotlys_2d_look() -> None:
    layout = make_figure([], {}).layout
    default = pio.templates["plotly"].layout.to_plotly_json()
    kept = layout["template"]["layout"]
    assert {"colorway", "font", "xaxis", "yaxis"} <= set(kept)
    assert all(kept[k] == default[k] for k in kept)
    assert layout["template"]["data"]["bar"][0]["marker"]["line"]["width"] == 0.5  # bar outlines
    assert set(layout["template"]["data"]) == {"bar", "scatter"}  # the types drawn here
    assert "heatmap" not in json.dumps(layout)  # other trace types' defaults dropped


def test_non_finite_numbers_become_gaps() -> None:
    fig = make_figure(
        [{"type": "scatter", "x": [0.0, 1.0, 2.0], "y": [1.0, math.nan, -math.inf]}], {}
    )
    data = json.loads(fig.to_json())["data"][0]  # strict JSON: no NaN tokens
    assert data["y"] == [1.0, None, None]
    assert data["x"] == [0.0, 1.0, 2.0]
    arrays = make_figure([{"x": np.arange(3), "y": np.array([0.5, np.nan, 2.0])}], {})
    assert json.loads(arrays.to_json())["data"][0] == {"x": [0, 1, 2], "y": [0.5, None, 2.0]}
