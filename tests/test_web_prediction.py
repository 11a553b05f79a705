"""The Transitions panel's predictor (web_panels/prediction.py)."""

from __future__ import annotations

import copy
import time
from typing import Any

import pytest

from gaitstudio.control.controller import GaitController
from gaitstudio.sim.sim_loop import Call
from gaitstudio.studio.transition_preview import predict_transition
from gaitstudio.web_panels.prediction import TransitionPredictor
from gaitstudio.web_panels.preview_compute import LocalPreviews


def test_the_predictor_predicts_the_selection_from_the_live_controller(
    robot: Any, library: Any
) -> None:
    c = GaitController(robot, library["tripod"])
    for _ in range(1700):
        c.step(0.001)
    posted: list[Any] = []

    def post(command: Any) -> None:  # what the sim loop does with it, at once
        posted.append(command)
        assert isinstance(command, Call)
        command.fn(c)

    wave = library["wave"]
    selection = (wave, 0.4, "auto")
    predictor = TransitionPredictor(post, LocalPreviews(robot).predict, lambda: selection)
    got = predictor.predict_now()
    want = predict_transition(copy.deepcopy(c, memo={id(robot): robot}), wave, 0.4, "auto")
    assert got == want and len(posted) == 1
    assert predictor.latest == (selection, want) and predictor.predictions == 1
    assert c.transition is None  # the live controller was only copied


def test_the_predictor_runs_about_once_a_period_and_waits_while_busy(
    robot: Any, library: Any
) -> None:
    c = GaitController(robot, library["tripod"])
    idle = [False]
    predictor = TransitionPredictor(
        lambda cmd: cmd.fn(c), LocalPreviews(robot).predict,
        lambda: (library["tetrapod"], None, "auto"), idle=lambda: idle[0], period_s=0.05,
    )  # fmt: skip
    predictor.start()
    try:
        time.sleep(0.5)
        assert predictor.predictions == 0  # the editor is busy
        idle[0] = True
        deadline = time.monotonic() + 30.0
        while predictor.predictions < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert predictor.predictions >= 2
    finally:
        predictor.close()


def test_a_coupled_transition_shows_measured_beside_predicted(library: Any) -> None:
    from types import SimpleNamespace

    import viser

    from gaitstudio.control.metrics import TransitionStatus
    from gaitstudio.studio.transition_preview import TransitionPrediction
    from gaitstudio.web_panels.transitions import TransitionsPanel

    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        posts: list[Any] = []
        panel = TransitionsPanel(srv.gui, posts.append, library, initial_destination="wave")
        predicted = TransitionPrediction("wave", 0.4, 0.05, 0, 1.5, 2, 0.8, 8.6)
        selection = panel.selection()
        assert selection is not None and selection[0].name == "wave"
        panel.prediction = lambda: (selection, predicted)
        panel._on_transition(None)
        assert len(posts) == 1
        status = TransitionStatus(
            "tripod", "wave", 2.0, 0.4, "closest-point", 0.1, 1.0, 3, 2.25, 0.0, True, 0.9,
            min_margin_m=0.043,
        )  # fmt: skip
        ctrl = SimpleNamespace(
            gait_name="wave", destination_name=None, transition=status, time_s=3.0
        )
        panel.update(SimpleNamespace(controller=ctrl))
        text = panel.handles.status.content
        assert (
            "Measured: min margin 4.3 cm, stoppage 2.2 %, liftoffs 3, coupled after 0.90 s" in text
        )
        assert "predicted then: min margin 5.0 cm, stoppage 1.5 %, liftoffs 2" in text
        # the robot now walks the selected destination: nothing to predict
        assert panel.selection() is None
        assert panel.handles.prediction.content == (
            "wave is the gait walking now: pick another destination to predict."
        )
        panel.close()
    finally:
        srv.stop()


def test_auto_time_shows_the_time_the_prediction_was_made_for(library: Any) -> None:
    """With ``Auto time`` the greyed box shows the controller's own time (the
    prediction's), not the paper's period / keyframes; typed times stay."""
    from types import SimpleNamespace

    import viser

    from gaitstudio.studio.transition_preview import TransitionPrediction
    from gaitstudio.web_panels.transitions import TransitionsPanel

    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        panel = TransitionsPanel(srv.gui, lambda _: None, library, initial_destination="hind")
        assert panel.handles.duration.value == pytest.approx(0.6)  # period / keyframes
        selection = panel.selection()
        assert selection is not None and selection[1] is None  # Auto: the controller's time
        predicted = TransitionPrediction("hind", 1.1047, 0.05, 0, 1.5, 2, 1.7, 8.6)
        panel.prediction = lambda: (selection, predicted)
        ctrl = SimpleNamespace(gait_name="tripod", destination_name=None, transition=None,
                               time_s=3.0)  # fmt: skip
        panel.update(SimpleNamespace(controller=ctrl))
        assert panel.handles.duration.value == pytest.approx(1.10)
        assert panel.handles.prediction.content.endswith("(a 1.10 s transition)")
        assert panel.selection() == selection  # (the box does not change the request)
        panel.handles.auto_time.value = False
        panel.handles.duration.value = 0.8
        panel.update(SimpleNamespace(controller=ctrl))
        assert panel.handles.duration.value == pytest.approx(0.8)
        panel.close()
    finally:
        srv.stop()


