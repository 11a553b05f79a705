"""Gait editor panels against a real headless viser server (port 0) and a fake post."""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import viser
from viser._gui_handles import GuiEvent, UploadedFile

from gaitstudio.gait.files import (
    builtin_gaits_dir,
    gait_to_yaml,
    load_gait,
    load_gait_text,
    load_library,
)
from gaitstudio.gait.model import Gait
from gaitstudio.sim.sim_loop import RequestTransition
from gaitstudio.studio.editor import GaitDraft
from gaitstudio.web_panels import InputRefused
from gaitstudio.web_panels.charts import footfall_svg
from gaitstudio.web_panels.editor import CELL_HINT, ERROR_MARK, PERIOD_HINT, EditorPanel
from gaitstudio.web_panels.figures import stability_caption
from gaitstudio.web_panels.files import FilesPanel, safe_file_stem
from gaitstudio.web_panels.footfall import FootfallPanel, GroundTrace, transition_window
from gaitstudio.web_panels.phase_circles import PhaseCirclesPanel
from gaitstudio.web_panels.preview import PreviewPanel, PreviewWorker
from gaitstudio.web_panels.preview_compute import LocalPreviews

LEGS = ("1", "2", "3", "4", "5", "6")


@pytest.fixture(scope="module")
def server() -> Any:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def library() -> dict[str, Gait]:
    return load_library(legs=LEGS)


class FakeClient:
    def __init__(self) -> None:
        self.notes: list[tuple[str, str]] = []
        self.colors: list[str | None] = []
        self.downloads: list[tuple[str, bytes]] = []

    def add_notification(self, title: str, body: str, **kw: Any) -> None:
        self.notes.append((title, body))
        self.colors.append(kw.get("color"))

    def send_file_download(self, name: str, content: bytes, **_: Any) -> None:
        self.downloads.append((name, content))


def _fire(handle: Any, client: Any = None, value: Any = None) -> None:
    """Run a handle's callbacks as a browser client would (optionally with a new value)."""
    if value is not None:
        handle._impl.value = value
    for cb in handle._impl.update_cb:
        cb(GuiEvent(client=client, client_id=None if client is None else 1, target=handle))


def _editor(server: Any, gait: Gait) -> tuple[EditorPanel, list[Any]]:
    posted: list[Any] = []
    return EditorPanel(server.gui, posted.append, GaitDraft.from_gait(gait)), posted


# -- editor ------------------------------------------------------------------
def test_grid_shows_the_gait_as_in_the_yaml_export(server: Any, library: Any) -> None:
    editor, _ = _editor(server, library["tetrapod"])
    assert len(editor.rows) == 3
    shown = [[c.value for c in row.cells] for row in editor.rows]
    assert shown == [list(r) for r in GaitDraft.from_gait(library["tetrapod"]).cells]
    assert "3pi/2" in {v for row in shown for v in row}
    assert editor.handles.period.value == repr(library["tetrapod"].period_s)


def test_edit_cell_then_apply_posts_an_equal_gait(server: Any, library: Any) -> None:
    editor, posted = _editor(server, library["tripod"])
    client = FakeClient()
    _fire(editor.handles.name, client, "tripod_edit")
    _fire(editor.rows[0].cells[2], client, "3pi/2")  # accepts pi fractions ...
    _fire(editor.rows[1].cells[2], client, "1.5707963267948966")  # ... and radians
    # (leg 3 now swings with 1 and 4: only 2 feet down for a quarter cycle,
    # so Apply asks once and runs it at the second press)
    _fire(editor.handles.apply, client)
    assert posted == [] and client.notes[-1][0] == "Press Apply again to run it"
    _fire(editor.handles.apply, client)
    title, body = client.notes[-1]
    assert title == "Applied" and body.startswith("Transition to tripod_edit requested")
    assert client.colors == ["yellow", "green"]  # a question, then a success; no refusal
    assert len(posted) == 1 and isinstance(posted[0], RequestTransition)
    cmd = posted[0]
    assert cmd.duration_s is None and cmd.target == "auto"
    keyframes = library["tripod"].keyframes.copy()
    keyframes[0, 2] = 3 * math.pi / 2
    keyframes[1, 2] = math.pi / 2
    expected = library["tripod"].replace(name="tripod_edit", keyframes=keyframes)
    assert cmd.gait == expected


