"""The editor goes first: while the user edits, the 3D scene holds still.

Without a GPU a browser draws one frame of the 3D view in software, in
100-250 ms on a 2-core machine (``benchmarks/bench_editor.py`` reports it as
``page_frame_interval_ms``). viser's page applies scene messages inside its
render loop, so a GUI message that arrives behind one (a redrawn phase
circle, a preview chart) waits for the next such frame; GUI-only messages
are applied at once when nothing else is queued. So while the user edits,
the render thread leaves the scene alone: for :data:`HOLD_S` after each
edit, and on until the edit's previews are out (at most :data:`MAX_WAIT_S`
after it). The first edit of a burst still waits for the scene messages
already on their way; the ones after it are shown as soon as they arrive.
The simulation itself runs on; only its drawing pauses, and the next scene
update shows the robot where it is by then.
"""

from __future__ import annotations

import time

#: The scene holds still this long after each edit [s] (typing is a burst
#: of edits a few hundred ms apart).
HOLD_S: float = 1.0
#: ... and on while the edit's previews are computed, up to this long after
#: it [s] (the first preview after start-up waits for the worker process).
MAX_WAIT_S: float = 2.0


def scene_waits(
    now_s: float,
    edited_at_s: float,
    edit_version: int,
    previews_version: int,
    *,
    hold_s: float = HOLD_S,
    max_wait_s: float = MAX_WAIT_S,
) -> bool:
    """Whether the 3D scene should skip this frame.

    Args:
        now_s: the time now [s] (one monotonic clock for both times).
        edited_at_s: when the last edit arrived [s] (-inf: never).
        edit_version: the editor's version now.
        previews_version: the version whose previews were computed last.
        hold_s, max_wait_s: see :data:`HOLD_S`, :data:`MAX_WAIT_S` [s]; a
            ``hold_s`` of 0 with a ``max_wait_s`` of 0 never waits.
    """
    since = now_s - edited_at_s
    if since < hold_s:
        return True
    return since < max_wait_s and previews_version != edit_version


class EditClock:
    """When the last edit arrived (an editor listener: it only stores the time)."""

    def __init__(self) -> None:
        self.edited_at_s = -float("inf")

    def edited(self) -> None:
        """Record an edit now (any thread; one float store)."""
        self.edited_at_s = time.monotonic()


__all__ = ["HOLD_S", "MAX_WAIT_S", "EditClock", "scene_waits"]
