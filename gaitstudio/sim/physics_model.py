"""The MuJoCo model of a robot, built from its own URDF (no second description).

:func:`build_model` imports the URDF with :class:`mujoco.MjSpec`, keeps the
foot links as bodies (``fusestatic = False``), adds a free joint on the base,
a floor plane and one position actuator per joint (in the robot's leg-major
joint order, so ``data.ctrl`` is ``joint_targets.ravel()``). Only the feet
collide, and only with the floor; each foot gets a touch sensor.
:class:`PhysicsParams` holds the world's settings; the running world is
:class:`gaitstudio.sim.physics.MujocoBackend`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from gaitstudio.errors import PhysicsError, RobotError

if TYPE_CHECKING:  # pragma: no cover
    from gaitstudio.robot.model import Robot

FLOOR_GEOM = "floor"
BASE_JOINT = "base_freejoint"
_FOOT_BIT = 2  # contype bit of the feet; the floor's conaffinity
_DEFAULT_FOOT_RADIUS_M = 0.02
TOUCH_SUFFIX = "_touch"  # site and touch sensor of each foot
_TOUCH_SITE_SCALE = 1.5  # touch site radius / foot radius


@dataclass(frozen=True)
class PhysicsParams:
    """Settings of the MuJoCo world.

    Attributes:
        timestep_s: physics step [s] (default 0.001).
        kp: position gains [N m/rad] of the three joints of every leg, in
            chain order (base yaw, shoulder, elbow); default (280, 700, 560):
            the 21 kg Daisy sags ~10 mm below its standing height. Stiffer
            legs rock the body off a supporting foot when it stands on
            three (measured, the 5 gaits + 20 transitions x 2 trigger
            phases: 1111 ticks with the COM outside the measured contacts
            at (400, 1000, 800), 109 at these gains; twice the old gains
            gave 2.5 times the old count on a subset of 6 runs; half of
            them gives 90 but sags 14 mm).
        dampratio: damping ratio of the position actuators (default 2.0:
            overdamped joints keep the body from rocking onto two feet
            when it stands on three; measured on quadruped: 566 -> 100
            ticks with the COM outside the measured contacts in 6 s).
        armature: reflected rotor inertia added to every joint [kg m^2]
            (default 0.01; geared actuators have it and it keeps 1 ms stable).
        friction: sliding friction coefficient foot-floor (default 1.0).
        foot_radius_m: foot sphere radius [m]; None (default) takes it from
            the foot link's sphere collision geom, else the robot spec's
            ``foot_radius_m`` if it has one, else 0.02.
        fall_height_m: the robot has fallen when the body origin is below
            this height [m] (default 0.08).
        fall_tilt_deg: ... or the body z axis tilts past this [deg] (30).
        settle_s: stand-up time simulated by ``reset`` with the targets held
            [s] (default 0.5).
        contact_force_threshold_n: a foot counts as in contact above this
            normal force [N] (default 0.5) ...
        contact_height_m: ... or while its contact point (the foot sphere's
            bottom) is less than this above the floor, z = 0 [m] (default
            0.001; at or below the controller's 2 mm ground tolerance, as
            issue 21's one support rule asks). MuJoCo's soft contact lets a
            lightly loaded stance foot (e.g. 10 % of the weight, the COM
            3.5 cm inside a three-foot support) bounce off the floor by a
            fraction of a millimetre for single ticks; by force alone such
            a tick lost that foot's support, and the search and the
            measured margin with it. Measured on ``gaitstudio certify
            --physics`` (180 runs), runs with any tick of the measured COM
            outside the measured contacts: 87 by force alone, 16 with
            0.2 mm, 12 with 0.5 mm, 9 with 1 mm (2026-12-25).
        default_effort_nm: actuator force limit [N m] for joints whose URDF
            gives no effort (default 60).
        check_all_geoms: fall detection tests every non-foot geom's lowest
            point against the floor (True, default) or only the base's.
        body_check_period_s: that geometric test runs at most this often
            [s] of sim time (default 0.005; 0 = every state); height and
            tilt are tested on every state.
        push_speed_mps: the seeded start push (``run --physics --seed``,
            :meth:`gaitstudio.sim.physics.MujocoBackend.reset`): the settled
            body is given a horizontal velocity [m/s] drawn uniformly from
            the disc of this radius (default 0.2: a firm shove; Daisy walks
            on, a few mm off its course) ...
        push_yaw_rate_rad_s: ... and a yaw rate [rad/s] drawn uniformly
            from +-this (default 0.5). No seed: no push.
    """

    timestep_s: float = 0.001
    kp: tuple[float, float, float] = (280.0, 700.0, 560.0)
    dampratio: float = 2.0
    armature: float = 0.01
    friction: float = 1.0
    foot_radius_m: float | None = None
    fall_height_m: float = 0.08
    fall_tilt_deg: float = 30.0
    settle_s: float = 0.5
    contact_force_threshold_n: float = 0.5
    contact_height_m: float = 0.001
    default_effort_nm: float = 60.0
    check_all_geoms: bool = True
    body_check_period_s: float = 0.005
    push_speed_mps: float = 0.2
    push_yaw_rate_rad_s: float = 0.5

    def __post_init__(self) -> None:
        positive = {
            "timestep_s": self.timestep_s,
            "dampratio": self.dampratio,
            "friction": self.friction,
            "fall_tilt_deg": self.fall_tilt_deg,
            "default_effort_nm": self.default_effort_nm,
        }
        for name, value in positive.items():
            if not (np.isfinite(value) and value > 0):
                raise PhysicsError(f"PhysicsParams.{name} must be > 0, got {value!r}")
        if len(self.kp) != 3 or not all(np.isfinite(k) and k > 0 for k in self.kp):
            raise PhysicsError(f"PhysicsParams.kp must be 3 gains > 0, got {self.kp!r}")
        nonneg = {
            "armature": self.armature,
            "fall_height_m": self.fall_height_m,
            "settle_s": self.settle_s,
            "contact_force_threshold_n": self.contact_force_threshold_n,
            "contact_height_m": self.contact_height_m,
            "body_check_period_s": self.body_check_period_s,
            "push_speed_mps": self.push_speed_mps,
            "push_yaw_rate_rad_s": self.push_yaw_rate_rad_s,
        }
        for name, value in nonneg.items():
            if not (np.isfinite(value) and value >= 0):
                raise PhysicsError(f"PhysicsParams.{name} must be >= 0, got {value!r}")
        if self.foot_radius_m is not None and not self.foot_radius_m > 0:
            raise PhysicsError("PhysicsParams.foot_radius_m must be > 0 or None")


def foot_links(robot: Robot) -> list[str]:
    """URDF link names of the feet, in leg order."""
    return [leg.foot for leg in robot.spec.legs]


def _name_geoms(spec: mujoco.MjSpec) -> None:
    """Give every unnamed geom the name ``<body>_geom<i>`` so ids are known."""
    for body in spec.bodies:
        for i, geom in enumerate(body.geoms):
            if not geom.name:
                geom.name = f"{body.name}_geom{i}"


def _foot_radius(
    spec: mujoco.MjSpec, feet: list[str], robot: Robot, params: PhysicsParams
) -> float:
    """Foot radius [m]: params, else the first foot sphere, else the spec."""
    if params.foot_radius_m is not None:
        return params.foot_radius_m
    for geom in spec.body(feet[0]).geoms:
        if geom.type == mujoco.mjtGeom.mjGEOM_SPHERE:
            return float(geom.size[0])
    from_spec = float(robot.spec.foot_radius_m)
    return from_spec if from_spec > 0 else _DEFAULT_FOOT_RADIUS_M


def build_model(robot: Robot, params: PhysicsParams | None = None) -> mujoco.MjModel:
    """Compile the MuJoCo model of ``robot`` from its URDF.

    Free base joint ``base_freejoint``, floor geom ``floor``, actuator
    ``act_<joint>`` per joint in ``robot.joint_names_in_order``; feet get a
    sphere geom (from the URDF, or added with the foot radius) and are the
    only geoms that collide (with the floor only). Raises RobotError when the
    URDF lacks a link or joint the robot spec names.
    """
    params = params or PhysicsParams()
    rspec = robot.spec
    urdf = Path(rspec.urdf_path)
    if not urdf.is_file():
        raise RobotError(f"URDF not found: {urdf}")
    spec = mujoco.MjSpec.from_file(str(urdf))
    spec.compiler.fusestatic = False  # keep the feet as bodies
    # The parser kept only collision geoms; discardvisual would also drop the
    # non-colliding ones the fall check measures.
    spec.compiler.discardvisual = False
    spec.option.timestep = params.timestep_s
    _name_geoms(spec)

    base_name = rspec.base_link
    base = spec.body(base_name)
    if base is None:
        raise RobotError(f"URDF {urdf.name} has no base link '{base_name}'")
    base.add_freejoint(name=BASE_JOINT)

    feet = foot_links(robot)
    for foot in feet:
        if spec.body(foot) is None:
            raise RobotError(f"URDF {urdf.name} has no foot link '{foot}'")
    radius = _foot_radius(spec, feet, robot, params)
    friction = [params.friction, 0.005, 0.0001]
    for body in spec.bodies:
        for geom in body.geoms:
            geom.contype = 0
            geom.conaffinity = 0
    for foot in feet:
        body = spec.body(foot)
        spheres = [g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE]
        for g in spheres:
            g.size = [radius, 0.0, 0.0]
        if not spheres:
            body.add_geom(
                name=f"{foot}_sphere", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0]
            )
        for g in body.geoms:
            g.contype = _FOOT_BIT
            g.conaffinity = 0
            g.friction = friction
            g.condim = 3
        # Touch sensor: MuJoCo sums the normal force of contacts in the site.
        body.add_site(
            name=f"{foot}{TOUCH_SUFFIX}",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[_TOUCH_SITE_SCALE * radius, 0.0, 0.0],
        )
        spec.add_sensor(
            name=f"{foot}{TOUCH_SUFFIX}",
            type=mujoco.mjtSensor.mjSENS_TOUCH,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"{foot}{TOUCH_SUFFIX}",
        )
    spec.worldbody.add_geom(
        name=FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[20.0, 20.0, 0.1],
        contype=0,
        conaffinity=_FOOT_BIT,
        friction=friction,
    )

    for i, joint_name in enumerate(robot.joint_names_in_order):
        joint = spec.joint(joint_name)
        if joint is None:
            raise RobotError(f"URDF {urdf.name} has no joint '{joint_name}'")
        joint.armature = params.armature
        effort = float(np.max(np.abs(joint.actfrcrange)))
        if effort <= 0.0:
            effort = params.default_effort_nm
        act = spec.add_actuator(
            name=f"act_{joint_name}", target=joint_name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        act.set_to_position(kp=params.kp[i % 3], dampratio=params.dampratio)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-effort, effort]
    try:
        return spec.compile()
    except ValueError as exc:  # mujoco reports compile errors as ValueError
        raise RobotError(f"MuJoCo could not compile {urdf.name}: {exc}") from exc
