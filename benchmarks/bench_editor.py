"""Benchmark of the gait editor in the browser: edit one cell, wait for the figures.

One app (kinematic mode) and one headless Chromium tab. Each edit sets the
text of keyframe 1 / leg 1 in the page (the input's native value setter +
an ``input`` event, as typing does) and polls, inside the page, until

1. the keyframe phase circles (tab "Gait editor", inline SVG) show the
   moved marker (the editing thread redraws them), and
2. the convergence preview chart (tab "Preview", inline SVG) has redrawn
   its lines (the preview worker's first job, ~45 ms of CPU alone), and
3. the predicted-stability chart (same tab) has redrawn its lines (the
   second job, ~95 ms of CPU alone, after the convergence chart is sent).

Times are measured in the page (``performance.now()``), from the edit to the
changed SVG, so they include the websocket round trip and the drawing.
The server-side preview job times of the last edit are reported as well, the
time from each edit to the moment its preview figure is handed to viser
(``server_edit_to_*_sent_ms``: the rest is the websocket and the page), and
the page's median frame interval before the edits (the 3D view renders on
demand while the robot walks, so this is its frame time; a changed figure
shows no sooner than the next frame; with ``--hide-3d`` it is the page's
frame interval without the 3D canvas).

The edits come 0.6 s (circles) and 0.3 s (previews) apart, as in a burst
of typing, so the app's 3D scene holds still between them
(``gaitstudio.web_panels.edit_priority``); then ``--first-edits`` more
edits per figure come 1.5 s apart, past that hold, so that each is the
first of a burst (``first_of_burst`` in the report). ``--gap-s`` sets the
spacing of the main series, and ``--no-edit-priority`` turns the hold
off, for an A/B.

Usage: ``.venv/bin/python benchmarks/bench_editor.py [--edits 10] [--hide-3d]
[--pause-sim] [--gap-s S] [--first-edits 5] [--no-edit-priority]
[--query fixedDpr=0.5] [--screenshot test-output/editor-bench.png]``. Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

# the headless-Chromium helper of the browser tests (tests/web/chromium.py)
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "web"))
from chromium import capture_png, launch, open_app

from gaitstudio.app import build_app
from gaitstudio.sim.sim_loop import SetPaused
from gaitstudio.web_panels.edit_priority import HOLD_S

# Edit a cell and wait (in the page) until the plot titled `title` changes.
_EDIT_AND_WAIT = """
async ([inputXPath, text, title, selector, timeoutMs]) => {
  const input = document.evaluate(inputXPath, document, null,
      XPathResult.FIRST_ORDERED_NODE_TYPE, null).singleNodeValue;
  if (!input) return {error: "no input"};
  // an inline SVG chart by its label (its title)
  const plotOf = () => [...document.querySelectorAll('svg[aria-label]')].find(
      s => s.getAttribute('aria-label').startsWith(title));
  const signature = () => {
    const plot = plotOf();
    if (!plot) return null;
    return [...plot.querySelectorAll(selector)].map(
        e => ['transform', 'd', 'cx', 'cy'].map(a => e.getAttribute(a) || '').join()).join('|');
  };
  const before = signature();
  if (before === null) return {error: "no plot " + title};
  const setter = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set;
  const start = performance.now();
  const startWall = Date.now();
  setter.call(input, text);
  input.dispatchEvent(new Event('input', {bubbles: true}));
  while (performance.now() - start < timeoutMs) {
    await new Promise(r => requestAnimationFrame(r));
    const now = signature();
    if (now !== null && now !== before) return {ms: performance.now() - start, startWall};
  }
  return {error: "timeout"};
}
"""

# The page's frame interval: time between animation frames while the robot
# walks (the 3D view renders on demand, so this is its software-WebGL frame
# time; a GUI update shows no sooner than the next frame).
_FRAME_INTERVALS = """
async (count) => {
  const ts = [];
  for (let i = 0; i <= count; i++) {
    await new Promise(r => requestAnimationFrame(r));
    ts.push(performance.now());
  }
  return ts.slice(1).map((t, i) => t - ts[i]);
}
"""

_CELL_XPATH = (
    "//*[normalize-space(text())='Keyframe 1']"
    "/ancestor::div[contains(@class, 'mantine-Paper-root')][1]"
    "//label[normalize-space(text())='Leg 1']"
    "/ancestor::div[contains(@class, 'mantine-Flex-root')][1]//input"
)
_VALUES = ("pi/6", "0")


def _select_tab(page: Any, name: str) -> None:
    tab = page.get_by_role("tab", name=name)
    for _ in range(5):
        if tab.get_attribute("aria-selected") == "true":
            return
        try:
            tab.click(timeout=15_000, force=True)
        except Exception:
            tab.dispatch_event("click")
        time.sleep(0.5)
    raise RuntimeError(f"could not select tab {name}")


STARTS: list[float] = []
ARRIVALS: list[float] = []


def _measure(page: Any, edits: int, title: str, selector: str, settle_s: float) -> list[float]:
    times: list[float] = []
    for j in range(edits):
        result = page.evaluate(
            _EDIT_AND_WAIT, [_CELL_XPATH, _VALUES[len(STARTS) % 2], title, selector, 10_000]
        )
        if "error" in result:
            raise RuntimeError(f"edit {j}: {result['error']}")
        times.append(float(result["ms"]))
        STARTS.append(float(result["startWall"]) / 1e3)
        time.sleep(settle_s)  # let the previews of this edit finish
    return times


def _instrument(app: Any) -> list[float]:
    """Server-side latency per edit: the editor's callback start to the moment
    the phase-circle figure of that version is handed to viser [ms]."""
    editor, circles = app.editor, app.phase_circles
    arrived: dict[int, float] = {}
    out: list[float] = []
    original_set = editor._set
    original_redraw = circles.redraw_keyframes

    def timed_set(draft: Any) -> None:
        ARRIVALS.append(time.time())
        start = time.perf_counter()
        original_set(draft)
        arrived[editor.version] = start

    def timed_redraw() -> bool:
        drawn = original_redraw()
        start = arrived.pop(circles.shown_version, None)
        if drawn and start is not None:
            out.append(1e3 * (time.perf_counter() - start))
        return bool(drawn)

    editor._set = timed_set
    circles.redraw_keyframes = timed_redraw
    editor._listeners = [
        timed_redraw if listener == original_redraw else listener for listener in editor._listeners
    ]
    return out


JOBS: list[tuple[str, float, float]] = []  # (job, wall start, wall end) [s]


def _instrument_jobs(worker: Any) -> None:
    """Record when each preview job starts and ends (its figure is handed to
    viser at its end)."""

    def timed(name: str, job: Any) -> Any:
        def run(gait: Any) -> None:
            start = time.time()
            try:
                job(gait)
            finally:
                JOBS.append((name, start, time.time()))

        return run

    worker._jobs = [(name, timed(name, job)) for name, job in worker._jobs]


def _server_sent(job: str, starts: list[float]) -> list[float]:
    """Per edit started at ``starts`` (page wall clock [s]): the time to the
    end of the first ``job`` that started after it [ms]."""
    out = []
    for s in starts:
        ends = [end for name, begin, end in JOBS if name == job and begin >= s]
        if ends:
            out.append(1e3 * (min(ends) - s))
    return out


def _summary(times: list[float]) -> dict[str, float]:
    """Median, 90th percentile (exclusive method; the largest time for
    fewer than 10), min and max [ms]."""
    p90 = statistics.quantiles(times, n=10)[-1] if len(times) >= 2 else times[0]
    return {
        "median_ms": round(statistics.median(times), 1),
        "p90_ms": round(min(p90, max(times)), 1),
        "min_ms": round(min(times), 1),
        "max_ms": round(max(times), 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--edits", type=int, default=10)
    parser.add_argument(
        "--hide-3d", action="store_true",
        help="hide the 3D canvas (software WebGL competes with the charts for the page's CPU)",
    )  # fmt: skip
    parser.add_argument(
        "--pause-sim", action="store_true",
        help="pause the simulation (the robot stands still): the server's load without walking",
    )  # fmt: skip
    parser.add_argument(
        "--no-edit-priority", action="store_true",
        help="draw the 3D scene while editing too (App.edit_hold_s = edit_wait_s = 0), for an A/B",
    )  # fmt: skip
    parser.add_argument(
        "--gap-s", type=float, default=None,
        help="seconds between edits (default 0.6 for the circles, 0.3 for the previews: "
        "a burst of typing; above the app's edit hold, 1 s, every edit is a burst's first)",
    )  # fmt: skip
    parser.add_argument(
        "--first-edits", type=int, default=5,
        help="then this many edits 1.5 s apart per figure (each the first of a burst; 0: none)",
    )  # fmt: skip
    parser.add_argument(
        "--query", default="",
        help="URL query of the page, e.g. 'fixedDpr=0.5' (viser's fixed device-pixel ratio)",
    )  # fmt: skip
    parser.add_argument("--screenshot", type=Path, default=Path("test-output/editor-bench.png"))
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    app = build_app("daisy", "tripod", "127.0.0.1", 0, mode="kinematic")
    server_ms = _instrument(app)
    _instrument_jobs(app.preview_worker)
    if args.no_edit_priority:
        app.edit_hold_s = app.edit_wait_s = 0.0
    app.start()
    if args.pause_sim:
        app.sim.post(SetPaused(True))
    try:
        with sync_playwright() as pw:
            browser = launch(pw)
            url = app.url + (f"?{args.query}" if args.query else "")
            page = open_app(browser, url, viewport={"width": 1000, "height": 900})
            if args.hide_3d:
                page.add_style_tag(content="canvas { display: none !important; }")
            _select_tab(page, "Gait editor")
            page.get_by_text("Phase circles", exact=True).scroll_into_view_if_needed()
            time.sleep(2.0)
            frames = page.evaluate(_FRAME_INTERVALS, 40)
            gap = args.gap_s
            apart = HOLD_S + 0.5  # past the app's edit hold: a burst's first edit

            def first_edits(title: str, selector: str) -> dict[str, float] | None:
                if args.first_edits <= 0:
                    return None
                time.sleep(apart)
                return _summary(_measure(page, args.first_edits, title, selector, apart))

            circles = _measure(page, args.edits, "Keyframes of", "g.leg circle", gap or 0.6)
            circles_first = first_edits("Keyframes of", "g.leg circle")
            capture_png(page, args.screenshot)
            _select_tab(page, "Preview")
            page.get_by_text("Convergence from random phases").first.wait_for(timeout=20_000)
            time.sleep(1.0)
            first = len(STARTS)
            preview = _measure(
                page, args.edits, "Convergence from random phases", "path.series", gap or 0.3,
            )  # fmt: skip
            preview_starts = STARTS[first:]
            preview_first = first_edits("Convergence from random phases", "path.series")
            first = len(STARTS)
            stability = _measure(
                page, args.edits, "Predicted stability margin", "path.series", gap or 0.3,
            )  # fmt: skip
            stability_starts = STARTS[first:]
            stability_first = first_edits("Predicted stability margin", "path.series")
            capture_png(page, args.screenshot.with_name(args.screenshot.stem + "-preview.png"))
            browser.close()
        report = {
            "edits": args.edits,
            "hide_3d": bool(args.hide_3d),
            "edit_priority": not args.no_edit_priority,
            "scene_skips": app.scene_skips,
            "sim_paused": bool(args.pause_sim),
            "gap_s": gap,
            "phase_circles": _summary(circles),
            "convergence_preview": _summary(preview),
            "stability_preview": _summary(stability),
            "first_of_burst": {
                "edits": args.first_edits,
                "apart_s": apart,
                "phase_circles": circles_first,
                "convergence_preview": preview_first,
                "stability_preview": stability_first,
            },
            "page_frame_interval_ms": round(statistics.median(frames), 1),
            "server_edit_to_circles_sent_ms": _summary(server_ms) if server_ms else None,
            "browser_edit_to_server_ms": _summary(
                [1e3 * (a - b) for a, b in zip(ARRIVALS, STARTS, strict=False)]
            ),
            "server_edit_to_convergence_sent_ms": _summary(
                _server_sent("convergence", preview_starts) or [math.nan]
            ),
            "server_edit_to_stability_sent_ms": _summary(
                _server_sent("stability", stability_starts) or [math.nan]
            ),
            "server_preview_job_ms": {
                k: round(v, 1) for k, v in app.preview_worker.last_times_ms.items()
            },
            "render_frame_ms": {
                "median": round(app.frame_stats().median_ms, 2),
                "p99": round(app.frame_stats().p99_ms, 2),
            },
        }
    finally:
        app.close()
    print(json.dumps(report))


if __name__ == "__main__":
    main()
