"""The Transitions panel's prediction: what pressing ``Transition`` now would do.

:class:`TransitionPredictor` owns one thread. About once a second (not while
the gait editor is busy: its previews share the worker process) it asks the
sim loop for a packed copy of the live controller (a :class:`Call`: ~1 ms on
the sim thread, :func:`gaitstudio.studio.transition_preview.pack`), has the
previews' worker process run the selected transition on it
(:func:`~gaitstudio.studio.transition_preview.predict_transition`, kinematic) and
keeps the result; the panel shows :attr:`TransitionPredictor.latest`. Given
``strip``, it then has the worker predict the same request at each moment of
the next cycle from the same copy
(:func:`~gaitstudio.studio.switch_strip.predict_strip`), kept in
:attr:`TransitionPredictor.latest_strip` for the safe-switch strip and
``Transition when best``.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from typing import Any

from gaitstudio.sim.sim_loop import Call
from gaitstudio.studio.switch_strip import SwitchStrip
from gaitstudio.studio.transition_preview import TransitionPrediction, pack
from gaitstudio.web_panels import Post

_LOG = logging.getLogger("gaitstudio.web")

#: Seconds between predictions (each takes ~0.1-0.3 s in the worker, a strip 0.5-6 s).
PERIOD_S = 1.0

Selection = tuple[Any, float | None, str | int]  #: (gait, transition time [s], target)
Predict = Callable[[bytes, Any, float | None, str | int], Any]


class TransitionPredictor:
    """Predicts the selected transition from the live state, off the GUI threads."""

    def __init__(
        self,
        post: Post,
        predict: Predict,
        selection: Callable[[], Selection | None],
        *,
        strip: Predict | None = None,
        idle: Callable[[], bool] = lambda: True,
        period_s: float = PERIOD_S,
    ) -> None:
        """``predict``: the previews' ``predict``; ``strip``: their
        ``strip`` (None: no strip); ``selection``: what the panel would
        request now (None: nothing to predict); ``idle``: False while the
        worker process is better left to the editor."""
        self._post, self._predict, self._selection, self._idle = post, predict, selection, idle
        self._strip = strip
        self._period_s = float(period_s)
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._latest: tuple[Selection, TransitionPrediction] | None = None
        self._latest_strip: tuple[Selection, SwitchStrip] | None = None
        self.predictions = 0
        self.strips = 0
        self._thread = threading.Thread(target=self._run, name="gaitstudio-predict", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def close(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout_s)

    @property
    def latest(self) -> tuple[Selection, TransitionPrediction] | None:
        """The last prediction and the selection it was made for."""
        with self._lock:
            return self._latest

    @property
    def latest_strip(self) -> tuple[Selection, SwitchStrip] | None:
        """The last strip and the selection it was made for."""
        with self._lock:
            return self._latest_strip

    def predict_now(self, timeout_s: float = 5.0) -> TransitionPrediction | None:
        """One prediction of the current selection, then its strip (when
        the predictor has ``strip``), on the calling thread."""
        selection = self._selection()
        if selection is None:
            return None
        box: queue.Queue[bytes] = queue.Queue(maxsize=1)
        self._post(Call(lambda controller: box.put(pack(controller))))
        try:
            packed = box.get(timeout=timeout_s)
        except queue.Empty:
            return None  # the sim loop is paused or busy
        gait, duration, target = selection
        result: TransitionPrediction = self._predict(packed, gait, duration, target)
        with self._lock:
            self._latest = (selection, result)
            self.predictions += 1
        if self._strip is not None and not self._stop.is_set():
            strip: SwitchStrip = self._strip(packed, gait, duration, target)
            with self._lock:
                self._latest_strip = (selection, strip)
                self.strips += 1
        return result

    def _run(self) -> None:
        while not self._stop.wait(self._period_s):
            if not self._idle():
                continue
            try:
                self.predict_now()
            except Exception:  # e.g. the previews closed; the app goes on
                if self._stop.is_set():
                    return
                _LOG.warning("transition prediction failed", exc_info=True)


__all__ = ["PERIOD_S", "TransitionPredictor"]
