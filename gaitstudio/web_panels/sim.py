"""Simulation panel: play/pause, reset, single step, speed, mode, status line."""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import Any

import viser

from gaitstudio.sim.sim_loop import Reset, SetMode, SetPaused, SetSpeed, StepOnce
from gaitstudio.web_panels import (
    TYPING_SETTLE_S,
    Post,
    SimSnapshotLike,
    choice,
    finite_in,
    guarded,
)
from gaitstudio.web_panels.markdown import literal

#: Backend modes the sim loop knows, in dropdown order.
MODES: tuple[str, ...] = ("physics", "kinematic")
#: Speed slider range [x real time].
SPEED_MIN: float = 0.1
SPEED_MAX: float = 4.0


@dataclass(frozen=True)
class SimHandles:
    """GUI handles of the simulation panel."""

    folder: viser.GuiFolderHandle
    play: viser.GuiButtonHandle
    step: viser.GuiButtonHandle
    reset: viser.GuiButtonHandle
    speed: viser.GuiSliderHandle[float]
    mode: viser.GuiDropdownHandle[str]
    status: viser.GuiMarkdownHandle


def play_label(paused: bool) -> str:
    """Label of the play/pause button: what a click will do."""
    return "Play" if paused else "Pause"


def status_text(snapshot: SimSnapshotLike) -> str:
    """One status line: sim time [s], real-time factor, mode and control
    rate, fall flag and error."""
    rtf = snapshot.real_time_factor
    rtf_text = f"{rtf:.2f}x" if math.isfinite(rtf) else "-"
    speed = snapshot.speed
    if not snapshot.paused and math.isfinite(rtf):
        # the machine may not keep up with the speed asked: say what was asked
        if not math.isfinite(speed):
            rtf_text += " (asked: as fast as possible)"
        elif abs(rtf - speed) > 0.1 * speed:
            rtf_text += f" (asked {speed:g}x)"
    fell = snapshot.backend is not None and bool(snapshot.backend.fell)
    parts = [
        f"Sim time: {snapshot.sim_time_s:.3f} s",
        f"RTF: {rtf_text}",
        f"mode: {snapshot.mode}, control {1.0 / snapshot.control_dt_s:.4g} Hz",
        "paused" if snapshot.paused else "running",
    ]
    if fell:
        parts.append("**FELL**")
    text = " | ".join(parts)
    if snapshot.error:
        lines = snapshot.error.strip().splitlines() or ["?"]
        text += f"\n\nError: {literal(lines[-1][:200])}"
    return text


class SimPanel:
    """Simulation controls. Callbacks post one command each."""

    def __init__(
        self,
        gui: viser.GuiApi,
        post: Post,
        *,
        mode: str = "physics",
        speed: float = 1.0,
        paused: bool = False,
        settle_s: float = TYPING_SETTLE_S,
    ) -> None:
        """``settle_s`` [s]: a refused speed is put back when no other value
        follows within this time (see :func:`guarded`)."""
        self._post = post
        self._paused = paused
        with gui.add_folder("Simulation") as folder:
            play = gui.add_button(play_label(paused))
            with gui.add_folder("Step and reset", expand_by_default=True):
                step = gui.add_button("Step", hint="One control tick (1 ms by default).")
                reset = gui.add_button("Reset", hint="Start again from standing, same mode.")
            speed_handle = gui.add_slider(
                "Speed [x]", min=SPEED_MIN, max=SPEED_MAX, step=0.1, initial_value=speed
            )
            mode_handle = gui.add_dropdown(
                "Mode", MODES, initial_value=choice(mode, MODES, "mode"),
                hint="physics: MuJoCo; kinematic: the controller's model. "
                "Switching restarts the simulation from standing.",
            )  # fmt: skip
            status = gui.add_markdown("Sim time: - s")
        self.handles = SimHandles(folder, play, step, reset, speed_handle, mode_handle, status)
        play.on_click(guarded(self._on_play))
        step.on_click(guarded(self._on_step))
        reset.on_click(guarded(self._on_reset))
        self._speed_handler = guarded(self._on_speed, restore=speed_handle, settle_s=settle_s)
        speed_handle.on_update(self._speed_handler)
        mode_handle.on_update(guarded(self._on_mode))
        self._last_status = ""

    def close(self) -> None:
        """Drop a refused speed's put-back still waiting (the app is closing)."""
        self._speed_handler.cancel()

    # -- callbacks: one command each ---------------------------------------
    def _on_play(self, _event: Any) -> None:
        self._post(SetPaused(not self._paused))

    def _on_step(self, _event: Any) -> None:
        self._post(StepOnce())

    def _on_reset(self, _event: Any) -> None:
        self._post(Reset())

    def _on_speed(self, event: Any) -> None:
        speed = finite_in(event.target.value, SPEED_MIN, SPEED_MAX, "Speed")
        self._post(SetSpeed(speed))

    def _on_mode(self, event: Any) -> None:
        mode = choice(event.target.value, MODES, "Mode")
        self._post(SetMode(mode))  # type: ignore[arg-type]  # checked against MODES
        client = getattr(event, "client", None)
        if client is not None:
            with contextlib.suppress(Exception):  # a client that just disconnected
                client.add_notification(
                    "Simulation restarted",
                    f"{mode} mode, from standing.",
                    auto_close_seconds=4.0,
                    color="blue",
                )

    # -- render -------------------------------------------------------------
    def update(self, snapshot: SimSnapshotLike) -> None:
        """Show the snapshot's pause state and status line."""
        self._paused = bool(snapshot.paused)
        label = play_label(self._paused)
        if self.handles.play.label != label:
            self.handles.play.label = label
        text = status_text(snapshot)
        if text != self._last_status:
            self.handles.status.content = text
            self._last_status = text
