"""Background simulation thread: the one owner of the controller and backend.

GUI callbacks (on Viser's thread pool) never touch the controller or the
MuJoCo data: they :meth:`SimLoop.post` small immutable commands to a queue.
The loop thread drains the queue at the top of every control tick (in
posting order), steps the controller and the backend, and publishes an
immutable :class:`SimSnapshot` (at most ``publish_hz``) by swapping one
reference, so a reader never sees a torn snapshot.

The commands and the snapshot are defined in :mod:`gaitstudio.sim.sim_commands`
(re-exported here).

Pacing: ticks follow wall time * ``speed`` (``speed = math.inf`` runs as fast
as possible). When the loop falls behind it runs ticks back to back, at most
``max_lag_s`` worth of them; older lag is dropped (recorded in ``lag_s``)
instead of spiralling.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from gaitstudio.defaults import DEFAULT_DT_S
from gaitstudio.sim.backend import Backend, BackendState
from gaitstudio.sim.sim_commands import (
    MODES,
    Call,
    Command,
    RequestTransition,
    Reset,
    SetGait,
    SetMode,
    SetParams,
    SetPaused,
    SetSpeed,
    SimLoopError,
    SimSnapshot,
    StepOnce,
)

logger = logging.getLogger(__name__)


def _standing_angles(controller: Any) -> np.ndarray:
    """``controller.standing_joint_angles`` or its robot's (N, 3) [rad]."""
    angles = getattr(controller, "standing_joint_angles", None)
    if angles is None:
        angles = controller.robot.standing_joint_angles
    return np.asarray(angles, dtype=float)