def test_a_refresh_never_overwrites_an_edit_in_flight(server: Any, library: Any) -> None:
    # the browser's new period has reached the handle, its callback not yet
    # run, when an edit of a cell refreshes the panel (seen in CI: the period
    # typed right after a cell edit was reset to the old one)
    editor, _posted = _editor(server, library["tripod"])
    client = FakeClient()
    editor.handles.period._impl.value = "1.1"
    _fire(editor.rows[1].cells[1], client, "pi")
    assert editor.handles.period.value == "1.1"
    _fire(editor.handles.period, client)  # now its callback runs
    assert editor.draft.period_text == "1.1"
    editor.load_gait(library["wave"])  # a change of the draft is still shown
    assert editor.handles.period.value == editor.draft.period_text == "2.4"


def test_invalid_cell_is_flagged_where_it_is_and_apply_posts_nothing(
    server: Any, library: Any
) -> None:
    editor, posted = _editor(server, library["wave"])
    original = editor.draft.cells[1][3]
    client = FakeClient()
    _fire(editor.rows[1].cells[3], client, "3p/2")
    cell = editor.rows[1].cells[3]
    assert cell.label.startswith(ERROR_MARK) and "not a phase" in (cell.hint or "")
    problems = editor.handles.problems.content
    assert "Keyframe 2, leg 4" in problems and "3p/2" in problems
    _fire(editor.handles.apply, client)
    assert posted == []
    assert client.notes and "problem" in client.notes[-1][1]
    # garbage of every kind never raises and is flagged
    for junk in ("", "nan", "inf", "x" * 500, "1e99999pi", "__import__('os')", "pi/0"):
        _fire(editor.rows[0].cells[0], client, junk)
        assert editor.check.gait is None
        assert editor.rows[0].cells[0].label.startswith(ERROR_MARK)
    _fire(editor.rows[0].cells[0], client, "0")
    _fire(editor.rows[1].cells[3], client, original)
    assert editor.check.gait == library["wave"]
    assert not editor.rows[1].cells[3].label.startswith(ERROR_MARK)
    _fire(editor.handles.period, client, "-1")
    assert ERROR_MARK in editor.handles.period.label and "Period" in editor.handles.problems.content


def test_row_buttons_add_remove_duplicate_move(server: Any, library: Any) -> None:
    editor, _ = _editor(server, library["tetrapod"])
    client = FakeClient()
    rows = [list(r) for r in editor.draft.cells]
    _fire(editor.rows[0].actions, client, "Down")
    assert [list(r) for r in editor.draft.cells] == [rows[1], rows[0], rows[2]]
    assert [c.value for c in editor.rows[0].cells] == rows[1]
    _fire(editor.rows[0].actions, client, "Up")  # already first: refused, not raised
    assert client.notes and next(list(r) for r in editor.draft.cells) == rows[1]
    assert client.notes[-1][1] == "Keyframe 1 is the first already"  # the UI's numbering
    _fire(editor.rows[2].actions, client, "Down")
    assert client.notes[-1][1] == "Keyframe 3 is the last already"
    _fire(editor.rows[2].actions, client, "Duplicate")
    assert editor.draft.num_keyframes == 4 and len(editor.rows) == 4
    assert [c.value for c in editor.rows[3].cells] == rows[2]
    _fire(editor.rows[3].actions, client, "Remove")
    _fire(editor.handles.add, client)
    assert len(editor.rows) == editor.draft.num_keyframes == 4
    for _ in range(3):
        _fire(editor.rows[0].actions, client, "Remove")
    assert len(editor.rows) == 1
    n = len(client.notes)
    _fire(editor.rows[0].actions, client, "Remove")  # the last row stays
    assert len(editor.rows) == 1 and len(client.notes) == n + 1


def test_raised_checkbox_and_custom_times(server: Any, library: Any) -> None:
    editor, posted = _editor(server, library["wave"])
    client = FakeClient()
    _fire(editor.handles.raised[2], client, True)
    assert all(row.cells[2].value == "pi/2" for row in editor.rows)
    _fire(editor.handles.raised[2], client, False)
    assert [r[2] for r in editor.draft.cells] == [
        r[2] for r in GaitDraft.from_gait(library["wave"]).cells
    ]
    _fire(editor.handles.custom_times, client, True)
    assert all(row.time.visible for row in editor.rows)
    _fire(editor.rows[1].time, client, "0.5")
    _fire(editor.rows[2].time, client, "0.4")  # not increasing
    assert editor.rows[2].time.label.startswith(ERROR_MARK)
    assert "Keyframe 3 time" in editor.handles.problems.content
    _fire(editor.handles.custom_times, client, False)
    assert editor.check.gait == library["wave"]
    _fire(editor.handles.apply, client)
    assert posted and posted[-1].gait == library["wave"]


