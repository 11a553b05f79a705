"""Gait panel: the gait now running, its period, and the coupling gain lambda."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import viser

from gaitstudio.defaults import DEFAULT_LAMBDA
from gaitstudio.sim.sim_loop import SetParams
from gaitstudio.web_panels import (
    TYPING_SETTLE_S,
    GaitLike,
    Post,
    SimSnapshotLike,
    finite_in,
    guarded,
)

#: Range of the Kuramoto gain slider lambda [rad/s].
LAMBDA_MIN: float = 0.0
LAMBDA_MAX: float = 10.0


@dataclass(frozen=True)
class GaitHandles:
    """GUI handles of the gait panel."""

    folder: viser.GuiFolderHandle
    info: viser.GuiMarkdownHandle
    lam: viser.GuiSliderHandle[float]


def gait_info_text(name: str, gait: GaitLike | None, destination: str | None = None) -> str:
    """Markdown naming the running gait with its period [s] and keyframe
    count; during a transition also its destination (``a -> b``), or, once
    the CPG runs the destination but the legs have not coupled to it yet,
    "(coupling)", as the Transitions panel says."""
    head = f"Running: **{name}**"
    if destination is not None:
        head += " (coupling)" if destination == name else f" -> **{destination}**"
    if gait is None:
        return head
    count = int(gait.num_keyframes)
    keyframes = "1 keyframe" if count == 1 else f"{count} keyframes"
    return f"{head}  \nPeriod: {gait.period_s:.3f} s, {keyframes}"


class GaitPanel:
    """Shows the running gait; the lambda slider posts ``SetParams(lam=...)``."""

    def __init__(
        self,
        gui: viser.GuiApi,
        post: Post,
        gaits: Mapping[str, GaitLike],
        *,
        lam: float = DEFAULT_LAMBDA,
        settle_s: float = TYPING_SETTLE_S,
    ) -> None:
        """``settle_s`` [s]: a refused lambda is put back when no other value
        follows within this time (see :func:`guarded`)."""
        self._post = post
        self._gaits: dict[str, GaitLike] = dict(gaits)
        with gui.add_folder("Gait") as folder:
            info = gui.add_markdown("Running: -")
            lam_handle = gui.add_slider(
                "Lambda [rad/s]", min=LAMBDA_MIN, max=LAMBDA_MAX, step=0.1, initial_value=lam
            )
        self.handles = GaitHandles(folder, info, lam_handle)
        self._lam_handler = guarded(self._on_lambda, restore=lam_handle, settle_s=settle_s)
        lam_handle.on_update(self._lam_handler)
        self._last_text = ""

    def close(self) -> None:
        """Drop a refused lambda's put-back still waiting (the app is closing)."""
        self._lam_handler.cancel()

    def set_gaits(self, gaits: Mapping[str, GaitLike]) -> None:
        """Add or replace gaits whose period the panel can show."""
        self._gaits.update(gaits)

    def _on_lambda(self, event: Any) -> None:
        lam = finite_in(event.target.value, LAMBDA_MIN, LAMBDA_MAX, "Lambda")
        self._post(SetParams({"lam": lam}))

    def update(self, snapshot: SimSnapshotLike) -> None:
        """Show the gait the controller runs now."""
        ctrl = snapshot.controller
        if ctrl is None:
            return
        name = ctrl.gait_name
        text = gait_info_text(name, self._gaits.get(name), ctrl.destination_name)
        if text != self._last_text:
            self.handles.info.content = text
            self._last_text = text