def test_the_predictor_adds_the_strip_of_the_same_copy(robot: Any, library: Any) -> None:
    from gaitstudio.studio.switch_strip import predict_strip

    c = GaitController(robot, library["tripod"])
    for _ in range(1500):
        c.step(0.001)
    previews = LocalPreviews(robot)
    wave = library["wave"]
    selection = (wave, 0.4, "auto")
    predictor = TransitionPredictor(
        lambda cmd: cmd.fn(c), previews.predict, lambda: selection, strip=previews.strip
    )
    predictor.predict_now()
    want = predict_strip(copy.deepcopy(c, memo={id(robot): robot}), wave, 0.4, "auto")
    assert predictor.latest_strip == (selection, want) and predictor.strips == 1
    assert c.transition is None and c.time_s == pytest.approx(1.5)  # only copied


def _strip(start_s: float = 2.0, source: str = "tripod") -> Any:
    from gaitstudio.studio.switch_strip import STRIP_DT_S, SwitchStrip, strip_moments
    from gaitstudio.studio.transition_preview import TransitionPrediction

    predictions = [
        TransitionPrediction("wave", 0.4, 0.05 + (0.1 if j == 5 else 0.0), 0, 1.0, 1, 0.8, 8.6)
        for j in range(24)
    ]
    predictions[9] = TransitionPrediction("wave", 0.4, -0.01, 3, 4.0, 2, None, 8.6)  # unsafe
    return SwitchStrip(
        source, "wave", start_s, 1.2, strip_moments(1.2, 24), tuple(predictions), STRIP_DT_S,
        0.005, True,
    )  # fmt: skip


def test_the_strip_is_drawn_and_transition_when_best_schedules_its_best_moment(
    library: Any,
) -> None:
    from types import SimpleNamespace

    import viser

    from gaitstudio.sim.sim_loop import RequestTransition
    from gaitstudio.web_panels import InputRefused
    from gaitstudio.web_panels.charts import STRIP_TITLE
    from gaitstudio.web_panels.transitions import BEST_LEAD_S, TransitionsPanel

    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        posts: list[Any] = []
        panel = TransitionsPanel(srv.gui, posts.append, library, initial_destination="wave")
        selection = panel.selection()
        strip = _strip()
        ctrl = SimpleNamespace(gait_name="tripod", destination_name=None, transition=None,
                               time_s=2.9)  # fmt: skip
        with pytest.raises(InputRefused, match="no prediction of the next cycle"):
            panel._on_best(None)  # nothing predicted yet
        panel.strip = lambda: (selection, strip)
        panel.update(SimpleNamespace(controller=ctrl, scheduled=None))
        drawn = panel.handles.strip.content
        assert STRIP_TITLE in drawn and "1/24 unsafe" in drawn
        panel._on_best(None)
        (cmd,) = posts
        # moment 5 (0.248 s into the strip's cycle), next after 2.9 s + the lead
        assert isinstance(cmd, RequestTransition) and cmd.gait.name == "wave"
        assert cmd.at_time_s == pytest.approx(strip.next_time_s(5, 2.9, BEST_LEAD_S))
        assert cmd.at_time_s == pytest.approx(2.248 + 1.2)  # (on the strip's 4 ms grid)
        assert (cmd.duration_s, cmd.target) == (selection[1], selection[2])
        panel.update(SimpleNamespace(controller=ctrl, scheduled=cmd))
        assert "Transition to wave at the best moment: t = 3.45 s (in 0.55 s)" in (
            panel.handles.status.content
        )
        # a strip of another gait than the one walking is not shown, nor used
        panel.strip = lambda: (selection, _strip(source="wave"))
        panel.update(SimpleNamespace(controller=ctrl, scheduled=None))
        assert panel.handles.strip.content == ""
        with pytest.raises(InputRefused):
            panel._on_best(None)
        panel.close()
    finally:
        srv.stop()


def test_transition_puts_the_strips_prediction_of_the_pressed_moment_beside_it(
    library: Any,
) -> None:
    """The latest single prediction was made for a copy up to seconds old;
    the strip's moment of the press is what the request then does."""
    from types import SimpleNamespace

    import viser

    from gaitstudio.control.metrics import TransitionStatus
    from gaitstudio.studio.transition_preview import TransitionPrediction
    from gaitstudio.web_panels.transitions import TransitionsPanel

    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        posts: list[Any] = []
        panel = TransitionsPanel(srv.gui, posts.append, library, initial_destination="wave")
        selection = panel.selection()
        strip = _strip()  # moment 9 (0.45 s into its cycle) never couples
        stale = TransitionPrediction("wave", 0.4, 0.2, 0, 0.0, 1, 0.5, 8.6)
        panel.prediction = lambda: (selection, stale)
        panel.strip = lambda: (selection, strip)
        pressed_at = strip.start_s + strip.period_s + 0.44  # a cycle on, just before moment 9
        ctrl = SimpleNamespace(gait_name="tripod", destination_name=None, transition=None,
                               time_s=pressed_at)  # fmt: skip
        panel.update(SimpleNamespace(controller=ctrl, scheduled=None))
        assert strip.moment_at(pressed_at) == 9
        panel._on_transition(None)
        status = TransitionStatus(
            "tripod", "wave", pressed_at, 0.4, "closest-point", 0.1, 1.0, 3, 2.25, 0.0, True,
            0.9, min_margin_m=0.043,
        )  # fmt: skip
        done = SimpleNamespace(gait_name="wave", destination_name=None, transition=status,
                               time_s=pressed_at + 1.0)  # fmt: skip
        panel.update(SimpleNamespace(controller=done, scheduled=None))
        assert "predicted then: min margin -1.0 cm, stoppage 4.0 %, liftoffs 2, not coupled" in (
            panel.handles.status.content
        )
        panel.close()
    finally:
        srv.stop()
