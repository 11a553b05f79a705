"""Cost of building the editor's SVG figures (phase circles, previews, footfall).

The app draws every figure of the editor as inline SVG (viser's
``add_html``): the render thread rebuilds the live phase circle 4 times a
second and the run's footfall diagram once a second, and on every edit the
editing thread rebuilds the keyframe circles and the preview thread the
charts, all while the simulation thread holds the GIL most of the time.
This times each builder on Daisy's tripod (median of ``--repeats`` calls)
and reports the document's size.

Usage: ``.venv/bin/python benchmarks/bench_figures.py [--repeats 30]``.
Prints one JSON object: median milliseconds and bytes per figure.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable

import numpy as np

from gaitstudio.gait.files import load_library
from gaitstudio.gait.footfall import footfall_from_trace
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.studio.preview import convergence_preview
from gaitstudio.studio.stability_preview import stability_preview
from gaitstudio.web_panels.charts import convergence_svg, footfall_svg, stability_svg
from gaitstudio.web_panels.circle_svg import live_circle_svg, phase_circles_svg
from gaitstudio.web_panels.footfall import gait_footfall_svg


def _median_ms(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(1e3 * (time.perf_counter() - start))
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()
    robot = Robot(load_robot_spec("daisy"))
    gait = load_library(legs=robot.leg_names)["tripod"]
    conv = convergence_preview(gait)
    stab = stability_preview(robot, gait)
    t = np.arange(0.0, 10.0, 1.0 / 30.0)  # the run's diagram: 10 s at the 30 Hz render rate
    run = footfall_from_trace(t, np.sin(2 * np.pi * t[:, None] / 1.2 + np.arange(6)) < 0)
    builders: dict[str, Callable[[], str]] = {
        "live_circle": lambda: live_circle_svg(np.linspace(0, 6, 6), np.zeros(6), gait.legs),
        "keyframe_circles": lambda: phase_circles_svg(gait.keyframes.tolist(), gait.legs),
        "convergence": lambda: convergence_svg(conv, gait.legs),
        "stability": lambda: stability_svg(stab),
        "gait_footfall": lambda: gait_footfall_svg(gait),
        "run_footfall": lambda: footfall_svg(run, "Last 10 s of the run"),
    }
    report: dict[str, object] = {"repeats": args.repeats}
    for name, build in builders.items():
        report[name] = {"ms": round(_median_ms(build, args.repeats), 3), "bytes": len(build())}
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