def test_load_gait_of_another_shape_rebuilds_the_grid(server: Any, library: Any) -> None:
    editor, _ = _editor(server, library["tripod"])
    version = editor.version
    editor.load_gait(library["wave"])
    assert len(editor.rows) == 6 and editor.version > version
    assert editor.check.gait == library["wave"]


# -- phase circles, previews, footfall ------------------------------------------
def test_phase_circles_follow_the_draft_and_the_live_phases(server: Any, library: Any) -> None:
    editor, _ = _editor(server, library["tripod"])
    panel = PhaseCirclesPanel(server.gui, editor, live_hz=1000.0)
    before = panel.handles.keyframes.content
    assert before.startswith("<svg") and "Keyframes of tripod" in before
    _fire(editor.rows[0].cells[0], FakeClient(), "pi/3")  # redrawn by the edit itself
    assert panel.shown_version == editor.version and not panel.redraw_keyframes()
    assert panel.handles.keyframes.content != before

    class Ctrl:
        phases = np.linspace(0.0, 5.0, 6)
        target_phases = np.zeros(6)
        gait_name = "tripod"

    class Snap:
        controller = Ctrl()

    empty = panel.handles.live.content
    panel.update(Snap())  # type: ignore[arg-type]
    live = panel.handles.live.content
    assert live != empty and "Oscillators now (tripod)" in live
    assert "leg 1: 0.00 rad" in live and "leg 6: 5.00 rad" in live


def test_preview_worker_runs_jobs_for_valid_drafts(server: Any, library: Any) -> None:
    from gaitstudio.robot.model import Robot, load_robot_spec

    editor, _ = _editor(server, library["hind"])
    worker = PreviewWorker(editor)
    previews = LocalPreviews(Robot(load_robot_spec("daisy")))
    panel = PreviewPanel(server.gui, editor, worker, previews)
    footfall = FootfallPanel(server.gui, LEGS)
    worker.add_job("footfall", footfall.show_gait, first=True)
    assert [n for n, _ in worker._jobs] == ["footfall", "convergence", "stability", "stability_run"]
    assert worker.run_once()
    assert "Time to couple" in panel.handles.coupling.content
    assert panel.shown == {"convergence": "hind", "stability": "hind", "stability_run": "hind"}
    assert 'aria-label="Convergence from random phases"' in panel.handles.convergence.content
    assert 'class="band"' not in panel.handles.stability.content  # hind is stable
    assert "Footfall of hind" in footfall.handles.gait.content
    # every left leg (1, 3, 5) swinging at once: the warning names when
    editor.set_draft(GaitDraft("side", "1.2", (("0", "pi") * 3, ("pi", "0") * 3), None, LEGS))
    assert worker.run_once()
    text = panel.handles.stability_text.content
    # the controller keeps the legs back there: the preview says so
    assert "Warning: unstable" in text and "unstable as drawn from 0% to 100% of the cycle" in text
    assert "orange: the controller keeps legs back" in text
    assert 'class="band"' in panel.handles.stability.content  # the unstable moments shaded
    _fire(editor.rows[0].cells[0], FakeClient(), "nope")
    assert not worker.run_once()  # an invalid draft keeps the last figures
    worker.start()
    _fire(editor.rows[0].cells[0], FakeClient(), "pi/2")
    assert worker.wait_idle(20.0)
    worker.stop()


