"""Robot descriptions on disk: ``robot.yaml`` read and validated against its URDF.

A robot folder holds a ``robot.yaml`` (format in ``docs/robot-format.md``)
and its URDF, inside the folder (read and bounded by
:mod:`gaitstudio.robot.urdf_check`, its meshes too). :func:`load_robot_spec`
reads the YAML safely (bounded size, ``yaml_safe``), checks every field
and that the links, joints and frames it names exist in the URDF, and
returns a frozen :class:`RobotSpec`; every error names the file and the
field. Lengths in metres. No Pinocchio here: :class:`gaitstudio.robot.model.Robot`
builds the model from a spec.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gaitstudio.errors import DOCUMENT_FIELD, FileFormatError, RobotError
from gaitstudio.limits import MAX_LEGS
from gaitstudio.package_data import builtin_dir
from gaitstudio.robot.urdf_check import inside_folder, read_urdf
from gaitstudio.yaml_safe import YamlDocument, check_keys, parse_yaml, read_limited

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


def robots_dir() -> Path:
    """The folder of robot descriptions: ``$GAITSTUDIO_ROBOTS``, or the
    built-in ones (the repository's ``robots/``, shipped in a wheel as
    ``gaitstudio/data/robots``: :func:`gaitstudio.package_data.builtin_dir`).

    Raises:
        InstallError: the built-in folder is missing (a broken install).
    """
    env = os.environ.get("GAITSTUDIO_ROBOTS")
    if env:
        return Path(env)
    return builtin_dir("robots")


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
            source, DOCUMENT_FIELD, "a mapping with keys " + ", ".join(_TOP_KEYS), 1
        )
    check_keys(data, _TOP_KEYS, _TOP_REQUIRED, source, doc)
    name = _text(data["name"], "name", source, doc)
    urdf_rel = _text(data["urdf"], "urdf", source, doc)
    folder = yaml_path.parent.resolve()
    urdf_path = (yaml_path.parent / urdf_rel).resolve()
    if not inside_folder(urdf_path, folder):
        raise FileFormatError(
            source, "urdf", f"a URDF inside the robot folder {folder}, found {urdf_rel!r}",
            doc.line("urdf"),
        )  # fmt: skip
    if not urdf_path.is_file():
        raise FileFormatError(
            source, "urdf", f"an existing URDF file, not found: {urdf_path}", doc.line("urdf")
        )
    urdf = read_urdf(urdf_path, folder)
    links, joint_types, root = set(urdf.links), urdf.joints, urdf.root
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
    if len(legs_data) > MAX_LEGS:
        raise FileFormatError(
            source, "legs", f"at most {MAX_LEGS} legs, got {len(legs_data)}", doc.line("legs")
        )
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
        folder=folder,
        urdf_path=urdf_path,
        base_link=base_link,
        standing_height_m=height,
        stride_length_m=stride,
        swing_clearance_m=clearance,
        legs=legs,
        foot_radius_m=radius,
    )


__all__ = ["LegSpec", "RobotSpec", "load_robot_spec", "robots_dir"]
