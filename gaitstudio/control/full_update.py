"""The full update of a control tick: the body offset's PD step, every
oscillator's update and the stance they imply (DESIGN.md "Data flow",
steps 1-2), before the stable-arrangement search weighs it.

For robots whose legs all have the closed form (the compiled stance) it is
one compiled call (:func:`gaitstudio.control.tick_kernel.full_update`); otherwise,
and as the reference ``tests/control/test_tick_kernel.py`` holds it to,
:func:`full_update_steps` does the same one step at a time.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gaitstudio.control.body import BodyParams, pd_step
from gaitstudio.control.stance import Stance
from gaitstudio.control.stance_evaluator import StanceEvaluator
from gaitstudio.control.tick_kernel import full_update as _full_update_kernel
from gaitstudio.control.tick_kernel import unpack
from gaitstudio.cpg.generator import Cpg, CpgState
from gaitstudio.errors import NonFiniteError
from gaitstudio.gait.phase import on_ground

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class FullUpdate(NamedTuple):
    """Every leg updated (not committed to the CPG yet).

    Attributes:
        proposal: the CPG state after the update.
        offset_m: (2,) the body offset after its PD step, grasp frame [m]
            (the one given when body translation is off).
        velocity_mps: (2,) its rate [m/s].
        grounded: (N,) the proposal's feet on the ground (phase) and
            measured in contact.
        stance: the proposal's stance with the body at ``offset_m`` and
            ``grounded`` as candidate support.
    """

    proposal: CpgState
    offset_m: FloatArray
    velocity_mps: FloatArray
    grounded: BoolArray
    stance: Stance


def full_update(
    cpg: Cpg,
    stances: StanceEvaluator,
    body: BodyParams,
    offset_m: FloatArray,
    velocity_mps: FloatArray,
    target_m: FloatArray,
    measured: BoolArray,
    seed: FloatArray,
    dt: float,
) -> FullUpdate:
    """The full update by ``dt`` [s] of ``cpg`` with the body at
    ``offset_m`` (2,) [m] moving at ``velocity_mps`` (2,) toward ``target_m``
    (2,) [m]; ``measured`` (N,) the feet in contact; ``seed`` (N, 3) joint
    angles [rad] a numerical IK starts from. On the compiled path every
    array returned is read-only (snapshots share them); the step-by-step
    path returns what its steps return."""
    model = stances.model
    if model is None:
        return full_update_steps(
            cpg, stances, body, offset_m, velocity_mps, target_m, measured, seed, dt
        )
    out = unpack(
        *_full_update_kernel(  # type: ignore[call-arg]
            *cpg.update_args(dt),
            measured,
            float(offset_m[0]), float(offset_m[1]), float(velocity_mps[0]), float(velocity_mps[1]),
            float(target_m[0]), float(target_m[1]),
            body.kp, body.kd, body.max_offset_m, body.max_speed_mps, float(body.enabled),
            *model.kernel_constants(),
        )
    )  # fmt: skip
    if not out.ok:
        raise NonFiniteError("foot target is not finite")
    stance = Stance(
        out.feet, out.joint_angles, out.parts, out.clamped, out.margin_m, out.com, out.support
    )
    if body.enabled:
        moved = out.body
        offset_m, velocity_mps = moved[:2], moved[2:]
    return FullUpdate(CpgState.from_block(out.block), offset_m, velocity_mps, out.grounded, stance)


def full_update_steps(
    cpg: Cpg,
    stances: StanceEvaluator,
    body: BodyParams,
    offset_m: FloatArray,
    velocity_mps: FloatArray,
    target_m: FloatArray,
    measured: BoolArray,
    seed: FloatArray,
    dt: float,
) -> FullUpdate:
    """:func:`full_update` one step at a time (any robot; the reference)."""
    if body.enabled:
        offset_m, velocity_mps = pd_step(offset_m, velocity_mps, target_m, dt, body)
    proposal = cpg.propose(dt)
    grounded = on_ground(proposal.theta) & measured
    stance = stances(proposal, offset_m, grounded, seed)
    return FullUpdate(proposal, offset_m, velocity_mps, grounded, stance)


__all__ = ["FullUpdate", "full_update", "full_update_steps"]
