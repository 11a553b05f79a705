"""Tests of the MuJoCo backend on the Daisy URDF."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.robot.model import Robot
from gaitstudio.sim import physics_kernels
from gaitstudio.sim.backend import BackendState
from gaitstudio.sim.physics import (
    BASE_JOINT,
    MujocoBackend,
    PhysicsError,
    PhysicsParams,
    measured_stability_margin,
    support_polygon_of_contacts,
    tilt_deg,
)

G = 9.81


@pytest.fixture(scope="module")
def stood(robot: Robot) -> tuple[MujocoBackend, BackendState]:
    """A backend that stood for 2 s (after settling) with the standing targets."""
    backend = MujocoBackend(robot)
    state = backend.state()
    for _ in range(2000):
        state = backend.step(robot.standing_joint_angles, 0.001)
    return backend, state


def _rot(wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion w, x, y, z."""
    w, x, y, z = wxyz / np.linalg.norm(wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _roll(deg: float) -> np.ndarray:
    half = math.radians(deg) / 2
    return np.array([math.cos(half), math.sin(half), 0.0, 0.0])


def test_stands_for_two_seconds(robot: Robot, stood: tuple[MujocoBackend, BackendState]) -> None:
    _, s = stood
    assert s.time_s == pytest.approx(2.0)
    assert not s.fell
    assert abs(s.base_position_in_world[2] - robot.spec.standing_height_m) < 0.02
    assert tilt_deg(s.base_wxyz_in_world) < 1.0
    assert s.foot_contacts.all()
    assert s.foot_forces_n.sum() == pytest.approx(robot.mass_kg * G, rel=0.05)
    # Feet are at floor level (contact point = sphere centre - radius).
    np.testing.assert_allclose(s.feet_in_world[:, 2], 0.0, atol=0.004)
    np.testing.assert_allclose(s.joint_angles, robot.standing_joint_angles, atol=0.05)


def test_com_and_feet_agree_with_pinocchio(stood: tuple[MujocoBackend, BackendState]) -> None:
    backend, s = stood
    robot = backend.robot
    rot = _rot(s.base_wxyz_in_world)
    com = s.base_position_in_world + rot @ robot.com_in_body(s.joint_angles)
    assert np.linalg.norm(com - s.com_in_world) < 0.01
    feet = s.base_position_in_world + robot.foot_positions_in_body(s.joint_angles) @ rot.T
    np.testing.assert_allclose(s.feet_in_world, feet, atol=1e-3)  # legs mapped by name


def test_measured_support_polygon_contains_com(stood: tuple[MujocoBackend, BackendState]) -> None:
    _, s = stood
    hull = support_polygon_of_contacts(s)
    assert hull.shape == (6, 2)
    assert measured_stability_margin(s) > 0.2
    lifted = BackendState(**{**s.__dict__, "foot_contacts": np.array([1, 1, 0, 0, 0, 0], bool)})
    assert measured_stability_margin(lifted) == -math.inf


def test_touch_sensors_agree_with_contact_forces(
    stood: tuple[MujocoBackend, BackendState],
) -> None:
    backend, _ = stood
    np.testing.assert_allclose(
        backend.state().foot_forces_n, backend.contact_forces_from_contacts(), rtol=1e-9
    )


def test_lifted_foot_loses_contact_and_the_others_carry_the_weight(robot: Robot) -> None:
    backend = MujocoBackend(robot, PhysicsParams(settle_s=0.3))
    targets = np.array(robot.standing_joint_angles)
    targets[2, 1] -= 0.4  # leg "3" shoulder pitches up: its foot leaves the floor
    for _ in range(400):
        s = backend.step(targets, 0.001)
    assert not s.fell
    np.testing.assert_array_equal(s.foot_contacts, [True, True, False, True, True, True])
    assert s.foot_forces_n[2] == 0.0
    assert s.feet_in_world[2, 2] > 0.02
    assert s.foot_forces_n.sum() == pytest.approx(robot.mass_kg * G, rel=0.05)


def test_joint_targets_map_to_the_named_joint(robot: Robot) -> None:
    backend = MujocoBackend(robot, PhysicsParams(settle_s=0.2))
    targets = np.array(robot.standing_joint_angles)
    targets[2, 2] += 0.3  # leg "3" elbow only
    for _ in range(300):
        s = backend.step(targets, 0.001)
    moved = np.abs(s.joint_angles - robot.standing_joint_angles) > 0.15
    assert moved[2, 2] and moved.sum() == 1


def test_fall_detected_when_tipped(robot: Robot) -> None:
    backend = MujocoBackend(robot, PhysicsParams(settle_s=0.1))
    high = np.array([0.0, 0.0, 1.0])  # nothing near the floor: tilt alone decides
    assert not backend.place_base(high, _roll(20.0)).fell
    assert backend.place_base(high, _roll(45.0)).fell
    assert backend.place_base(high, _roll(0.0)).fell  # latched until reset
    assert not backend.reset(robot.standing_joint_angles).fell


def test_fall_detected_when_the_legs_fold(robot: Robot) -> None:
    backend = MujocoBackend(robot, PhysicsParams(settle_s=0.1))
    folded = np.array(robot.standing_joint_angles)
    folded[:, 1] = -1.4  # shoulders pitch up: the feet leave, the body drops
    first = None
    for _ in range(1500):
        s = backend.step(folded, 0.001)
        if s.fell:
            first = s
            break
    assert first is not None
    # The body box (bottom 0.12 m below the origin) reached the floor before
    # the origin fell below fall_height: the geometric check fired.
    assert first.base_position_in_world[2] > backend.params.fall_height_m
    assert backend.lowest_body_point_z() < 0.0


def test_timestep_and_control_rate(robot: Robot) -> None:
    backend = MujocoBackend(robot, PhysicsParams(timestep_s=0.002, settle_s=0.2))
    assert backend.model.opt.timestep == pytest.approx(0.002)
    assert backend.state().time_s == 0.0
    s = backend.step(robot.standing_joint_angles, 0.01)  # 5 physics steps
    assert s.time_s == pytest.approx(0.01)
    for bad in (0.0001, 0.003, 0.0105):  # not whole multiples of 2 ms: refused, nothing stepped
        with pytest.raises(PhysicsError, match="whole multiple"):
            backend.step(robot.standing_joint_angles, bad)
    assert backend.state().time_s == pytest.approx(0.01)
    assert backend.substeps(0.004) == 2
    for _ in range(200):
        s = backend.step(robot.standing_joint_angles, 0.01)
    assert not s.fell and s.foot_contacts.all()


def test_inputs_validated(robot: Robot) -> None:
    backend = MujocoBackend(robot, PhysicsParams(settle_s=0.0))
    with pytest.raises(PhysicsError):
        backend.step(np.zeros((5, 3)), 0.001)
    with pytest.raises(PhysicsError):
        backend.step(np.full((6, 3), np.nan), 0.001)
    with pytest.raises(PhysicsError):
        backend.step(robot.standing_joint_angles, 0.0)


def test_a_non_finite_target_writes_nothing(robot: Robot) -> None:
    backend = MujocoBackend(robot, PhysicsParams(settle_s=0.0))
    before = backend.data.ctrl.copy()
    targets = np.array(robot.standing_joint_angles) + 0.1
    targets[4, 2] = np.inf
    with pytest.raises(PhysicsError, match="finite"):
        backend.step(targets, 0.001)
    np.testing.assert_array_equal(backend.data.ctrl, before)
    targets[4, 2] = 0.3
    backend.step(targets, 0.001)
    np.testing.assert_array_equal(backend.data.ctrl, targets.ravel())


def test_state_is_mujocos_arrays(robot: Robot) -> None:
    """The compiled read-out against MuJoCo's arrays read by name, mid-stride."""
    backend = MujocoBackend(robot)
    backend.reset(robot.standing_joint_angles)  # the read-out's views survive a reset
    targets = np.array(robot.standing_joint_angles)
    targets[2, 1] -= 0.4  # leg "3" lifted
    targets[4, 0] += 0.1  # and leg "5" turned
    for _ in range(300):
        state = backend.step(targets, 0.001)
    m, d = backend.model, backend.data
    base = m.joint(BASE_JOINT).qposadr[0]
    np.testing.assert_array_equal(state.base_position_in_world, d.qpos[base : base + 3])
    np.testing.assert_array_equal(state.base_wxyz_in_world, d.qpos[base + 3 : base + 7])
    for leg, names in enumerate(np.reshape(robot.joint_names_in_order, (-1, 3))):
        np.testing.assert_array_equal(state.joint_angles[leg], [d.joint(n).qpos[0] for n in names])
    np.testing.assert_allclose(
        state.foot_forces_n, backend.contact_forces_from_contacts(), rtol=0.02, atol=0.5
    )
    threshold = backend.params.contact_force_threshold_n
    z = d.geom_xpos[backend.foot_geoms, 2] - backend.foot_radius_m
    near = z < backend.params.contact_height_m
    assert state.foot_contacts.tolist() == ((state.foot_forces_n > threshold) | near).tolist()
    assert not state.foot_contacts[2] and state.foot_contacts[1]
    np.testing.assert_array_equal(state.feet_in_world[:, 2], z)
    np.testing.assert_array_equal(state.feet_in_world[:, :2], d.geom_xpos[backend.foot_geoms, :2])
    np.testing.assert_array_equal(
        state.com_in_world, d.subtree_com[m.body(robot.spec.base_link).id]
    )
    assert state.time_s == d.time and not state.fell


def _lowest_z_reference(kind: int, size: np.ndarray, centre: np.ndarray, rot: np.ndarray) -> float:
    """Closed-form lowest world z [m] of a MuJoCo primitive (independent of MuJoCo)."""
    rz = rot[2]  # world-z components of the local axes
    r, h = size[0], size[1]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return centre[2] - r
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return centre[2] - abs(rz[2]) * h - r
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return centre[2] - abs(rz[2]) * h - r * math.sqrt(max(1 - rz[2] ** 2, 0.0))
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return centre[2] - float(np.abs(rz) @ size)
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return centre[2] - float(np.linalg.norm(rz * size))
    raise AssertionError(f"no reference for geom type {kind}")


@settings(max_examples=30, deadline=None)
@given(
    height=st.floats(0.0, 0.4),
    quat=st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: sum(v * v for v in q) > 0.05),
)
def test_lowest_body_point_matches_closed_form(
    robot: Robot, height: float, quat: tuple[float, ...]
) -> None:
    """The body-floor check equals the primitives' exact lowest points."""
    backend = _shared_backend(robot)
    backend.place_base(np.array([0.0, 0.0, height]), np.array(quat))
    m, d = backend.model, backend.data
    feet = {m.body(leg.foot).id for leg in robot.spec.legs}
    lows = [
        _lowest_z_reference(
            int(m.geom_type[g]), m.geom_size[g], d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3)
        )
        for g in range(m.ngeom)
        if m.geom_bodyid[g] not in feet and m.geom_bodyid[g] != 0
    ]
    got = backend.lowest_body_point_z()
    if min(lows) < 0:  # exact where it matters (at the floor)
        assert got == pytest.approx(min(lows), abs=1e-6)
    else:  # far from the floor a bounding-sphere lower bound is enough
        assert 0 <= got <= min(lows) + 1e-9