def test_a_failed_preview_is_said_where_its_figure_is(server: Any, library: Any) -> None:
    """A preview that fails (e.g. timed out in the worker) is named in the
    status, with its reason, until it succeeds again."""
    from gaitstudio.web_panels.preview_compute import PreviewTimeout

    editor, _ = _editor(server, library["tripod"])
    worker = PreviewWorker(editor)
    previews = LocalPreviews(None)
    fail = [True]

    def convergence(gait: Any, seeds: Any) -> Any:
        if fail[0]:
            raise PreviewTimeout("took over 60 s and was dropped")
        return LocalPreviews(None).convergence(gait, seeds)

    previews.convergence = convergence  # type: ignore[method-assign]
    panel = PreviewPanel(server.gui, editor, worker, previews)
    assert worker.run_once()
    panel.update(None)  # type: ignore[arg-type]  # it reads the editor only
    status = panel.handles.status.content
    from gaitstudio.web_panels.markdown import literal

    assert literal("the convergence preview failed (took over 60 s and was dropped)") in status
    assert "earlier gait" in status
    fail[0] = False
    _fire(editor.rows[0].cells[0], FakeClient(), "pi/3")
    assert worker.run_once()
    panel.update(None)  # type: ignore[arg-type]  # it reads the editor only
    assert "failed" not in panel.handles.status.content
    assert "Preview of **tripod**" in panel.handles.status.content


def test_stability_caption_without_warnings() -> None:
    class P:
        min_margin_m = 0.1
        warnings: tuple[str, ...] = ()
        method = "controller"

    assert "stable" in stability_caption(P())


def test_ground_trace_and_transition_window() -> None:
    trace = GroundTrace(window_s=1.0)
    for j in range(300):
        t = 0.01 * j
        trace.add(t, [j % 50 < 25, True])
    footfall = trace.footfall(("a", "b"), (2.5, 2.7))
    assert footfall is not None and footfall.start_s >= 1.9
    assert footfall.window == (2.5, 2.7)
    assert footfall.intervals_s[1] == ((footfall.start_s, 2.99),)
    trace.add(0.0, [True, True])  # reset
    assert len(trace) == 1

    class S:
        start_s = 1.0
        coupled_after_s = 0.4
        coupled = True

    assert transition_window(S(), 5.0) == (1.0, 1.4)
    assert transition_window(None, 5.0) is None
    assert footfall_svg(footfall, "t").startswith("<svg")
    # a window outside the buffer (from before a reset, or over) is dropped
    trace = GroundTrace(window_s=1.0)
    for j in range(100):
        trace.add(0.01 * j, [True, j % 20 < 10])
    for outside in ((394.58, 1.07), (394.0, 395.0), (-5.0, -1.0)):
        footfall = trace.footfall(("a", "b"), outside)
        assert footfall is not None and footfall.window is None, outside
    assert trace.footfall(("a", "b"), (0.5, 7.0)).window == (0.5, 0.99)


def test_footfall_panel_forgets_the_transition_on_reset(server: Any) -> None:
    from gaitstudio.web_panels.footfall import TRACE_S

    class Status:
        start_s, coupled_after_s, coupled = 394.5, 0.5, True
        source, destination = "tripod", "wave"

    @dataclasses.dataclass
    class Ctrl:
        time_s: float
        transition: Any
        grounded: Any = (True,) * 6

    @dataclasses.dataclass
    class Snap:
        controller: Any

    panel = FootfallPanel(server.gui, LEGS, redraw_hz=1e6)
    for j in range(50):
        panel.update(Snap(Ctrl(394.0 + 0.02 * j, Status() if j > 25 else None)))
    assert panel.last_window == (394.5, 394.98)
    for j in range(50):  # Reset: the clock starts again, no transition yet
        panel.update(Snap(Ctrl(0.001 + 0.02 * j, None)))
    assert panel.last_window is None
    assert f"Last {TRACE_S:g} s of the run" in panel.handles.run.content
    assert "tripod -> wave" not in panel.handles.run.content


# -- files -------------------------------------------------------------------------
def _files(server: Any, library: Any, folder: Path, start: str = "tripod") -> Any:
    editor, _posted = _editor(server, library[start])
    gaits: dict[str, Gait] = dict(library)
    added: list[dict[str, Gait]] = []

    def add(new: Any) -> None:
        gaits.update(new)
        added.append(dict(new))

    panel = FilesPanel(server.gui, editor, lambda: gaits, add, directory=folder)
    return editor, panel, gaits, added


