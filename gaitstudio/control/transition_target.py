"""Where a gait transition aims: the paper's choice of the destination target.

A transition drives the legs to one point of the destination gait's cycle
(Section V): the *closest point*, the cycle fraction tau whose phases the
legs reach with the least forward motion, when the robot is stable there;
else the closest keyframe among those where it is stable. "Closest" is
measured forward (phases only increase): :func:`forward_cost` is the sum of
squared counter-clockwise distances from the legs' phases to the target's.

Pure functions; the caller supplies the stability test (the controller's
nominal-COM margin at a set of phases), so nothing here owns state.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from gaitstudio.cpg.maths import closest_point, forward_distance, signed_distance
from gaitstudio.cpg.state import CpgParams
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import FloatArray, Gait

TWO_PI = 2.0 * np.pi
#: a target counts as stable when the margin there is at least this [m]
STABLE_MARGIN_M = 0.02
#: a phase this little behind its target counts as reached, not a lap away
#: [rad]: the CPG's default :attr:`~gaitstudio.cpg.state.CpgParams.overshoot_tol`
REACHED_RAD: float = CpgParams.overshoot_tol
CHOICES = ("auto", "closest-point", "keyframe")


def forward_cost(
    theta: FloatArray, phases: FloatArray, tol: float = REACHED_RAD, signed: bool = False
) -> float:
    """Sum of squared forward (ccw) phase distances from ``theta`` to ``phases`` [rad^2].

    A leg up to ``tol`` [rad] past its target costs 0 (it is there), not a
    lap of (2 pi)^2: the cost the CPG minimises
    (:func:`gaitstudio.cpg.maths.closest_point`). ``signed``: the wrapped
    signed distances instead (the signed feedforward's cost).
    """
    distance = signed_distance if signed else forward_distance
    d = distance(np.asarray(theta, float), np.asarray(phases, float), tol)
    return float(np.sum(d * d))


def closest_fraction(
    theta: FloatArray, gait: Gait, tol: float = REACHED_RAD, signed: bool = False
) -> float:
    """The cycle fraction tau in [0, 1) of ``gait`` closest (forward) to
    ``theta``: the very point a "closest-point" transition of the CPG heads
    for (:func:`gaitstudio.cpg.maths.closest_point`, with the CPG's
    ``overshoot_tol`` as ``tol``), so the stability checked is the target's."""
    return closest_point(gait, np.asarray(theta, float), tol, signed=signed)[0]


def choose_target(
    theta: FloatArray,
    gait: Gait,
    choice: str | int,
    standing_margin: Callable[[FloatArray], float],
    tol: float = REACHED_RAD,
    signed: bool = False,
) -> tuple[str, str | int]:
    """The target of a transition to ``gait`` from phases ``theta`` [rad].

    Args:
        theta: the legs' phases now (N,) [rad].
        gait: the destination gait.
        choice: a keyframe index, "closest-point", "keyframe" (the closest
            stable keyframe) or "auto" (the paper: the closest point when the
            robot is stable there, else the closest stable keyframe).
        standing_margin: margin [m] of the robot standing at given phases.
        tol: the CPG's ``overshoot_tol`` [rad]: how far past a target a leg
            counts as there (the CPG's closest point depends on it).
        signed: the CPG's feedforward is "signed": "closest" by the wrapped
            signed distances, as the CPG then measures it.

    Returns:
        ("closest-point", "closest-point") or ("keyframe", index); when no
        keyframe is stable, the closest keyframe.

    Raises:
        ControllerError: an index out of range, or an unknown choice.
    """
    if isinstance(choice, (int, np.integer)) and not isinstance(choice, bool):
        if not 0 <= int(choice) < gait.num_keyframes:
            raise ControllerError(f"keyframe {choice} out of range for gait {gait.name!r}")
        return "keyframe", int(choice)
    if choice not in CHOICES:
        raise ControllerError(f"transition target must be one of {CHOICES} or an index")
    if choice == "closest-point":
        return "closest-point", "closest-point"
    if choice == "auto":
        best = closest_fraction(theta, gait, tol, signed)
        if standing_margin(gait.phases_at(best)) >= STABLE_MARGIN_M:
            return "closest-point", "closest-point"
    costs = [forward_cost(theta, row, tol, signed) for row in gait.keyframes]
    order = np.argsort(costs, kind="stable")
    for k in order:
        if standing_margin(gait.keyframes[k]) >= STABLE_MARGIN_M:
            return "keyframe", int(k)
    return "keyframe", int(order[0])


__all__ = ["choose_target", "closest_fraction", "forward_cost"]