_BACKENDS: dict[int, MujocoBackend] = {}


def _shared_backend(robot: Robot) -> MujocoBackend:
    if id(robot) not in _BACKENDS:
        _BACKENDS[id(robot)] = MujocoBackend(robot, PhysicsParams(settle_s=0.0))
    return _BACKENDS[id(robot)]


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(
        [
            mujoco.mjtGeom.mjGEOM_SPHERE,
            mujoco.mjtGeom.mjGEOM_CAPSULE,
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            mujoco.mjtGeom.mjGEOM_BOX,
            mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        ]
    ),
    size=st.tuples(*[st.floats(0.01, 0.3)] * 3),
    quat=st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: sum(v * v for v in q) > 0.05),
)
def test_reference_lowest_z_matches_sampled_surface(
    kind: mujoco.mjtGeom, size: tuple[float, float, float], quat: tuple[float, ...]
) -> None:
    """The test's closed form equals the minimum over points sampled on the shape."""
    r, h, c = size
    rot = _rot(np.array(quat))
    u = np.linspace(0, 2 * np.pi, 181)
    th, ph = np.meshgrid(u, np.linspace(0, np.pi, 91))
    ball = r * np.stack([np.sin(ph) * np.cos(th), np.sin(ph) * np.sin(th), np.cos(ph)], -1)
    ball = ball.reshape(-1, 3)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        pts = ball
    elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        pts = ball / r * np.array([r, h, c])
    elif kind == mujoco.mjtGeom.mjGEOM_BOX:
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        pts = signs * [r, h, c]
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        pts = np.concatenate([ball + np.array([0, 0, h]), ball - np.array([0, 0, h])])
    else:
        rim = np.stack([r * np.cos(u), r * np.sin(u), np.zeros_like(u)], -1)
        pts = np.concatenate([rim + np.array([0, 0, h]), rim - np.array([0, 0, h])])
    centre = np.array([0.1, -0.2, 0.5])
    sampled = float(np.min((pts @ rot.T)[:, 2])) + centre[2]
    got = _lowest_z_reference(int(kind), np.array([r, h, c]), centre, rot)
    assert got <= sampled + 1e-9  # never above a real surface point
    assert got == pytest.approx(sampled, abs=2e-3 * max(size))


