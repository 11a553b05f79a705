"""Browser tests of ``gaitstudio serve``: headless Debian Chromium + Playwright.

One app (kinematic mode, real controller) per module, on a free port.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from browser import MARKS, OPEN_S, png, responsive, wait_until
from chromium import launch, open_app

import gaitstudio.web_panels.scene as scene_module
from gaitstudio.web_panels.charts import STRIP_TITLE

pytestmark = MARKS


@pytest.fixture(scope="module")
def app() -> Iterator[Any]:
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
        tab = open_app(browser, app.url, OPEN_S, viewport={"width": 1200, "height": 800})
        yield tab
        browser.close()


@pytest.fixture(autouse=True)
def _page_answers(page: Any) -> None:
    """Each test starts once the page runs script (see ``browser.responsive``)."""
    responsive(page)


def _status_text(page: Any) -> str:
    return str(page.get_by_text(re.compile(r"^Sim time: ")).first.inner_text())


def _sim_time(page: Any) -> float:
    match = re.search(r"Sim time: ([0-9.]+) s", _status_text(page))
    assert match, _status_text(page)
    return float(match.group(1))


def test_page_loads_and_draws_the_robot(app: Any, page: Any) -> None:
    from matplotlib.image import imread

    from gaitstudio.sim.sim_loop import SetPaused

    app.sim.post(SetPaused(True))  # nothing moves between the two pictures
    time.sleep(4.0)  # the view fades in at software-rendering speed
    shown = imread(str(png(page, "serve.png")))
    app.scene.urdf.show_visual = False
    time.sleep(1.5)
    hidden = imread(str(png(page, "serve-no-robot.png")))
    app.scene.urdf.show_visual = True
    app.sim.post(SetPaused(False))
    changed = np.abs(shown[..., :3] - hidden[..., :3]).max(axis=-1) > 0.05
    # The robot covers a visible part of the 3D view (not just a few pixels).
    assert changed.mean() > 0.003, f"robot pixels: {changed.mean():.4f}"


def test_the_transitions_panel_predicts_the_selected_transition(app: Any, page: Any) -> None:
    page.get_by_label("Destination gait").click()
    page.get_by_role("option", name="wave", exact=True).click()
    assert wait_until(lambda: app.transitions.handles.destination.value == "wave", 5.0)
    line = re.compile(r"^Predicted: min margin -?[0-9.]+ cm, stoppage [0-9.]+ %, liftoffs \d+, ")
    assert wait_until(lambda: page.get_by_text(line).count() == 1, 60.0)
    latest = app.predictor.latest
    assert latest is not None and latest[0][0].name == "wave"
    # the safe-switch strip of the same selection, drawn
    strip = page.locator(f'svg[aria-label="{STRIP_TITLE}"]')
    assert wait_until(lambda: strip.count() == 1 and strip.first.is_visible(), 60.0)
    assert app.predictor.latest_strip is not None


def test_transition_when_best_fires_at_the_best_moment_into_wave(app: Any, page: Any) -> None:
    from gaitstudio.sim.sim_loop import RequestTransition

    page.get_by_label("Destination gait").click()
    page.get_by_role("option", name="wave", exact=True).click()
    assert wait_until(lambda: app.transitions.handles.destination.value == "wave", 5.0)
    strip = page.locator(f'svg[aria-label="{STRIP_TITLE}"]')
    assert wait_until(lambda: strip.count() == 1 and strip.first.is_visible(), 60.0)
    page.get_by_role("button", name="Transition when best").dispatch_event("click")
    scheduled = re.compile(r"^Transition to wave at the best moment: t = [0-9.]+ s")
    wave = re.compile(r"^Gait: wave$")
    saw_scheduled = False
    deadline = time.monotonic() + 40.0
    while time.monotonic() < deadline and not page.get_by_text(wave).count():
        saw_scheduled = saw_scheduled or page.get_by_text(scheduled).count() > 0
        time.sleep(0.05)
    assert page.get_by_text(wave).count() == 1
    assert app.sim.latest().error is None and app.sim.latest().scheduled is None
    # it fired at the moment the strip chose, and says how it went beside that
    measured = re.compile(r"predicted then: min margin")
    assert wait_until(lambda: page.get_by_text(measured).count() == 1, 30.0), (
        app.transitions.handles.status.content
    )
    png(page, "serve-when-best.png")
    assert saw_scheduled or app.sim.latest().controller.transition is not None
    app.sim.post(RequestTransition(app.gaits["tripod"], 0.4, "auto"))
    assert wait_until(lambda: page.get_by_text(re.compile(r"^Gait: tripod$")).count() == 1, 60.0)


def test_transition_to_wave_shows_destination_then_gait(app: Any, page: Any) -> None:
    page.get_by_label("Destination gait").click()
    page.get_by_role("option", name="wave", exact=True).click()
    assert wait_until(lambda: app.transitions.handles.destination.value == "wave", 5.0)
    # A 2 s transition, so that the "during" state is on screen for a while
    # (Auto time off first: the box is greyed while it is on).
    page.get_by_label("Auto time").click()
    assert wait_until(lambda: not app.transitions.handles.auto_time.value, 5.0)
    duration = page.get_by_label("Transition time [s]")
    duration.fill("2")
    duration.press("Enter")
    assert wait_until(lambda: app.transitions.handles.duration.value == 2.0, 5.0)
    page.get_by_role("button", name="Transition", exact=True).dispatch_event("click")
    saw_destination = False
    deadline = time.monotonic() + 40.0  # generous: the other test worker loads the CPU
    while time.monotonic() < deadline:
        if page.get_by_text("-> wave").count():
            saw_destination = True
        if page.get_by_text(re.compile(r"^Gait: wave$")).count():
            break
        time.sleep(0.1)
    assert page.get_by_text(re.compile(r"^Gait: wave$")).count() == 1
    assert saw_destination, "the status never showed the destination during the transition"
    png(page, "serve-wave.png")


def test_failing_leg_1_walks_on_the_others_and_restoring_it_goes_back(app: Any, page: Any) -> None:
    from gaitstudio.sim.sim_loop import RequestTransition

    app.sim.post(RequestTransition(app.gaits["tripod"], 0.4, "auto"))
    tripod = re.compile(r"^Gait: tripod$")
    assert wait_until(lambda: page.get_by_text(tripod).count() == 1, 60.0)
    page.get_by_label("Leg 1", exact=True).click()
    page.get_by_role("option", name="failed", exact=True).click()
    # synthesis in the worker process (~3 s alone), then the transition
    without = re.compile(r"^Gait: without-1$")
    assert wait_until(lambda: page.get_by_text(without).count() == 1, 120.0), app.legs.status
    assert wait_until(lambda: page.get_by_text(re.compile("leg 1 raised")).count() > 0, 30.0)
    assert page.get_by_text(re.compile(r"Walking \*?\*?without-1")).count() or (
        "without-1" in app.legs.status
    )
    snap = app.sim.latest()
    assert snap.error is None and snap.controller.margin_m > 0  # standing on the others
    assert abs(float(snap.controller.phases[0]) - np.pi / 2) < 0.05  # leg 1 held up
    assert "without-1" in app.transitions.gait_names  # it joined the library
    # the freed leg as an arm: its gizmo, and a 5 cm drag the robot follows
    assert wait_until(lambda: 0 in app.legs._gizmos, 10.0)
    before = app.sim.latest().controller
    target = before.foot_targets_in_body[0] + np.array([0.05, 0.0, 0.0])
    app.legs.drag(0, target)
    # the target is taken at the body offset of the tick that applies it, and
    # then held in the grasp frame: the foot sits at target + that offset,
    # one of the offsets seen from the drag on (the body walks meanwhile)
    offsets = [np.array(before.body_offset_m)]

    def moved() -> bool:
        now = app.sim.latest().controller
        offsets.append(np.array(now.body_offset_m))
        foot_body = now.foot_targets_in_body[0]
        foot = foot_body + np.array([*now.body_offset_m, 0.0])
        off_before = abs(foot_body[0] - before.foot_targets_in_body[0][0]) > 0.02
        held = any(np.all(np.abs(foot[:2] - (target[:2] + o)) < 0.005) for o in offsets)
        return bool(off_before and held)

    assert wait_until(moved, 10.0), app.legs.status
    png(page, "serve-leg-1-failed.png")
    page.get_by_label("Leg 1", exact=True).click()
    page.get_by_role("option", name="working", exact=True).click()
    assert wait_until(lambda: page.get_by_text(tripod).count() == 1, 60.0), app.legs.status
    assert app.sim.latest().error is None


def test_pause_stops_sim_time(page: Any) -> None:
    button = page.get_by_role("button", name="Pause")
    button.dispatch_event("click")
    page.get_by_role("button", name="Play").wait_for(timeout=10_000)
    time.sleep(0.5)
    frozen = _sim_time(page)
    time.sleep(1.5)
    assert _sim_time(page) == frozen
    page.get_by_role("button", name="Play").dispatch_event("click")
    page.get_by_role("button", name="Pause").wait_for(timeout=10_000)
    time.sleep(1.5)
    assert _sim_time(page) > frozen


def test_second_tab_sees_the_same_robot_and_closing_it_harms_nothing(app: Any, page: Any) -> None:
    context = page.context.browser.new_context(viewport={"width": 1000, "height": 700})
    second = open_app(context, app.url, OPEN_S)
    assert wait_until(lambda: len(app.server.get_clients()) == 2, 10.0)
    # both tabs show the same simulation clock: the new tab catches up with
    # the time the first one showed (a loaded machine delays its messages)
    shown_first = _sim_time(page)
    assert wait_until(lambda: _sim_time(second) >= shown_first, 15.0)
    context.close()  # an abrupt disconnect
    assert wait_until(lambda: len(app.server.get_clients()) == 1, 10.0)
    before = _sim_time(page)
    time.sleep(1.5)
    assert _sim_time(page) > before, "the simulation stopped when a tab closed"
    assert app.sim.latest() is not None


def test_turning_follow_on_aims_every_tab_at_the_robot(
    app: Any, page: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    # a tab opened while Follow is off is framed where the robot is shown then;
    # turning Follow on moves the robot to the origin, and that tab's camera too.
    # The app gives up framing a tab 5 s after its first camera report; a
    # loaded CI machine (two test workers and Chromium on two cores) once
    # took longer to confirm the move, and the camera stayed at viser's
    # origin: this test gives the tab longer, it is not about the give-up
    monkeypatch.setattr(scene_module, "_FRAME_GIVE_UP_S", 20.0)
    follow = app.scene.handles.follow
    follow.value = False
    before = set(app.server.get_clients())
    context = page.context.browser.new_context(viewport={"width": 1000, "height": 700})
    try:
        time.sleep(1.5)  # the robot walks off the origin
        open_app(context, app.url, OPEN_S)
        assert wait_until(lambda: len(set(app.server.get_clients()) - before) == 1, 10.0)
        (cid,) = set(app.server.get_clients()) - before
        window = scene_module._FRAME_GIVE_UP_S
        assert wait_until(lambda: app.scene._framed.get(cid) == -1.0, 30.0 + window)
        camera = app.server.get_clients()[cid].camera
        assert np.linalg.norm(np.asarray(camera.look_at)[:2]) > 0.1  # framed off the origin
        follow.value = True
        assert wait_until(lambda: np.linalg.norm(np.asarray(camera.look_at)[:2]) < 0.05, 15.0), (
            camera.look_at
        )
    finally:
        follow.value = True
        context.close()


def test_a_new_tab_is_framed_on_the_robot(app: Any, page: Any) -> None:
    offset = np.asarray(app.scene._camera_offset)
    # viser's default eye is (3, 3, 3) m from the origin: far from this offset
    assert np.linalg.norm(offset) < 3.0
    before = set(app.server.get_clients())
    context = page.context.browser.new_context(viewport={"width": 1000, "height": 700})
    try:
        open_app(context, app.url, OPEN_S)
        assert wait_until(lambda: len(set(app.server.get_clients()) - before) == 1, 10.0)
        (cid,) = set(app.server.get_clients()) - before
        camera = app.server.get_clients()[cid].camera

        def framed() -> bool:
            eye = np.asarray(camera.position) - np.asarray(camera.look_at)
            return bool(np.allclose(eye, offset, atol=0.05))

        # the server's copy of the camera follows the tab's reports: once the
        # framing is over (the window starts at the tab's first camera report,
        # which a loaded machine delays), a tab that undid the move shows here
        window = scene_module._FRAME_GIVE_UP_S
        assert wait_until(lambda: app.scene._framed.get(cid) == -1.0, 30.0 + window)
        time.sleep(1.0)
        assert framed(), camera.position
    finally:
        context.close()
