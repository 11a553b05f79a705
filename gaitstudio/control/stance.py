"""One candidate stance of a control tick, compiled for planar legs.

The controller evaluates the stance a CPG state implies once or more per
tick (DESIGN.md "Data flow", step 2): task-space feet (ERRATA map) minus
the body offset, closed-form IK with the leg COMs, feet that IK had to clamp
moved to where the clamped angles put them (and off the support when they
no longer reach the ground), then the COM and its stability margin. Done
step by step in Python that is ~15 small numpy calls and three kernels;
:func:`planar_stance` is the same in one compiled call.

It applies to robots whose legs all have the closed form
(:attr:`gaitstudio.robot.model.Robot.leg_constants` is not None); the controller's
generic path (any robot) is the reference in ``tests/control/test_stance.py``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gaitstudio.errors import NonFiniteError
from gaitstudio.geometry.stability import EPS_M, _grounded_margin_kernel
from gaitstudio.jit import B1R, B1W, F1R, F2R, f8, kernel
from gaitstudio.robot import leg_kernels
from gaitstudio.robot.leg_kinematics import LegConstants

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class Stance(NamedTuple):
    """A candidate stance (body frame).

    Attributes:
        feet: (N, 3) contact points [m] (clamped legs where IK put them).
        joint_angles: (N, 3) [rad].
        parts: (N, 3) m_leg * com_leg [kg m].
        clamped: (N,) legs whose target IK clamped.
        margin_m: signed stability margin of the COM over ``support`` [m].
        com: (3,) centre of mass [m].
        support: (N,) the feet that carry the robot: the legs given as
            grounded, minus clamped feet that no longer reach the ground.
            The stable-arrangement search must use these, not the CPG's
            phases: a foot in the air supports nothing.
    """

    feet: FloatArray
    joint_angles: FloatArray
    parts: FloatArray
    clamped: BoolArray
    margin_m: float
    com: FloatArray
    support: BoolArray


class StanceModel(NamedTuple):
    """The robot constants :func:`planar_stance` needs.

    Attributes:
        legs: the closed-form legs' tables.
        nominal_feet: (N, 3) nominal contact points in the body frame [m].
        half_stride_m: L / 2 / sqrt(mu) [m] (the task map's x scale).
        clearance_m: h / sqrt(mu) [m] (the task map's z scale).
        base_part: (3,) base mass times base COM [kg m].
        mass_kg: total mass [kg].
        ground_tol_m: a clamped foot this far above its nominal height is
            in the air [m].
    """

    legs: LegConstants
    nominal_feet: FloatArray
    half_stride_m: float
    clearance_m: float
    base_part: FloatArray
    mass_kg: float
    ground_tol_m: float

    def kernel_constants(self) -> tuple[object, ...]:
        """The constant arguments of ``_stance_kernel`` after the state,
        offset and grounded flags, in its order."""
        legs = self.legs
        return (
            self.nominal_feet, self.half_stride_m, self.clearance_m, legs.ik, legs.com,
            legs.feet, self.base_part, self.mass_kg, self.ground_tol_m, EPS_M,
        )  # fmt: skip


def planar_stance(
    model: StanceModel,
    x: FloatArray,
    y: FloatArray,
    offset_xy: FloatArray,
    grounded: BoolArray,
) -> Stance:
    """The stance of oscillator states (x, y) (N,) with the body at ``offset_xy`` [m].

    Args:
        x, y: (N,) float64 oscillator states (as
            :class:`~gaitstudio.cpg.state.CpgState` holds them).
        grounded: (N,) bool, legs that count as support before clamping.

    Raises:
        NonFiniteError: a foot target is not finite.
    """
    out = _stance_kernel(
        x, y, float(offset_xy[0]), float(offset_xy[1]), grounded, *model.kernel_constants()
    )
    return stance_of(out)


def stance_of(
    out: tuple[FloatArray, FloatArray, FloatArray, BoolArray, FloatArray, float, BoolArray, bool],
) -> Stance:
    """The :class:`Stance` of ``_stance_kernel``'s results (also those of
    :mod:`gaitstudio.control.tick_kernel`), its arrays made read-only: snapshots
    share them, nobody may write.

    Raises:
        NonFiniteError: a foot target was not finite.
    """
    feet, q, parts, clamped, com, margin, support, ok = out
    if not ok:
        raise NonFiniteError("foot target is not finite")
    for arr in (feet, q, parts, clamped, com, support):
        arr.flags.writeable = False
    return Stance(feet, q, parts, clamped, float(margin), com, support)


@kernel(F2R, B1R, F2R, f8, B1R, B1W)
def support_of(feet, clamped, nominal, tol, grounded, out):  # type: ignore[no-untyped-def]
    """``out`` (N,) = ``grounded`` without the clamped feet above the ground
    (more than ``tol`` [m] over their nominal height ``nominal`` (N, 3)): a
    foot whose IK target was clamped carries nothing once it no longer
    reaches the ground. The support rule of every stance, in one place (the
    compiled stance, ``StanceEvaluator.support``, the compiled tick)."""
    for i in range(feet.shape[0]):
        out[i] = grounded[i] and not (clamped[i] and feet[i, 2] > nominal[i, 2] + tol)


@kernel(F1R, F1R, f8, f8, B1R, F2R, f8, f8, F2R, F2R, F2R, F1R, f8, f8, f8)
def _stance_kernel(  # type: ignore[no-untyped-def]
    x,
    y,
    ox,
    oy,
    grounded,
    nominal,
    half_stride,
    clearance,
    ik_t,
    com_t,
    feet_t,
    base,
    mass,
    tol,
    eps,
):
    """The loop of :func:`planar_stance`."""
    n = x.shape[0]
    targets = np.empty((n, 3))
    for i in range(n):
        targets[i, 0] = nominal[i, 0] - half_stride * x[i] - ox
        targets[i, 1] = nominal[i, 1] - oy
        targets[i, 2] = nominal[i, 2] + clearance * max(y[i], 0.0)
    q, clamped, ok = leg_kernels.ik(ik_t, targets)
    support = grounded.copy()
    if not ok:
        return targets, q, np.zeros((n, 3)), clamped, np.zeros(3), -math.inf, support, False
    parts, _ = leg_kernels.com_parts(com_t, q)
    if clamped.any():
        # out of reach: the feet go where the clamped angles put them, and a
        # foot that no longer reaches the ground gives no support
        reached, _ = leg_kernels.feet(feet_t, q)
        for i in range(n):
            if clamped[i]:
                for j in range(3):
                    targets[i, j] = reached[i, j]
        support_of(targets, clamped, nominal, tol, grounded, support)
    com = np.empty(3)
    for j in range(3):  # (base + sum of the parts) / mass, summed in numpy's order
        total = parts[0, j]
        for i in range(1, n):
            total += parts[i, j]
        com[j] = (base[j] + total) / mass
    margin = _grounded_margin_kernel(targets, support, com[0], com[1], eps)
    return targets, q, parts, clamped, com, margin, support, True
