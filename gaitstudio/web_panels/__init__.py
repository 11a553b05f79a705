"""Panels of the web app: one module per panel, plus the shared plumbing.

Every panel follows the same contract:

- its constructor builds GUI handles (kept in a small dataclass) on a
  ``viser`` GUI API;
- its callbacks only *post one command* to the sim loop (or set a flag);
  a callback body is wrapped by :func:`guarded`, so bad client input is
  refused with a notification and never reaches the sim loop;
- ``update(snapshot)`` renders the latest immutable sim snapshot; the app's
  render loop calls it at ~30 Hz from one thread (never the sim thread).

The snapshot types are described here as read-only protocols, so panels can
be tested against small fakes as well as the real ``SimSnapshot``.
"""

from __future__ import annotations

import functools
import logging
import math
import threading
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from gaitstudio.errors import GaitstudioError, InputRefused
from gaitstudio.sim.sim_loop import Command

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Posts one command to the sim loop (``SimLoop.post``).
Post = Callable[[Command], None]

_LOG = logging.getLogger("gaitstudio.web")

#: A refused number is put back only when no other value follows within
#: this time [s]: a number box sends each keystroke (:func:`guarded`).
TYPING_SETTLE_S = 1.5


class GaitLike(Protocol):
    """What the panels read from a :class:`gaitstudio.gait.model.Gait`."""

    @property
    def name(self) -> str: ...
    @property
    def period_s(self) -> float: ...
    @property
    def num_keyframes(self) -> int: ...


class TransitionLike(Protocol):
    """What the panels read from the controller's ``TransitionStatus``."""

    @property
    def target_kind(self) -> str: ...
    @property
    def progress(self) -> float: ...
    @property
    def liftoffs(self) -> int: ...
    @property
    def stoppage_pct(self) -> float: ...
    @property
    def coupled(self) -> bool: ...
    @property
    def coupled_after_s(self) -> float | None: ...
    @property
    def destination(self) -> str: ...


class ControllerSnapshotLike(Protocol):
    """What the panels read from a ``ControllerSnapshot`` (body frame)."""

    @property
    def time_s(self) -> float: ...
    @property
    def gait_name(self) -> str: ...
    @property
    def destination_name(self) -> str | None: ...
    @property
    def transition(self) -> TransitionLike | None: ...
    @property
    def enabled(self) -> BoolArray: ...
    @property
    def arrangements_checked(self) -> int: ...
    @property
    def fallback(self) -> bool: ...
    @property
    def held(self) -> bool: ...
    @property
    def next_polygon_in_body(self) -> FloatArray: ...
    @property
    def target_region_in_body(self) -> FloatArray: ...
    @property
    def margin_m(self) -> float: ...


class BackendStateLike(Protocol):
    """What the panels read from a :class:`gaitstudio.sim.backend.BackendState`."""

    @property
    def time_s(self) -> float: ...
    @property
    def base_position_in_world(self) -> FloatArray: ...
    @property
    def base_wxyz_in_world(self) -> FloatArray: ...
    @property
    def joint_angles(self) -> FloatArray: ...
    @property
    def feet_in_world(self) -> FloatArray: ...
    @property
    def foot_contacts(self) -> BoolArray: ...
    @property
    def com_in_world(self) -> FloatArray: ...
    @property
    def fell(self) -> bool: ...


class SimSnapshotLike(Protocol):
    """What the panels read from a ``SimSnapshot``."""

    @property
    def tick(self) -> int: ...
    @property
    def sim_time_s(self) -> float: ...
    @property
    def paused(self) -> bool: ...
    @property
    def speed(self) -> float: ...
    @property
    def mode(self) -> str: ...
    @property
    def real_time_factor(self) -> float: ...
    @property
    def controller(self) -> ControllerSnapshotLike | None: ...
    @property
    def backend(self) -> BackendStateLike | None: ...
    @property
    def error(self) -> str | None: ...
    @property
    def control_dt_s(self) -> float: ...
    @property
    def scheduled(self) -> Any: ...


