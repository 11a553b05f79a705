"""The Transitions panel's predictor (web_panels/prediction.py)."""

from __future__ import annotations

import copy
import time
from typing import Any

from gaitstudio.controller import GaitController
from gaitstudio.sim_loop import Call
from gaitstudio.transition_preview import predict_transition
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

    from gaitstudio.metrics import TransitionStatus
    from gaitstudio.transition_preview import TransitionPrediction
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
        ctrl = SimpleNamespace(gait_name="wave", destination_name=None, transition=status)
        panel.update(SimpleNamespace(controller=ctrl))
        text = panel.handles.status.content
        assert (
            "Measured: min margin 4.3 cm, stoppage 2.2 %, liftoffs 3, coupled after 0.90 s" in text
        )
        assert "predicted then: min margin 5.0 cm, stoppage 1.5 %, liftoffs 2" in text
        assert panel.handles.prediction.content == predicted.line()
        panel.close()
    finally:
        srv.stop()
