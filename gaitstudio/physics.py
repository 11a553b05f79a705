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

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from gaitstudio.backend import Backend, BackendState, BoolArray, FloatArray
from gaitstudio.errors import RobotError

if TYPE_CHECKING:  # pragma: no cover
    from gaitstudio.robot import Robot

FLOOR_GEOM = "floor"
BASE_JOINT = "base_freejoint"
_FOOT_BIT = 2  # contype bit of the feet; the floor's conaffinity
_DEFAULT_FOOT_RADIUS_M = 0.02


@dataclass(frozen=True)
class PhysicsParams:
    """Settings of the MuJoCo world.

    Attributes:
        timestep_s: physics step [s] (default 0.001).
        kp: position gains [N m/rad] of the three joints of every leg, in
            chain order (base yaw, shoulder, elbow); default (300, 600, 600)
            holds the 21 kg Daisy within ~1 cm of its standing height.
        dampratio: damping ratio of the position actuators (default 1.0,
            critically damped at the model's reference pose).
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
    """

    timestep_s: float = 0.001
    kp: tuple[float, float, float] = (300.0, 600.0, 600.0)
    dampratio: float = 1.0
    armature: float = 0.01
    friction: float = 1.0
    foot_radius_m: float | None = None
    fall_height_m: float = 0.08
    fall_tilt_deg: float = 30.0
    settle_s: float = 0.5
    contact_force_threshold_n: float = 0.5
    default_effort_nm: float = 60.0
    check_all_geoms: bool = True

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
                raise ValueError(f"PhysicsParams.{name} must be > 0, got {value!r}")
        if len(self.kp) != 3 or not all(np.isfinite(k) and k > 0 for k in self.kp):
            raise ValueError(f"PhysicsParams.kp must be 3 gains > 0, got {self.kp!r}")
        nonneg = {
            "armature": self.armature,
            "fall_height_m": self.fall_height_m,
            "settle_s": self.settle_s,
            "contact_force_threshold_n": self.contact_force_threshold_n,
        }
        for name, value in nonneg.items():
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"PhysicsParams.{name} must be >= 0, got {value!r}")
        if self.foot_radius_m is not None and not self.foot_radius_m > 0:
            raise ValueError("PhysicsParams.foot_radius_m must be > 0 or None")


def _robot_spec(robot: Robot) -> object:
    """The robot's RobotSpec (``robot.spec``)."""
    spec = getattr(robot, "spec", None)
    if spec is None:
        raise RobotError("robot has no 'spec' (RobotSpec) attribute")
    return spec


def _foot_bodies(robot: Robot) -> list[str]:
    """URDF link names of the feet, in leg order."""
    return [leg.foot for leg in _robot_spec(robot).legs]  # type: ignore[attr-defined]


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
    from_spec = getattr(_robot_spec(robot), "foot_radius_m", None)
    return float(from_spec) if from_spec else _DEFAULT_FOOT_RADIUS_M


def build_model(robot: Robot, params: PhysicsParams | None = None) -> mujoco.MjModel:
    """Compile the MuJoCo model of ``robot`` from its URDF.

    Free base joint ``base_freejoint``, floor geom ``floor``, actuator
    ``act_<joint>`` per joint in ``robot.joint_names_in_order``; feet get a
    sphere geom (from the URDF, or added with the foot radius) and are the
    only geoms that collide (with the floor only). Raises RobotError when the
    URDF lacks a link or joint the robot spec names.
    """
    params = params or PhysicsParams()
    rspec = _robot_spec(robot)
    urdf = Path(rspec.urdf_path)  # type: ignore[attr-defined]
    if not urdf.is_file():
        raise RobotError(f"URDF not found: {urdf}")
    spec = mujoco.MjSpec.from_file(str(urdf))
    spec.compiler.fusestatic = False  # keep the feet as bodies
    spec.compiler.discardvisual = True  # Viser draws the URDF; physics needs none
    spec.option.timestep = params.timestep_s
    _name_geoms(spec)

    base_name = rspec.base_link  # type: ignore[attr-defined]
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


def _lowest_z(
    types: np.ndarray, sizes: FloatArray, aabb: FloatArray, xpos: FloatArray, xmat: FloatArray
) -> FloatArray:
    """Lowest world z [m] of each geom (exact for primitives, OBB otherwise).

    ``xmat`` is (G, 9) row-major rotation; its row 2 holds the world-z
    components of the geom's local axes.
    """
    rz = xmat[:, 6:9]  # world z of local x, y, z axes
    z = xpos[:, 2]
    azz = np.abs(rz[:, 2])
    sphere = z - sizes[:, 0]
    capsule = z - azz * sizes[:, 1] - sizes[:, 0]
    cylinder = z - azz * sizes[:, 1] - sizes[:, 0] * np.sqrt(np.clip(1 - rz[:, 2] ** 2, 0, 1))
    box = z - np.sum(np.abs(rz) * sizes, axis=1)
    ellipsoid = z - np.sqrt(np.sum((rz * sizes) ** 2, axis=1))
    obb = z + np.sum(rz * aabb[:, :3], axis=1) - np.sum(np.abs(rz) * aabb[:, 3:], axis=1)
    g = mujoco.mjtGeom
    return np.select(
        [
            types == g.mjGEOM_SPHERE,
            types == g.mjGEOM_CAPSULE,
            types == g.mjGEOM_CYLINDER,
            types == g.mjGEOM_BOX,
            types == g.mjGEOM_ELLIPSOID,
        ],
        [sphere, capsule, cylinder, box, ellipsoid],
        default=obb,
    )