def test_save_refuses_to_overwrite_without_confirmation(
    server: Any, library: Any, tmp_path: Path
) -> None:
    editor, panel, gaits, _ = _files(server, library, tmp_path)
    client = FakeClient()
    _fire(editor.handles.name, client, "my gait!")  # invalid name: refused
    _fire(panel.handles.save, client)
    assert client.notes and not list(tmp_path.iterdir())
    # the refusal names the problem, in the notification and the panel
    assert "Name: 'my gait!'" in client.notes[-1][1]
    assert panel.handles.status.content.startswith("Save refused")
    _fire(editor.handles.name, client, "my_gait")
    _fire(panel.handles.save, client)
    path = tmp_path / "my_gait.yaml"
    assert load_gait(path) == editor.check.gait and "my_gait" in gaits
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temp file left"
    assert panel.handles.status.content.startswith("Saved")
    _fire(editor.handles.name, client, "../x")  # a later refusal replaces "Saved ..."
    _fire(panel.handles.save, client)
    assert "Save refused" in panel.handles.status.content
    assert "Saved" not in panel.handles.status.content
    _fire(editor.handles.name, client, "my_gait")
    original = path.read_text()
    _fire(editor.rows[0].cells[0], client, "pi/3")
    _fire(panel.handles.save, client)  # exists: asks first
    assert path.read_text() == original
    assert panel.handles.overwrite.visible and "exists" in panel.handles.status.content
    _fire(panel.handles.overwrite, client)
    assert load_gait(path) == editor.check.gait and not panel.handles.overwrite.visible
    # an edit after Save cancels the confirmation
    _fire(editor.rows[0].cells[0], client, "0")
    _fire(panel.handles.save, client)
    _fire(editor.rows[0].cells[1], client, "pi")
    assert not panel.handles.overwrite.visible
    n = len(client.notes)
    _fire(panel.handles.overwrite, client)
    assert len(client.notes) == n + 1 and load_gait(path).keyframes[0, 0] == pytest.approx(
        math.pi / 3
    )
    # Export after the prompt disarms it (the prompt was for Save)
    _fire(panel.handles.save, client)
    assert panel.handles.overwrite.visible
    with pytest.raises(InputRefused, match="no browser"):  # no client: nothing to download
        panel._on_export(GuiEvent(client=None, client_id=None, target=panel.handles.export))
    assert not panel.handles.overwrite.visible


