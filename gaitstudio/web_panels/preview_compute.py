"""Where the editor's previews are computed: on the calling thread or in a worker process.

The convergence and stability previews are pure functions of a gait (and
the robot). On the preview thread they share the GIL with the 1 kHz
simulation thread and the render thread: in the running app each takes
2-5 times its CPU time alone (``benchmarks/bench_editor.py`` reports the
app's job times) and delays the 3D frames while it runs.
:class:`ProcessPreviews` computes them in one worker process instead (spawned,
so no thread state is inherited), where they use the second core and leave
the GIL to the simulation. :class:`LocalPreviews` computes them on the
calling thread (tests, and the fallback when the worker process fails).
Both give the same results (tested).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import threading
from concurrent.futures import BrokenExecutor, Future, ProcessPoolExecutor
from typing import Any, Protocol

from gaitstudio.errors import PreviewsClosed, PreviewTimeout, PreviewWorkerDied
from gaitstudio.gait.model import Gait
from gaitstudio.robot.model import Robot
from gaitstudio.robot.spec import RobotSpec
from gaitstudio.studio.preview import ConvergencePreview, convergence_preview
from gaitstudio.studio.stability_preview import CONTROLLER, StabilityPreview, stability_preview
from gaitstudio.studio.switch_strip import SwitchStrip, predict_strip
from gaitstudio.studio.synthesis import Synthesis, synthesize
from gaitstudio.studio.transition_preview import TransitionPrediction, predict_transition, unpack

_LOG = logging.getLogger("gaitstudio.web")

#: Longest wait for one preview from the worker process [s] (it starts in ~1-3 s).
TIMEOUT_S: float = 60.0
#: Fresh worker processes started after one timed out or died, before the
#: previews fall back to the calling thread for the rest of the session.
MAX_RESTARTS: int = 3


class Previews(Protocol):
    """Computes the editor's previews of a gait."""

    @property
    def has_robot(self) -> bool:
        """True when the stability preview is available (a robot is known)."""
        ...

    def convergence(self, gait: Gait, seeds: tuple[int, ...]) -> ConvergencePreview:
        """:func:`gaitstudio.studio.preview.convergence_preview` of ``gait``."""
        ...

    def stability(self, gait: Gait, method: str = CONTROLLER) -> StabilityPreview:
        """:func:`gaitstudio.studio.stability_preview.stability_preview` by
        ``method`` ("controller": the controller's own run; "fast": its
        quick model)."""
        ...

    def synthesize(self, failed: tuple[str, ...]) -> Synthesis:
        """:func:`gaitstudio.studio.synthesis.synthesize` for the robot with these
        legs failed (raises SynthesisError, or ValueError without a robot)."""
        ...

    def predict(
        self, packed: bytes, gait: Gait, duration_s: float | None, target: str | int
    ) -> TransitionPrediction:
        """:func:`gaitstudio.studio.transition_preview.predict_transition` of the
        controller ``packed`` by :func:`~gaitstudio.studio.transition_preview.pack`."""
        ...

    def strip(
        self, packed: bytes, gait: Gait, duration_s: float | None, target: str | int
    ) -> SwitchStrip:
        """:func:`gaitstudio.studio.switch_strip.predict_strip` of the controller
        ``packed`` by :func:`~gaitstudio.studio.transition_preview.pack`."""
        ...

    def close(self) -> None:
        """Release what the previews hold (a worker process)."""
        ...


