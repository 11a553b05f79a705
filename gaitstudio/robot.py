"""Robot description (robot.yaml + URDF) -> Pinocchio model, COM, feet, IK.

A robot folder holds a ``robot.yaml`` (format in ``docs/robot-format.md``)
and its URDF. :func:`load_robot_spec` reads and validates the YAML against
the URDF; :class:`Robot` builds a Pinocchio model with a free-flyer base and
answers the controller's per-tick queries in the *body frame* (the base
link's frame: +x forward, +y left, +z up) with the base at the identity.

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

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gaitstudio.errors import FileFormatError, RobotError
from gaitstudio.leg_kinematics import (
    NonFiniteError,
    PlanarLegs,
    leg_constants,
    numerical_leg_ik,
    planar_com_contributions,
    planar_feet,
    planar_feet_and_com,
    planar_ik,
    planar_ik_with_com,
    planar_legs_from_model,
)
from gaitstudio.yaml_safe import YamlDocument, check_keys, parse_yaml, read_limited

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_TOP_KEYS = (
    "name",
    "urdf",
    "base_link",
    "standing_height",
    "stride_length",
    "swing_clearance",
    "foot_radius",
    "legs",
)
_TOP_REQUIRED = (*_TOP_KEYS[:6], "legs")
_LEG_KEYS = ("name", "foot", "joints", "nominal_foot")
_JOINT_TYPES = ("revolute", "prismatic")


@dataclass(frozen=True)
class LegSpec:
    """One leg of a robot description.

    Attributes:
        name: leg name as gait files use it (text, e.g. ``"1"``).
        foot: URDF link (or frame) whose origin is the foot centre.
        joints: the leg's three URDF joint names, base to tip.
        nominal_foot: nominal contact point (x, y) in the body frame [m];
            its z is ``-standing_height_m``.
    """

    name: str
    foot: str
    joints: tuple[str, str, str]
    nominal_foot: tuple[float, float]


@dataclass(frozen=True)
class RobotSpec:
    """A validated ``robot.yaml``.

    Attributes:
        name: robot name.
        folder: folder of the robot.yaml.
        urdf_path: absolute path of the URDF.
        base_link: the URDF link of the body (the URDF root).
        standing_height_m: body origin above flat ground when standing [m].
        stride_length_m: L of the task-space mapping [m].
        swing_clearance_m: h of the task-space mapping [m].
        legs: the legs, in gait-matrix column order.
        foot_radius_m: contact point = foot origin - radius * z [m];
            default 0 (the foot frame is the contact point).
    """

    name: str
    folder: Path
    urdf_path: Path
    base_link: str
    standing_height_m: float
    stride_length_m: float
    swing_clearance_m: float
    legs: tuple[LegSpec, ...]
    foot_radius_m: float = 0.0

    @property
    def leg_names(self) -> tuple[str, ...]:
        """Leg names in column order."""
        return tuple(leg.name for leg in self.legs)


@dataclass(frozen=True)
class IkResult:
    """Result of :meth:`Robot.ik`.

    Attributes:
        joint_angles: (N, 3) joint angles [rad], always finite and within
            the joint limits.
        clamped: (N,) True where the target was unreachable and the leg went
            to (approximately) the nearest reachable point instead.
        num_clamped: number of clamped legs.
    """

    joint_angles: FloatArray
    clamped: BoolArray
    num_clamped: int


def robots_dir() -> Path:
    """The folder of robot descriptions: ``$GAITSTUDIO_ROBOTS`` or the repo's ``robots/``."""
    env = os.environ.get("GAITSTUDIO_ROBOTS")
    if env:
        return Path(env)
    return Path(__file__).resolve().parent.parent / "robots"


