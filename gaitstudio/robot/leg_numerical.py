"""Numerical inverse kinematics of one leg (damped least squares on
Pinocchio): the fallback for legs without the closed form of
:mod:`gaitstudio.robot.leg_kinematics`, used by :class:`gaitstudio.robot.model.Robot`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def numerical_leg_ik(
    model: pin.Model,
    data: pin.Data,
    q: FloatArray,
    q_index: NDArray[np.int64],
    v_index: NDArray[np.int64],
    foot_frame: int,
    target: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    damping: float = 1e-3,
    max_iterations: int = 200,
    tolerance_m: float = 1e-10,
) -> tuple[FloatArray, bool]:
    """Damped least-squares IK of one leg's foot frame origin (base at the identity).

    Args:
        q: full Pinocchio configuration holding the seed; not modified.
        q_index, v_index: the leg's 3 entries in q and in the velocity.
        target: (3,) foot frame origin in the body frame [m].
        lower, upper: (3,) joint limits [rad]; iterates are projected onto them.
        damping: DLS damping lambda [m].
        max_iterations: iteration cap; stops early on stagnation.
        tolerance_m: converged below this position error [m].

    Returns:
        (joint angles (3,) [rad], True when the error ended below 1e-6 m).
    """
    q = q.copy()
    best_err = np.inf
    stalled = 0
    eye = np.eye(3) * damping**2
    for _ in range(max_iterations):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, foot_frame)
        err = target - data.oMf[foot_frame].translation
        norm = float(np.linalg.norm(err))
        if norm < tolerance_m:
            break
        if norm > best_err - 1e-13:
            stalled += 1
            if stalled >= 5:
                break
        else:
            stalled = 0
            best_err = norm
        jac = pin.computeFrameJacobian(model, data, q, foot_frame, pin.LOCAL_WORLD_ALIGNED)
        j = jac[:3, v_index]
        step = j.T @ np.linalg.solve(j @ j.T + eye, err)
        q[q_index] = np.clip(q[q_index] + step, lower, upper)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacement(model, data, foot_frame)
    final = float(np.linalg.norm(target - data.oMf[foot_frame].translation))
    return q[q_index].copy(), final < 1e-6


__all__ = ["numerical_leg_ik"]