def tilt_deg(wxyz: FloatArray) -> float:
    """Angle [deg] between the body z axis and world z for quaternion w, x, y, z."""
    w, x, y, _ = (float(v) for v in wxyz / np.linalg.norm(wxyz))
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
        self._base_body = m.body(_robot_spec(robot).base_link).id  # type: ignore[attr-defined]
        free = m.joint(BASE_JOINT)
        self._base_q = int(free.qposadr[0])
        self._base_v = int(free.dofadr[0])
        names = list(robot.joint_names_in_order)
        self._qadr = np.array([m.joint(n).qposadr[0] for n in names], dtype=int)
        self._vadr = np.array([m.joint(n).dofadr[0] for n in names], dtype=int)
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
        self.foot_geoms = np.array(primary, dtype=int)
        self.foot_radius_m = float(m.geom_size[self.foot_geoms[0], 0])
        robot_geoms = (self._geom_leg < 0) & (m.geom_bodyid != 0)
        if not self.params.check_all_geoms:
            robot_geoms &= m.geom_bodyid == self._base_body
        self._check_geoms = np.flatnonzero(robot_geoms)
        self.mass_kg = float(m.body_subtreemass[self._base_body])
        self._fell = False
        self._force6 = np.zeros(6)
        self.reset(np.asarray(robot.standing_joint_angles, dtype=float))

    @property
    def timestep_s(self) -> float:
        """Physics step [s]."""
        return float(self.model.opt.timestep)

    def _check_angles(self, angles: FloatArray, what: str) -> FloatArray:
        """Validate an (N, 3) finite array of joint angles [rad]."""
        a = np.asarray(angles, dtype=float)
        if a.shape != (self.num_legs, 3):
            raise ValueError(f"{what} must have shape ({self.num_legs}, 3), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{what} must be finite")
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
        n = int(round(self.params.settle_s / self.timestep_s))
        if n > 0:
            mujoco.mj_step(m, d, n)
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self._fell = False
        self.settled_state = self.state()
        return self.settled_state

    def step(self, joint_targets: FloatArray, dt: float) -> BackendState:
        """Track joint targets (N, 3) [rad] for ``round(dt / timestep)`` steps (>= 1)."""
        targets = self._check_angles(joint_targets, "joint_targets")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be > 0 [s], got {dt!r}")
        self.data.ctrl[:] = targets.ravel()
        mujoco.mj_step(self.model, self.data, max(1, int(round(dt / self.timestep_s))))
        return self.state()

    def _foot_forces(self) -> FloatArray:
        """Normal force [N] of floor contacts summed per foot (N,)."""
        d = self.data
        forces = np.zeros(self.num_legs)
        ncon = d.ncon
        if ncon == 0:
            return forces
        geoms = d.contact.geom[:ncon]
        for i in range(ncon):
            g1, g2 = int(geoms[i, 0]), int(geoms[i, 1])
            other = g2 if g1 == self.floor_geom else g1 if g2 == self.floor_geom else -1
            leg = self._geom_leg[other] if other >= 0 else -1
            if leg >= 0:
                mujoco.mj_contactForce(self.model, d, i, self._force6)
                forces[leg] += abs(self._force6[0])
        return forces

    def lowest_body_point_z(self) -> float:
        """Lowest world z [m] of the non-foot geoms checked for floor contact."""
        ids = self._check_geoms
        if ids.size == 0:
            return float("inf")
        m, d = self.model, self.data
        lows = _lowest_z(
            m.geom_type[ids], m.geom_size[ids], m.geom_aabb[ids], d.geom_xpos[ids], d.geom_xmat[ids]
        )
        return float(np.min(lows))

    def state(self) -> BackendState:
        """The measured state (world frame); ``fell`` latches until ``reset``."""
        d = self.data
        q = d.qpos
        pos = np.array(q[self._base_q : self._base_q + 3])
        wxyz = np.array(q[self._base_q + 3 : self._base_q + 7])
        forces = self._foot_forces()
        feet = np.array(d.geom_xpos[self.foot_geoms])
        feet[:, 2] -= self.foot_radius_m
        if not self._fell:
            self._fell = bool(
                pos[2] < self.params.fall_height_m
                or tilt_deg(wxyz) > self.params.fall_tilt_deg
                or self.lowest_body_point_z() < 0.0
            )
        return BackendState(
            time_s=float(d.time),
            base_position_in_world=pos,
            base_wxyz_in_world=wxyz,
            joint_angles=np.array(q[self._qadr]).reshape(self.num_legs, 3),
            feet_in_world=feet,
            foot_contacts=forces > self.params.contact_force_threshold_n,
            foot_forces_n=forces,
            com_in_world=np.array(d.subtree_com[self._base_body]),
            fell=self._fell,
        )

    def measured_support_polygon(self) -> FloatArray:
        """Convex hull (H, 2) [m] of the feet in contact now (world xy, ccw)."""
        return support_polygon_of_contacts(self.state())


def support_polygon_of_contacts(state: BackendState) -> FloatArray:
    """Convex hull (H, 2) [m], ccw, of the contact feet of ``state`` (world xy).

    Fewer than three contacts (or collinear ones) give the points themselves
    (H < 3 or a degenerate hull); stability treats those as unstable.
    """
    pts = np.asarray(state.feet_in_world, dtype=float)[np.asarray(state.foot_contacts), :2]
    try:
        from gaitstudio.stability import support_polygon
    except ImportError:  # stability.py not written yet
        support_polygon = _hull_ccw
    if len(pts) < 3:
        return pts
    return np.asarray(support_polygon(pts), dtype=float)


def _hull_ccw(points_xy: FloatArray) -> FloatArray:
    """Monotone-chain convex hull (H, 2), counter-clockwise, no repeat."""
    pts = sorted(map(tuple, np.asarray(points_xy, dtype=float)))
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o: tuple[float, ...], a: tuple[float, ...], b: tuple[float, ...]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, ...]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, ...]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)
