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


def launch(playwright: Any) -> Any:
    """Debian's Chromium, headless with :data:`ARGS`, from a Playwright instance."""
    return playwright.chromium.launch(executable_path=str(CHROMIUM), args=list(ARGS))


def open_app(target: Any, url: str, timeout_s: float = 60.0, **page_options: Any) -> Any:
    """A new page of ``target`` (a Playwright browser or context) on the app
    at ``url``, returned once the app's GUI has loaded (its ``Transition``
    button shows; ``timeout_s`` [s]). ``page_options`` go to ``new_page``."""
    page = target.new_page(**page_options)
    page.goto(url)
    page.get_by_role("button", name="Transition", exact=True).wait_for(timeout=1e3 * timeout_s)
    return page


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


__all__ = ["ARGS", "CHROMIUM", "capture_png", "launch", "open_app"]
