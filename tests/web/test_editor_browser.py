"""Browser tests of the gait editor: headless Debian Chromium + Playwright.

One app (kinematic mode, real controller) per module, on a free port. The
tests run in order: edit + Apply, Export/Import round trip, a bad import.

The page hides the 3D canvas: these tests are about the editor's panels
(``test_serve_browser.py`` covers the 3D view), and without a GPU the 3D
view is most of the page's work. On a starved 2-core CI machine the page
once did not answer Playwright for more than 45 s (a ``fill`` and a role
query timed out; most likely the environment lighting the app then had,
built in software after the load: see ``browser.responsive``). Every action
waits first until the page runs script again (:func:`responsive`), with
the generous timeouts of :data:`ACT_S`.
"""

from __future__ import annotations

import contextlib
import re
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from browser import ACT_S, MARKS, OPEN_S, png, responsive, wait_until
from chromium import launch, open_app

pytestmark = MARKS


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    from gaitstudio.app import build_app

    application = build_app("daisy", "tripod", "127.0.0.1", 0, mode="kinematic")
    application.start()
    yield application
    application.close()


@pytest.fixture(scope="module")
def page(app: Any) -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = launch(pw)
        tab = open_app(
            browser, app.url, OPEN_S, viewport={"width": 1000, "height": 800}, accept_downloads=True
        )
        tab.add_style_tag(content="canvas { display: none !important; }")
        yield tab
        browser.close()


def text_input(page: Any, label: str, folder: str | None = None) -> Any:
    """The visible text input of the row labelled ``label`` (inside ``folder``)."""
    scope = ""
    if folder is not None:
        scope = (
            f"//*[normalize-space(text())='{folder}']"
            "/ancestor::div[contains(@class, 'mantine-Paper-root')][1]"
        )
    xpath = (
        f"{scope}//label[normalize-space(text())='{label}']"
        "/ancestor::div[contains(@class, 'mantine-Flex-root')][1]//input"
    )
    return page.locator(f"xpath={xpath}").first


def _fill(page: Any, field: Any, value: str) -> None:
    responsive(page)
    field.fill(value, force=True, timeout=1e3 * ACT_S)


def _click(page: Any, name: str) -> None:
    responsive(page)
    button = page.get_by_role("button", name=name, exact=True).first
    button.dispatch_event("click", timeout=1e3 * ACT_S)


def _upload_click(page: Any) -> None:
    """A trusted click (a file chooser needs a user gesture, dispatch_event is not one)."""
    responsive(page)
    page.get_by_role("button", name="Import YAML").click(timeout=1e3 * ACT_S, force=True)


def _tab(page: Any, name: str) -> None:
    tab = page.get_by_role("tab", name=name)

    def selected() -> bool:
        return bool(tab.get_attribute("aria-selected") == "true")

    responsive(page)
    for _ in range(3):  # a click can be lost while the panel settles
        if selected():
            return
        with contextlib.suppress(Exception):
            tab.click(timeout=15_000, force=True)
        wait_until(selected, 2.0)
    assert selected(), f"tab {name} not selected"


def test_edit_cell_and_apply_runs_the_edited_gait(app: Any, page: Any) -> None:
    _tab(page, "Gait editor")
    name = text_input(page, "Name")
    name.wait_for(timeout=1e3 * ACT_S)
    _fill(page, name, "tripod_edit")
    assert wait_until(lambda: app.editor.draft.name == "tripod_edit", 15.0)
    cell = text_input(page, "Leg 2", folder="Keyframe 2")
    _fill(page, cell, "3.141592653589793")  # radians are accepted too
    period = text_input(page, "Period [s]")
    _fill(page, period, "1.1")
    assert wait_until(lambda: app.editor.draft.period_text == "1.1", 15.0)
    assert app.editor.draft.cells[1][1] == "3.141592653589793"
    assert app.editor.check.gait is not None
    _click(page, "Apply")
    assert wait_until(
        lambda: page.get_by_text(re.compile(r"^Gait: tripod_edit$")).count() == 1, 40.0
    ), "the status never showed the edited gait running"
    assert "tripod_edit" in app.transitions.gait_names
    time.sleep(1.0)  # previews and the live circle catch up
    png(page, "editor.png")