def test_save_goes_to_the_library_dir_from_the_environment(
    server: Any, library: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("GAITSTUDIO_GAITS", str(tmp_path))
    editor, _posted = _editor(server, library["wave"])
    panel = FilesPanel(server.gui, editor, lambda: dict(library), lambda _g: None)
    _fire(editor.handles.name, FakeClient(), "my_wave")
    assert panel.save() == tmp_path / "my_wave.yaml"
    assert load_gait(tmp_path / "my_wave.yaml") == dataclasses.replace(
        library["wave"], name="my_wave"
    )
    assert os.environ["GAITSTUDIO_GAITS"] == str(tmp_path)


def test_save_goes_to_the_users_folder_by_default(
    server: Any, library: Any, user_data_in_tmp: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Not the built-in folder (inside site-packages when installed from a
    wheel): the user's XDG data folder, created by the first save."""
    monkeypatch.delenv("GAITSTUDIO_GAITS", raising=False)
    editor, _posted = _editor(server, library["wave"])
    panel = FilesPanel(server.gui, editor, lambda: dict(library), lambda _g: None)
    folder = user_data_in_tmp / "gaitstudio" / "gaits"
    assert panel.directory == folder and not folder.exists()
    assert str(folder) in panel.handles.status.content
    _fire(editor.handles.name, FakeClient(), "my_wave")
    assert panel.save() == folder / "my_wave.yaml"
    assert load_gait(folder / "my_wave.yaml").name == "my_wave"
    assert not (builtin_gaits_dir() / "my_wave.yaml").exists()
    assert "my_wave" in load_library()  # it joins the library


def test_saving_under_a_built_in_name_asks_first(server: Any, library: Any, tmp_path: Path) -> None:
    """No file of that name in the folder, but the library has a gait of
    that name (built in): saving would silently shadow it (a browser
    review saved an edited 'tripod' and lost the paper's)."""
    editor, panel, gaits, added = _files(server, library, tmp_path)
    client = FakeClient()
    _fire(editor.rows[0].cells[0], client, "pi/3")  # an edited tripod, still named tripod
    _fire(panel.handles.save, client)
    assert not list(tmp_path.iterdir()) and added == []
    assert panel.handles.overwrite.visible and panel.handles.overwrite.label == "Replace"
    assert "already in the library" in panel.handles.status.content
    assert client.notes[-1][0] == "Name taken"
    assert gaits["tripod"] == library["tripod"]
    _fire(panel.handles.overwrite, client)  # confirmed
    assert load_gait(tmp_path / "tripod.yaml") == editor.check.gait == added[-1]["tripod"]
    # the gait itself in the library (just applied or imported) is no other gait
    _fire(editor.handles.name, client, "mine")
    gaits["mine"] = editor.check.gait  # as Apply adds it
    _fire(panel.handles.save, client)
    assert load_gait(tmp_path / "mine.yaml") == gaits["mine"]
    assert not panel.handles.overwrite.visible and "Saved" in panel.handles.status.content


def test_export_then_import_round_trips(server: Any, library: Any, tmp_path: Path) -> None:
    editor, panel, gaits, added = _files(server, library, tmp_path, start="tetrapod")
    client = FakeClient()
    _fire(editor.handles.name, client, "tetra_b")
    _fire(editor.rows[2].cells[5], client, "4pi/3")
    _fire(panel.handles.export, client)
    ((name, data),) = client.downloads
    assert name == "tetra_b.yaml" and data.decode() == gait_to_yaml(editor.check.gait)
    exported = load_gait_text(data, name)
    editor.load_gait(library["tripod"])
    _fire(panel.handles.upload, client, UploadedFile(name, data))
    assert client.notes[-1][0] == "Imported"
    assert editor.check.gait == exported and gaits["tetra_b"] == exported
    assert added[-1] == {"tetra_b": exported}
    assert panel.handles.library.value == "tetra_b"
    # a valid gait that cannot stand statically somewhere: imported, with a warning
    ripple = (
        b"name: ripple6\nperiod: 2.0\nkeyframes:\n  - [0, pi, 4pi/3, 5pi/3, pi, 4pi/3]\n"
        b"  - [pi, 4pi/3, 5pi/3, 0, 4pi/3, 5pi/3]\n  - [4pi/3, 5pi/3, 0, pi, 5pi/3, 0]\n"
    )
    _fire(panel.handles.upload, client, UploadedFile("ripple.yaml", ripple))
    title, body = client.notes[-1]
    assert title == "Imported, with a warning" and "only 2 legs on the ground" in body
    assert "Warning: from 75% to 92%" in panel.handles.status.content
    assert editor.check.gait.name == "ripple6"


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"name: x\nperiod: 1\nkeyframes: [[0, pi, 0, pi, 0, pi]]\nperoid: 2\n", "peroid"),
        (b"!!python/object/apply:os.system ['echo hacked']\n", "bad.yaml"),
        (b"\x00\xff\xfe garbage", "bad.yaml"),
        (b"a: &a [1,1,1,1,1,1,1,1,1]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
         b"c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: [*c,*c,*c,*c,*c,*c,*c,*c,*c]\n", "bad.yaml"),
        (b"name: x\nperiod: 1\nkeyframes: [[0, pi]]\n", "bad.yaml"),
    ],
)  # fmt: skip
def test_import_of_a_bad_file_notifies_and_changes_nothing(
    server: Any, library: Any, tmp_path: Path, content: bytes, expected: str
) -> None:
    editor, panel, gaits, added = _files(server, library, tmp_path)
    before = editor.draft
    client = FakeClient()
    _fire(panel.handles.upload, client, UploadedFile("bad.yaml", content))
    title, body = client.notes[-1]
    assert title == "Import failed" and "bad.yaml" in body and expected in body
    assert editor.draft == before and not added and set(gaits) == set(library)


def test_import_of_a_huge_number_shows_the_field_and_line_in_the_status(
    server: Any, library: Any, tmp_path: Path
) -> None:
    """A 5000-digit phase logged a callback traceback and left the status as it was."""
    _editor, panel, _gaits, added = _files(server, library, tmp_path)
    client = FakeClient()
    content = f"name: x\nperiod: 1\nkeyframes:\n  - [{'7' * 5000}, 0, 0, 0, 0, 0]\n".encode()
    _fire(panel.handles.upload, client, UploadedFile("big.yaml", content))
    status = panel.handles.status.content.replace("\\", "")  # markdown escapes
    assert status.startswith("Import failed: big.yaml, line 4: field")
    assert "keyframes[0][0]" in status and "at most 100 characters" in status
    assert client.notes[-1][0] == "Import failed" and not added
    panel.upload_refused(client, "huge.yaml", "a file of at most 1000000 bytes, this one has 9")
    assert client.notes[-1] == (
        "Import failed",
        "huge.yaml: refused unread: expected a file of at most 1000000 bytes, this one has 9",
    )
    status = panel.handles.status.content.replace("\\", "")
    assert status.startswith("Import failed: huge.yaml: refused unread")


