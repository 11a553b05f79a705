"""Previews computed in a worker process equal those computed here."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gaitstudio.web_panels.preview_compute import (
    MAX_RESTARTS,
    LocalPreviews,
    PreviewsClosed,
    PreviewTimeout,
    PreviewWorkerDied,
    ProcessPreviews,
)


def _same(a: Any, b: Any) -> None:
    for field in a.__dataclass_fields__:
        x, y = getattr(a, field), getattr(b, field)
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)
        else:
            assert x == y, field


def test_worker_process_gives_the_local_results(robot: Any, library: Any) -> None:
    gait = library["wave"].for_robot(robot.leg_names)
    local = LocalPreviews(robot)
    remote = ProcessPreviews(robot.spec)
    try:
        assert remote.has_robot and remote.in_process
        # Ctrl-C in a terminal reaches the whole process group: the worker lives on
        os.kill(remote._pid.result(60.0), signal.SIGINT)
        time.sleep(1.0)
        _same(remote.convergence(gait, (0, 1)), local.convergence(gait, (0, 1)))
        _same(remote.stability(gait), local.stability(gait))
        assert remote.in_process  # no fallback was needed
    finally:
        remote.close()
    assert not remote.in_process


def _gone(pid: int) -> bool:
    """True when process ``pid`` has ended (no such process, or a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return True  # (ProcessLookupError: it ended while its stat was read)
    return state in ("Z", "X")


def _stop_worker(remote: ProcessPreviews) -> int:
    """Freeze ``remote``'s (current) worker process with SIGSTOP so that it
    never answers, whatever the machine's load: a timeout alone raced a fast
    worker on a descheduled caller (CI saw the answer arrive in time)."""
    pid = remote._pid.result(60.0)  # the worker is up
    assert not _gone(pid)
    os.kill(pid, signal.SIGSTOP)
    return pid


def test_a_worker_that_does_not_answer_is_killed_replaced_then_dropped(
    robot: Any, library: Any, caplog: pytest.LogCaptureFixture
) -> None:
    """A preview that times out is dropped (PreviewTimeout) and its process
    killed and replaced; after MAX_RESTARTS replacements the previews are
    computed on the calling thread."""
    gait = library["tripod"].for_robot(robot.leg_names)
    remote = ProcessPreviews(robot.spec, timeout_s=0.2)
    try:
        pid = _stop_worker(remote)
        with pytest.raises(PreviewTimeout, match="dropped"):
            remote.convergence(gait, (3,))
        assert remote.in_process and remote.restarts == 1  # a new worker
        assert "starting a new one" in caplog.text
        deadline = time.monotonic() + 10.0
        while not _gone(pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _gone(pid)  # killed, not left computing
        for _ in range(MAX_RESTARTS):
            _stop_worker(remote)
            with pytest.raises(PreviewTimeout):
                remote.convergence(gait, (3,))
        assert not remote.in_process and remote.restarts == MAX_RESTARTS
        assert "computing previews here" in caplog.text
        result = remote.convergence(gait, (3,))
        _same(result, LocalPreviews(robot).convergence(gait, (3,)))
        _same(remote.stability(gait), LocalPreviews(robot).stability(gait))
    finally:
        remote.close()
    with pytest.raises(PreviewsClosed):
        remote.convergence(gait, (3,))


def test_a_worker_that_dies_is_replaced_and_asked_again(robot: Any, library: Any) -> None:
    import os
    import signal

    gait = library["tripod"].for_robot(robot.leg_names)
    remote = ProcessPreviews(robot.spec)
    try:
        pid = remote._pid.result(60.0)
        os.kill(pid, signal.SIGKILL)  # e.g. the kernel's OOM killer
        while not _gone(pid):
            time.sleep(0.05)
        result = remote.convergence(gait, (3,))  # answered by a new worker
        assert remote.in_process and remote.restarts == 1
        assert remote._pid.result(60.0) != pid
        _same(result, LocalPreviews(robot).convergence(gait, (3,)))
    finally:
        remote.close()


class _KillsTheWorker:
    """Unpickled in the worker process, it ends that process at once (as a
    segfault or the OOM killer would)."""

    def __reduce__(self) -> tuple[Any, tuple[int]]:
        import os

        return os._exit, (3,)


def test_a_preview_that_kills_two_workers_is_dropped_not_run_here(robot: Any, library: Any) -> None:
    remote = ProcessPreviews(robot.spec)
    try:
        remote._pid.result(60.0)
        with pytest.raises(PreviewWorkerDied, match="died twice"):
            remote.convergence(_KillsTheWorker(), (0,))  # type: ignore[arg-type]
        assert remote.in_process and remote.restarts == 2 and remote._local is None
        gait = library["tripod"].for_robot(robot.leg_names)
        _same(remote.convergence(gait, (3,)), LocalPreviews(robot).convergence(gait, (3,)))
    finally:
        remote.close()


def test_no_worker_is_started_once_closed(robot: Any) -> None:
    """A failure handled after close() (another thread closed meanwhile)
    raises PreviewsClosed and starts no new worker process."""
    remote = ProcessPreviews(robot.spec)
    pool = remote._pool
    remote.close()
    assert pool is not None
    with pytest.raises(PreviewsClosed):
        remote._replace_after(TimeoutError(), pool)
    assert remote._pool is None and remote.restarts == 0


def test_errors_of_the_preview_itself_reach_the_caller(robot: Any, library: Any) -> None:
    remote = ProcessPreviews(None)
    try:
        assert not remote.has_robot
        with pytest.raises(ValueError, match="needs a robot"):
            remote.stability(library["tripod"])
        assert remote.in_process  # the worker is fine: no fallback
    finally:
        remote.close()
    with pytest.raises(ValueError, match="needs a robot"):
        LocalPreviews(None).stability(library["tripod"])


def test_close_stops_a_starting_worker_and_frees_its_caller(robot: Any, library: Any) -> None:
    """Closing while the worker process is still starting (spawn + imports:
    seconds on a loaded machine) ends it at once, and a preview waiting on
    it fails with PreviewsClosed instead of waiting for it."""
    import threading

    gait = library["wave"].for_robot(robot.leg_names)
    remote = ProcessPreviews(robot.spec)
    processes = list(remote._pool._processes.values())  # type: ignore[union-attr]
    assert processes and not remote._pid.done()  # still starting
    outcome: list[BaseException | None] = []

    def ask() -> None:
        try:
            remote.convergence(gait, (0,))
            outcome.append(None)
        except BaseException as exc:
            outcome.append(exc)

    caller = threading.Thread(target=ask)
    caller.start()
    time.sleep(0.2)
    start = time.monotonic()
    remote.close()
    caller.join(10.0)
    assert not caller.is_alive() and time.monotonic() - start < 5.0
    assert len(outcome) == 1 and isinstance(outcome[0], PreviewsClosed)
    # ended, judged by /proc: the executor's own thread may reap the process
    # first, and then Process.is_alive() can still say True (its waitpid fails)
    deadline = time.monotonic() + 10.0
    for process in processes:
        while not _gone(process.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _gone(process.pid)
