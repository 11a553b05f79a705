"""Preview panel: CPG convergence and predicted stability of the edited gait.

The previews cost ~70 ms (convergence), ~6 ms (stability, the quick
``fast`` model, shown first) and 0.15-0.85 s (stability, the controller's
own kinematic run at 1 ms, which replaces it) per edit, too much for a GUI
callback or the render thread. Edits only wake
a :class:`PreviewWorker` thread (the editor's listener sets an event); the
worker waits :data:`DEBOUNCE_S` for typing to settle, takes the latest valid
gait and runs its jobs in order, skipping the rest when a newer edit
arrives. It never touches the sim loop. The panel's jobs get the previews
from a :class:`~gaitstudio.web_panels.preview_compute.Previews`: in the app
a worker process (off the GIL that the simulation holds), in tests the
calling thread with its own :class:`~gaitstudio.robot.model.Robot`.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import viser

from gaitstudio.errors import GaitstudioError
from gaitstudio.gait.model import Gait
from gaitstudio.studio.stability_preview import CONTROLLER, FAST
from gaitstudio.web_panels import SimSnapshotLike
from gaitstudio.web_panels.chart_svg import placeholder_svg
from gaitstudio.web_panels.charts import (
    CONVERGENCE_TITLE,
    STABILITY_TITLE,
    convergence_svg,
    stability_svg,
)
from gaitstudio.web_panels.editor import EditorPanel
from gaitstudio.web_panels.figures import coupling_caption, stability_caption
from gaitstudio.web_panels.markdown import literal
from gaitstudio.web_panels.preview_compute import Previews

_LOG = logging.getLogger("gaitstudio.web")

#: Wait after an edit before recomputing, so that typing coalesces [s].
DEBOUNCE_S: float = 0.01

#: A preview job: runs on the worker thread with the gait to preview.
Job = Callable[[Gait], None]


class PreviewWorker:
    """One background thread running preview jobs for the editor's latest gait."""

    def __init__(self, editor: EditorPanel, debounce_s: float = DEBOUNCE_S) -> None:
        self._editor = editor
        self._debounce_s = float(debounce_s)
        self._jobs: list[tuple[str, Job]] = []
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._idle = threading.Event()
        self.done_version = -1
        self.last_times_ms: dict[str, float] = {}
        self.errors = 0
        #: job name -> why it failed for the latest gait (a job that then
        #: succeeds is removed); its figure still shows an earlier gait
        self.failures: dict[str, str] = {}
        self._thread: threading.Thread | None = None
        editor.add_listener(self._wake.set)

    def add_job(self, name: str, job: Job, *, first: bool = False) -> None:
        """Run ``job(gait)`` for every new valid gait, after the jobs added
        before (``first``: before them; for cheap jobs)."""
        if first:
            self._jobs.insert(0, (name, job))
        else:
            self._jobs.append((name, job))

    def start(self) -> None:
        """Start the thread (and compute the editor's current gait)."""
        if self._thread is not None:
            return
        self._thread = threading.Thread(target=self._run, name="gaitstudio-preview", daemon=True)
        self._thread.start()
        self._wake.set()

    def request_stop(self) -> None:
        """Ask the thread to stop (no wait); a job that fails from now on,
        e.g. because its previews were closed under it, fails quietly."""
        self._stop.set()
        self._wake.set()

    def stop(self, timeout_s: float = 2.0) -> None:
        """Stop the thread (a job under way finishes first) and join it."""
        self.request_stop()
        if self._thread is not None:
            self._thread.join(timeout_s)

    def wait_idle(self, timeout_s: float = 10.0) -> bool:
        """Block until the latest edit is computed (for tests); True if it was."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.done_version == self._editor.version and not self._wake.is_set():
                return True
            time.sleep(0.01)
        return False

    def run_once(self) -> bool:
        """Compute the editor's latest gait now on this thread; True if it was valid."""
        version, _draft, check = self._editor.state()
        if check.gait is None:
            self.done_version = version
            return False
        for name, job in self._jobs:
            if self._stop.is_set():
                return False  # the app is closing
            if self._editor.version != version and self._thread is not None:
                return False  # a newer edit: start over with it
            start = time.perf_counter()
            try:
                job(check.gait)
            except Exception as exc:
                if self._stop.is_set():
                    return False  # e.g. the previews were closed under the job
                self.errors += 1
                # replaced whole, never changed in place: the render thread
                # reads it without a lock
                self.failures = {**self.failures, name: str(exc) or type(exc).__name__}
                if self.errors <= 3:  # an expected failure in one line, a bug with its trace
                    if isinstance(exc, GaitstudioError):
                        _LOG.warning("preview job %s failed: %s", name, exc)
                    else:
                        _LOG.exception("preview job %s failed", name)
            else:
                if name in self.failures:
                    self.failures = {k: v for k, v in self.failures.items() if k != name}
            self.last_times_ms[name] = 1e3 * (time.perf_counter() - start)
        self.done_version = version
        return True

    def _run(self) -> None:
        while not self._stop.is_set():
            self._wake.wait()
            if self._stop.is_set():
                return
            time.sleep(self._debounce_s)
            self._wake.clear()
            self.run_once()


