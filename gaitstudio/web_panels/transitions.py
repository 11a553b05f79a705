"""Transitions panel: pick a destination gait, a time and a target; go.

The status shows ``Gait: <name>`` for the gait now running and
``Gait: <name> -> <destination>`` while a transition is under way, with the
target kind, progress and the live liftoff and leg-stoppage counts.

Above it, the prediction of the selected transition requested now (the
``Predicted:`` line) and the safe-switch strip: the same request predicted
at each moment of the next cycle (:mod:`gaitstudio.studio.switch_strip`).
``Transition`` requests now; ``Transition when best`` schedules the request
for the next occurrence of the strip's best moment and says when it fires.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import viser

from gaitstudio.sim.sim_loop import RequestTransition
from gaitstudio.web_panels import (
    TYPING_SETTLE_S,
    GaitLike,
    InputRefused,
    Post,
    SimSnapshotLike,
    TransitionLike,
    choice,
    finite_in,
    guarded,
)
from gaitstudio.web_panels.charts import strip_svg

#: Dropdown labels of the non-keyframe targets (the controller's "auto" is the
#: paper's rule: closest point if stable there, else closest stable keyframe).
AUTO = "auto"
CLOSEST_POINT = "closest point"
#: Longest transition time accepted [s].
MAX_TRANSITION_S: float = 60.0
#: Shortest transition time offered and taken [s] (the paper's one 1 ms step).
MIN_TRANSITION_S: float = 1e-3
#: ``Transition when best`` fires no sooner than this after the press [s]
#: (the command's way to the sim thread).
BEST_LEAD_S: float = 0.05
#: Least wall time between two redraws of the strip [s] (its present moves).
STRIP_REDRAW_S: float = 0.25


@dataclass(frozen=True)
class TransitionHandles:
    """GUI handles of the transitions panel."""

    folder: viser.GuiFolderHandle
    destination: viser.GuiDropdownHandle[str]
    auto_time: viser.GuiCheckboxHandle
    duration: viser.GuiNumberHandle[float]
    target: viser.GuiDropdownHandle[str]
    go: viser.GuiButtonHandle
    status: viser.GuiMarkdownHandle
    prediction: viser.GuiMarkdownHandle
    go_best: viser.GuiButtonHandle
    strip: viser.GuiHtmlHandle


def default_transition_time_s(gait: GaitLike) -> float:
    """Default transition time [s]: one keyframe interval, period / M."""
    return float(gait.period_s) / max(1, int(gait.num_keyframes))


def target_options(gait: GaitLike) -> tuple[str, ...]:
    """Target dropdown labels: auto, closest point, then keyframes 1..M."""
    return (AUTO, CLOSEST_POINT, *(f"keyframe {k + 1}" for k in range(int(gait.num_keyframes))))


def parse_target(label: str, gait: GaitLike) -> str | int:
    """Map a target label to the controller's target.

    Returns ``"auto"``, ``"closest-point"`` or the 0-based keyframe index
    (label ``keyframe k`` is index k - 1). Raises InputRefused otherwise.
    """
    choice(label, target_options(gait), "Target")
    if label == AUTO:
        return "auto"
    if label == CLOSEST_POINT:
        return "closest-point"
    return int(label.split()[-1]) - 1


def gait_line(gait_name: str, destination: str | None, transitioning: bool) -> str:
    """``Gait: a`` or, during a transition to another gait, ``Gait: a -> b``."""
    if transitioning and destination and destination != gait_name:
        return f"Gait: {gait_name} -> {destination}"
    return f"Gait: {gait_name}"


def transition_text(status: TransitionLike) -> str:
    """Markdown of a transition's target kind, progress and counts."""
    head = "Last transition" if status.coupled else "Transition"
    coupled = "coupled" if status.coupled else "coupling"
    return (
        f"{head}: target {status.target_kind}, {100.0 * status.progress:.0f}% ({coupled})  \n"
        f"Liftoffs: {status.liftoffs} | leg stoppage: {status.stoppage_pct:.2f}%"
    )


