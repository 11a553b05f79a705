"""Stability panel: margin over the last seconds, search effort, fallbacks.

The legs the arrangement search froze are drawn on the robot by the scene
(:mod:`gaitstudio.web_panels.scene`).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import viser
import viser.uplot

from gaitstudio.web_panels import FloatArray, SimSnapshotLike
from gaitstudio.web_panels.scene_geometry import SAFE_MARGIN_M  # the polygon turns red below

#: Seconds of margin history shown [s].
WINDOW_S: float = 10.0
#: Where an undefined margin (< 3 feet down) is drawn on the plot [m].
PLOT_FLOOR_M: float = -0.05


@dataclass(frozen=True)
class StabilityHandles:
    """GUI handles of the stability panel."""

    folder: viser.GuiFolderHandle
    plot: viser.GuiUplotHandle
    stats: viser.GuiMarkdownHandle


class MarginHistory:
    """Ring buffer of (controller time [s], margin [m]) over a time window."""

    def __init__(self, window_s: float = WINDOW_S) -> None:
        self.window_s = float(window_s)
        self._times: deque[float] = deque()
        self._margins: deque[float] = deque()

    def add(self, time_s: float, margin_m: float) -> None:
        """Append a sample; a time going backwards (reset) clears the buffer."""
        if self._times and time_s < self._times[-1]:
            self.clear()
        if self._times and time_s == self._times[-1]:
            return
        self._times.append(float(time_s))
        self._margins.append(float(margin_m))
        while self._times and self._times[0] < time_s - self.window_s:
            self._times.popleft()
            self._margins.popleft()

    def clear(self) -> None:
        """Forget every sample."""
        self._times.clear()
        self._margins.clear()

    def __len__(self) -> int:
        return len(self._times)

    def arrays(self) -> tuple[FloatArray, FloatArray]:
        """(times [s], margins [m]); non-finite margins drawn at PLOT_FLOOR_M."""
        times = np.fromiter(self._times, dtype=np.float64, count=len(self._times))
        margins = np.fromiter(self._margins, dtype=np.float64, count=len(self._margins))
        margins = np.where(np.isfinite(margins), margins, PLOT_FLOOR_M)
        return times, np.maximum(margins, PLOT_FLOOR_M)


def stats_text(
    margin_m: float, checked: int, fallbacks: int, frozen: int, held: bool = False
) -> str:
    """Markdown of the current margin [m], search effort and fallback count.

    ``held``: the CPG waits while the body shifts at a keyframe change
    (every leg still, by design); said as such rather than as legs the
    search froze.
    """
    margin = f"{margin_m:.3f} m" if math.isfinite(margin_m) else "none (< 3 feet)"
    now = (
        "CPG held: the body shifts before the next keyframe"
        if held
        else f"legs frozen by the search: {frozen}"
    )
    return (
        f"Margin: {margin}  \nArrangements checked: {checked}  \n"
        f"Fallbacks: {fallbacks} frames | {now}"
    )


class StabilityPanel:
    """Margin plot and search statistics (render only; no callbacks)."""

    def __init__(self, gui: viser.GuiApi, *, window_s: float = WINDOW_S) -> None:
        self.history = MarginHistory(window_s)
        self.fallback_frames = 0
        with gui.add_folder("Stability") as folder:
            plot = gui.add_uplot(
                data=(np.zeros(1), np.zeros(1), np.full(1, SAFE_MARGIN_M)),
                series=(
                    viser.uplot.Series(label="t [s]"),
                    viser.uplot.Series(label="margin [m]", stroke="#1f77b4", width=2),
                    viser.uplot.Series(
                        label=f"safe ({100 * SAFE_MARGIN_M:g} cm)",
                        stroke="#d62728",
                        width=1,
                        dash=(4.0, 4.0),
                    ),
                ),
                scales={"x": viser.uplot.Scale(time=False, auto=True)},
                title="Stability margin [m]",
                aspect=2.0,
                # room above the plot for the top y tick's label (uPlot's
                # automatic padding cut it in half)
                padding=(12, 8, 0, 0),
            )
            stats = gui.add_markdown("Margin: -")
        self.handles = StabilityHandles(folder, plot, stats)
        self._last_time_s = -math.inf
        self._last_text = ""

    def update(self, snapshot: SimSnapshotLike) -> None:
        """Append the margin, redraw the plot, show search statistics."""
        ctrl = snapshot.controller
        if ctrl is None:
            return
        if ctrl.time_s < self._last_time_s:  # reset
            self.fallback_frames = 0
        if ctrl.time_s != self._last_time_s:
            self.history.add(ctrl.time_s, ctrl.margin_m)
            self.fallback_frames += int(bool(ctrl.fallback))
            self._last_time_s = ctrl.time_s
            times, margins = self.history.arrays()
            self.handles.plot.data = (times, margins, np.full_like(times, SAFE_MARGIN_M))
        held = bool(ctrl.held)
        frozen = 0 if held else int(np.count_nonzero(~np.asarray(ctrl.enabled, dtype=bool)))
        text = stats_text(
            float(ctrl.margin_m),
            int(ctrl.arrangements_checked),
            self.fallback_frames,
            frozen,
            held,
        )
        if text != self._last_text:
            self.handles.stats.content = text
            self._last_text = text
