"""``gaitstudio serve``: the web app's process, from start to a clean exit.

:func:`serve` builds the app (:func:`gaitstudio.app.build_app`), prints its
URL and serves until SIGINT or SIGTERM. A shutdown has a deadline: a second
signal, or a close that takes over :data:`SHUTDOWN_DEADLINE_S`, prints every
thread's stack and exits at once. SIGUSR1 prints the stacks and goes on.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import traceback
from collections.abc import Sequence
from types import FrameType

from gaitstudio.app import build_app
from gaitstudio.defaults import (
    DEFAULT_DT_S,
    DEFAULT_GAIT,
    DEFAULT_HOST,
    DEFAULT_PORT,
    DEFAULT_ROBOT,
)
from gaitstudio.errors import GaitstudioError

#: Longest wait for the app to close after SIGINT/SIGTERM before ``serve``
#: prints every thread's stack and exits anyway (code 3) [s].
SHUTDOWN_DEADLINE_S: float = 15.0


def _thread_stacks() -> str:
    """Every thread's Python stack, as ``Thread 0x<id> (<name>)`` blocks.

    Read with :func:`sys._current_frames` from a Python signal handler (the
    main thread, between bytecodes): ``faulthandler``'s all-thread dump
    reads the other threads' frames while they run, and about one SIGUSR1
    in 15 crashed the serving process with SIGSEGV (test_serve found it)."""
    names = {t.ident: t.name for t in threading.enumerate()}
    blocks = []
    for ident, frame in sys._current_frames().items():
        stack = "".join(traceback.format_stack(frame))
        blocks.append(f"Thread 0x{ident:x} ({names.get(ident, '?')}):\n{stack}")
    return "\n".join(blocks)


def _dump_stacks(_signum: int, _frame: FrameType | None) -> None:
    """SIGUSR1: every thread's stack on stderr; serving goes on."""
    print(_thread_stacks(), file=sys.stderr, flush=True)


def _force_exit(why: str) -> None:
    """A shutdown that does not finish: show where each thread is, then exit."""
    print(f"gaitstudio serve: {why}; exiting now. Threads:", file=sys.stderr, flush=True)
    print(_thread_stacks(), file=sys.stderr, flush=True)
    os._exit(3)


def serve(
    robot: str = DEFAULT_ROBOT,
    gait: str = DEFAULT_GAIT,
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    mode: str = "physics",
    control_dt_s: float = DEFAULT_DT_S,
    allow_origins: Sequence[str] = (),
) -> int:
    """Run the web app until SIGINT/SIGTERM; print its URL. Returns the exit code.

    ``mode``: the simulation it starts in, "physics" or "kinematic";
    ``control_dt_s``: the control tick [s], a whole multiple of the physics
    timestep (1 ms); ``allow_origins``: origins (``https://host:port``) whose
    pages may connect besides the app's own (e.g. behind a proxy; see
    :mod:`gaitstudio.web_guard`).

    A second signal, or a close that takes over :data:`SHUTDOWN_DEADLINE_S`,
    ends the process at once (exit code 3, thread stacks on stderr). SIGUSR1
    (where the platform has it) prints every thread's stack on stderr and
    keeps serving: ``kill -USR1 <pid>`` shows where a stuck server is.

    A robot, gait or option the app refuses (a :class:`GaitstudioError`)
    prints one line on stderr and returns 1, the exit code of bad input in
    every command (2 is argparse's, for a bad command line)."""
    try:
        app = build_app(
            robot, gait, host, port, mode=mode, control_dt_s=control_dt_s,
            allow_origins=allow_origins,
        )  # fmt: skip
    except GaitstudioError as exc:  # a bad robot, gait or option: bad input, as everywhere
        print(f"gaitstudio serve: {exc}", file=sys.stderr)
        return 1
    stop = threading.Event()

    def _on_signal(_signum: int, _frame: FrameType | None) -> None:
        if stop.is_set():
            _force_exit("a second stop signal")
        stop.set()

    previous = {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    dump = getattr(signal, "SIGUSR1", None)
    if dump is not None:
        previous[dump] = signal.signal(dump, _dump_stacks)
    try:
        app.start()
        print(f"gaitstudio: serving {gait} on {robot} at {app.url}", flush=True)
        while not stop.wait(0.2):
            pass
    finally:
        why = f"the app did not close in {SHUTDOWN_DEADLINE_S:g} s"
        deadline = threading.Timer(SHUTDOWN_DEADLINE_S, _force_exit, (why,))
        deadline.daemon = True
        deadline.start()
        app.close()
        deadline.cancel()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0
