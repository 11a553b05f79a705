"""MuJoCo physics backend: the robot's world stepped under its joint targets.

:class:`MujocoBackend` implements :class:`~gaitstudio.sim.backend.Backend`
(``mode = "physics"``) on the model of :func:`gaitstudio.sim.physics_model.build_model`
(built from the robot's own URDF). Only the feet collide with the floor; a
cheap geometric check on the other geoms (lowest point below the floor)
stands in for body-floor contact in fall detection. MuJoCo's ``qpos``
quaternion is w, x, y, z, as is :class:`~gaitstudio.sim.backend.BackendState`'s.
The model's names (:class:`PhysicsParams`, :func:`build_model`, ...) are
re-exported here.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING, Any, NamedTuple

import mujoco
import numpy as np

from gaitstudio.arrays import build_frozen, read_only
from gaitstudio.geometry.stability import stability_margin, support_polygon
from gaitstudio.sim import physics_kernels
from gaitstudio.sim.backend import Backend, BackendState, FloatArray
from gaitstudio.sim.physics_model import (
    BASE_JOINT,
    FLOOR_GEOM,
    TOUCH_SUFFIX,
    PhysicsError,
    PhysicsParams,
    build_model,
    foot_links,
)

if TYPE_CHECKING:  # pragma: no cover
    from gaitstudio.robot.model import Robot


class CompiledView(NamedTuple):
    """A :class:`MujocoBackend`'s world as a compiled loop takes it
    (:meth:`MujocoBackend.compiled_view`; MjData's arrays are views, written
    in place).

    Attributes:
        time_s: MjData's time now [s].
        next_body_check_s: when the body-floor check is due next [s].
        model_address, data_address: ``mjModel*``, ``mjData*`` for ``mj_step``.
        timestep_s: the physics step [s].
        geom_xmat .. check_period_s: the body check: MjData's geom
            orientations, the geoms checked, their kinds, sizes and bounding
            radii [m], its period [s].
        ctrl: MjData's actuator targets (3 N,) [rad] (written).
        qpos .. subtree_com: MjData's arrays the measurement reads.
        base_q, qadr, touch_adr, foot_geoms, base_body: addresses of the base
            in ``qpos``, the joints, the touch sensors, the foot geoms, the base body.
        foot_radius_m, contact_rule, fall_height_m, cos_fall_tilt: the
            measurement's and the fall's constants (``contact_rule``: (2,)
            the contact force threshold [N] and height [m], as
            ``physics_kernels.measure`` takes them).
    """

    time_s: float
    next_body_check_s: float
    model_address: int
    data_address: int
    timestep_s: float
    geom_xmat: FloatArray
    check_geoms: np.ndarray
    check_kinds: np.ndarray
    check_sizes: FloatArray
    check_rbound: FloatArray
    check_period_s: float
    ctrl: FloatArray
    qpos: FloatArray
    sensordata: FloatArray
    geom_xpos: FloatArray
    xmat: FloatArray
    subtree_com: FloatArray
    base_q: int
    qadr: np.ndarray
    touch_adr: np.ndarray
    foot_geoms: np.ndarray
    base_body: int
    foot_radius_m: float
    contact_rule: FloatArray
    fall_height_m: float
    cos_fall_tilt: float


def tilt_deg(wxyz: FloatArray) -> float:
    """Angle [deg] between the body z axis and world z for quaternion w, x, y, z."""
    _, x, y, _ = (float(v) for v in wxyz / np.linalg.norm(wxyz))
    r22 = 1.0 - 2.0 * (x * x + y * y)
    return float(np.degrees(np.arccos(np.clip(r22, -1.0, 1.0))))


class MujocoBackend(Backend):
    """MuJoCo world of one robot; joint targets drive position actuators."""

    mode = "physics"

    def __init__(
        self, robot: Robot, params: PhysicsParams | None = None, seed: int | None = None
    ) -> None:
        """``seed``: perturb every :meth:`reset` with a push drawn from
        ``numpy.random.default_rng(seed)`` (None: the nominal start)."""
        self.robot = robot
        self.params = params or PhysicsParams()
        self.seed = None if seed is None else int(seed)
        self.model = build_model(robot, self.params)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.num_legs = int(robot.num_legs)
        self._base_body = m.body(robot.spec.base_link).id
        free = m.joint(BASE_JOINT)
        self._base_q = int(free.qposadr[0])
        self._base_v = int(free.dofadr[0])
        names = list(robot.joint_names_in_order)
        self._qadr = np.array([m.joint(n).qposadr[0] for n in names], dtype=np.int64)
        self.floor_geom = m.geom(FLOOR_GEOM).id
        feet = foot_links(robot)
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
        self._check_kinds = m.geom_type[ids].astype(np.int64)
        self._check_sizes = np.array(m.geom_size[ids])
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
        self._last_dt, self._last_substeps = -1.0, 1  # substeps' last answer
        self.mass_kg = float(m.body_subtreemass[self._base_body])
        self._fell = False
        self._cos_fall_tilt = float(np.cos(np.radians(self.params.fall_tilt_deg)))
        p = self.params
        self._contact_rule = read_only([p.contact_force_threshold_n, p.contact_height_m])
        self.reset(np.asarray(robot.standing_joint_angles, dtype=float))

    def __deepcopy__(self, memo: dict[int, Any]) -> MujocoBackend:
        """An independent copy of the world now (``gaitstudio certify``
        branches a run this way): its own ``MjData`` (``mj_copyData``: the
        whole state, warm starts included) and views into it; the model,
        the robot and the constant index arrays are shared (never written)."""
        twin = copy.copy(self)
        memo[id(self)] = twin
        twin.data = mujoco.MjData(self.model)
        mujoco.mj_copyData(twin.data, self.model, self.data)
        d = twin.data
        twin._views = (d.qpos, d.sensordata, d.geom_xpos, d.xmat, d.subtree_com)
        twin._ctrl = d.ctrl
        return twin

    @property
    def timestep_s(self) -> float:
        """Physics step [s]."""
        return self._timestep_s

    @property
    def fell(self) -> bool:
        """A fall was measured since the last :meth:`reset` (latched)."""
        return self._fell

    def compiled_view(self) -> CompiledView:
        """What a compiled loop of MuJoCo steps reads and writes of this world
        (:func:`gaitstudio.sim.batch_kernel.fast_ticks`), named; after the loop,
        :meth:`resume` takes back the body check's clock."""
        d, p = self.data, self.params
        return CompiledView(
            d.time, self._next_body_check_s, self.model._address, d._address, self._timestep_s,
            d.geom_xmat, self._check_geoms, self._check_kinds, self._check_sizes,
            self._check_rbound, p.body_check_period_s, self._ctrl, *self._views,
            self._base_q, self._qadr, self._touch_adr, self.foot_geoms, self._base_body,
            self.foot_radius_m, self._contact_rule, p.fall_height_m,
            self._cos_fall_tilt,
        )  # fmt: skip

    def resume(self, next_body_check_s: float) -> None:
        """Take back the body check's clock [s] from a compiled loop that
        stepped ``data`` in place (:meth:`compiled_view`)."""
        self._next_body_check_s = float(next_body_check_s)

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
        With a ``seed``, the settled body is then pushed (:meth:`push`):
        the same seed gives the same push at every reset.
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
        if self.seed is not None:
            self.push(np.random.default_rng(self.seed))
        mujoco.mj_forward(m, d)
        self._fell = False
        self._next_body_check_s = 0.0
        self.settled_state = self.state()
        return self.settled_state

    def push(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """Set the base's velocity to a random push: horizontal velocity
        (vx, vy) [m/s] uniform in the disc of radius
        ``params.push_speed_mps``, yaw rate [rad/s] uniform in
        +-``params.push_yaw_rate_rad_s``, nothing else moving; returns
        (vx, vy, yaw rate)."""
        p = self.params
        heading = rng.uniform(0.0, 2.0 * math.pi)
        speed = p.push_speed_mps * math.sqrt(rng.uniform())
        yaw_rate = rng.uniform(-p.push_yaw_rate_rad_s, p.push_yaw_rate_rad_s)
        vx, vy = speed * math.cos(heading), speed * math.sin(heading)
        v = self._base_v  # free joint: world linear velocity, then body angular
        self.data.qvel[v : v + 6] = [vx, vy, 0.0, 0.0, 0.0, yaw_rate]
        return vx, vy, float(yaw_rate)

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
        """MuJoCo steps in a control tick of ``dt`` [s]
        (:func:`control_substeps` with this model's timestep).

        Raises:
            PhysicsError: dt not finite > 0, or not a whole multiple of the timestep.
        """
        if dt == self._last_dt:  # (the same dt every tick: checked once)
            return self._last_substeps
        n = control_substeps(dt, self.timestep_s)
        self._last_dt, self._last_substeps = dt, n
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

        Closed form for the primitive shapes (one compiled call:
        :func:`gaitstudio.sim.physics_kernels.lowest_points`); a geom of another
        shape (a mesh) gets its bounding-sphere lower bound, and MuJoCo's
        exact geom-plane distance only when that bound reaches below the
        floor. Exact whenever some geom reaches below the floor (< 0);
        otherwise a lower bound >= 0.
        """
        ids = self._check_geoms
        if ids.size == 0:
            return float("inf")
        m, d = self.model, self.data
        low, exact, lowest = physics_kernels.lowest_points(
            d.geom_xpos, d.geom_xmat, ids, self._check_kinds, self._check_sizes, self._check_rbound
        )
        if lowest >= 0.0:  # every geom above the floor (nearly always)
            return float(lowest)
        for n in np.flatnonzero(~exact & (low < 0.0)).tolist():  # a bound below the floor
            low[n] = mujoco.mj_geomDistance(m, d, int(ids[n]), self.floor_geom, 1.0, None)
        return float(np.min(low))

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
            self._contact_rule,
        )
        time_s = d.time
        if not self._fell:
            # R[2, 2] of the base = cos(tilt); compare against the cosine.
            self._fell = bool(pos[2] < self.params.fall_height_m or cos_tilt < self._cos_fall_tilt)
            if not self._fell and time_s >= self._next_body_check_s:
                self._next_body_check_s = time_s + self.params.body_check_period_s
                self._fell = self.lowest_body_point_z() < 0.0
        return build_frozen(  # BackendState(...) without its frozen __init__ (hot path)
            BackendState,
            dict(
                time_s=time_s,
                base_position_in_world=pos,
                base_wxyz_in_world=quat,
                joint_angles=joints,
                feet_in_world=feet,
                foot_contacts=contacts,
                foot_forces_n=forces,
                com_in_world=com,
                fell=self._fell,
            ),
        )

    def measured_support_polygon(self) -> FloatArray:
        """Convex hull (H, 2) [m] of the feet in contact now (world xy, ccw)."""
        return support_polygon_of_contacts(self.state())


def control_substeps(dt: float, timestep_s: float) -> int:
    """MuJoCo steps of ``timestep_s`` [s] in a control tick of ``dt`` [s]:
    dt / timestep, which must be a whole number >= 1 (else the physics
    clock would drift from the controller's).

    Raises:
        PhysicsError: dt not finite > 0, or not a whole multiple of the timestep.
    """
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise PhysicsError(f"dt must be > 0 [s], got {dt!r}")
    ratio = dt / timestep_s
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-6 * max(1.0, ratio):
        raise PhysicsError(
            f"control tick dt = {dt:g} s must be a whole multiple of the physics "
            f"timestep {timestep_s:g} s (e.g. {timestep_s:g}, {2 * timestep_s:g} or "
            f"{5 * timestep_s:g} s)"
        )
    return n


def support_polygon_of_contacts(state: BackendState) -> FloatArray:
    """Convex hull (H, 2) [m], ccw, of the feet in contact in ``state`` (world xy).

    Fewer than three contacts (or collinear ones) give a degenerate hull
    (H < 3), which :func:`gaitstudio.geometry.stability.stability_margin` rates -inf.
    """
    pts = np.asarray(state.feet_in_world, dtype=float)[np.asarray(state.foot_contacts), :2]
    return support_polygon(pts)


def measured_stability_margin(state: BackendState) -> float:
    """Signed distance [m] of the measured COM (xy) to the measured support polygon.

    Positive inside; -inf with fewer than three (or collinear) contacts.
    """
    pts = np.asarray(state.feet_in_world, dtype=float)[np.asarray(state.foot_contacts), :2]
    return float(stability_margin(pts, np.asarray(state.com_in_world, dtype=float)[:2]))


__all__ = [
    "BASE_JOINT",
    "FLOOR_GEOM",
    "TOUCH_SUFFIX",
    "CompiledView",
    "MujocoBackend",
    "PhysicsError",
    "PhysicsParams",
    "build_model",
    "control_substeps",
    "measured_stability_margin",
    "support_polygon_of_contacts",
    "tilt_deg",
]