_KINDS = [
    mujoco.mjtGeom.mjGEOM_SPHERE,
    mujoco.mjtGeom.mjGEOM_CAPSULE,
    mujoco.mjtGeom.mjGEOM_CYLINDER,
    mujoco.mjtGeom.mjGEOM_BOX,
    mujoco.mjtGeom.mjGEOM_ELLIPSOID,
]


@settings(max_examples=40, deadline=None)
@given(
    sizes=st.lists(st.tuples(*[st.floats(0.01, 0.3)] * 3), min_size=6, max_size=6),
    quats=st.lists(
        st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: sum(v * v for v in q) > 0.05),
        min_size=6,
        max_size=6,
    ),
    heights=st.lists(st.floats(-0.2, 0.5), min_size=6, max_size=6),
)
def test_lowest_points_kernel_is_the_closed_form(
    sizes: list[tuple[float, float, float]], quats: list[tuple[float, ...]], heights: list[float]
) -> None:
    """Each primitive's lowest point equals the reference; another shape
    (a mesh) gets its bounding-sphere bound, flagged as not exact."""
    kinds = [*(int(k) for k in _KINDS), int(mujoco.mjtGeom.mjGEOM_MESH)]
    # the six geoms sit at scattered rows of a 10-geom model (ids index the
    # model's arrays; kinds, sizes and bounds are per checked geom)
    ids = np.array([7, 2, 9, 0, 4, 5], dtype=np.int64)
    xpos = np.full((10, 3), 99.0)
    xmat = np.tile(np.eye(3).ravel(), (10, 1))
    rots = [_rot(np.array(q)) for q in quats]
    for n, g in enumerate(ids):
        xpos[g] = [0.1 * n, -0.05, heights[n]]
        xmat[g] = rots[n].ravel()
    size = np.array(sizes)
    rbound = np.linalg.norm(size, axis=1) + 0.01
    low, exact, lowest = physics_kernels.lowest_points(
        xpos, xmat, ids, np.array(kinds, np.int64), size, rbound
    )
    assert lowest == low.min()
    for n, kind in enumerate(kinds[:5]):
        assert exact[n]
        want = _lowest_z_reference(kind, size[n], xpos[ids[n]], rots[n])
        assert low[n] == pytest.approx(want)
    assert not exact[5] and low[5] == pytest.approx(xpos[ids[5], 2] - rbound[5])


