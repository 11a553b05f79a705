"""Shared helpers of the browser tests: Debian's Chromium driven by Playwright.

Nothing here downloads a browser: the tests use ``/usr/bin/chromium``
(``.ci/run`` installs it with apt). Outside CI a machine without it skips the
browser tests; under CI (``CI`` set) a missing Chromium fails them.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from chromium import CHROMIUM, capture_png

OUT = Path(__file__).resolve().parents[2] / "test-output"
#: how long a tab may take to show the app's panels [s]: on a slow 2-core
#: machine Chromium's software WebGL, the simulation and the other test
#: worker share the cores, and the first page load has been seen at ~30 s
OPEN_S = 90.0
#: how long one action (a fill, a click, a query) may wait [s], after
#: :func:`responsive`: generous for the same reason
ACT_S = 60.0

#: marks for a browser test module
MARKS = [
    pytest.mark.browser,
    pytest.mark.xdist_group("browser"),  # one browser at a time on 2 cores
    pytest.mark.skipif(
        not CHROMIUM.exists() and not os.environ.get("CI"), reason="needs /usr/bin/chromium"
    ),
]


def wait_until(predicate: Callable[[], object], timeout_s: float) -> bool:
    """Poll ``predicate`` every 50 ms; True as soon as it holds."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def responsive(page: Any, timeout_s: float = OPEN_S) -> None:
    """Wait until the page's main thread runs script again (polled every
    100 ms, not per animation frame: a starved software-WebGL page can go
    seconds without a frame). With viser's environment map, the page
    answered nothing for 6-8 s right after a load, building the lighting in
    software (the app now has none: docs/architecture.md); a starved
    machine can still stall it."""
    page.wait_for_function("() => true", polling=100, timeout=1e3 * timeout_s)


def png(page: Any, name: str) -> Path:
    """A DevTools PNG of the page in test-output/ (see tests/web/chromium.py)."""
    return capture_png(page, OUT / name)