def test_an_import_error_quoting_markup_shows_it_as_text(
    server: Any, library: Any, tmp_path: Path
) -> None:
    """viser renders raw HTML in markdown: the file's name and values quoted
    in the error must arrive escaped, and show as text."""
    _editor_panel, panel, _gaits, _added = _files(server, library, tmp_path)
    client = FakeClient()
    content = b'name: ok\nperiod: "<iframe srcdoc=x>"\nkeyframes: [[0, pi, 0, pi, 0, pi]]\n'
    _fire(panel.handles.upload, client, UploadedFile("<b>evil</b>.yaml", content))
    assert client.notes[-1][0] == "Import failed"
    assert "<iframe srcdoc=x>" in client.notes[-1][1]  # notifications are plain text
    status = panel.handles.status.content
    assert "<" not in status and "&lt;iframe srcdoc=x&gt;" in status


def test_safe_file_stem() -> None:
    assert safe_file_stem("../../etc/passwd") == "etc_passwd"
    assert safe_file_stem("...") == "gait"
    assert safe_file_stem("ok-name_1") == "ok-name_1"


# -- the composed app ---------------------------------------------------------------
def test_app_wires_the_editor_and_apply_joins_the_destinations(library: Any) -> None:
    from gaitstudio.app import build_app

    app = build_app("daisy", "tripod", "127.0.0.1", 0, mode="kinematic")
    try:
        posted: list[Any] = []
        app.editor._post = posted.append
        client = FakeClient()
        _fire(app.editor.handles.name, client, "tripod_b")
        _fire(app.editor.handles.apply, client)
        assert posted and posted[-1].gait.name == "tripod_b"
        assert "tripod_b" in app.transitions.gait_names
        assert "tripod_b" in app.files.handles.library.options
    finally:
        app.close()


def test_every_text_input_keeps_a_hint_through_errors(server: Any, library: Any) -> None:
    """viser wraps an input that has a hint in a tooltip: a hint coming or
    going re-creates the input under the user's caret (keys typed next were
    lost). So the error replaces the hint and the hint comes back."""
    editor, _posted = _editor(server, library["tripod"])
    client = FakeClient()
    cell = editor.rows[0].cells[0]
    inputs = [editor.handles.name, editor.handles.period, cell, editor.rows[0].time]
    assert all(h.hint for h in inputs)
    for text in ("3p", "3pi", "3pi/", "3pi/2"):
        _fire(cell, client, text)
        assert cell.hint, text
        assert (ERROR_MARK in cell.label) == text.endswith(("p", "/")), text
    assert cell.hint == CELL_HINT
    _fire(editor.handles.period, client, "x")
    assert editor.handles.period.hint and editor.handles.period.hint != PERIOD_HINT
    _fire(editor.handles.period, client, "1.2")
    assert editor.handles.period.hint == PERIOD_HINT


def test_apply_asks_again_for_a_gait_that_cannot_stand(server: Any, library: Any) -> None:
    """Tripod with legs 2 and 3 raised has one foot down while legs 1, 4, 5
    swing: Apply warns once and runs it on a second press; an edit in
    between asks again (a browser review applied it without a word)."""
    editor, posted = _editor(server, library["tripod"])
    client = FakeClient()
    _fire(editor.handles.raised[1], client, True)
    _fire(editor.handles.raised[2], client, True)
    assert editor.check.gait is not None  # valid, with warnings
    _fire(editor.handles.apply, client)
    assert posted == [] and client.notes[-1][0] == "Press Apply again to run it"
    _fire(editor.rows[0].cells[0], client, "0")  # an edit (same text: same draft?)
    _fire(editor.handles.period, client, "1.3")  # a real edit: a new version
    _fire(editor.handles.apply, client)
    assert posted == [] and client.notes[-1][0] == "Press Apply again to run it"
    _fire(editor.handles.apply, client)
    assert len(posted) == 1 and posted[0].gait == editor.check.gait
    assert client.notes[-1][0] == "Applied"
    # a gait that stands is applied at the first press
    editor.load_gait(library["wave"])
    _fire(editor.handles.apply, client)
    assert len(posted) == 2 and posted[1].gait == library["wave"]
