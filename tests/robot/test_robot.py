"""Tests of gaitstudio.robot.model: spec loading, mass properties, FK, IK, clamping."""

from __future__ import annotations

import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from gaitstudio.errors import RobotError
from gaitstudio.robot.model import IkResult, Robot, load_robot_spec

DAISY_DIR = Path(__file__).resolve().parents[2] / "robots" / "daisy"
STRIDE_HALF = 0.07  # [m] half of robot.yaml's stride_length 0.14
FAST = settings(max_examples=150, deadline=None)


# ---------------------------------------------------------------- URDF by hand


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _floats(text: str | None, default: str = "0 0 0") -> np.ndarray:
    return np.array([float(v) for v in (text or default).split()])


def _urdf_link_poses(urdf: Path, angles: dict[str, float]) -> tuple[dict, dict]:
    """Own FK from the URDF XML: link -> (R, p) in the base frame; link -> (mass, com local)."""
    root = ET.parse(urdf).getroot()
    inertials = {}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        origin = inertial.find("origin")
        inertials[link.get("name")] = (
            float(inertial.find("mass").get("value")),
            _floats(origin.get("xyz") if origin is not None else None),
        )
    joints = {j.find("child").get("link"): j for j in root.iter("joint")}
    poses: dict[str, tuple[np.ndarray, np.ndarray]] = {"base_link": (np.eye(3), np.zeros(3))}

    def pose(link: str) -> tuple[np.ndarray, np.ndarray]:
        if link not in poses:
            joint = joints[link]
            r_parent, p_parent = pose(joint.find("parent").get("link"))
            origin = joint.find("origin")
            r_o = _rpy(*_floats(origin.get("rpy")))
            p_o = _floats(origin.get("xyz"))
            rot = r_parent @ r_o
            if joint.get("type") == "revolute":
                axis = _floats(joint.find("axis").get("xyz"))
                rot = rot @ _axis_angle(axis, angles[joint.get("name")])
            poses[link] = (rot, p_parent + r_parent @ p_o)
        return poses[link]

    for link in inertials:
        pose(link)
    return poses, inertials


def _angles_dict(robot: Robot, joint_angles: np.ndarray) -> dict[str, float]:
    return dict(zip(robot.joint_names_in_order, joint_angles.ravel().tolist(), strict=True))


# ---------------------------------------------------------------- mass and COM


def test_total_mass_is_21_kg_and_matches_urdf(robot: Robot) -> None:
    root = ET.parse(DAISY_DIR / "daisy.urdf").getroot()
    urdf_mass = sum(float(m.get("value")) for m in root.iter("mass"))
    assert robot.mass_kg == pytest.approx(21.0, abs=0.1)
    assert robot.mass_kg == pytest.approx(urdf_mass, rel=1e-12)


angles_strategy = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=18, max_size=18).map(
    lambda v: np.array(v).reshape(6, 3)
)


def _in_limits(robot: Robot, unit: np.ndarray) -> np.ndarray:
    """Map values in [-1, 1] onto the joint ranges."""
    return robot.joint_lower + (unit + 1.0) / 2.0 * (robot.joint_upper - robot.joint_lower)


@FAST
@given(unit=angles_strategy)
def test_com_and_feet_match_hand_fk_of_urdf(robot: Robot, unit: np.ndarray) -> None:
    q = _in_limits(robot, unit)
    poses, inertials = _urdf_link_poses(DAISY_DIR / "daisy.urdf", _angles_dict(robot, q))
    weighted = sum(m * (poses[name][1] + poses[name][0] @ c) for name, (m, c) in inertials.items())
    total = sum(m for m, _ in inertials.values())
    np.testing.assert_allclose(robot.com_in_body(q), weighted / total, atol=1e-12)
    feet = np.array([poses[f"L{i}_foot"][1] for i in range(1, 7)]) - [0, 0, 0.02]
    np.testing.assert_allclose(robot.foot_positions_in_body(q), feet, atol=1e-12)
    # per-leg contributions: the leg's four links, mass-weighted
    for i, contribution in enumerate(robot.leg_com_contributions(q), start=1):
        links = [f"L{i}_{part}" for part in ("hip", "thigh", "shin", "foot")]
        hand = sum(inertials[k][0] * (poses[k][1] + poses[k][0] @ inertials[k][1]) for k in links)
        np.testing.assert_allclose(contribution, hand, atol=1e-12)


