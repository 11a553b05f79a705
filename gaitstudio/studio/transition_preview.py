"""What a transition requested now would do, before it is requested.

The kinematic controller is deterministic, so a copy of it, told to
transition and run against a kinematic backend, *is* the outcome of the
same request on the original (a kinematic run gives the same numbers,
tested exactly); in physics it is the kinematic prediction of it.

- :func:`predict_transition` runs that copy (it mutates the controller it is
  given: pass a copy) and returns a :class:`TransitionPrediction`;
- :func:`kinematic_backend` and :func:`advance_kinematically` drive a
  controller kinematically without snapshots (also the switch strip's walk);
- :func:`pack` / :func:`unpack` carry a controller to another process
  without its robot model (~10 kB, ~0.5 ms each way; the other process has
  its own robot), for the web app's worker process.

Times in seconds, margins in metres.
"""

from __future__ import annotations

import io
import math
import pickle
from dataclasses import dataclass
from typing import Any

from gaitstudio.control.controller import GaitController
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import Gait
from gaitstudio.robot.model import Robot
from gaitstudio.sim.backend import KinematicBackend

HORIZON_PERIODS = 3.0
"""A prediction runs at most the requested time plus this many destination
periods (issue 21's coupling bound), plus one second."""


@dataclass(frozen=True)
class TransitionPrediction:
    """The outcome of a transition requested now, predicted.

    Attributes:
        destination: the destination gait's name.
        requested_s: the requested transition time [s].
        min_margin_m: least stability margin from the request to coupling
            (or the horizon) [m].
        unstable_ticks: ticks with a margin below 0 in that window.
        stoppage_pct: leg stoppage of the transition [%].
        liftoffs: liftoffs of the transition.
        coupled_after_s: coupling time after the request [s] (None: not
            within the horizon).
        horizon_s: how far the prediction ran [s].
    """

    destination: str
    requested_s: float
    min_margin_m: float
    unstable_ticks: int
    stoppage_pct: float
    liftoffs: int
    coupled_after_s: float | None
    horizon_s: float

    def line(self) -> str:
        """``Predicted: min margin X cm, stoppage Y %, liftoffs N, coupled after
        T s (a D s transition)``; D is the time requested, which with the
        controller's default (the web app's ``Auto time``) is the time it chose."""
        coupled = (
            f"coupled after {self.coupled_after_s:.2f} s"
            if self.coupled_after_s is not None
            else f"not coupled within {self.horizon_s:.1f} s"
        )
        return (
            f"Predicted: min margin {100 * self.min_margin_m:.1f} cm, stoppage "
            f"{self.stoppage_pct:.1f} %, liftoffs {self.liftoffs}, {coupled} "
            f"(a {self.requested_s:.2f} s transition)"
        )


def predict_transition(
    controller: GaitController,
    gait: Gait,
    duration_s: float | None = None,
    target: str | int | None = None,
    *,
    dt_s: float = 0.001,
) -> TransitionPrediction:
    """Request the transition on ``controller`` (mutated: give a copy) and
    run it kinematically, tick by tick of ``dt_s`` [s], until it couples or
    the horizon (:data:`HORIZON_PERIODS`) ends."""
    if not (dt_s > 0 and math.isfinite(dt_s)):
        raise ControllerError(f"predict_transition: dt_s must be > 0 [s], got {dt_s}")
    backend = kinematic_backend(controller)
    controller.request_transition(gait, duration_s, target)
    status = controller.transition
    assert status is not None
    horizon = status.requested_s + HORIZON_PERIODS * gait.period_s + 1.0
    ticks = math.ceil(horizon / dt_s)
    least, unstable = math.inf, 0
    for _ in range(ticks):
        advance_kinematically(controller, backend, dt_s)
        margin = controller.margin_m
        least = min(least, margin)
        unstable += margin < 0
        if controller.transition_coupled:
            break
    status = controller.transition
    assert status is not None
    return TransitionPrediction(
        destination=gait.name,
        requested_s=float(status.requested_s),
        min_margin_m=float(least),
        unstable_ticks=int(unstable),
        stoppage_pct=float(status.stoppage_pct),
        liftoffs=int(status.liftoffs),
        coupled_after_s=status.coupled_after_s,
        horizon_s=float(horizon),
    )


def kinematic_backend(controller: GaitController) -> KinematicBackend:
    """A kinematic backend standing at ``controller``'s joint targets, its
    state observed by ``controller``: where a prediction starts."""
    backend = KinematicBackend(controller.robot)
    controller.observe(backend.reset(controller.snapshot().joint_targets))
    return backend


def advance_kinematically(
    controller: GaitController, backend: KinematicBackend, dt_s: float
) -> None:
    """One tick of ``dt_s`` [s] of ``controller`` on ``backend``: ``step``,
    ``backend.step`` and ``observe`` without their snapshots (the same numbers)."""
    controller.advance(dt_s)
    controller.observe_contacts(backend.advance(controller.joint_targets, dt_s))


class _Packer(pickle.Pickler):
    def __init__(self, file: io.BytesIO, robot: Robot) -> None:
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self._robot = robot

    def persistent_id(self, obj: Any) -> str | None:
        return "robot" if obj is self._robot else None


class _Unpacker(pickle.Unpickler):
    def __init__(self, file: io.BytesIO, robot: Robot) -> None:
        super().__init__(file)
        self._robot = robot

    def persistent_load(self, pid: Any) -> Robot:
        if pid != "robot":
            raise pickle.UnpicklingError(f"unknown persistent id {pid!r}")
        return self._robot


def pack(controller: GaitController) -> bytes:
    """``controller`` as bytes, without its robot model."""
    buffer = io.BytesIO()
    _Packer(buffer, controller.robot).dump(controller)
    return buffer.getvalue()


def unpack(data: bytes, robot: Robot) -> GaitController:
    """A controller packed by :func:`pack`, on ``robot`` (the same robot
    description, this process's model). Only for bytes this program packed:
    pickle runs code, so the app never takes them from a client."""
    controller = _Unpacker(io.BytesIO(data), robot).load()
    if not isinstance(controller, GaitController):
        raise ControllerError("unpack: the bytes are not a packed controller")
    return controller


__all__ = [
    "HORIZON_PERIODS",
    "TransitionPrediction",
    "advance_kinematically",
    "kinematic_backend",
    "pack",
    "predict_transition",
    "unpack",
]
