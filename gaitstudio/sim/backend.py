"""Backends: what the controller's joint targets drive (kinematic or physics).

The same :class:`~gaitstudio.control.controller.GaitController` runs against any
backend. A backend owns the world state (base pose, joint angles, contacts);
the controller owns the gait. Frames are in the names: ``*_in_world`` is the
world frame (z up, flat ground at z = 0).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from gaitstudio.sim.kinematic_kernel import kinematic_advance

if TYPE_CHECKING:
    from gaitstudio.robot.model import Robot

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class BackendState:
    """Measured (or, kinematically, commanded) state of the robot.

    Attributes:
        time_s: backend time [s].
        base_position_in_world: (3,) body origin [m].
        base_wxyz_in_world: (4,) body orientation, unit quaternion w, x, y, z.
        joint_angles: (N, 3) joint angles [rad], legs in the robot's order.
        feet_in_world: (N, 3) foot contact points [m].
        foot_contacts: (N,) True where the foot touches the ground.
        foot_forces_n: (N,) normal contact force [N] (kinematic: weight share
            or 0).
        com_in_world: (3,) centre of mass [m].
        fell: True once the body touched the ground, tilted past the limit or
            a non-foot part touched the floor (kinematic backend: never).
    """

    time_s: float
    base_position_in_world: FloatArray
    base_wxyz_in_world: FloatArray
    joint_angles: FloatArray
    feet_in_world: FloatArray
    foot_contacts: BoolArray
    foot_forces_n: FloatArray
    com_in_world: FloatArray
    fell: bool


class Backend(abc.ABC):
    """Something joint targets can be sent to, one control tick at a time."""

    #: "kinematic" or "physics"
    mode: str

    @abc.abstractmethod
    def reset(self, joint_angles: FloatArray) -> BackendState:
        """Place the robot standing with these joint angles (N, 3) [rad]."""

    @abc.abstractmethod
    def step(self, joint_targets: FloatArray, dt: float) -> BackendState:
        """Track joint targets (N, 3) [rad] for dt [s]; return the new state."""

    @abc.abstractmethod
    def state(self) -> BackendState:
        """The current state, without stepping."""


class KinematicBackend(Backend):
    """No physics: joints reach their targets at once; the base moves so that
    the feet on the ground stay where they are in the world.

    Contacts are the feet whose contact point is at ground height (within
    ``contact_tol_m``). The base's planar motion is the mean displacement
    that keeps the feet grounded at both ticks fixed (exact for rigid
    stance, the least-squares translation otherwise); height and
    orientation stay at the standing pose.
    """

    mode = "kinematic"

    def __init__(self, robot: Robot, contact_tol_m: float = 2e-4) -> None:
        self._robot = robot
        self._tol = contact_tol_m
        self._height = float(robot.spec.standing_height_m)
        self._base_part = np.asarray(robot.base_com_contribution, float)
        self._mass = float(robot.mass_kg)
        self._weight = robot.mass_kg * 9.81
        constants = robot.leg_constants  # planar legs: the compiled tick
        self._feet_table = None if constants is None else constants.feet
        self._q: FloatArray  # joint angles (N, 3) [rad]
        self._feet_body: FloatArray  # feet (N, 3) in the body frame [m]
        self._contacts: BoolArray  # (N,), read-only
        self.reset(robot.standing_joint_angles)

    @property
    def contact_tol_m(self) -> float:
        """A foot touches within this height above the ground [m]."""
        return self._tol

    def reset(self, joint_angles: FloatArray) -> BackendState:
        self._time = 0.0
        self._base = np.array([0.0, 0.0, self._height])
        self._pose(np.asarray(joint_angles, float).copy())
        self._state: BackendState | None = self._make_state()
        return self._state

    def step(self, joint_targets: FloatArray, dt: float) -> BackendState:
        self.advance(joint_targets, dt)
        return self.state()

    def advance(self, joint_targets: FloatArray, dt: float) -> BoolArray:
        """:meth:`step` without building its state (built when asked for);
        returns the foot contacts (N,) (read-only)."""
        q = np.array(joint_targets, dtype=float)
        if self._feet_table is not None and q.shape == self._q.shape:
            feet, contacts, ok = kinematic_advance(
                self._feet_table, q, self._feet_body, self._contacts, self._base,
                self._height, self._tol,
            )  # fmt: skip
            if ok:  # (else the numpy path below raises the robot's error)
                contacts.flags.writeable = False
                self._q, self._feet_body, self._contacts = q, feet, contacts
                self._time += dt
                self._state = None
                return contacts
        return self._advance_numpy(q, dt)

    def _advance_numpy(self, q: FloatArray, dt: float) -> BoolArray:
        """:meth:`advance` in numpy, from the joint angles ``q`` (owned): the
        reference of :func:`gaitstudio.sim.kinematic_kernel.kinematic_advance`,
        and the path of robots without planar legs."""
        before_feet, before = self._feet_body, self._contacts
        self._pose(q)
        both = before & self._contacts
        count = int(np.count_nonzero(both))
        if count:  # (the mean, as np.mean sums it)
            moved = self._feet_body[both, :2] - before_feet[both, :2]
            self._base[:2] -= moved.sum(axis=0) / count
        self._time += dt
        self._state = None
        return self._contacts

    def state(self) -> BackendState:
        if self._state is None:
            self._state = self._make_state()
        return self._state

    def _pose(self, q: FloatArray) -> None:
        """Take the joint angles ``q`` (owned): feet and contacts in the body
        frame [m] (the COM is computed when a state is built)."""
        self._q = q
        self._feet_body = np.asarray(self._robot.foot_positions_in_body(q), float)
        self._contacts = self._grounded(self._feet_body)
        self._contacts.flags.writeable = False

    def _grounded(self, feet_body: FloatArray) -> BoolArray:
        return np.asarray(feet_body[:, 2] <= -self._height + self._tol)

    def _make_state(self) -> BackendState:
        """The state now; the COM is the same per-leg sum the controller uses."""
        contacts = self._contacts
        parts = np.asarray(self._robot.leg_com_contributions(self._q), float)
        com_body = (self._base_part + parts.sum(axis=0)) / self._mass
        n = max(int(contacts.sum()), 1)
        return BackendState(
            time_s=self._time,
            base_position_in_world=self._base.copy(),
            base_wxyz_in_world=np.array([1.0, 0.0, 0.0, 0.0]),
            joint_angles=self._q.copy(),
            feet_in_world=self._feet_body + self._base,
            foot_contacts=contacts,
            foot_forces_n=np.where(contacts, self._weight / n, 0.0),
            com_in_world=com_body + self._base,
            fell=False,
        )
