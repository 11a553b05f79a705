"""Robot description (robot.yaml + URDF) -> Pinocchio model, COM, feet, IK.

A robot folder holds a ``robot.yaml`` (format in ``docs/robot-format.md``)
and its URDF. :func:`~gaitstudio.robot.spec.load_robot_spec` reads and
validates the YAML against the URDF (re-exported here); :class:`Robot`
builds a Pinocchio model with a free-flyer base and answers the
controller's per-tick queries in the *body frame* (the base link's frame:
+x forward, +y left, +z up) with the base at the identity.

Feet are *contact points*: the foot frame's origin minus ``foot_radius``
along the body z axis (for a level body, the lowest point of a spherical
foot). Joint angles are (N, 3) arrays [rad], legs in the robot's order and
joints in chain order (J1, J2, J3) within a leg.

Legs whose chain is yaw-pitch-pitch (pitch axes parallel, perpendicular to
and intersecting the yaw axis, foot in the pitch plane) get a vectorised
closed-form IK and closed-form forward kinematics read from the model's own
geometry (Daisy's legs do); other 3-joint chains use a damped least-squares
numerical IK on Pinocchio's frame Jacobians.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gaitstudio.errors import NonFiniteError, RobotError
from gaitstudio.robot.leg_kinematics import (
    LegConstants,
    PlanarLegs,
    leg_constants,
    planar_com_contributions,
    planar_feet,
    planar_ik,
    planar_ik_with_com,
    planar_legs_from_model,
)
from gaitstudio.robot.leg_numerical import numerical_leg_ik
from gaitstudio.robot.spec import LegSpec, RobotSpec, load_robot_spec, robots_dir

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class IkResult:
    """Result of :meth:`Robot.ik`.

    Attributes:
        joint_angles: (N, 3) joint angles [rad], always finite and within
            the joint limits.
        clamped: (N,) True where the target was unreachable and the leg went
            to a reachable point near it instead (a target too far away at
            a reachable height keeps that height, nearer the hip; else
            about the nearest point; closed-form legs, ``planar_ik``).
        num_clamped: number of clamped legs.
    """

    joint_angles: FloatArray
    clamped: BoolArray
    num_clamped: int


def _as_leg_array(values: Any, num_legs: int, what: str) -> FloatArray:
    """A finite (N, 3) float array, else RobotError."""
    arr = np.asarray(values, dtype=float)
    if arr.shape != (num_legs, 3):
        raise RobotError(f"{what}: expected shape ({num_legs}, 3), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise RobotError(f"{what}: values must be finite")
    return arr


def _shaped(values: Any, num_legs: int, what: str) -> FloatArray:
    """A float (N, 3) array (finiteness is checked by the fast paths), else RobotError."""
    arr = np.asarray(values, dtype=float)
    if arr.shape != (num_legs, 3):
        raise RobotError(f"{what}: expected shape ({num_legs}, 3), got {arr.shape}")
    return arr


class Robot:
    """A robot's kinematics and mass properties (Pinocchio, free-flyer base).

    All queries are in the body frame with the base at the identity; joint
    angles are (N, 3) [rad]; feet are contact points [m].

    Raises (constructor):
        RobotError: the URDF does not build, a leg is not a 3-joint chain
            hanging from the base, some joint belongs to no leg, or a nominal
            foot is unreachable.
    """

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        try:
            model = pin.buildModelFromUrdf(str(spec.urdf_path), pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as exc:
            raise RobotError(
                f"{spec.urdf_path}: Pinocchio cannot build the model ({exc})"
            ) from None
        self.model = model
        self._data = model.createData()
        self.leg_names: tuple[str, ...] = spec.leg_names
        self.num_legs = len(spec.legs)
        self.joint_names_in_order: tuple[str, ...] = tuple(
            j for leg in spec.legs for j in leg.joints
        )
        self._joint_ids = [self._leg_chain(leg) for leg in spec.legs]
        in_legs = {j for ids in self._joint_ids for j in ids}
        strays = [model.names[j] for j in range(2, model.njoints) if j not in in_legs]
        if strays:
            raise RobotError(f"{spec.name}: joints {strays} belong to no leg")
        for leg in spec.legs:
            if not model.existFrame(leg.foot):
                raise RobotError(f"leg {leg.name}: no frame {leg.foot!r} in the model")
        self._foot_frames = [int(model.getFrameId(leg.foot)) for leg in spec.legs]
        for leg, frame, ids in zip(spec.legs, self._foot_frames, self._joint_ids, strict=True):
            if int(model.frames[frame].parentJoint) != ids[2]:
                raise RobotError(
                    f"leg {leg.name}: foot {leg.foot!r} is not attached after {leg.joints[2]!r}"
                )
        self._q_index = np.array([[model.joints[j].idx_q for j in ids] for ids in self._joint_ids])
        self._v_index = np.array([[model.joints[j].idx_v for j in ids] for ids in self._joint_ids])
        self.joint_lower: FloatArray = np.asarray(model.lowerPositionLimit)[self._q_index].astype(
            float
        )
        self.joint_upper: FloatArray = np.asarray(model.upperPositionLimit)[self._q_index].astype(
            float
        )
        self.mass_kg = float(sum(model.inertias[j].mass for j in range(1, model.njoints)))
        base = model.inertias[1]
        self.base_com_contribution: FloatArray = float(base.mass) * np.asarray(
            base.lever, dtype=float
        )
        self._z_offset = np.array([0.0, 0.0, spec.foot_radius_m])
        self._planar: PlanarLegs | None = planar_legs_from_model(
            model, self._joint_ids, self._foot_frames, self.joint_lower, self.joint_upper
        )
        self._constants = (
            None if self._planar is None else leg_constants(self._planar, spec.foot_radius_m)
        )
        nominal = np.array([[*leg.nominal_foot, -spec.standing_height_m] for leg in spec.legs])
        self.nominal_feet_in_body: FloatArray = nominal
        standing = self.ik(nominal, seed=(self.joint_lower + self.joint_upper) / 2)
        if standing.num_clamped:
            bad = [n for n, c in zip(self.leg_names, standing.clamped, strict=True) if c]
            raise RobotError(
                f"{spec.name}: nominal foot of leg(s) {', '.join(bad)} is out of reach"
            )
        self.standing_joint_angles: FloatArray = standing.joint_angles
        for arr in (
            self.base_com_contribution,
            self.nominal_feet_in_body,
            self.standing_joint_angles,
            self.joint_lower,
            self.joint_upper,
        ):
            arr.setflags(write=False)

    def _leg_chain(self, leg: LegSpec) -> tuple[int, int, int]:
        """Pinocchio joint ids of a leg, checked to be a chain from the base."""
        model = self.model
        ids = tuple(int(model.getJointId(name)) for name in leg.joints)
        parents = (1, ids[0], ids[1])
        for jid, parent, name in zip(ids, parents, leg.joints, strict=True):
            if jid >= model.njoints or model.joints[jid].nq != 1:
                raise RobotError(f"leg {leg.name}: {name!r} is not a 1-dof joint of the model")
            if int(model.parents[jid]) != parent:
                raise RobotError(
                    f"leg {leg.name}: {name!r} does not follow the previous joint of the leg"
                )
        if sorted(int(j) for j in model.subtrees[ids[0]]) != sorted(ids):
            raise RobotError(
                f"leg {leg.name}: joints other than its own hang below {leg.joints[0]!r}"
            )
        return (ids[0], ids[1], ids[2])

    @property
    def uses_closed_form(self) -> bool:
        """True when every leg uses the closed-form (yaw-pitch-pitch) kinematics."""
        return self._planar is not None

    def q_from_joint_angles(
        self,
        joint_angles: FloatArray,
        base_position: Any = (0.0, 0.0, 0.0),
        base_xyzw: Any = (0.0, 0.0, 0.0, 1.0),
    ) -> FloatArray:
        """Pinocchio configuration: base position [m], unit quaternion x, y, z, w, joints [rad]."""
        angles = _as_leg_array(joint_angles, self.num_legs, "joint_angles")
        quat = np.asarray(base_xyzw, dtype=float)
        if quat.shape != (4,) or not np.isfinite(quat).all() or np.linalg.norm(quat) < 1e-9:
            raise RobotError("base_xyzw: expected a non-zero quaternion x, y, z, w")
        q = np.zeros(self.model.nq)
        q[:3] = np.asarray(base_position, dtype=float)
        q[3:7] = quat / np.linalg.norm(quat)
        q[self._q_index] = angles
        return q

    @property
    def leg_constants(self) -> LegConstants | None:
        """The closed-form legs' constant tables (None when a leg is not a
        planar yaw-pitch-pitch chain): for compiled hot paths such as
        :func:`gaitstudio.control.stance.planar_stance`."""
        return self._constants

    def joint_angles_from_q(self, q: FloatArray) -> FloatArray:
        """(N, 3) joint angles [rad] from a Pinocchio configuration."""
        return np.asarray(q, dtype=float)[self._q_index].copy()

    def foot_positions_in_body(self, joint_angles: FloatArray) -> FloatArray:
        """Contact points (N, 3) in the body frame [m] for joint angles (N, 3) [rad]."""
        if self._constants is not None:
            angles = _shaped(joint_angles, self.num_legs, "joint_angles")
            try:
                return planar_feet(self._constants, angles)
            except NonFiniteError:
                raise RobotError("joint_angles: values must be finite") from None
        angles = _as_leg_array(joint_angles, self.num_legs, "joint_angles")
        return self._pin_feet(self.q_from_joint_angles(angles)) - self._z_offset

    def _pin_feet(self, q: FloatArray) -> FloatArray:
        """Foot frame origins (N, 3) [m] by Pinocchio."""
        pin.forwardKinematics(self.model, self._data, q)
        feet = np.empty((self.num_legs, 3))
        for i, frame in enumerate(self._foot_frames):
            pin.updateFramePlacement(self.model, self._data, frame)
            feet[i] = self._data.oMf[frame].translation
        return feet

    def leg_com_contributions(self, joint_angles: FloatArray) -> FloatArray:
        """m_leg * com_leg (N, 3) of each leg's subtree in the body frame [kg m]."""
        if self._constants is not None:
            angles = _shaped(joint_angles, self.num_legs, "joint_angles")
            try:
                return planar_com_contributions(self._constants, angles)
            except NonFiniteError:
                raise RobotError("joint_angles: values must be finite") from None
        angles = _as_leg_array(joint_angles, self.num_legs, "joint_angles")
        q = self.q_from_joint_angles(angles)
        pin.forwardKinematics(self.model, self._data, q)
        out = np.zeros((self.num_legs, 3))
        for i, ids in enumerate(self._joint_ids):
            for j in ids:
                inertia = self.model.inertias[j]
                out[i] += inertia.mass * np.asarray(self._data.oMi[j].act(inertia.lever))
        return out

    def com_in_body(self, joint_angles: FloatArray) -> FloatArray:
        """Centre of mass (3,) in the body frame [m]."""
        total = self.base_com_contribution + self.leg_com_contributions(joint_angles).sum(axis=0)
        return np.asarray(total / self.mass_kg)

    def ik(self, feet_in_body: FloatArray, seed: FloatArray | None = None) -> IkResult:
        """Joint angles that put the contact points at ``feet_in_body`` (N, 3) [m].

        Closed form for planar legs (``seed`` unused: the joint limits pick
        the branch); otherwise damped least squares from ``seed`` (default:
        the standing angles). Unreachable targets are clamped, never NaN.
        """
        if self._constants is not None:
            targets = _shaped(feet_in_body, self.num_legs, "feet_in_body")
            try:
                angles, clamped, count = planar_ik(self._constants, targets)
            except NonFiniteError:
                raise RobotError("feet_in_body: values must be finite") from None
        else:
            feet = _as_leg_array(feet_in_body, self.num_legs, "feet_in_body") + self._z_offset
            angles, clamped = self._numerical(feet, seed)
            count = int(clamped.sum())
        return IkResult(angles, clamped, count)

    def ik_with_com(
        self, feet_in_body: FloatArray, seed: FloatArray | None = None
    ) -> tuple[IkResult, FloatArray]:
        """:meth:`ik` and :meth:`leg_com_contributions` of its angles (fused in
        one pass for planar legs: the controller needs both every tick)."""
        if self._constants is None:
            ik = self.ik(feet_in_body, seed)
            return ik, self.leg_com_contributions(ik.joint_angles)
        targets = _shaped(feet_in_body, self.num_legs, "feet_in_body")
        try:
            angles, clamped, count, parts = planar_ik_with_com(self._constants, targets)
        except NonFiniteError:
            raise RobotError("feet_in_body: values must be finite") from None
        return IkResult(angles, clamped, count), parts

    def ik_numerical(self, feet_in_body: FloatArray, seed: FloatArray | None = None) -> IkResult:
        """Damped least-squares IK for every leg (any chain); see :meth:`ik`."""
        feet = _as_leg_array(feet_in_body, self.num_legs, "feet_in_body") + self._z_offset
        angles, clamped = self._numerical(feet, seed)
        return IkResult(angles, clamped, int(clamped.sum()))

    def _numerical(self, feet: FloatArray, seed: FloatArray | None) -> tuple[FloatArray, BoolArray]:
        """Numerical IK of foot frame origins (N, 3) [m]."""
        if seed is None:
            seed = getattr(self, "standing_joint_angles", (self.joint_lower + self.joint_upper) / 2)
        start = np.clip(
            _as_leg_array(seed, self.num_legs, "seed"), self.joint_lower, self.joint_upper
        )
        q = self.q_from_joint_angles(start)
        angles = np.empty((self.num_legs, 3))
        clamped = np.zeros(self.num_legs, dtype=bool)
        for i in range(self.num_legs):
            angles[i], reached = numerical_leg_ik(
                self.model,
                self._data,
                q,
                self._q_index[i],
                self._v_index[i],
                self._foot_frames[i],
                feet[i],
                self.joint_lower[i],
                self.joint_upper[i],
            )
            clamped[i] = not reached
        return angles, clamped


__all__ = ["IkResult", "LegSpec", "Robot", "RobotSpec", "load_robot_spec", "robots_dir"]
