"""MuJoCo physics backend built from the robot's own URDF (no second description).

:func:`build_model` imports the URDF with :class:`mujoco.MjSpec`, keeps the
foot links as bodies (``fusestatic = False``), adds a free joint on the base,
a floor plane and one position actuator per joint (in the robot's leg-major
joint order, so ``data.ctrl`` is ``joint_targets.ravel()``). Only the feet
collide, and only with the floor; a cheap geometric check on the other geoms
(lowest point below the floor) stands in for body-floor contact in fall
detection.

:class:`MujocoBackend` implements :class:`~gaitstudio.backend.Backend`
(``mode = "physics"``). MuJoCo's ``qpos`` quaternion is w, x, y, z, as is
:class:`~gaitstudio.backend.BackendState`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from gaitstudio import physics_kernels
from gaitstudio.backend import Backend, BackendState, FloatArray
from gaitstudio.errors import GaitstudioError, RobotError
from gaitstudio.stability import stability_margin, support_polygon

if TYPE_CHECKING:  # pragma: no cover
    from gaitstudio.robot import Robot

FLOOR_GEOM = "floor"
BASE_JOINT = "base_freejoint"
_FOOT_BIT = 2  # contype bit of the feet; the floor's conaffinity
_DEFAULT_FOOT_RADIUS_M = 0.02
TOUCH_SUFFIX = "_touch"  # site and touch sensor of each foot
_TOUCH_SITE_SCALE = 1.5  # touch site radius / foot radius


class PhysicsError(GaitstudioError, ValueError):
    """Invalid physics settings or inputs (bad shapes, non-finite values)."""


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
            normal force [N] (default 0.5).
        default_effort_nm: actuator force limit [N m] for joints whose URDF
            gives no effort (default 60).
        check_all_geoms: fall detection tests every non-foot geom's lowest
            point against the floor (True, default) or only the base's.
        body_check_period_s: that geometric test runs at most this often
            [s] of sim time (default 0.005; 0 = every state); height and
            tilt are tested on every state.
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
    default_effort_nm: float = 60.0
    check_all_geoms: bool = True
    body_check_period_s: float = 0.005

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
            "body_check_period_s": self.body_check_period_s,
        }
        for name, value in nonneg.items():
            if not (np.isfinite(value) and value >= 0):
                raise PhysicsError(f"PhysicsParams.{name} must be >= 0, got {value!r}")
        if self.foot_radius_m is not None and not self.foot_radius_m > 0:
            raise PhysicsError("PhysicsParams.foot_radius_m must be > 0 or None")


def _foot_bodies(robot: Robot) -> list[str]:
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

    feet = _foot_bodies(robot)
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


def tilt_deg(wxyz: FloatArray) -> float:
    """Angle [deg] between the body z axis and world z for quaternion w, x, y, z."""
    _, x, y, _ = (float(v) for v in wxyz / np.linalg.norm(wxyz))
    r22 = 1.0 - 2.0 * (x * x + y * y)
    return float(np.degrees(np.arccos(np.clip(r22, -1.0, 1.0))))


class MujocoBackend(Backend):
    """MuJoCo world of one robot; joint targets drive position actuators."""

    mode = "physics"

    def __init__(self, robot: Robot, params: PhysicsParams | None = None) -> None:
        self.robot = robot
        self.params = params or PhysicsParams()
        self.model = build_model(robot, self.params)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.num_legs = int(robot.num_legs)
        self._base_body = m.body(robot.spec.base_link).id
        free = m.joint(BASE_JOINT)
        self._base_q = int(free.qposadr[0])
        names = list(robot.joint_names_in_order)
        self._qadr = np.array([m.joint(n).qposadr[0] for n in names], dtype=np.int64)
        self.floor_geom = m.geom(FLOOR_GEOM).id
        feet = _foot_bodies(robot)
        foot_body_ids = [m.body(f).id for f in feet]
        self._geom_leg = np.full(m.ngeom, -1, dtype=int)
        primary = []
        for leg, bid in enumerate(foot_body_ids):
            gids = np.flatnonzero(m.geom_bodyid == bid)
            self._geom_leg[gids] = leg
            spheres = [g for g in gids if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE]
            primary.append(spheres[0] if spheres else gids[0])
        self.foot_geoms = np.array(primary, dtype=np.int64)
        self.foot_radius_m = float(m.geom_size[self.foot_geoms[0], 0])
        robot_geoms = (self._geom_leg < 0) & (m.geom_bodyid != 0)
        if not self.params.check_all_geoms:
            robot_geoms &= m.geom_bodyid == self._base_body
        self._check_geoms = np.flatnonzero(robot_geoms)
        ids = self._check_geoms
        self._check_rbound = np.array(m.geom_rbound[ids])
        self._geom_leg_list = self._geom_leg.tolist()
        self._touch_adr = np.array(
            [m.sensor_adr[m.sensor(f"{foot}{TOUCH_SUFFIX}").id] for foot in feet], dtype=np.int64
        )
        d = self.data
        # views into MjData's fixed buffers (mj_resetData keeps them), read every step
        self._views = (d.qpos, d.sensordata, d.geom_xpos, d.xmat, d.subtree_com)
        self._ctrl = d.ctrl
        if self._ctrl.size != 3 * self.num_legs:  # write_targets fills 3N entries
            raise PhysicsError(
                f"model has {self._ctrl.size} actuators, expected {3 * self.num_legs}"
            )
        self._next_body_check_s = 0.0
        self._timestep_s = float(m.opt.timestep)
        self.mass_kg = float(m.body_subtreemass[self._base_body])
        self._fell = False
        self._cos_fall_tilt = float(np.cos(np.radians(self.params.fall_tilt_deg)))
        self.reset(np.asarray(robot.standing_joint_angles, dtype=float))

    @property
    def timestep_s(self) -> float:
        """Physics step [s]."""
        return self._timestep_s

    def _check_angles(self, angles: FloatArray, what: str) -> FloatArray:
        """Validate an (N, 3) finite array of joint angles [rad]."""
        a = np.asarray(angles, dtype=float)
        if a.shape != (self.num_legs, 3):
            raise PhysicsError(f"{what} must have shape ({self.num_legs}, 3), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise PhysicsError(f"{what} must be finite")
        return a

    def reset(self, joint_angles: FloatArray) -> BackendState:
        """Stand the robot on its feet with these joint angles (N, 3) [rad].

        The base starts level, its feet touching the floor; the targets are
        held for ``settle_s`` of physics; the clock restarts at 0 after that.
        """
        angles = self._check_angles(joint_angles, "joint_angles")
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self._base_q : self._base_q + 7] = [0, 0, 0, 1, 0, 0, 0]
        d.qpos[self._qadr] = angles.ravel()
        mujoco.mj_kinematics(m, d)
        feet_bottom = d.geom_xpos[self.foot_geoms, 2] - m.geom_size[self.foot_geoms, 0]
        d.qpos[self._base_q + 2] = -float(np.min(feet_bottom)) + 1e-4
        d.ctrl[:] = angles.ravel()
        mujoco.mj_forward(m, d)
        n = round(self.params.settle_s / self.timestep_s)
        if n > 0:
            mujoco.mj_step(m, d, n)
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self._fell = False
        self._next_body_check_s = 0.0
        self.settled_state = self.state()
        return self.settled_state

    def place_base(self, position: FloatArray, wxyz: FloatArray) -> BackendState:
        """Teleport the base to ``position`` (3,) [m] / ``wxyz`` (4,), at rest.

        Joint angles are kept; ``fell`` stays latched if it already was.
        """
        p = np.asarray(position, dtype=float)
        quat = np.asarray(wxyz, dtype=float)
        norm = float(np.linalg.norm(quat)) if quat.shape == (4,) else 0.0
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not np.isfinite(norm) or norm == 0:
            raise PhysicsError("place_base needs a finite position (3,) and quaternion (4,)")
        b = self._base_q
        self.data.qpos[b : b + 3] = p
        self.data.qpos[b + 3 : b + 7] = quat / norm
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)
        self._next_body_check_s = 0.0  # test the new pose now
        return self.state()

    def substeps(self, dt: float) -> int:
        """MuJoCo steps in a control tick of ``dt`` [s]: dt / timestep, which
        must be a whole number >= 1 (else the physics clock would drift from
        the controller's).

        Raises:
            PhysicsError: dt not finite > 0, or not a whole multiple of the timestep.
        """
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise PhysicsError(f"dt must be > 0 [s], got {dt!r}")
        ratio = dt / self.timestep_s
        n = round(ratio)
        if n < 1 or abs(ratio - n) > 1e-6 * max(1.0, ratio):
            raise PhysicsError(
                f"control tick dt = {dt:g} s must be a whole multiple of the physics "
                f"timestep {self.timestep_s:g} s"
            )
        return n

    def step(self, joint_targets: FloatArray, dt: float) -> BackendState:
        """Track joint targets (N, 3) [rad] for ``dt`` [s] (:meth:`substeps` MuJoCo steps)."""
        targets = np.asarray(joint_targets, dtype=float)
        if targets.shape != (self.num_legs, 3):
            self._check_angles(targets, "joint_targets")  # raises the shape error
        n = self.substeps(dt)
        if not physics_kernels.write_targets(self._ctrl, targets):
            raise PhysicsError("joint_targets must be finite")
        mujoco.mj_step(self.model, self.data, n)
        return self.state()

    def contact_forces_from_contacts(self) -> FloatArray:
        """Normal force [N] per foot (N,) summed over ``data.contact``
        (``mj_contactForce``); slower than the sensors, used to check them."""
        d = self.data
        forces = [0.0] * self.num_legs
        floor, geom_leg, f6 = self.floor_geom, self._geom_leg_list, np.zeros(6)
        for i, (g1, g2) in enumerate(d.contact.geom[: d.ncon].tolist()):
            if floor not in (g1, g2):
                continue
            leg = geom_leg[g2 if g1 == floor else g1]
            if leg >= 0:
                mujoco.mj_contactForce(self.model, d, i, f6)
                forces[leg] += abs(float(f6[0]))
        return np.array(forces)

    def lowest_body_point_z(self) -> float:
        """Lowest world z [m] of the non-foot geoms checked for floor contact.

        Bounding spheres first (one vector op); MuJoCo's exact geom-plane
        distance only for the geoms whose bounding sphere reaches the floor.
        Exact whenever some geom reaches below the floor (< 0); otherwise a
        lower bound >= 0.
        """
        ids = self._check_geoms
        if ids.size == 0:
            return float("inf")
        m, d = self.model, self.data
        clearance = d.geom_xpos[ids, 2] - self._check_rbound
        near = clearance < 0.0
        lowest = float(np.min(clearance))  # a lower bound, exact below need
        if near.any():
            floor = self.floor_geom
            far = clearance[~near]
            exact = min(
                mujoco.mj_geomDistance(m, d, g, floor, 1.0, None) for g in ids[near].tolist()
            )
            lowest = min(exact, float(far.min()) if far.size else math.inf)
        return lowest

    def state(self) -> BackendState:
        """The measured state (world frame); ``fell`` latches until ``reset``.

        Foot forces come from the feet's touch sensors: MuJoCo sums the normal
        force of every contact inside a foot's touch site (a sphere 1.5 foot
        radii around the foot centre); only the floor touches feet.
        """
        d = self.data
        pos, quat, joints, feet, forces, contacts, com, cos_tilt = physics_kernels.measure(
            *self._views,
            self._base_q,
            self._qadr,
            self._touch_adr,
            self.foot_geoms,
            self._base_body,
            self.foot_radius_m,
            self.params.contact_force_threshold_n,
        )
        time_s = d.time
        if not self._fell:
            # R[2, 2] of the base = cos(tilt); compare against the cosine.
            self._fell = bool(pos[2] < self.params.fall_height_m or cos_tilt < self._cos_fall_tilt)
            if not self._fell and time_s >= self._next_body_check_s:
                self._next_body_check_s = time_s + self.params.body_check_period_s
                self._fell = self.lowest_body_point_z() < 0.0
        return BackendState(
            time_s=time_s,
            base_position_in_world=pos,
            base_wxyz_in_world=quat,
            joint_angles=joints,
            feet_in_world=feet,
            foot_contacts=contacts,
            foot_forces_n=forces,
            com_in_world=com,
            fell=self._fell,
        )

    def measured_support_polygon(self) -> FloatArray:
        """Convex hull (H, 2) [m] of the feet in contact now (world xy, ccw)."""
        return support_polygon_of_contacts(self.state())


def support_polygon_of_contacts(state: BackendState) -> FloatArray:
    """Convex hull (H, 2) [m], ccw, of the feet in contact in ``state`` (world xy).

    Fewer than three contacts (or collinear ones) give a degenerate hull
    (H < 3), which :func:`gaitstudio.stability.stability_margin` rates -inf.
    """
    pts = np.asarray(state.feet_in_world, dtype=float)[np.asarray(state.foot_contacts), :2]
    return support_polygon(pts)


def measured_stability_margin(state: BackendState) -> float:
    """Signed distance [m] of the measured COM (xy) to the measured support polygon.

    Positive inside; -inf with fewer than three (or collinear) contacts.
    """
    pts = np.asarray(state.feet_in_world, dtype=float)[np.asarray(state.foot_contacts), :2]
    return float(stability_margin(pts, np.asarray(state.com_in_world, dtype=float)[:2]))
