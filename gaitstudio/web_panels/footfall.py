"""Footfall diagrams (paper Fig. 6): the edited gait, and the recent run.

- The edited gait's diagram (one cycle) is a preview-worker job, redrawn
  after each valid edit.
- The run's diagram is drawn from the grounded flags of the snapshots the
  render thread sees, over the last :data:`TRACE_S` seconds of controller
  time, with the last transition's window shaded (request to coupling, or
  to now while it is still coupling). Redrawn at :data:`REDRAW_HZ`.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser

from gaitstudio.gait.footfall import Footfall, footfall_data, footfall_from_trace
from gaitstudio.gait.model import Gait
from gaitstudio.web_panels import SimSnapshotLike
from gaitstudio.web_panels.chart_svg import placeholder_svg
from gaitstudio.web_panels.charts import footfall_svg

#: Seconds of controller time kept for the run's diagram [s].
TRACE_S: float = 10.0
#: Redraws per second of the run's diagram.
REDRAW_HZ: float = 1.0


@dataclass(frozen=True)
class FootfallHandles:
    """The two footfall diagrams (SVG)."""

    gait: viser.GuiHtmlHandle
    run: viser.GuiHtmlHandle


class GroundTrace:
    """Ring buffer of (controller time [s], grounded flags (N,)) samples."""

    def __init__(self, window_s: float = TRACE_S) -> None:
        self.window_s = float(window_s)
        self._times: deque[float] = deque()
        self._flags: deque[np.ndarray] = deque()

    def add(self, time_s: float, grounded: Any) -> None:
        """Append a sample; time going backwards (a reset) clears the buffer."""
        t = float(time_s)
        if self._times and t < self._times[-1]:
            self.clear()
        if self._times and t == self._times[-1]:
            return
        flags = np.asarray(grounded, dtype=bool).copy()
        if self._flags and flags.shape != self._flags[-1].shape:
            self.clear()
        self._times.append(t)
        self._flags.append(flags)
        while self._times and self._times[0] < t - self.window_s:
            self._times.popleft()
            self._flags.popleft()

    def clear(self) -> None:
        """Forget every sample."""
        self._times.clear()
        self._flags.clear()

    def __len__(self) -> int:
        return len(self._times)

    def footfall(
        self, legs: tuple[str, ...] | None = None, window: tuple[float, float] | None = None
    ) -> Footfall | None:
        """The contact intervals of the buffer (None with fewer than 2 samples)."""
        if len(self._times) < 2:
            return None
        t = np.fromiter(self._times, dtype=float, count=len(self._times))
        g = np.array(self._flags, dtype=bool)
        if window is not None:
            if window[1] < t[0] or window[0] > t[-1]:
                window = None  # not in the buffer (over, or from before a reset)
            else:
                window = (max(window[0], float(t[0])), min(window[1], float(t[-1])))
        names = legs if legs is not None and len(legs) == g.shape[1] else None
        return footfall_from_trace(t, g, window=window, legs=names)


def transition_window(status: Any, now_s: float) -> tuple[float, float] | None:
    """(request, coupling) controller times [s] of a transition status; to now
    while it has not coupled yet."""
    if status is None:
        return None
    start = float(getattr(status, "start_s", now_s))
    after = getattr(status, "coupled_after_s", None)
    if after is not None:
        return start, start + float(after)
    if getattr(status, "coupled", False):
        return start, start + float(getattr(status, "requested_s", 0.0))
    return start, float(now_s)


def gait_footfall_svg(gait: Gait) -> str:
    """One cycle of ``gait`` as a footfall diagram (SVG)."""
    title = f"Footfall of {gait.name} (edited gait, one cycle)"
    return footfall_svg(footfall_data(gait, samples=360), title, cycle_axis=True)


class FootfallPanel:
    """Footfall of the edited gait and of the last seconds of the run."""

    def __init__(
        self, gui: viser.GuiApi, legs: tuple[str, ...], *, redraw_hz: float = REDRAW_HZ
    ) -> None:
        self._legs = tuple(legs)
        self._period_s = 1.0 / float(redraw_hz)
        with gui.add_folder("Footfall"):
            gait_plot = gui.add_html(placeholder_svg("Footfall of the edited gait"))
            run_plot = gui.add_html(placeholder_svg(f"Last {TRACE_S:g} s of the run", "waiting..."))
        self.handles = FootfallHandles(gait_plot, run_plot)
        self.trace = GroundTrace()
        self._last_draw = -np.inf
        self.last_window: tuple[float, float] | None = None
        self._last_transition: Any = None
        self._last_time_s = -np.inf

    def show_gait(self, gait: Gait) -> None:
        """Draw the edited gait's diagram (a preview-worker job)."""
        self.handles.gait.content = gait_footfall_svg(gait)

    def update(self, snapshot: SimSnapshotLike) -> None:
        """Record the grounded flags; redraw the run's diagram at REDRAW_HZ."""
        ctrl = snapshot.controller
        grounded = getattr(ctrl, "grounded", None) if ctrl is not None else None
        if ctrl is None or grounded is None:
            return
        now_s = float(ctrl.time_s)
        if now_s < self._last_time_s:  # a reset: its transitions are gone
            self._last_transition = None
            self._last_draw = -np.inf
        self._last_time_s = now_s
        self.trace.add(now_s, grounded)
        if ctrl.transition is not None:
            self._last_transition = ctrl.transition
        now = time.monotonic()
        if now - self._last_draw < self._period_s:
            return
        self._last_draw = now
        window = transition_window(self._last_transition, now_s)
        footfall = self.trace.footfall(self._legs, window)
        if footfall is None:
            return
        self.last_window = footfall.window
        status = self._last_transition
        title = f"Last {TRACE_S:g} s of the run"
        if footfall.window is not None and status is not None:
            title += f" (transition {status.source} -> {status.destination})"
        self.handles.run.content = footfall_svg(footfall, title)


__all__ = [
    "REDRAW_HZ",
    "TRACE_S",
    "FootfallHandles",
    "FootfallPanel",
    "GroundTrace",
    "gait_footfall_svg",
    "transition_window",
]
