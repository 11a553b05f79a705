"""A gait transition as the CPG schedules it: where it heads and its
book-keeping (private to :class:`gaitstudio.cpg.generator.Cpg`).

A transition heads for ``dest.phases_at(tau*)``: tau* is the closest point
of the destination's cycle to the current phases
(:func:`gaitstudio.cpg.maths.closest_point`) or a chosen keyframe's time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitstudio.cpg.maths import closest_point
from gaitstudio.cpg.scalar import _Plan
from gaitstudio.cpg.state import CpgParams
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import FloatArray, Gait

CLOSEST_POINT = "closest-point"
"""The transition target "the closest point of the destination's cycle"."""


@dataclass(frozen=True)
class CpgTransition:
    """A running gait transition, as the CPG schedules it (its clock and
    target; the recorded outcome is :class:`gaitstudio.control.metrics.TransitionStatus`).

    Attributes:
        start_s: CPG time at the request [s].
        duration_s: requested duration [s].
        target: "closest-point" or "keyframe".
        tau: destination cycle fraction tau* in [0, 1).
        destination: destination gait name.
        progress: elapsed / duration in [0, 1].
        keyframe: destination keyframe index for target "keyframe".
        source: the gait name at the request.
    """

    start_s: float
    duration_s: float
    target: str
    tau: float
    destination: str
    progress: float
    keyframe: int | None = None
    source: str = ""


@dataclass
class _Transition:
    """Mutable book-keeping of a transition (private to Cpg)."""

    gait: Gait
    status: CpgTransition
    plan: _Plan
    elapsed_s: float = 0.0


def transition_tau(
    gait: Gait, theta: FloatArray, target: str | int, params: CpgParams
) -> tuple[float, str, int | None]:
    """(tau* in [0, 1), target kind, keyframe index or None) of a transition
    to ``gait`` from phases ``theta`` (N,) [rad].

    ``target``: :data:`CLOSEST_POINT` (within ``params.overshoot_tol``) or a
    keyframe index of ``gait``.

    Raises:
        ControllerError: another target, or a keyframe the gait lacks.
    """
    keyframe: int | None = None
    if isinstance(target, str):
        if target != CLOSEST_POINT:
            raise ControllerError(
                f"transition target must be '{CLOSEST_POINT}' or a keyframe index"
            )
        signed = params.feedforward == "signed"
        tau, _ = closest_point(gait, theta, params.overshoot_tol, signed=signed)
        kind = CLOSEST_POINT
    elif isinstance(target, (int, np.integer)) and not isinstance(target, bool):
        keyframe = int(target)
        if not 0 <= keyframe < gait.num_keyframes:
            raise ControllerError(
                f"gait {gait.name} has keyframes 0..{gait.num_keyframes - 1}, got {keyframe}"
            )
        tau = float(gait.times[keyframe])
        kind = "keyframe"
    else:
        raise ControllerError(f"transition target must be '{CLOSEST_POINT}' or an int")
    return tau, kind, keyframe


__all__ = ["CLOSEST_POINT", "CpgTransition", "transition_tau"]