def _resolve_yaml_path(name_or_path: str | Path) -> Path:
    """The robot.yaml for a robot name, a folder, or a robot.yaml path."""
    path = Path(name_or_path)
    if path.is_dir():
        return path / "robot.yaml"
    if path.is_file():
        return path
    text = str(name_or_path)
    if "/" not in text and os.sep not in text and not text.endswith((".yaml", ".yml")):
        candidate = robots_dir() / text / "robot.yaml"
        if candidate.is_file():
            return candidate
        known = sorted(p.parent.name for p in robots_dir().glob("*/robot.yaml"))
        raise RobotError(
            f"unknown robot {text!r}: no {candidate}; known robots: {', '.join(known) or 'none'}"
        )
    raise RobotError(f"robot description not found: {text} (expected a folder or a robot.yaml)")


def _urdf_names(urdf: Path, source: str) -> tuple[set[str], dict[str, str], str | None]:
    """Links, joint name -> type, and root link of a URDF file."""
    try:
        root = ET.parse(urdf).getroot()
    except (ET.ParseError, OSError) as exc:
        raise FileFormatError(source, "urdf", f"a readable URDF XML file ({exc})") from None
    links = {el.get("name", "") for el in root.iter("link")}
    joints = {el.get("name", ""): el.get("type", "") for el in root.iter("joint")}
    children = {
        child.get("link", "")
        for child in (el.find("child") for el in root.iter("joint"))
        if child is not None
    }
    roots = sorted(links - children)
    return links, joints, roots[0] if len(roots) == 1 else None