def measured_text(status: TransitionLike, predicted: Any) -> str:
    """The coupled transition beside what was predicted when it was requested."""
    coupled = status.coupled_after_s
    return (
        f"Measured: min margin {100 * float(getattr(status, 'min_margin_m', math.nan)):.1f} cm, "
        f"stoppage {status.stoppage_pct:.1f} %, liftoffs {status.liftoffs}, "
        f"coupled after {'-' if coupled is None else f'{coupled:.2f}'} s  \n"
        + predicted.line().replace("Predicted:", "predicted then:")
    )


class TransitionsPanel:
    """Destination, time, target and a ``Transition`` button."""

    def __init__(
        self,
        gui: viser.GuiApi,
        post: Post,
        gaits: Mapping[str, GaitLike],
        *,
        initial_destination: str | None = None,
        settle_s: float = TYPING_SETTLE_S,
    ) -> None:
        """``settle_s`` [s]: a refused transition time (0, negative, over
        the maximum, not a number) is put back, with the refusal, when no
        other value follows within this time (see :func:`guarded`)."""
        if not gaits:
            raise InputRefused("the transitions panel needs at least one gait")
        self._post = post
        self._gaits: dict[str, GaitLike] = dict(gaits)
        names = tuple(self._gaits)
        first = initial_destination if initial_destination in self._gaits else names[0]
        assert first is not None
        gait = self._gaits[first]
        with gui.add_folder("Transitions") as folder:
            destination = gui.add_dropdown("Destination gait", names, initial_value=first)
            auto_time = gui.add_checkbox(
                "Auto time",
                initial_value=True,
                hint="The controller's own transition time: one keyframe interval, longer "
                "when the body has farther to go to the destination's stance (into hind). "
                "The box below shows it once the prediction is in. Untick to type a time.",
            )
            duration = gui.add_number(
                "Transition time [s]",
                initial_value=round(default_transition_time_s(gait), 4),
                min=MIN_TRANSITION_S,
                max=MAX_TRANSITION_S,
                step=0.01,
                disabled=True,
            )
            target = gui.add_dropdown("Target", target_options(gait), initial_value=AUTO)
            go = gui.add_button("Transition")
            go_best = gui.add_button(
                "Transition when best",
                hint="Request the transition at the moment of the next cycle with the best "
                "prediction (largest least margin, then least stoppage)",
            )
            prediction = gui.add_markdown(" ")
            strip = gui.add_html("")
            status = gui.add_markdown("Gait: -")
        self.handles = TransitionHandles(
            folder, destination, auto_time, duration, target, go, status, prediction, go_best,
            strip,
        )  # fmt: skip
        destination.on_update(guarded(self._on_destination))
        auto_time.on_update(guarded(self._on_auto_time))
        self._duration_handler = guarded(self._on_duration, restore=duration, settle_s=settle_s)
        duration.on_update(self._duration_handler)
        go.on_click(guarded(self._on_transition))
        go_best.on_click(guarded(self._on_best))
        self._last_text = ""
        self._last_prediction = ""
        self._last_strip: tuple[Any, int] | None = None  # (strip, present moment) drawn
        self._strip_drawn_at = -math.inf
        self._pressed: Any = None  # the prediction shown when Transition was pressed
        self._live: tuple[str, float, bool] | None = None  # (gait, time [s], transitioning)
        #: the latest prediction and its selection (set by the app's predictor)
        self.prediction: Callable[[], tuple[Any, Any] | None] = lambda: None
        #: the latest strip and its selection (set by the app's predictor)
        self.strip: Callable[[], tuple[Any, Any] | None] = lambda: None

    def close(self) -> None:
        """Drop a refused time's put-back still waiting (the app is closing)."""
        self._duration_handler.cancel()

    @property
    def gait_names(self) -> tuple[str, ...]:
        """Names offered in ``Destination gait``."""
        return tuple(self.handles.destination.options)

    def set_gait_names(
        self, names: Sequence[str], gaits: Mapping[str, GaitLike] | None = None
    ) -> None:
        """Offer these gaits (e.g. after an import); ``gaits`` adds new ones."""
        if gaits:
            self._gaits.update(gaits)
        known = tuple(n for n in names if n in self._gaits)
        if not known:
            raise InputRefused("no known gait among " + ", ".join(names))
        self.handles.destination.options = known

    def _selected_gait(self) -> GaitLike:
        name = choice(self.handles.destination.value, self.gait_names, "Destination gait")
        return self._gaits[name]

    # -- callbacks ---------------------------------------------------------
    def _on_destination(self, _event: Any) -> None:
        gait = self._selected_gait()
        self.handles.target.options = target_options(gait)
        self.handles.duration.value = round(default_transition_time_s(gait), 4)  # type: ignore[misc]

    def _on_auto_time(self, _event: Any) -> None:
        """Auto time on: the box is greyed and shows the controller's time
        (the paper's advice, period / keyframes, until a prediction gives the
        time chosen); off: it is typed."""
        self.handles.duration.disabled = bool(self.handles.auto_time.value)

    def _on_duration(self, event: Any) -> None:
        """Check a typed transition time at once (refused: put back, with why)."""
        _duration(event.target.value)

    def selection(self) -> tuple[GaitLike, float | None, str | int] | None:
        """What ``Transition`` would request now, to predict (None: nothing
        valid, or the destination is the gait the robot walks now)."""
        if self._walking_destination() is not None:
            return None
        try:
            return self._requested()
        except InputRefused:
            return None

    def _walking_destination(self) -> str | None:
        """The selected destination's name if the robot walks it now, steady
        (a transition to it predicts nothing a user needs), else None."""
        live, name = self._live, self.handles.destination.value
        return name if live is not None and not live[2] and live[0] == name else None

    def _requested(self) -> tuple[GaitLike, float | None, str | int]:
        """(gait, transition time [s], target) of the inputs, or InputRefused;
        the time is None with ``Auto time`` (the controller's default)."""
        gait = self._selected_gait()
        auto = bool(self.handles.auto_time.value)
        return (
            gait,
            None if auto else _duration(self.handles.duration.value),
            parse_target(self.handles.target.value, gait),
        )

    def _on_transition(self, _event: Any) -> None:
        selection = self._requested()
        # the prediction of this very request, to put beside what it does:
        # the strip's for the moment of the press when there is one (the
        # latest single prediction was made for a copy up to a few seconds
        # old, at another moment of the cycle)
        strip, live = self._strip_of(selection), self._live
        if self._walking_destination() is not None:
            self._pressed = None  # (nothing was predicted for a transition to itself)
        elif strip is not None and live is not None:
            self._pressed = strip.prediction_at(strip.moment_at(live[1]))
        else:
            self._pressed = self._prediction_of(selection)
        self._post(RequestTransition(*selection))

    def _on_best(self, _event: Any) -> None:
        """Schedule the selected transition at the strip's best moment."""
        selection = self._requested()
        strip, live = self._strip_of(selection), self._live
        walking = self._walking_destination()
        if walking is not None:
            raise InputRefused(
                f"Transition when best: {walking} is the gait walking now; pick another destination"
            )
        if strip is None or live is None:  # (no strip without a live snapshot)
            raise InputRefused(
                "Transition when best: no prediction of the next cycle for this selection "
                "yet (it needs the robot walking one gait, no transition under way); "
                "wait a moment, or press Transition"
            )
        best = strip.best()
        at = strip.next_time_s(best, live[1], BEST_LEAD_S)
        self._pressed = strip.best_prediction()
        self._post(RequestTransition(*selection, at_time_s=at))

    def _prediction_of(self, selection: tuple[GaitLike, float | None, str | int]) -> Any:
        """The latest prediction if it was made for ``selection``, else None."""
        return _matching(self.prediction(), selection)

    def _strip_of(self, selection: tuple[GaitLike, float | None, str | int] | None) -> Any:
        """The latest strip if it was made for ``selection`` and still
        describes the robot (steady in the gait it walks now), else None."""
        strip = None if selection is None else _matching(self.strip(), selection)
        live = self._live
        if strip is None or live is None or live[2]:
            return None
        return strip if strip.steady and strip.source == live[0] else None

    # -- render ------------------------------------------------------------
    def update(self, snapshot: SimSnapshotLike) -> None:
        """Show the running gait, the destination and the transition counts."""
        ctrl = snapshot.controller
        if ctrl is None:
            return
        status = ctrl.transition
        transitioning = status is not None and not status.coupled
        self._live = (ctrl.gait_name, float(ctrl.time_s), transitioning)
        lines = [gait_line(ctrl.gait_name, ctrl.destination_name, status is not None)]
        scheduled = getattr(snapshot, "scheduled", None)
        if scheduled is not None and scheduled.at_time_s is not None:
            wait = max(0.0, scheduled.at_time_s - float(ctrl.time_s))
            lines.append(
                f"Transition to {scheduled.gait.name} at the best moment: t = "
                f"{scheduled.at_time_s:.2f} s (in {wait:.2f} s)"
            )
        if status is not None:
            lines.append(transition_text(status))
            pressed = self._pressed
            if status.coupled and pressed is not None and pressed.destination == status.destination:
                lines.append(measured_text(status, pressed))
        text = "\n\n".join(lines)
        if text != self._last_text:
            self.handles.status.content = text
            self._last_text = text
        self._show_prediction()
        self._show_strip()

    def _show_prediction(self) -> None:
        """The prediction of the selected transition, once there is one."""
        selection = self.selection()
        text = " "
        walking = self._walking_destination()
        if walking is not None:
            text = f"{walking} is the gait walking now: pick another destination to predict."
        elif self.prediction() is not None and selection is not None:
            result = self._prediction_of(selection)
            text = "Predicting..." if result is None else result.line()
            if result is not None and self.handles.auto_time.value:
                # the time the controller chose (Auto time), in the greyed box
                chosen = min(MAX_TRANSITION_S, max(MIN_TRANSITION_S, round(result.requested_s, 2)))
                if self.handles.duration.value != chosen:
                    self.handles.duration.value = chosen  # type: ignore[misc]
        if text != self._last_prediction:
            self.handles.prediction.content = text
            self._last_prediction = text

    def _show_strip(self) -> None:
        """The strip of the selected transition, its present moment marked
        (redrawn when the present moves to another moment, at most every
        :data:`STRIP_REDRAW_S`)."""
        strip = self._strip_of(self.selection())
        live = self._live
        if strip is None or live is None:
            if self._last_strip is not None:
                self.handles.strip.content = ""
                self._last_strip = None
            return
        present = (live[1] - strip.start_s) % strip.period_s
        moment = int(present / strip.period_s * len(strip.moments_s))
        now = time.monotonic()
        drawn = self._last_strip
        if (
            drawn is not None
            and drawn[0] is strip
            and (drawn[1] == moment or now - self._strip_drawn_at < STRIP_REDRAW_S)
        ):
            return
        self.handles.strip.content = strip_svg(strip, present)
        self._last_strip, self._strip_drawn_at = (strip, moment), now


def _matching(
    latest: tuple[Any, Any] | None, selection: tuple[GaitLike, float | None, str | int]
) -> Any:
    """The result of ``latest`` (selection, result) if made for ``selection``."""
    if latest is None:
        return None
    (gait, duration, target), result = latest
    now_gait, now_duration, now_target = selection
    same = (gait.name, duration, target) == (now_gait.name, now_duration, now_target)
    return result if same else None


def _duration(value: object) -> float:
    """A transition time [s] in [MIN_TRANSITION_S, MAX_TRANSITION_S].

    Raises:
        InputRefused: anything else, saying the range.
    """
    return finite_in(value, MIN_TRANSITION_S, MAX_TRANSITION_S, "Transition time [s]")