def test_typing_slowly_through_invalid_text_keeps_every_key(app: Any, page: Any) -> None:
    """Typing 3pi/2 a key at a time passes through invalid cells ("3p",
    "3pi/"): the flag that comes and goes must not re-create the input and
    drop the keys after it (a browser review typed 3pi/2 and got 3p)."""
    _tab(page, "Gait editor")
    cell = text_input(page, "Leg 3", folder="Keyframe 1")
    cell.wait_for(timeout=1e3 * ACT_S)
    responsive(page)
    cell.focus(timeout=1e3 * ACT_S)
    page.keyboard.press("Control+A")
    page.keyboard.type("3pi/2", delay=300)
    assert wait_until(lambda: app.editor.draft.cells[0][2] == "3pi/2", 15.0), (
        app.editor.draft.cells[0][2]
    )
    assert page.evaluate("document.activeElement && document.activeElement.tagName") == "INPUT"


def test_export_then_import_round_trips(app: Any, page: Any, tmp_path: Path) -> None:
    from gaitstudio.gait.files import load_gait_text

    edited = app.editor.check.gait
    assert edited is not None and edited.name == "tripod_edit"
    _tab(page, "Files")
    export = page.get_by_role("button", name="Export YAML")
    export.wait_for(timeout=1e3 * ACT_S)
    with page.expect_download(timeout=1e3 * ACT_S) as download:
        export.dispatch_event("click")
    path = tmp_path / download.value.suggested_filename
    download.value.save_as(str(path))
    assert path.name == "tripod_edit.yaml"
    exported = load_gait_text(path.read_bytes(), path.name)
    assert exported == edited
    app.editor.load_gait(app.gaits["wave"])  # something else in the editor
    with page.expect_file_chooser(timeout=1e3 * ACT_S) as chooser:
        _upload_click(page)
    chooser.value.set_files(str(path))
    assert wait_until(lambda: app.editor.check.gait == exported, 15.0)
    assert app.gaits["tripod_edit"] == exported
    assert "tripod_edit" in app.transitions.handles.destination.options


def test_bad_import_shows_the_error_and_the_server_stays_up(
    app: Any, page: Any, tmp_path: Path
) -> None:
    bad = tmp_path / "bad_gait.yaml"
    bad.write_text("name: x\nperiod: 1\nkeyframes: [[0, pi, 0, pi, 0, pi]]\nperoid: 2\n")
    before = app.editor.draft
    with page.expect_file_chooser(timeout=1e3 * ACT_S) as chooser:
        _upload_click(page)
    chooser.value.set_files(str(bad))
    note = page.get_by_text(re.compile(r"bad_gait\.yaml.*peroid"))
    note.first.wait_for(timeout=1e3 * ACT_S)
    assert app.editor.draft == before
    snap = app.sim.latest()
    t0 = snap.sim_time_s
    assert wait_until(lambda: app.sim.latest().sim_time_s > t0 + 0.5, 10.0)
    status = page.get_by_text(re.compile(r"^Sim time: "))
    first = status.first.inner_text()
    assert wait_until(lambda: status.first.inner_text() != first, 10.0)


def test_an_oversized_import_is_refused_unread_and_says_so(
    app: Any, page: Any, tmp_path: Path
) -> None:
    """A 3 MB file is dropped by the server as its parts arrive (web_guard):
    the Files status and a notification say so, nothing else changes."""
    big = tmp_path / "big_gait.yaml"
    big.write_text("name: big\nperiod: 1\nkeyframes: [[0, pi, 0, pi, 0, pi]]\n# " + "x" * 3_000_000)
    before = app.editor.draft
    with page.expect_file_chooser(timeout=1e3 * ACT_S) as chooser:
        _upload_click(page)
    chooser.value.set_files(str(big))
    assert wait_until(lambda: "refused unread" in app.files.handles.status.content, 15.0)
    note = page.get_by_text(re.compile(r"big_gait\.yaml: refused unread"))
    note.first.wait_for(timeout=1e3 * ACT_S)
    assert app.editor.draft == before and "big" not in app.gaits
    assert app.server.gui._current_file_upload_states == {}