@FAST
@given(unit=angles_strategy)
def test_leg_contributions_add_up_to_pinocchio_com(robot: Robot, unit: np.ndarray) -> None:
    q = _in_limits(robot, unit)
    total = robot.base_com_contribution + robot.leg_com_contributions(q).sum(axis=0)
    data = robot.model.createData()
    com = pin.centerOfMass(robot.model, data, robot.q_from_joint_angles(q))
    np.testing.assert_allclose(total, robot.mass_kg * com, atol=1e-12)
    np.testing.assert_allclose(robot.com_in_body(q), com, atol=1e-12)


def test_standing_pose_is_mirror_symmetric(robot: Robot) -> None:
    q = robot.standing_joint_angles
    assert abs(robot.com_in_body(q)[1]) < 1e-9
    # left/right pairs (1,2), (3,4), (5,6) have equal angles (mirrored J1 axes)
    np.testing.assert_allclose(q[0::2], q[1::2], atol=1e-9)
    feet = robot.foot_positions_in_body(q)
    np.testing.assert_allclose(feet, robot.nominal_feet_in_body, atol=1e-9)
    np.testing.assert_allclose(feet[1::2], feet[0::2] * [1, -1, 1], atol=1e-9)


@FAST
@given(unit=angles_strategy)
def test_equal_angles_give_mirrored_left_and_right_legs(robot: Robot, unit: np.ndarray) -> None:
    q = _in_limits(robot, unit)
    q[1::2] = q[0::2]
    feet = robot.foot_positions_in_body(q)
    np.testing.assert_allclose(feet[1::2], feet[0::2] * [1, -1, 1], atol=1e-12)
    contributions = robot.leg_com_contributions(q)
    np.testing.assert_allclose(contributions[1::2], contributions[0::2] * [1, -1, 1], atol=1e-12)


# ---------------------------------------------------------------- IK


def _workspace_targets(
    robot: Robot, dx: np.ndarray, height: np.ndarray, body: np.ndarray | None = None
) -> np.ndarray:
    """Feet at nominal x + dx (stride), z up to 0.08 above ground, body moved by ``body``."""
    feet = robot.nominal_feet_in_body.copy()
    feet[:, 0] += dx
    feet[:, 2] += height
    if body is not None:
        feet[:, :2] -= body
    return feet


workspace = st.tuples(
    st.lists(st.floats(-STRIDE_HALF, STRIDE_HALF), min_size=6, max_size=6),
    st.lists(st.floats(0.0, 0.08), min_size=6, max_size=6),
    # body offsets up to 0.014 m per axis (<= 0.02 m): the whole stride stays reachable
    st.tuples(st.floats(-0.014, 0.014), st.floats(-0.014, 0.014)),
).map(lambda t: (np.array(t[0]), np.array(t[1]), np.array(t[2])))


@FAST
@given(w=workspace)
def test_fk_of_ik_is_identity_over_gait_workspace(robot: Robot, w: tuple) -> None:
    feet = _workspace_targets(robot, *w)
    result = robot.ik(feet)
    assert isinstance(result, IkResult)
    assert result.num_clamped == 0 and not result.clamped.any()
    np.testing.assert_allclose(robot.foot_positions_in_body(result.joint_angles), feet, atol=1e-6)
    assert (result.joint_angles >= robot.joint_lower).all()
    assert (result.joint_angles <= robot.joint_upper).all()


@FAST
@given(w=workspace)
def test_closed_form_agrees_with_numerical_ik(robot: Robot, w: tuple) -> None:
    feet = _workspace_targets(robot, *w)
    closed = robot.ik(feet)
    numerical = robot.ik_numerical(feet, seed=robot.standing_joint_angles)
    assert not numerical.clamped.any()
    np.testing.assert_allclose(numerical.joint_angles, closed.joint_angles, atol=1e-6)


