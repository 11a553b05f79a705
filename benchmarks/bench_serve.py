"""Benchmark of ``gaitstudio serve`` with one headless browser connected.

Measures, at 1 kHz control and 30 Hz publishing:

- the sim loop's real-time factor at speed 1 (paced: at most ~1.0) and
  flat out (speed = inf: the capacity left), as reported by the sim loop;
- the render (publish-to-browser) cost per frame of the app's render
  thread: median and p99 [ms].

Usage: ``.venv/bin/python benchmarks/bench_serve.py [--mode physics]
[--seconds 10] [--no-browser]``. Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import Any

# the headless-Chromium helper of the browser tests (tests/web/chromium.py)
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "web"))
from chromium import CHROMIUM, launch, open_app

from gaitstudio.app import App, build_app
from gaitstudio.sim.sim_loop import SetSpeed


class _Browser(AbstractContextManager["_Browser"]):
    """One headless Chromium tab on the app's page."""

    def __init__(self, url: str) -> None:
        self.url = url
        self._pw: Any = None
        self._browser: Any = None

    def __enter__(self) -> _Browser:
        from playwright.sync_api import sync_playwright

        self._pw = sync_playwright().start()
        self._browser = launch(self._pw)
        open_app(self._browser, self.url, viewport={"width": 1200, "height": 800})
        return self

    def __exit__(self, *_exc: object) -> None:
        self._browser.close()
        self._pw.stop()


def _sample_rtf(app: App, seconds: float) -> list[float]:
    """Real-time factors reported by the sim loop every 0.5 s for ``seconds`` [s]."""
    samples: list[float] = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        time.sleep(0.5)
        snap = app.sim.latest()
        if snap is not None and not snap.paused:
            samples.append(float(snap.real_time_factor))
    return samples[2:] if len(samples) > 4 else samples  # drop the ramp-up


def _summary(values: list[float]) -> dict[str, float]:
    if not values:
        return {"median": math.nan, "min": math.nan}
    return {"median": round(statistics.median(values), 3), "min": round(min(values), 3)}


def _made(app: App) -> tuple[int, int]:
    """(predictions, strips) the app's predictor has made so far."""
    predictor = app.predictor
    return (0, 0) if predictor is None else (predictor.predictions, predictor.strips)


def run(mode: str, seconds: float, browser: bool) -> dict[str, Any]:
    """Run the benchmark; return its numbers."""
    app = build_app("daisy", "tripod", "127.0.0.1", 0, mode=mode)
    app.start()
    ctx: AbstractContextManager[Any] = _Browser(app.url) if browser else nullcontext()
    try:
        with ctx:
            app.frame_times_s.clear()
            made = _made(app)
            paced = _sample_rtf(app, seconds)
            frames = app.frame_stats()
            made = tuple(b - a for a, b in zip(made, _made(app), strict=True))
            app.sim.post(SetSpeed(math.inf))
            flat_out = _sample_rtf(app, seconds / 2)
            clients = len(app.server.get_clients())
    finally:
        app.close()
    return {
        "mode": mode,
        "browser": browser,
        "clients": clients,
        "control_hz": 1000,
        "publish_hz": 30,
        "rtf_speed_1": _summary(paced),
        # transition predictions and safe-switch strips made while paced
        "predictions_while_paced": made[0],
        "strips_while_paced": made[1],
        "rtf_flat_out": _summary(flat_out),
        "render_ms": {
            "frames": frames.frames,
            "median": round(frames.median_ms, 2),
            "p99": round(frames.p99_ms, 2),
            "max": round(frames.max_ms, 2),
        },
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", choices=("physics", "kinematic"), default="physics")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--no-browser", action="store_true")
    args = parser.parse_args()
    browser = not args.no_browser and CHROMIUM.exists()
    print(json.dumps(run(args.mode, args.seconds, browser)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