class SimLoop:
    """Owns one controller and one backend on a background thread."""

    def __init__(
        self,
        make_controller: Callable[[], Any],
        make_backend: Callable[[str], Backend],
        mode: str = "physics",
        control_dt_s: float = DEFAULT_DT_S,
        publish_hz: float = 30.0,
        speed: float = 1.0,
        *,
        start_paused: bool = False,
        max_lag_s: float = 0.1,
    ) -> None:
        if mode not in MODES:
            raise SimLoopError(f"mode must be one of {MODES}, got {mode!r}")
        if not (math.isfinite(control_dt_s) and control_dt_s > 0):
            raise SimLoopError(f"control_dt_s must be > 0 [s], got {control_dt_s!r}")
        if not publish_hz > 0:
            raise SimLoopError(f"publish_hz must be > 0 [Hz], got {publish_hz!r}")
        _check_speed(speed)
        self._make_controller = make_controller
        self._make_backend = make_backend
        self.control_dt_s = float(control_dt_s)
        self._publish_period = 1.0 / float(publish_hz)
        self._max_lag_s = float(max_lag_s)
        self._queue: queue.SimpleQueue[Command] = queue.SimpleQueue()
        self._wake = threading.Event()
        self._stopping = threading.Event()
        self._thread: threading.Thread | None = None
        self._latest: SimSnapshot | None = None
        # Loop-thread state (only the loop thread writes these after start()).
        self._mode = mode
        self._speed = float(speed)
        self._paused = start_paused
        self._pending_steps = 0
        self._scheduled: RequestTransition | None = None
        self._controller: Any = None
        self._backend: Backend | None = None
        self._ctrl_snap: Any = None
        self._state: BackendState | None = None
        self._tick = 0
        self._error: str | None = None
        self._lag_s = 0.0
        self._rtf_samples: deque[tuple[float, float]] = deque()
        self._pace_wall = 0.0
        self._pace_tick = 0

    # ----------------------------------------------------------- public API
    def start(self) -> None:
        """Start the loop thread (once)."""
        if self._thread is not None:
            raise RuntimeError("SimLoop already started")
        self._thread = threading.Thread(target=self._run, name="gaitstudio-sim", daemon=True)
        self._thread.start()

    def stop(self, timeout_s: float = 1.0) -> bool:
        """Stop the thread and join it; True if it ended within ``timeout_s`` [s]."""
        self._stopping.set()
        self._wake.set()
        if self._thread is None:
            return True
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    @property
    def running(self) -> bool:
        """Whether the loop thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    def post(self, cmd: Command) -> None:
        """Queue a command (thread-safe); applied at the top of the next tick."""
        self._queue.put(cmd)
        self._wake.set()

    @property
    def mode(self) -> str:
        """The backend mode the loop runs (``"physics"`` or ``"kinematic"``;
        a posted ``SetMode`` takes effect on the loop thread)."""
        return self._mode

    def latest(self) -> SimSnapshot | None:
        """The last published snapshot (immutable), None before the first."""
        return self._latest

    def wait_for(
        self, pred: Callable[[SimSnapshot], bool], timeout_s: float = 2.0
    ) -> SimSnapshot | None:
        """Poll ``latest()`` until ``pred(snapshot)``; the snapshot, or None on timeout."""
        deadline = time.monotonic() + timeout_s
        while True:
            snap = self._latest
            if snap is not None and pred(snap):
                return snap
            if time.monotonic() >= deadline:
                return None
            time.sleep(0.002)

    # ---------------------------------------------------------- loop thread
    def _run(self) -> None:
        """Thread body: build, then tick / publish until stopped."""
        self._safely(self._reset, pause_on_error=True)
        self._drain()
        self._publish()
        next_publish = time.monotonic() + self._publish_period
        self._restart_pacing()
        batch = max(1, round(0.01 / self.control_dt_s))
        while not self._stopping.is_set():
            applied = self._drain()
            now = time.monotonic()
            if self._paused and self._pending_steps == 0:
                if applied or now >= next_publish:
                    self._publish()
                    next_publish = now + self._publish_period
                self._wake.wait(max(0.0, min(next_publish - now, 0.05)))
                self._wake.clear()
                self._restart_pacing()
                continue
            if self._paused:  # StepOnce: exactly the requested ticks, then publish
                while self._pending_steps > 0 and self._paused:
                    self._pending_steps -= 1
                    if not self._safely(self._tick_once, pause_on_error=True):
                        self._pending_steps = 0
                self._publish()
                next_publish = time.monotonic() + self._publish_period
                continue
            due = self._due_ticks(now)
            if due <= 0:
                wait = (self._pace_tick + 1) * self.control_dt_s / self._speed
                wait -= now - self._pace_wall
                self._wake.wait(min(max(wait, 0.0), 0.005, max(next_publish - now, 0.0)))
                self._wake.clear()
            for i in range(min(due, batch)):
                if i:
                    self._drain()
                if self._paused or self._stopping.is_set():
                    break
                if not self._safely(self._tick_once, pause_on_error=True):
                    break
                self._pace_tick += 1
            now = time.monotonic()
            if now >= next_publish:
                self._publish()
                next_publish = now + self._publish_period

    def _restart_pacing(self) -> None:
        """Measure pacing from now (after a pause, reset or speed change)."""
        self._pace_wall = time.monotonic()
        self._pace_tick = 0

    def _due_ticks(self, now: float) -> int:
        """Ticks owed to wall time * speed now, capping the catch-up."""
        if math.isinf(self._speed):
            return 1 << 30
        owed = int((now - self._pace_wall) * self._speed / self.control_dt_s) - self._pace_tick
        cap = max(1, int(self._max_lag_s * self._speed / self.control_dt_s))
        if owed > cap:  # too far behind: drop the excess instead of spiralling
            dropped = owed - cap
            self._lag_s += dropped * self.control_dt_s / self._speed
            self._pace_wall += dropped * self.control_dt_s / self._speed
            owed = cap
        return owed

    def _safely(self, fn: Callable[[], None], pause_on_error: bool) -> bool:
        """Run ``fn``; on an exception record and log it (and pause). True if ok."""
        try:
            fn()
        except Exception:  # the loop must survive any failure
            self._error = traceback.format_exc()
            logger.exception("sim loop: %s failed", getattr(fn, "__name__", fn))
            if pause_on_error:
                self._paused = True
                self._pending_steps = 0
            return False
        return True

    def _drain(self) -> int:
        """Apply every queued command, in posting order; how many there were."""
        count = 0
        while True:
            try:
                cmd = self._queue.get_nowait()
            except queue.Empty:
                return count
            count += 1
            self._safely(partial(self._apply, cmd), pause_on_error=False)

    def _apply(self, cmd: Command) -> None:
        """Apply one command on the loop thread."""
        if isinstance(cmd, SetPaused):
            self._paused = bool(cmd.paused)
            self._pending_steps = 0
            if not cmd.paused:
                self._error = None
                self._restart_pacing()
        elif isinstance(cmd, StepOnce):
            if cmd.ticks < 0:
                raise SimLoopError(f"StepOnce.ticks must be >= 0, got {cmd.ticks}")
            if self._paused:
                self._pending_steps += int(cmd.ticks)
        elif isinstance(cmd, Reset):
            self._reset_or_pause()
        elif isinstance(cmd, SetSpeed):
            _check_speed(cmd.factor)
            self._speed = float(cmd.factor)
            self._restart_pacing()
        elif isinstance(cmd, SetMode):
            if cmd.mode not in MODES:
                raise SimLoopError(f"mode must be one of {MODES}, got {cmd.mode!r}")
            self._mode = cmd.mode
            self._backend = None
            self._reset_or_pause()
        elif isinstance(cmd, RequestTransition):
            controller = self._require_controller()
            self._scheduled = None
            if cmd.at_time_s is not None:
                if not math.isfinite(cmd.at_time_s):
                    raise SimLoopError(f"at_time_s must be finite [s], got {cmd.at_time_s!r}")
                self._scheduled = cmd
            else:
                controller.request_transition(
                    cmd.gait, duration_s=cmd.duration_s, target=cmd.target
                )
        elif isinstance(cmd, SetGait):
            self._require_controller().set_gait(cmd.gait)
        elif isinstance(cmd, SetParams):
            self._require_controller().set_params(**dict(cmd.changes))
        elif isinstance(cmd, Call):
            cmd.fn(self._require_controller())
        else:
            raise TypeError(f"unknown command {cmd!r}")

    def _require_controller(self) -> Any:
        """The controller, or a RuntimeError when it failed to build."""
        if self._controller is None:
            raise RuntimeError("no controller (construction failed; post Reset())")
        return self._controller

    def _reset_or_pause(self) -> None:
        """Reset; on failure pause (nothing left to tick) and re-raise."""
        try:
            self._reset()
        except Exception:
            self._paused = True
            self._pending_steps = 0
            raise

    def _reset(self) -> None:
        """Build a fresh controller (and the backend if needed) and stand up."""
        self._controller = None
        self._ctrl_snap = None
        self._state = None
        self._scheduled = None
        self._tick = 0
        self._lag_s = 0.0
        self._rtf_samples.clear()
        self._restart_pacing()
        if self._backend is None:
            self._backend = self._make_backend(self._mode)
        controller = self._make_controller()
        self._state = self._backend.reset(_standing_angles(controller))
        self._controller = controller
        # the state at once, before any tick (a reset while paused shows it)
        snapshot = getattr(controller, "snapshot", None)
        self._ctrl_snap = snapshot() if callable(snapshot) else None
        self._error = None

    def _tick_once(self) -> None:
        """One control tick: controller -> backend -> observe."""
        controller = self._require_controller()
        if self._backend is None:
            raise RuntimeError(f"no backend for mode {self._mode!r} (post Reset())")
        dt = self.control_dt_s
        due = self._scheduled
        if (  # (the controller's time read only while a request waits)
            due is not None
            and due.at_time_s is not None
            and float(getattr(controller, "time_s", math.inf)) >= due.at_time_s - 0.5 * dt
        ):
            self._scheduled = None
            controller.request_transition(due.gait, duration_s=due.duration_s, target=due.target)
        snap = controller.step(dt)
        state = self._backend.step(snap.joint_targets, dt)
        observe = getattr(controller, "observe", None)
        if callable(observe):
            observe(state)
        self._ctrl_snap, self._state = snap, state
        self._tick += 1

    def _publish(self) -> None:
        """Swap in a new immutable snapshot."""
        wall = time.monotonic()
        sim = self._tick * self.control_dt_s
        samples = self._rtf_samples
        samples.append((wall, sim))
        while len(samples) > 2 and wall - samples[1][0] >= 1.0:
            samples.popleft()
        w0, s0 = samples[0]
        rtf = (sim - s0) / (wall - w0) if wall > w0 else 0.0
        self._latest = SimSnapshot(
            tick=self._tick,
            sim_time_s=sim,
            paused=self._paused,
            speed=self._speed,
            mode=self._mode,
            real_time_factor=max(rtf, 0.0),
            controller=self._ctrl_snap,
            backend=self._state,
            error=self._error,
            published_wall_time=wall,
            lag_s=self._lag_s,
            control_dt_s=self.control_dt_s,
            scheduled=self._scheduled,
        )


def _check_speed(speed: float) -> None:
    """Speed must be > 0 (inf allowed)."""
    if not (isinstance(speed, (int, float)) and speed > 0 and not math.isnan(speed)):
        raise SimLoopError(f"speed must be > 0, got {speed!r}")


__all__ = [
    "MODES",
    "Call",
    "Command",
    "RequestTransition",
    "Reset",
    "SetGait",
    "SetMode",
    "SetParams",
    "SetPaused",
    "SetSpeed",
    "SimLoop",
    "SimLoopError",
    "SimSnapshot",
    "StepOnce",
]
