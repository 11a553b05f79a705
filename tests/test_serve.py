"""Tests of ``gaitstudio serve``'s process: URL, signals, shutdown (serve.py)."""

from __future__ import annotations

import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_a_stuck_shutdown_shows_the_threads_and_exits() -> None:
    import subprocess
    import sys

    code = (
        "import threading, time\n"
        "threading.Thread(target=time.sleep, args=(60,), name='stuck-worker').start()\n"
        "from gaitstudio.serve import _force_exit\n"
        "_force_exit('test')\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 3  # at once, although a non-daemon thread still runs
    assert "gaitstudio serve: test; exiting now" in done.stderr
    assert "Thread 0x" in done.stderr  # the stacks of every thread
    assert "(stuck-worker)" in done.stderr  # each stack under its thread's name


def test_serve_prints_url_and_stops_on_sigint() -> None:
    import re
    import signal
    import subprocess
    import sys
    import urllib.request

    code = "from gaitstudio.serve import serve; raise SystemExit(serve(port=0))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = None
        assert proc.stdout is not None
        for line in proc.stdout:  # viser's banner first, then our line
            match = re.search(r"serving .* at (http://127\.0\.0\.1:(\d+))$", line.strip())
            if match:
                url = match.group(1)
                break
        assert url is not None and not url.endswith(":0")
        with urllib.request.urlopen(url, timeout=5) as response:
            assert response.status == 200
        _only_its_own_pages_connect(url)
        proc.send_signal(signal.SIGUSR1)  # the stacks, and it keeps serving
        time.sleep(0.5)
        try:
            with urllib.request.urlopen(url, timeout=5) as response:
                assert response.status == 200
        except OSError as exc:  # (SIGSEGV 1 in ~15, with faulthandler's dump)
            proc.kill()
            raise AssertionError(f"not serving after SIGUSR1: {exc}; exit {proc.wait()}") from exc
        start = time.monotonic()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10) == 0
        assert time.monotonic() - start < 5.0
        assert proc.stderr is not None
        assert "Thread 0x" in proc.stderr.read()  # the stacks, printed on SIGUSR1
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _only_its_own_pages_connect(url: str) -> None:
    """A page of another site is refused at the websocket handshake (issue 22)."""
    import asyncio

    import viser
    from websockets.asyncio.client import connect
    from websockets.exceptions import InvalidStatus

    async def handshake(origin: str | None) -> int:
        ws_url = url.replace("http://", "ws://")
        try:
            async with connect(
                ws_url,
                origin=origin,
                subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[arg-type,list-item]
            ):
                return 101
        except InvalidStatus as exc:
            return int(exc.response.status_code)

    assert asyncio.run(handshake("http://evil.example.com")) == 403
    assert asyncio.run(handshake(url)) == 101 and asyncio.run(handshake(None)) == 101