@FAST
@given(w=workspace)
def test_ik_picks_knee_up_branch(robot: Robot, w: tuple) -> None:
    feet = _workspace_targets(robot, *w)
    q = robot.ik(feet).joint_angles
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_from_joint_angles(q))
    for leg, foot in zip(robot.spec.legs, feet + np.array([0, 0, 0.02]), strict=True):
        hip = data.oMi[robot.model.getJointId(leg.joints[1])].translation
        knee = data.oMi[robot.model.getJointId(leg.joints[2])].translation
        t = np.dot(knee - hip, foot - hip) / np.dot(foot - hip, foot - hip)
        line_point = hip + t * (foot - hip)
        assert knee[2] > line_point[2] + 0.01


def test_standing_knee_is_bent_upward(robot: Robot) -> None:
    # J3 > 0 bends the shin down from the thigh: the knee-up branch of this URDF
    assert (robot.standing_joint_angles[:, 2] > 0.3).all()
    np.testing.assert_allclose(robot.joint_lower[:, 0], -1.2)
    np.testing.assert_allclose(robot.joint_upper[:, 0], 1.2)


def test_far_target_keeps_its_height_nearer_the_yaw_axis(robot: Robot) -> None:
    """A target too far away, at a height the leg reaches: the foot keeps
    the target's height and comes in along the horizontal line from the
    yaw axis to the target, to the farthest point in reach (1 mm nearer is
    reachable, 1 mm farther is not). A foot meant to be on the ground stays
    on it (issue 21: clamped toward the shoulder, the front feet of hind ->
    quadruped hung above the ground and the transition deadlocked)."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.q_from_joint_angles(robot.standing_joint_angles))
    feet = robot.nominal_feet_in_body.copy()
    axes = np.empty_like(feet)
    for i, leg in enumerate(robot.spec.legs):
        hip = np.array(data.oMi[robot.model.getJointId(leg.joints[1])].translation)
        axes[i] = data.oMi[robot.model.getJointId(leg.joints[0])].translation
        direction = feet[i] + [0, 0, 0.02] - hip
        direction /= np.linalg.norm(direction)
        feet[i] = hip + 1.2 * direction - [0, 0, 0.02]
    result = robot.ik(feet)
    assert result.clamped.all() and result.num_clamped == 6
    reached = robot.foot_positions_in_body(result.joint_angles)
    np.testing.assert_allclose(reached[:, 2], feet[:, 2], atol=1e-9)
    for i in range(robot.num_legs):
        line = (feet[i] - axes[i])[:2] / np.linalg.norm((feet[i] - axes[i])[:2])
        out = reached[i, :2] - axes[i, :2]
        assert abs(line[0] * out[1] - line[1] * out[0]) < 1e-9 and out @ line > 0
        assert np.linalg.norm(reached[i] - axes[i]) < np.linalg.norm(feet[i] - axes[i])
        for step, clamped in ((-1e-3, False), (1e-3, True)):
            probe = feet.copy()
            probe[i] = reached[i] + step * np.append(line, 0.0)
            assert robot.ik(probe).clamped[i] == clamped, (i, step)


_GRID: dict[int, np.ndarray] = {}


def _grid_min_distance(robot: Robot, leg: int, target: np.ndarray) -> float:
    """Brute force: distance from target to the nearest of a grid of reachable feet."""
    if not _GRID:
        axes = [np.linspace(robot.joint_lower[0, k], robot.joint_upper[0, k], 21) for k in range(3)]
        grid = np.stack(np.meshgrid(*axes), axis=-1).reshape(-1, 3)
        feet = np.array([robot.foot_positions_in_body(np.tile(g, (6, 1))) for g in grid])
        _GRID.update({i: feet[:, i] for i in range(6)})
    return float(np.linalg.norm(_GRID[leg] - target, axis=1).min())


MOUNTS = {
    0: (30, 0.2375),
    1: (-30, 0.2375),
    2: (90, 0.1875),
    3: (-90, 0.1875),
    4: (150, 0.2375),
    5: (-150, 0.2375),
}


@settings(max_examples=60, deadline=None)
@given(
    leg=st.integers(0, 5),
    yaw=st.floats(-1.5, 1.5),
    radius=st.floats(0.0, 1.5),
    height=st.floats(-1.2, 0.8),
)
# far and low: the point at its height needs the thigh past its limit (CI, stop 34)
@example(leg=0, yaw=0.0, radius=1.0, height=-0.5625)
def test_any_target_in_front_clamps_to_its_height_or_about_the_nearest_point(
    robot: Robot, leg: int, yaw: float, radius: float, height: float
) -> None:
    """Targets anywhere in front of the mount (yaw a bit past its limits)."""
    a, r = MOUNTS[leg]
    a = math.radians(a)
    target = np.array(
        [
            r * math.cos(a) + radius * math.cos(a + yaw),
            r * math.sin(a) + radius * math.sin(a + yaw),
            -0.1 + height,
        ]
    )
    feet = robot.nominal_feet_in_body.copy()
    feet[leg] = target
    result = robot.ik(feet)
    q = result.joint_angles
    assert np.isfinite(q).all()
    assert (q >= robot.joint_lower - 1e-12).all() and (q <= robot.joint_upper + 1e-12).all()
    reached = robot.foot_positions_in_body(q)[leg]
    error = float(np.linalg.norm(reached - target))
    if not result.clamped[leg]:
        assert error < 1e-6
    else:
        assert error > 1e-9
        # a target too far away keeps its height: the foot is then the
        # farthest reachable point at that height in the leg's plane, the
        # target farther out (1 mm farther is clamped); any other clamp (too
        # near, past a joint limit) is roughly the nearest reachable point
        # (within 3 cm of a brute-force grid search)
        farthest_at_height = False
        if abs(reached[2] - target[2]) < 1e-9:
            out = reached[:2] - np.array([r * math.cos(a), r * math.sin(a)])
            probe = feet.copy()
            probe[leg] = reached + np.append(1e-3 * out / np.linalg.norm(out), 0.0)
            farthest_at_height = bool(
                out @ (target[:2] - reached[:2]) > 0 and robot.ik(probe).clamped[leg]
            )
        assert farthest_at_height or error <= _grid_min_distance(robot, leg, target) + 0.03


def test_target_at_shoulder_and_behind_mount_do_not_nan(robot: Robot) -> None:
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.q_from_joint_angles(robot.standing_joint_angles))
    feet = np.array(
        [data.oMi[robot.model.getJointId(leg.joints[1])].translation for leg in robot.spec.legs]
    ) - [0, 0, 0.02]
    feet[1] = [0.0, 0.0, -0.21]  # body centre: behind leg 2's mount, yaw clamps
    result = robot.ik(feet)
    assert np.isfinite(result.joint_angles).all() and result.clamped.all()


def test_bad_inputs_raise_robot_error(robot: Robot) -> None:
    with pytest.raises(RobotError, match="shape"):
        robot.ik(np.zeros((5, 3)))
    bad = robot.nominal_feet_in_body.copy()
    bad[2, 1] = np.nan
    with pytest.raises(RobotError, match="finite"):
        robot.ik(bad)
    angles = robot.standing_joint_angles.copy()
    angles[0, 0] = np.inf
    with pytest.raises(RobotError, match="finite"):
        robot.com_in_body(angles)
    with pytest.raises(RobotError, match="quaternion"):
        robot.q_from_joint_angles(robot.standing_joint_angles, base_xyzw=(0, 0, 0, 0))


def test_q_layout_and_base_pose(robot: Robot) -> None:
    q_angles = robot.standing_joint_angles + 0.05
    yaw = 0.4
    quat = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    q = robot.q_from_joint_angles(q_angles, base_position=(1.0, -2.0, 0.3), base_xyzw=quat)
    np.testing.assert_array_equal(robot.joint_angles_from_q(q), q_angles)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    rot = _rpy(0, 0, yaw)
    for i, leg in enumerate(robot.spec.legs):
        world = data.oMf[robot.model.getFrameId(leg.foot)].translation
        body = robot.foot_positions_in_body(q_angles)[i] + [0, 0, 0.02]
        np.testing.assert_allclose(world, rot @ body + [1.0, -2.0, 0.3], atol=1e-12)
    assert robot.joint_names_in_order[:3] == ("L1_J1_base", "L1_J2_shoulder", "L1_J3_elbow")
    assert len(robot.joint_names_in_order) == 18


# ---------------------------------------------------------------- numerical path


def test_non_planar_leg_uses_numerical_ik(tmp_path: Path) -> None:
    folder = tmp_path / "sideways"
    shutil.copytree(DAISY_DIR, folder)
    urdf = folder / "daisy.urdf"
    text = urdf.read_text()
    # feet 4 cm out of the leg plane (DAISY.md mentions this offset): no closed form
    text = text.replace(
        '<origin xyz="0.325 0 0" rpy="0 0 0"/>\n  </joint>',
        '<origin xyz="0.325 0.04 0" rpy="0 0 0"/>\n  </joint>',
    )
    urdf.write_text(text)
    robot = Robot(load_robot_spec(folder))
    assert not robot.uses_closed_form
    np.testing.assert_allclose(
        robot.foot_positions_in_body(robot.standing_joint_angles),
        robot.nominal_feet_in_body,
        atol=1e-6,
    )
    feet = _workspace_targets(robot, np.full(6, 0.05), np.full(6, 0.06))
    result = robot.ik(feet)
    assert result.num_clamped == 0
    np.testing.assert_allclose(robot.foot_positions_in_body(result.joint_angles), feet, atol=1e-6)
    far = robot.ik(feet * [3, 3, 1])
    assert far.clamped.all() and np.isfinite(far.joint_angles).all()


def test_unreachable_nominal_foot_is_refused(tmp_path: Path) -> None:
    folder = tmp_path / "far"
    shutil.copytree(DAISY_DIR, folder)
    path = folder / "robot.yaml"
    text = path.read_text()
    assert "nominal_foot: [0.55, 0.50]" in text
    path.write_text(text.replace("nominal_foot: [0.55, 0.50]", "nominal_foot: [1.55, 0.55]", 1))
    with pytest.raises(RobotError, match=r"leg\(s\) 1 is out of reach"):
        Robot(load_robot_spec(path))


def test_joint_outside_every_leg_is_refused(tmp_path: Path) -> None:
    folder = tmp_path / "tail"
    shutil.copytree(DAISY_DIR, folder)
    urdf = folder / "daisy.urdf"
    tail = (
        '  <link name="tail"><inertial><mass value="0.1"/>'
        '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>\n'
        '  <joint name="tail_joint" type="revolute"><parent link="base_link"/><child link="tail"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
        "</robot>"
    )
    urdf.write_text(urdf.read_text().replace("</robot>", tail))
    with pytest.raises(RobotError, match="tail_joint"):
        Robot(load_robot_spec(folder))


def test_tilted_mounts_keep_closed_form_exact(tmp_path: Path) -> None:
    """Yaw axes tilted off body z: the general (non-vertical) closed-form path."""
    folder = tmp_path / "tilted"
    shutil.copytree(DAISY_DIR, folder)
    urdf = folder / "daisy.urdf"
    text = urdf.read_text().replace('-0.1" rpy="0 0 ', '-0.1" rpy="0.15 -0.1 ')
    assert text.count('rpy="0.15 -0.1 ') == 6
    urdf.write_text(text)
    robot = Robot(load_robot_spec(folder))
    assert robot.uses_closed_form
    rng = np.random.default_rng(3)
    data = robot.model.createData()
    for _ in range(20):
        feet = _workspace_targets(robot, rng.uniform(-0.05, 0.05, 6), rng.uniform(0, 0.06, 6))
        result = robot.ik(feet)
        assert result.num_clamped == 0
        q = result.joint_angles
        np.testing.assert_allclose(robot.foot_positions_in_body(q), feet, atol=1e-9)
        pin_q = robot.q_from_joint_angles(q)
        com = pin.centerOfMass(robot.model, data, pin_q)
        np.testing.assert_allclose(robot.com_in_body(q), com, atol=1e-12)
        pin.framesForwardKinematics(robot.model, data, pin_q)
        for i, leg in enumerate(robot.spec.legs):
            foot = data.oMf[robot.model.getFrameId(leg.foot)].translation - [0, 0, 0.02]
            np.testing.assert_allclose(feet[i], foot, atol=1e-9)
