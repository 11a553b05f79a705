"""StanceEvaluator: the candidate stances a control tick weighs.

For a CPG state and a body offset, a stance is the feet in the body frame
(the task-space map of :func:`gaitstudio.cpg.generator.foot_positions` minus the
offset), the joint angles that reach them (IK), each leg's COM part, which
legs IK had to clamp (their feet moved to where the clamped angles put
them, and no longer support when they do not reach the ground), the COM
and its stability margin over the grounded feet (DESIGN.md "Data flow",
step 2). Robots whose legs all have the closed form get it in one compiled
call (:func:`gaitstudio.control.stance.planar_stance`); any other robot step by
step (:meth:`StanceEvaluator.generic`, also the reference the compiled one
is tested against). Lengths in metres, the body frame throughout.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gaitstudio.control.body import lift_xy
from gaitstudio.control.stance import Stance, StanceModel, planar_stance, support_of
from gaitstudio.cpg.generator import CpgState, foot_positions
from gaitstudio.geometry.stability import grounded_margin
from gaitstudio.robot.model import Robot

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: A clamped foot more than this above its ground target is in the air [m].
GROUND_TOL_M = 2e-3


class StanceEvaluator:
    """Stances of one robot at the CPG's amplitude ``mu``.

    Args:
        robot: the robot (its nominal feet, stride, clearance, masses, IK).
        mu: the CPG's squared amplitude (the task map scales by 1/sqrt(mu)).
        compiled: use the compiled stance when every leg has the closed
            form (False: always :meth:`generic`).
    """

    def __init__(self, robot: Robot, mu: float, *, compiled: bool = True) -> None:
        self.robot = robot
        self.mass_kg = float(robot.mass_kg)
        self.base_part = np.asarray(robot.base_com_contribution, float)
        # this evaluator's own copy: an arm target moves one row in place
        # (the compiled model holds the same array)
        self.nominal = np.array(robot.nominal_feet_in_body, float)
        self._stride = float(robot.spec.stride_length_m)
        self._clearance = float(robot.spec.swing_clearance_m)
        self._compiled = bool(compiled)
        self.mu = float(mu)
        self.model = self._model()

    def set_mu(self, mu: float) -> None:
        """A new CPG amplitude (the task map and the compiled model follow)."""
        self.mu = float(mu)
        self.model = self._model()

    def _model(self) -> StanceModel | None:
        """The constants of :func:`planar_stance`; None unless compiled and
        every leg has the closed form."""
        legs = self.robot.leg_constants
        if legs is None or not self._compiled:
            return None
        scale = 1.0 / math.sqrt(self.mu)  # as in cpg.state.foot_positions
        return StanceModel(
            legs,
            self.nominal,
            0.5 * self._stride * scale,
            self._clearance * scale,
            self.base_part,
            self.mass_kg,
            GROUND_TOL_M,
        )

    def __call__(
        self, state: CpgState, offset: FloatArray, grounded: BoolArray, seed: FloatArray
    ) -> Stance:
        """The stance of ``state`` with the body at ``offset`` (2,) and these
        feet (N,) counted as support; ``seed``: (N, 3) joint angles [rad] the
        generic IK starts from."""
        if self.model is not None:
            return planar_stance(self.model, state.x, state.y, offset, grounded)
        return self.generic(state, offset, grounded, seed)

    def generic(
        self, state: CpgState, offset: FloatArray, grounded: BoolArray, seed: FloatArray
    ) -> Stance:
        """:meth:`__call__` for any robot, step by step (the reference)."""
        feet = self.task_feet(state) - lift_xy(offset)
        ik, parts = self.robot.ik_with_com(feet, seed=seed)
        if ik.num_clamped:
            # out of reach: the feet go where the clamped angles put them, and
            # a foot that no longer reaches the ground gives no support
            reached = np.asarray(self.robot.foot_positions_in_body(ik.joint_angles))
            feet = np.where(ik.clamped[:, None], reached, feet)
            grounded = self.support(feet, ik.clamped, grounded)
        com = self.com(parts)
        support = np.array(grounded, bool)
        return Stance(
            feet, ik.joint_angles, parts, ik.clamped, margin_of(feet, support, com), com, support
        )

    def set_nominal_foot(self, leg: int, xyz: FloatArray | None) -> None:
        """Move leg ``leg``'s nominal foot to ``xyz`` (body frame, body
        centred [m]; None: the robot's own), in place, for every stance this
        evaluator computes (the task map, the compiled model, the search)."""
        row = self.robot.nominal_feet_in_body[leg] if xyz is None else xyz
        self.nominal[leg] = np.asarray(row, float)

    def task_feet(self, state: CpgState) -> FloatArray:
        """(N, 3) feet [m] of ``state`` with the body centred."""
        return foot_positions(state, self.nominal, self._stride, self._clearance, self.mu)

    def com(self, parts: FloatArray) -> FloatArray:
        """(3,) COM [m] of the robot with these (N, 3) leg parts [kg m]."""
        return (self.base_part + parts.sum(axis=0)) / self.mass_kg

    def off_ground(self, feet: FloatArray, clamped: BoolArray) -> BoolArray:
        """(N,) clamped legs whose foot is above the ground (> GROUND_TOL_M)."""
        return ~self.support(feet, clamped, np.ones(len(clamped), bool))

    def support(self, feet: FloatArray, clamped: BoolArray, grounded: BoolArray) -> BoolArray:
        """(N,) ``grounded`` without the clamped feet above the ground: the
        feet that carry the robot (the rule of :func:`gaitstudio.control.stance.support_of`)."""
        out = np.empty(len(grounded), bool)
        support_of(
            np.asarray(feet, float), np.asarray(clamped, bool), self.nominal, GROUND_TOL_M,
            np.asarray(grounded, bool), out,
        )  # fmt: skip
        return out


def margin_of(feet: FloatArray, grounded: BoolArray, com: FloatArray) -> float:
    """Signed margin [m] of ``com`` over the grounded (N, 3) ``feet``."""
    return grounded_margin(feet, grounded, com)


__all__ = ["GROUND_TOL_M", "StanceEvaluator", "margin_of"]