@dataclass(frozen=True)
class PreviewHandles:
    """GUI handles of the preview panel."""

    status: viser.GuiMarkdownHandle
    coupling: viser.GuiMarkdownHandle
    convergence: viser.GuiHtmlHandle
    stability_text: viser.GuiMarkdownHandle
    stability: viser.GuiHtmlHandle


class PreviewPanel:
    """Convergence (phases vs time, time to couple) and stability over a cycle."""

    def __init__(
        self,
        gui: viser.GuiApi,
        editor: EditorPanel,
        worker: PreviewWorker,
        previews: Previews,
        *,
        seeds: tuple[int, ...] = (0, 1, 2),
    ) -> None:
        self._editor = editor
        self._previews = previews
        self._seeds = seeds
        with gui.add_folder("Preview of the edited gait"):
            status = gui.add_markdown("Preview: computing...")
            coupling = gui.add_markdown("")
            convergence = gui.add_html(placeholder_svg(CONVERGENCE_TITLE))
            stability_text = gui.add_markdown(
                "" if previews.has_robot else "Stability preview needs the robot model."
            )
            stability = gui.add_html(
                placeholder_svg(STABILITY_TITLE, "computing..." if previews.has_robot else "-")
            )
        self.handles = PreviewHandles(status, coupling, convergence, stability_text, stability)
        self.shown: dict[str, str] = {}
        worker.add_job("convergence", self._convergence)
        if previews.has_robot:  # the quick model first, then the controller's own run
            worker.add_job("stability", self._stability_quick)
            worker.add_job("stability_run", self._stability)
        self._worker = worker
        self._status = ""

    def _convergence(self, gait: Gait) -> None:
        preview = self._previews.convergence(gait, self._seeds)
        self.handles.convergence.content = convergence_svg(preview, gait.legs)
        self.handles.coupling.content = coupling_caption(preview)
        self.shown["convergence"] = gait.name

    def _stability_quick(self, gait: Gait) -> None:
        self._show_stability(gait, FAST, "stability", "  \n_The controller's own run follows..._")

    def _stability(self, gait: Gait) -> None:
        self._show_stability(gait, CONTROLLER, "stability_run", "")

    def _show_stability(self, gait: Gait, method: str, job: str, note: str) -> None:
        preview = self._previews.stability(gait, method)
        self.handles.stability.content = stability_svg(preview)
        self.handles.stability_text.content = stability_caption(preview) + note
        self.shown[job] = gait.name

    def update(self, snapshot: SimSnapshotLike) -> None:
        """Show whether the previews match the draft (render thread)."""
        version, draft, check = self._editor.state()
        if check.gait is None:
            text = "Preview: the draft has problems; showing the last valid gait."
        elif self._worker.done_version != version:
            text = f"Preview of **{literal(draft.name)}**: computing..."
        elif failures := self._worker.failures:  # one reference: it is replaced, not changed
            failed = "; ".join(
                f"the {job} preview failed ({reason})" for job, reason in failures.items()
            )
            text = (
                f"Preview of **{literal(draft.name)}**: {literal(failed)}; "
                "its figure still shows an earlier gait."
            )
        else:
            ms = ", ".join(f"{k} {v:.0f} ms" for k, v in self._worker.last_times_ms.items())
            text = f"Preview of **{literal(draft.name)}** ({ms})"
        if text != self._status:
            self.handles.status.content = text
            self._status = text


__all__ = ["DEBOUNCE_S", "PreviewHandles", "PreviewPanel", "PreviewWorker"]