def _number(value: Any, field: str, source: str, doc: YamlDocument, minimum: float) -> float:
    """A finite number >= minimum (bools refused)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise FileFormatError(source, field, "a number", doc.line(field))
    if value < minimum:
        raise FileFormatError(source, field, f"a number >= {minimum}", doc.line(field))
    return float(value)


def _text(value: Any, field: str, source: str, doc: YamlDocument) -> str:
    """A non-empty string."""
    if not isinstance(value, str) or not value.strip():
        raise FileFormatError(source, field, "a non-empty text", doc.line(field))
    return value


def _leg_spec(
    data: Any,
    index: int,
    source: str,
    doc: YamlDocument,
    urdf: tuple[set[str], dict[str, str]],
) -> LegSpec:
    """One validated ``legs[i]`` entry, names checked against the URDF."""
    path = f"legs[{index}]"
    if not isinstance(data, dict):
        raise FileFormatError(
            source, path, "a mapping with keys " + ", ".join(_LEG_KEYS), doc.line(path)
        )
    check_keys(data, _LEG_KEYS, _LEG_KEYS, source, doc, path)
    name = data["name"]
    if isinstance(name, bool) or not isinstance(name, str | int) or not str(name).strip():
        raise FileFormatError(
            source, f"{path}.name", "a leg name (text or integer)", doc.line(f"{path}.name")
        )
    links, joint_types = urdf
    foot = _text(data["foot"], f"{path}.foot", source, doc)
    if foot not in links and foot not in joint_types:
        raise FileFormatError(
            source,
            f"{path}.foot",
            f"a link or joint of the URDF, found {foot!r}",
            doc.line(f"{path}.foot"),
        )
    joints = data["joints"]
    if not isinstance(joints, list) or len(joints) != 3:
        raise FileFormatError(
            source, f"{path}.joints", "a list of 3 URDF joint names", doc.line(f"{path}.joints")
        )
    for j, joint in enumerate(joints):
        field = f"{path}.joints[{j}]"
        _text(joint, field, source, doc)
        if joint not in joint_types:
            raise FileFormatError(
                source, field, f"a joint of the URDF, found {joint!r}", doc.line(field)
            )
        if joint_types[joint] not in _JOINT_TYPES:
            raise FileFormatError(
                source,
                field,
                f"a revolute or prismatic joint, {joint!r} is {joint_types[joint]!r}",
                doc.line(field),
            )
    nominal = data["nominal_foot"]
    field = f"{path}.nominal_foot"
    if not isinstance(nominal, list) or len(nominal) != 2:
        raise FileFormatError(source, field, "[x, y] in metres", doc.line(field))
    xy = tuple(_number(v, f"{field}[{k}]", source, doc, -np.inf) for k, v in enumerate(nominal))
    return LegSpec(str(name), foot, (joints[0], joints[1], joints[2]), (xy[0], xy[1]))


def load_robot_spec(name_or_path: str | Path) -> RobotSpec:
    """Read and validate a robot description.

    Args:
        name_or_path: a robot name in :func:`robots_dir`, a robot folder, or
            the path of a ``robot.yaml``.

    Raises:
        RobotError: the robot cannot be found.
        FileFormatError: the file is invalid (unknown or missing keys, bad
            values, missing URDF, names the URDF does not have).
    """
    yaml_path = _resolve_yaml_path(name_or_path)
    source = str(yaml_path)
    doc = parse_yaml(read_limited(yaml_path, source), source)
    data = doc.data
    if not isinstance(data, dict):
        raise FileFormatError(
            source, "<document>", "a mapping with keys " + ", ".join(_TOP_KEYS), 1
        )
    check_keys(data, _TOP_KEYS, _TOP_REQUIRED, source, doc)
    name = _text(data["name"], "name", source, doc)
    urdf_rel = _text(data["urdf"], "urdf", source, doc)
    urdf_path = (yaml_path.parent / urdf_rel).resolve()
    if not urdf_path.is_file():
        raise FileFormatError(
            source, "urdf", f"an existing URDF file, not found: {urdf_path}", doc.line("urdf")
        )
    links, joint_types, root = _urdf_names(urdf_path, source)
    base_link = _text(data["base_link"], "base_link", source, doc)
    if base_link not in links:
        raise FileFormatError(
            source, "base_link", f"a link of the URDF, found {base_link!r}", doc.line("base_link")
        )
    if root is not None and base_link != root:
        raise FileFormatError(
            source,
            "base_link",
            f"the URDF's root link {root!r}, found {base_link!r}",
            doc.line("base_link"),
        )
    height = _number(data["standing_height"], "standing_height", source, doc, 0.0)
    if height <= 0:
        raise FileFormatError(
            source, "standing_height", "a number > 0", doc.line("standing_height")
        )
    stride = _number(data["stride_length"], "stride_length", source, doc, 0.0)
    clearance = _number(data["swing_clearance"], "swing_clearance", source, doc, 0.0)
    radius = _number(data.get("foot_radius", 0.0), "foot_radius", source, doc, 0.0)
    legs_data = data["legs"]
    if not isinstance(legs_data, list) or not legs_data:
        raise FileFormatError(source, "legs", "a non-empty list of legs", doc.line("legs"))
    legs = tuple(
        _leg_spec(leg, i, source, doc, (links, joint_types)) for i, leg in enumerate(legs_data)
    )
    seen: dict[str, int] = {}
    used: set[str] = set()
    for i, leg in enumerate(legs):
        if leg.name in seen:
            raise FileFormatError(
                source,
                f"legs[{i}].name",
                f"a unique leg name, {leg.name!r} repeats",
                doc.line(f"legs[{i}].name"),
            )
        seen[leg.name] = i
        for j, joint in enumerate(leg.joints):
            if joint in used:
                raise FileFormatError(
                    source,
                    f"legs[{i}].joints[{j}]",
                    f"a joint of one leg only, {joint!r} repeats",
                    doc.line(f"legs[{i}].joints[{j}]"),
                )
            used.add(joint)
    return RobotSpec(
        name=name,
        folder=yaml_path.parent.resolve(),
        urdf_path=urdf_path,
        base_link=base_link,
        standing_height_m=height,
        stride_length_m=stride,
        swing_clearance_m=clearance,
        legs=legs,
        foot_radius_m=radius,
    )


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

    def feet_and_com_contributions(self, joint_angles: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`foot_positions_in_body` and :meth:`leg_com_contributions` of
        the same angles (one pass for planar legs)."""
        if self._constants is None:
            return self.foot_positions_in_body(joint_angles), self.leg_com_contributions(
                joint_angles
            )
        angles = _shaped(joint_angles, self.num_legs, "joint_angles")
        try:
            return planar_feet_and_com(self._constants, angles)
        except NonFiniteError:
            raise RobotError("joint_angles: values must be finite") from None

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
