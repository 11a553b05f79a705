"""Backends: what the controller's joint targets drive (kinematic or physics).

The same :class:`~gaitstudio.controller.GaitController` runs against any
backend. A backend owns the world state (base pose, joint angles, contacts);
the controller owns the gait. Frames are in the names: ``*_in_world`` is the
world frame (z up, flat ground at z = 0).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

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
