"""Legs panel: mark a leg failed and walk on the others.

Each leg has a ``working`` / ``failed`` dropdown. Marking a leg failed while
the robot walks asks for a gait for the legs that still work
(:func:`gaitstudio.studio.synthesis.synthesize`, in the previews' worker process:
never on the sim thread, never on the render thread); the gait joins the
library, opens in the editor (with its previews) and the robot transitions
into it, the failed leg lifting and staying raised. Restoring every leg
transitions back to the gait that ran before the first failure; restoring
one of several failed legs synthesises again for the rest.

Threads: the dropdowns' callbacks only hand the failed set over
(:meth:`LegsPanel.request`); one worker thread owned by the panel runs the
synthesis and then calls ``on_gait`` and ``post``; the render thread shows
the status (:meth:`LegsPanel.update`).
"""

from __future__ import annotations

import functools
import logging
import math
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import viser

from gaitstudio.errors import GaitstudioError
from gaitstudio.sim.sim_loop import Call, RequestTransition
from gaitstudio.web_panels import GaitLike, Post, SimSnapshotLike, choice, guarded
from gaitstudio.web_panels.markdown import literal

_LOG = logging.getLogger("gaitstudio.web")

WORKING = "working"
FAILED = "failed"
STATES = (WORKING, FAILED)


class Synthesizer(Protocol):
    """What computes a gait for the working legs (the previews' worker)."""

    def synthesize(self, failed: tuple[str, ...]) -> Any:
        """A :class:`gaitstudio.studio.synthesis.Synthesis` (raises SynthesisError)."""
        ...


@dataclass(frozen=True)
class LegsHandles:
    """GUI handles of the legs panel."""

    folder: viser.GuiFolderHandle
    legs: tuple[viser.GuiDropdownHandle[str], ...]
    status: viser.GuiMarkdownHandle


def raised_text(phases: Any, names: tuple[str, ...], failed: tuple[str, ...]) -> str:
    """``Raised: leg 1 (1.57 rad)`` for the failed legs, from the CPG's phases."""
    if not failed or phases is None:
        return ""
    cells = []
    for leg in failed:
        theta = float(phases[names.index(leg)]) % (2 * math.pi)
        up = 0.0 < theta < math.pi
        cells.append(f"leg {leg} {'raised' if up else 'down'} ({theta:.2f} rad)")
    return "Failed: " + ", ".join(cells)