class LocalPreviews:
    """Previews computed on the calling thread.

    ``robot`` must not be used by another thread (Pinocchio data is not
    thread-safe): give the previews their own :class:`Robot`.
    """

    def __init__(self, robot: Robot | None) -> None:
        self._robot = robot

    @property
    def has_robot(self) -> bool:
        return self._robot is not None

    def convergence(self, gait: Gait, seeds: tuple[int, ...]) -> ConvergencePreview:
        return convergence_preview(gait, seeds=seeds)

    def stability(self, gait: Gait, method: str = CONTROLLER) -> StabilityPreview:
        return stability_preview(self._need_robot("the stability preview"), gait, method=method)

    def synthesize(self, failed: tuple[str, ...]) -> Synthesis:
        return synthesize(self._need_robot("a gait synthesis"), tuple(failed))

    def predict(
        self, packed: bytes, gait: Gait, duration_s: float | None, target: str | int
    ) -> TransitionPrediction:
        robot = self._need_robot("a transition prediction")
        return predict_transition(unpack(packed, robot), gait, duration_s, target)

    def strip(
        self, packed: bytes, gait: Gait, duration_s: float | None, target: str | int
    ) -> SwitchStrip:
        robot = self._need_robot("a switch strip")
        return predict_strip(unpack(packed, robot), gait, duration_s, target)

    def close(self) -> None:
        pass

    def _need_robot(self, what: str) -> Robot:
        """The previews' robot, or ValueError: ``what`` needs a robot."""
        if self._robot is None:
            raise ValueError(f"{what} needs a robot")
        return self._robot


# -------------------------------------------------------- the worker process
_WORKER: LocalPreviews | None = None


def _local_of(spec: RobotSpec | None) -> LocalPreviews:
    """Local previews with their own robot model built from ``spec``."""
    return LocalPreviews(None if spec is None else Robot(spec))


def _start_worker(spec: RobotSpec | None) -> None:
    """Worker process initializer: its own previews and robot model, built
    once. Ctrl-C in a terminal reaches the whole process group; the app
    stops the worker itself, so the worker ignores SIGINT."""
    global _WORKER
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER = _local_of(spec)


def _in_worker(method: str, *args: Any) -> Any:
    """``_WORKER.<method>(*args)``, run in the worker process."""
    assert _WORKER is not None, "the worker initializer did not run"
    return getattr(_WORKER, method)(*args)


