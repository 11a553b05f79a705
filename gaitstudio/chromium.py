"""Headless Chromium settings shared by the browser tests, the benchmarks
and ``docs/make_screenshot.py`` (not used by the app itself).

gaitstudio drives Debian's ``/usr/bin/chromium`` with Playwright and never
downloads a browser. Screenshots go through the DevTools protocol:
Playwright's own screenshot waits for stable frames, which takes 3-30 s with
software WebGL on a machine without a GPU.
"""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any

CHROMIUM = Path("/usr/bin/chromium")
#: launch arguments for a headless, quiet, GPU-less Chromium
ARGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)


def capture_png(page: Any, path: Path) -> Path:
    """Write a PNG of a Playwright ``page`` to ``path`` (parents created)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    cdp = page.context.new_cdp_session(page)
    try:
        data = cdp.send("Page.captureScreenshot", {"format": "png"})["data"]
    finally:
        cdp.detach()
    path.write_bytes(base64.b64decode(data))
    return path


__all__ = ["ARGS", "CHROMIUM", "capture_png"]