class _Guarded:
    """The callable :func:`guarded` returns (see there); ``cancel()`` drops
    a put-back still waiting (call it when the app closes)."""

    def __init__(self, fn: Callable[[Any], None], restore: Any, settle_s: float) -> None:
        functools.update_wrapper(self, fn)
        self._fn, self._restore, self._settle_s = fn, restore, settle_s
        self._accepted = [restore.value] if restore is not None else []
        # re-entered by our own put-back, on this thread: viser runs the
        # callbacks again when the value is set
        self._local = threading.local()
        self._lock = threading.RLock()  # one event or put-back at a time
        self._generation = 0  # events so far: a put-back of an older one is moot
        self._timer: threading.Timer | None = None

    def cancel(self) -> None:
        with self._lock:
            self._generation += 1
            if self._timer is not None:
                self._timer.cancel()
                self._timer = None

    def __call__(self, event: Any) -> None:
        if getattr(self._local, "restoring", False):
            return  # our own put-back: the app already runs with that value
        with self._lock:
            self._generation += 1
            if self._timer is not None:  # a newer value: the refusal is moot
                self._timer.cancel()
                self._timer = None
            try:
                self._fn(event)
            except Exception as exc:
                if not isinstance(exc, GaitstudioError):
                    _LOG.exception("GUI callback %s failed", getattr(self._fn, "__name__", "?"))
                message = str(exc) or type(exc).__name__
                if self._restore is not None and self._settle_s > 0:
                    args = (event, message, self._generation)
                    self._timer = threading.Timer(self._settle_s, self._put_back, args)
                    self._timer.daemon = True
                    self._timer.start()
                else:
                    self._put_back(event, message, self._generation)
            else:
                if self._restore is not None:
                    self._accepted[:] = [self._restore.value]

    def _put_back(self, event: Any, message: str, generation: int) -> None:
        with self._lock:
            if generation != self._generation:
                return  # another value came (or the app closed): nothing to say
            self._timer = None
            notify(getattr(event, "client", None), "Refused", message)
            restore, accepted = self._restore, self._accepted
            if restore is None or not accepted or restore.value == accepted[0]:
                return
            self._local.restoring = True
            try:
                restore.value = accepted[0]  # viser runs the callbacks again
            finally:
                self._local.restoring = False


def guarded(fn: Callable[[Any], None], *, restore: Any = None, settle_s: float = 0.0) -> _Guarded:
    """Wrap a GUI callback so that no exception escapes it.

    A :class:`GaitstudioError` (e.g. :class:`InputRefused`) becomes a
    notification to the client that sent the event; any other exception is
    logged and also notified. The server and the sim loop keep running.

    ``restore``: an input handle whose refused value is put back to the last
    accepted one (its value when wrapped, then after each accepted event), so
    the widget never shows a value the app did not take for long.

    ``settle_s`` [s]: with ``restore``, a refused value is put back (and the
    refusal shown) only if no other value follows within this time. A
    number box sends every keystroke: typing 0.5 over 2 sends 0 first, and
    putting 2 back at once made the box read 2.5. The put-back then runs on
    a timer thread; events and put-backs take one lock, and a put-back for
    an event older than the last one does nothing.
    """
    return _Guarded(fn, restore, settle_s)


def notify(
    client: Any, title: str, body: str, color: str = "red", auto_close_s: float = 6.0
) -> None:
    """Show a notification on one client: red (the default) for a refusal or
    an error, green for a success, yellow for a question. For a
    server-side event (no client) a refusal is logged as a warning, anything
    else at INFO."""
    if client is None:
        _LOG.log(logging.WARNING if color == "red" else logging.INFO, "%s: %s", title, body)
        return
    try:
        client.add_notification(title, body, auto_close_seconds=auto_close_s, color=color)
    except Exception:  # a client that just disconnected
        _LOG.info("could not notify client: %s: %s", title, body)


def choice(value: object, options: Sequence[str], what: str) -> str:
    """Return ``value`` if it is one of ``options``; else raise InputRefused."""
    if not isinstance(value, str) or value not in options:
        raise InputRefused(f"{what}: {value!r} is not one of {', '.join(options)}")
    return value


def finite_in(value: object, low: float, high: float, what: str) -> float:
    """Return ``value`` as a float in [low, high]; else raise InputRefused.

    Rejects NaN, infinities, booleans and non-numbers.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputRefused(f"{what}: {value!r} is not a number")
    number = float(value)
    if not math.isfinite(number) or not low <= number <= high:
        raise InputRefused(f"{what}: {value!r} is not in [{low:g}, {high:g}]")
    return number


__all__ = [
    "TYPING_SETTLE_S",
    "BackendStateLike",
    "BoolArray",
    "ControllerSnapshotLike",
    "FloatArray",
    "GaitLike",
    "InputRefused",
    "Post",
    "SimSnapshotLike",
    "TransitionLike",
    "choice",
    "finite_in",
    "guarded",
    "notify",
]
