"""Cost of handing a figure to viser: plain :class:`Figure` vs plotly's ``go.Figure``.

viser's ``GuiPlotlyHandle.figure`` setter calls ``figure.to_json()``; the
preview worker does that for the previews on every edit, while the
simulation thread holds the GIL most of the time. For each Plotly figure of
the editor (Daisy's tripod) this times, in one process and interleaved,

- ``plotly``: ``go.Figure(spec, _validate=False).to_json()``, what gaitstudio
  did before (plotly deep-copies the spec and embeds its default template);
- ``plain``: ``Figure(spec).to_json()`` (``json.dumps`` of the dicts).

Usage: ``.venv/bin/python benchmarks/bench_figures.py [--repeats 30]``.
Prints one JSON object: median milliseconds per figure, bytes of JSON and
the ratio plotly / plain; and the phase circles, which are inline SVG (no
Plotly): milliseconds to build each and its bytes.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable

import numpy as np
import plotly.graph_objects as go

from gaitstudio.gait import load_library
from gaitstudio.preview import convergence_preview
from gaitstudio.robot import Robot, load_robot_spec
from gaitstudio.stability_preview import stability_preview
from gaitstudio.web_panels.circle_svg import live_circle_svg, phase_circles_svg
from gaitstudio.web_panels.figures import (
    Figure,
    convergence_figure,
    make_figure,
    stability_figure,
)


def _median_ms(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(1e3 * (time.perf_counter() - start))
    return statistics.median(times)


def _old(figure: Figure) -> str:
    layout = {k: v for k, v in figure.layout.items() if k != "template"}
    return str(go.Figure({"data": list(figure.data), "layout": layout}, _validate=False).to_json())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()
    robot = Robot(load_robot_spec("daisy"))
    gait = load_library(legs=robot.leg_names)["tripod"]
    conv = convergence_preview(gait)
    stab = stability_preview(robot, gait)
    figures = {
        "convergence": convergence_figure(conv, gait.legs),
        "stability": stability_figure(stab),
    }
    report: dict[str, object] = {"repeats": args.repeats}
    for name, fig in figures.items():
        spec = (list(fig.data), dict(fig.layout))
        plain_ms, plotly_ms = [], []
        for _ in range(3):  # interleaved rounds
            plain_ms.append(
                _median_ms(lambda: make_figure(*spec).to_json(), args.repeats)  # noqa: B023
            )
            plotly_ms.append(_median_ms(lambda: _old(fig), args.repeats))  # noqa: B023
        plain, old = statistics.median(plain_ms), statistics.median(plotly_ms)
        report[name] = {
            "plain_ms": round(plain, 2),
            "plotly_ms": round(old, 2),
            "ratio_plotly_over_plain": round(old / plain, 1),
            "plain_bytes": len(fig.to_json()),
            "plotly_bytes": len(_old(fig)),
        }
    svgs: dict[str, Callable[[], str]] = {
        "live_circle_svg": lambda: live_circle_svg(np.linspace(0, 6, 6), np.zeros(6), gait.legs),
        "keyframe_circles_svg": lambda: phase_circles_svg(gait.keyframes.tolist(), gait.legs),
    }
    for name, build in svgs.items():
        report[name] = {"ms": round(_median_ms(build, args.repeats), 3), "bytes": len(build())}
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