class ProcessPreviews:
    """Previews computed in one spawned worker process.

    The process starts at once (``spec``'s robot is built there, ~1-3 s) and
    takes one preview at a time. A preview that does not answer within
    ``timeout_s`` is dropped (:class:`PreviewTimeout`) and its process killed
    and replaced, so one slow gait neither blocks the next nor moves the
    work onto the simulation's GIL; a process that dies is replaced and the
    preview asked again. After :data:`MAX_RESTARTS` replacements the
    previews fall back to :class:`LocalPreviews` on the calling thread for
    the rest of the session (logged). After :meth:`close` the previews
    raise :class:`PreviewsClosed`.
    """

    def __init__(self, spec: RobotSpec | None, *, timeout_s: float = TIMEOUT_S) -> None:
        self._spec = spec
        self._timeout_s = float(timeout_s)
        self._local: LocalPreviews | None = None
        self._pool: ProcessPoolExecutor | None = None
        self._pid: Future[int]
        self._closed = False
        self.restarts = 0
        # close() (any thread) and a replacement (the preview thread) swap
        # the pool under this lock; never held while waiting for a result
        self._lock = threading.Lock()
        self._start_pool()

    def _start_pool(self) -> None:
        """A new worker process, started now (not at the next preview)."""
        self._pool = ProcessPoolExecutor(
            max_workers=1,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_start_worker,
            initargs=(self._spec,),
        )
        # its pid, to kill it if it hangs
        self._pid = self._pool.submit(os.getpid)

    @property
    def has_robot(self) -> bool:
        return self._spec is not None

    @property
    def in_process(self) -> bool:
        """True while previews run in the worker process (False after a fallback)."""
        return self._pool is not None

    def convergence(self, gait: Gait, seeds: tuple[int, ...]) -> ConvergencePreview:
        result: ConvergencePreview = self._call("convergence", gait, tuple(seeds))
        return result

    def stability(self, gait: Gait, method: str = CONTROLLER) -> StabilityPreview:
        result: StabilityPreview = self._call("stability", gait, method)
        return result

    def synthesize(self, failed: tuple[str, ...]) -> Synthesis:
        result: Synthesis = self._call("synthesize", tuple(failed))
        return result

    def predict(
        self, packed: bytes, gait: Gait, duration_s: float | None, target: str | int
    ) -> TransitionPrediction:
        result: TransitionPrediction = self._call("predict", packed, gait, duration_s, target)
        return result

    def strip(
        self, packed: bytes, gait: Gait, duration_s: float | None, target: str | int
    ) -> SwitchStrip:
        result: SwitchStrip = self._call("strip", packed, gait, duration_s, target)
        return result

    def _call(self, method: str, *args: Any) -> Any:
        """``LocalPreviews.<method>(*args)`` in the worker process, or here
        once the workers have failed :data:`MAX_RESTARTS` times."""
        if self._closed:
            raise PreviewsClosed("the previews are closed")
        for _attempt in range(2):  # a worker that died: once more in a new one
            pool = self._pool
            if pool is None:
                break
            try:
                return pool.submit(_in_worker, method, *args).result(self._timeout_s)
            except Exception as exc:
                if not self._replace_after(exc, pool):
                    raise
        if self._pool is not None:  # two workers died on it: not here either
            raise PreviewWorkerDied("the worker process died twice on this preview; dropped")
        if self._local is None:
            self._local = _local_of(self._spec)
        return getattr(self._local, method)(*args)

    def close(self) -> None:
        """Stop the worker process now: a preview under way there is dropped,
        and a caller waiting for one gets :class:`PreviewsClosed` at once.
        (Left to finish, a worker still starting up kept the app's exit
        waiting for seconds on a loaded machine.)"""
        with self._lock:
            self._closed = True
            self._stop_pool(kill=True)

    def _stop_pool(self, kill: bool) -> None:
        """Shut the pool down (the lock held); ``kill`` its process."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        # ProcessPoolExecutor has no public way to stop a busy worker (one
        # still starting has no pid yet); CPython keeps them in ``_processes``
        # until shutdown
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        if not kill:
            return
        if self._pid.done() and self._pid.exception() is None:
            with contextlib.suppress(ProcessLookupError):  # a hung job never ends
                os.kill(self._pid.result(), signal.SIGKILL)
            return
        for process in processes:  # still starting: no pid yet
            with contextlib.suppress(Exception):
                process.kill()

    def _replace_after(self, exc: Exception, pool: ProcessPoolExecutor) -> bool:
        """After a call to ``pool`` failed: False for an error of the preview
        itself (the caller re-raises it). A worker that timed out or died is
        killed and replaced (or, after :data:`MAX_RESTARTS`, dropped for
        local previews); a timeout raises :class:`PreviewTimeout`, a death
        returns True (ask again). Errors after :meth:`close` become
        PreviewsClosed (also one that closes while this runs: no new worker
        is started then)."""
        if self._closed:
            raise PreviewsClosed("the previews were closed") from exc
        if not isinstance(exc, (BrokenExecutor, TimeoutError)):
            return False
        with self._lock:
            if self._closed:
                raise PreviewsClosed("the previews were closed") from exc
            if self._pool is pool:  # (not replaced since the call began)
                self._stop_pool(kill=True)
                if self.restarts < MAX_RESTARTS:
                    self.restarts += 1
                    _LOG.warning("preview worker process failed (%r); starting a new one", exc)
                    self._start_pool()
                else:
                    _LOG.warning("preview worker process failed (%r); computing previews here", exc)
        if isinstance(exc, TimeoutError):
            raise PreviewTimeout(f"took over {self._timeout_s:g} s and was dropped") from exc
        return True


__all__ = [
    "MAX_RESTARTS",
    "TIMEOUT_S",
    "LocalPreviews",
    "PreviewTimeout",
    "PreviewWorkerDied",
    "Previews",
    "PreviewsClosed",
    "ProcessPreviews",
]
