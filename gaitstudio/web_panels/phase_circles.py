"""Phase circles (paper Fig. 2): one per keyframe of the edited gait, and a live one.

Each circle shows every leg's phase as a coloured marker at angle theta:
counter-clockwise, phase 0 (liftoff) at the right, upper half swing, lower
half stance (ERRATA). The keyframe circles are redrawn right after each edit
by the editing thread (an editor listener: the circles should answer an
edit before the previews), and by the render thread if one was missed;
cells that are not valid phases are left out; the live circle shows the
oscillators' phases (filled) and the current target keyframe (hollow) from
the snapshots, at :data:`LIVE_HZ`. Both are inline SVG (viser's
``add_html``, :mod:`gaitstudio.web_panels.circle_svg`): the browser redraws
one in about a millisecond, where a Plotly figure took tens of ms of the
page's main thread with software rendering.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import numpy as np
import viser

from gaitstudio.studio.editor import GaitDraft
from gaitstudio.studio.editor_text import read_phase_text
from gaitstudio.web_panels import SimSnapshotLike
from gaitstudio.web_panels.circle_svg import live_circle_svg, phase_circles_svg
from gaitstudio.web_panels.editor import EditorPanel

#: Redraws per second of the live circle (building one costs ~0.2 ms).
LIVE_HZ: float = 4.0


@dataclass(frozen=True)
class PhaseCircleHandles:
    """The two SVG drawings (``content`` is the markup)."""

    keyframes: viser.GuiHtmlHandle
    live: viser.GuiHtmlHandle


def draft_phases(draft: GaitDraft) -> list[list[float | None]]:
    """The draft's cells as phases [rad]; None where a cell is not a phase."""
    return [[read_phase_text(text)[0] for text in row] for row in draft.cells]


def keyframe_svg_of(draft: GaitDraft, times: list[float] | None = None) -> str:
    """The keyframe phase circles of a draft, as SVG."""
    return phase_circles_svg(
        draft_phases(draft), draft.legs, title=f"Keyframes of {draft.name or '?'}", times=times
    )


class PhaseCirclesPanel:
    """Keyframe circles of the edited gait plus the live oscillators."""

    def __init__(self, gui: viser.GuiApi, editor: EditorPanel, *, live_hz: float = LIVE_HZ):
        self._editor = editor
        self._live_period_s = 1.0 / float(live_hz)
        _version, draft, _check = editor.state()
        with gui.add_folder("Phase circles"):
            keyframes = gui.add_html(keyframe_svg_of(draft))
            live = gui.add_html(live_circle_svg(None, None, editor.legs))
        self.handles = PhaseCircleHandles(keyframes, live)
        self.shown_version = -1
        self._last_live = -np.inf
        self._lock = threading.Lock()
        self.redraw_keyframes()
        editor.add_listener(self.redraw_keyframes, first=True)

    def redraw_keyframes(self) -> bool:
        """Redraw the keyframe circles if the draft changed; True if redrawn."""
        version, draft, check = self._editor.state()
        with self._lock:
            if version <= self.shown_version:
                return False
            times = None
            if check.gait is not None and not check.gait.uniform_times:
                times = [float(t) for t in check.gait.times]
            self.handles.keyframes.content = keyframe_svg_of(draft, times)
            self.shown_version = version
            return True

    def update(self, snapshot: SimSnapshotLike) -> None:
        """Redraw the keyframe circles on edits; the live circle at LIVE_HZ."""
        self.redraw_keyframes()
        now = time.monotonic()
        if now - self._last_live < self._live_period_s:
            return
        ctrl = snapshot.controller
        phases = getattr(ctrl, "phases", None) if ctrl is not None else None
        if phases is None:
            return
        self._last_live = now
        targets = getattr(ctrl, "target_phases", None)
        name = getattr(ctrl, "gait_name", "")
        self.handles.live.content = live_circle_svg(
            np.asarray(phases, dtype=float),
            None if targets is None else np.asarray(targets, dtype=float),
            self._editor.legs,
            title=f"Oscillators now ({name})" if name else "Oscillators now",
        )


__all__ = ["LIVE_HZ", "PhaseCirclesPanel", "draft_phases", "keyframe_svg_of"]