class LegsPanel:
    """One working / failed dropdown per leg, and the synthesis behind it."""

    def __init__(
        self,
        gui: viser.GuiApi,
        legs: tuple[str, ...],
        post: Post,
        synthesizer: Synthesizer,
        gaits: Callable[[], Mapping[str, GaitLike]],
        on_gait: Callable[[Any], None],
        running_gait: Callable[[], str | None],
        scene: viser.SceneApi | None = None,
        body_frame: str = "/world/robot",
    ) -> None:
        """``gaits``: the library now (to find the gait to go back to);
        ``on_gait``: called with a synthesised gait (from the worker thread)
        before the robot transitions into it; ``running_gait``: the name of
        the gait the robot walks now (from the latest snapshot); ``scene``:
        where a failed leg's foot gets a transform gizmo (under the body
        frame node ``body_frame``) to use it as an arm."""
        self._names = tuple(legs)
        self._post = post
        self._synth = synthesizer
        self._gaits = gaits
        self._on_gait = on_gait
        self._running_gait = running_gait
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._pending: tuple[str, ...] | None = None  # the failed set to act on
        self._failed: tuple[str, ...] = ()  # the set the robot walks for
        self._previous: str | None = None  # the gait before the first failure
        self._status = "All legs working."
        self._stop = False
        self.synthesised: dict[tuple[str, ...], str] = {}  # failed set -> gait name
        with gui.add_folder("Legs") as folder:
            handles = tuple(
                gui.add_dropdown(f"Leg {name}", STATES, initial_value=WORKING) for name in legs
            )
            status = gui.add_markdown(self._status)
        self.handles = LegsHandles(folder, handles, status)
        for handle in handles:
            handle.on_update(guarded(self._on_leg))
        self._shown = ""
        self._scene = scene
        self._body_frame = body_frame
        self._gizmos: dict[int, Any] = {}  # leg index -> transform controls
        self._dragged_at: dict[int, float] = {}  # leg index -> monotonic time of a drag
        self._thread = threading.Thread(target=self._run, name="gaitstudio-legs", daemon=True)
        self._thread.start()

    # -- callbacks (viser's threads): forward only ---------------------------
    def _on_leg(self, _event: Any) -> None:
        failed = tuple(
            name
            for name, h in zip(self._names, self.handles.legs, strict=True)
            if choice(h.value, STATES, f"Leg {name}") == FAILED
        )
        self.request(failed)

    def request(self, failed: tuple[str, ...]) -> None:
        """Walk with these legs failed (the latest request wins)."""
        with self._wake:
            self._pending = tuple(failed)
            self._wake.notify()

    # -- the worker thread ---------------------------------------------------
    def _run(self) -> None:
        while True:
            with self._wake:
                while self._pending is None and not self._stop:
                    self._wake.wait()
                if self._stop:
                    return
                failed, self._pending = self._pending, None
            assert failed is not None
            try:
                self._apply(failed)
            except Exception as exc:  # the panel lives on; the status says why
                _LOG.exception("leg failure handling failed")
                self._set_status(f"Could not change the gait: {exc}")

    def _apply(self, failed: tuple[str, ...]) -> None:
        if failed == self._failed:
            return
        if not failed:
            back = self._previous
            self._failed, self._previous = (), None
            gait = self._gaits().get(back) if back else None
            if gait is None:
                self._set_status("All legs working.")
                return
            self._post(RequestTransition(gait, None, "auto"))
            self._set_status(f"All legs working: back to **{back}**.")
            return
        if not self._failed:
            self._previous = self._running_gait()
        legs = ", ".join(failed)
        self._set_status(f"Leg {legs} failed: synthesising a gait for the others...")
        try:
            result = self._synth.synthesize(failed)
        except GaitstudioError as exc:
            self._set_status(f"Leg {legs} failed: no statically stable gait. {exc}")
            return
        gait = result.gait
        self.synthesised[failed] = gait.name
        self._on_gait(gait)
        self._post(RequestTransition(gait, None, "auto"))
        self._failed = failed
        self._set_status(
            f"Walking **{gait.name}**: legs {' -> '.join(result.order)} one at a time, "
            f"{result.speed_mps:.3f} m/s, least margin {100 * result.min_margin_m:.1f} cm "
            f"(synthesised in {result.seconds:.1f} s)."
            + (f" Warning: {literal(result.entry_failure)}." if result.entry_failure else "")
        )

    def _set_status(self, text: str) -> None:
        with self._lock:
            self._status = text

    @property
    def status(self) -> str:
        with self._lock:
            return self._status

    @property
    def failed(self) -> tuple[str, ...]:
        """The failed legs the robot walks for now."""
        return self._failed

    def close(self, timeout_s: float = 2.0) -> None:
        """Stop the worker thread (a synthesis under way is not waited for)."""
        with self._wake:
            self._stop = True
            self._wake.notify()
        self._thread.join(timeout_s)

    # -- arms: a failed leg's foot dragged with a gizmo -------------------------
    def drag(self, leg: int, foot_in_body: Any) -> None:
        """Send leg ``leg``'s raised foot to ``foot_in_body`` (body frame [m]);
        the controller refuses what its IK cannot reach (shown in the status)."""
        target = tuple(float(v) for v in foot_in_body)
        self._dragged_at[leg] = time.monotonic()
        self._post(Call(functools.partial(_set_arm, leg, target)))

    def _sync_gizmos(self, ctrl: Any) -> None:
        """One gizmo per failed leg while its gait runs; none otherwise."""
        if self._scene is None:
            return
        wanted = set()
        if self._failed and self.synthesised.get(self._failed) == str(ctrl.gait_name):
            wanted = {self._names.index(leg) for leg in self._failed}
        for i in set(self._gizmos) - wanted:
            self._gizmos.pop(i).remove()
        feet = getattr(ctrl, "foot_targets_in_body", None)
        for i in wanted:
            handle = self._gizmos.get(i)
            if handle is None:
                handle = self._scene.add_transform_controls(
                    f"{self._body_frame}/arm_{self._names[i]}", scale=0.25,
                    disable_rotations=True, depth_test=False,
                )  # fmt: skip
                handle.on_update(guarded(functools.partial(self._on_gizmo, i)))
                self._gizmos[i] = handle
            recent = time.monotonic() - self._dragged_at.get(i, -math.inf) < 1.0
            if feet is not None and not recent:  # follow the foot between drags
                handle.position = tuple(float(v) for v in feet[i])

    def _on_gizmo(self, leg: int, event: Any) -> None:
        self.drag(leg, event.target.position)

    # -- render ----------------------------------------------------------------
    def update(self, snapshot: SimSnapshotLike) -> None:
        """The status and, for the failed legs, whether they are raised (and
        their gizmos)."""
        ctrl = snapshot.controller
        if ctrl is None:
            return
        self._sync_gizmos(ctrl)
        lines = [self.status]
        raised = raised_text(getattr(ctrl, "phases", None), self._names, self._failed)
        if raised:
            lines.append(raised)
        error = getattr(snapshot, "error", None)
        if error and "arm:" in error:
            lines.append("Arm: " + error.strip().splitlines()[-1].split("arm:", 1)[1].strip())
        elif self._gizmos:
            lines.append("Drag a failed leg's gizmo to use it as an arm.")
        text = "\n\n".join(lines)
        if text != self._shown:
            self.handles.status.content = text
            self._shown = text


def _set_arm(leg: int, target: tuple[float, ...], controller: Any) -> None:
    """On the sim thread: ``controller.set_arm_target(leg, target)``."""
    controller.set_arm_target(leg, target)


__all__ = ["FAILED", "STATES", "WORKING", "LegsPanel", "raised_text"]
