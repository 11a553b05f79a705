"""Regenerate docs/screenshot.png: the app as a new user first sees it.

Starts the app in-process (physics mode, tripod), opens it in Debian's
headless Chromium, lets Daisy walk for a few seconds, opens the phase
circles and saves one PNG. Run from the project root:

    .venv/bin/python docs/make_screenshot.py [--out docs/screenshot.png]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("docs/screenshot.png"))
    parser.add_argument("--walk-s", type=float, default=8.0, help="seconds of walking first")
    args = parser.parse_args()

    from playwright.sync_api import sync_playwright

    from gaitstudio.app import build_app

    # the headless-Chromium helper of the browser tests
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "web"))
    from chromium import capture_png, launch, open_app

    app = build_app("daisy", "tripod", "127.0.0.1", 0, mode="physics")
    app.start()
    try:
        with sync_playwright() as pw:
            browser = launch(pw)
            page = open_app(browser, app.url, viewport={"width": 1400, "height": 860})
            time.sleep(args.walk_s)
            # close viser's "software WebGL" notice: it is about this machine
            for button in page.locator(".mantine-Notification-closeButton").all():
                button.click(force=True)
            page.get_by_role("tab", name="Gait editor").click(force=True)
            page.get_by_text("Phase circles", exact=True).first.scroll_into_view_if_needed()
            time.sleep(3.0)
            capture_png(page, args.out)
            browser.close()
    finally:
        app.close()
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