def test_a_mesh_below_the_floor_is_measured_exactly(robot: Robot) -> None:
    """Shapes without a closed form (meshes) get MuJoCo's exact geom-floor
    distance when their bounding sphere reaches the floor: here every checked
    geom is treated as such a shape, and the result is still the primitives'
    exact lowest point."""
    backend = MujocoBackend(robot, PhysicsParams(settle_s=0.0))
    backend._check_kinds = np.full_like(backend._check_kinds, int(mujoco.mjtGeom.mjGEOM_MESH))
    reference = _shared_backend(robot)
    for height in (0.02, 0.05):
        for b in (backend, reference):
            b.place_base(np.array([0.0, 0.0, height]), _roll(20.0))
        exact = reference.lowest_body_point_z()
        assert exact < 0  # some geom reaches below the floor
        assert backend.lowest_body_point_z() == pytest.approx(exact, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    forces=st.lists(st.floats(0.0, 50.0), min_size=6, max_size=6),
    heights=st.lists(st.floats(-0.003, 0.003), min_size=6, max_size=6),
    threshold=st.floats(0.0, 5.0),
    height=st.floats(0.0, 0.002),
)
def test_a_foot_is_in_contact_by_force_or_by_height(
    forces: list[float], heights: list[float], threshold: float, height: float
) -> None:
    """``measure``'s contact rule on made-up MuJoCo arrays: a foot touches
    when its normal force is above the threshold [N] or its contact point
    (sphere centre minus radius) is below the height [m] above z = 0."""
    n, radius = 6, 0.02
    geom_xpos = np.zeros((n, 3))
    geom_xpos[:, 0] = np.arange(n)
    geom_xpos[:, 2] = np.array(heights) + radius
    args = (
        np.zeros(7 + 3 * n), np.array(forces), geom_xpos, np.zeros((2, 9)), np.zeros((2, 3)),
        0, np.arange(7, 7 + 3 * n), np.arange(n), np.arange(n), 1, radius,
        np.array([threshold, height]),
    )  # fmt: skip
    _, _, _, feet, got_forces, contacts, _, _ = physics_kernels.measure(*args)
    np.testing.assert_array_equal(got_forces, forces)
    np.testing.assert_allclose(feet[:, 2], heights, atol=1e-12)
    expected = (np.array(forces) > threshold) | (feet[:, 2] < height)
    assert contacts.tolist() == expected.tolist()


def test_contact_tolerances_are_within_the_controllers(robot: Robot) -> None:
    """Issue 21's one support rule: no backend counts a foot as touching
    higher above the floor than the controller counts it as support."""
    from gaitstudio.control.stance_evaluator import GROUND_TOL_M
    from gaitstudio.sim.backend import KinematicBackend

    assert 0.0 < PhysicsParams().contact_height_m <= GROUND_TOL_M
    assert 0.0 < KinematicBackend(robot).contact_tol_m <= GROUND_TOL_M
