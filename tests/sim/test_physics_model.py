"""Tests of the MuJoCo model built from the robot's URDF (physics_model.py)."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from gaitstudio.errors import RobotError
from gaitstudio.robot.model import Robot
from gaitstudio.sim.physics_model import (
    BASE_JOINT,
    FLOOR_GEOM,
    TOUCH_SUFFIX,
    PhysicsError,
    PhysicsParams,
    build_model,
    foot_links,
)


def test_model_compiles_with_actuators_limits_and_feet_only_collision(robot: Robot) -> None:
    m = build_model(robot, PhysicsParams())
    assert m.nu == 18
    assert m.opt.timestep == pytest.approx(0.001)
    assert m.joint(BASE_JOINT).type == mujoco.mjtJoint.mjJNT_FREE
    for i, name in enumerate(robot.joint_names_in_order):
        assert m.actuator(i).name == f"act_{name}"
        assert m.actuator_trnid[i, 0] == m.joint(name).id
    # URDF efforts (J1 20, J2 40, J3 20 N m) became force limits.
    np.testing.assert_allclose(m.actuator_forcerange[:3], [[-20, 20], [-40, 40], [-20, 20]])
    assert np.all(m.actuator_forcelimited == 1)
    # Only the feet can collide, and only with the floor.
    floor = m.geom(FLOOR_GEOM).id
    feet = {m.body(leg.foot).id for leg in robot.spec.legs}
    for g in range(m.ngeom):
        if g == floor:
            continue
        hits_floor = (m.geom_contype[g] & m.geom_conaffinity[floor]) or (
            m.geom_contype[floor] & m.geom_conaffinity[g]
        )
        assert bool(hits_floor) == (m.geom_bodyid[g] in feet), m.geom(g).name
        assert not (m.geom_contype[g] & m.geom_conaffinity[g])  # feet never hit feet
    assert m.geom(floor).friction[0] == pytest.approx(1.0)
    assert all(m.geom(g).name for g in range(m.ngeom))
    assert float(m.body_subtreemass[m.body(robot.spec.base_link).id]) == pytest.approx(
        robot.mass_kg
    )


def test_every_foot_has_a_touch_sensor_in_leg_order(robot: Robot) -> None:
    m = build_model(robot)
    feet = foot_links(robot)
    assert feet == [leg.foot for leg in robot.spec.legs]
    assert m.nsensor == len(feet)
    for i, foot in enumerate(feet):
        sensor = m.sensor(i)
        assert sensor.name == f"{foot}{TOUCH_SUFFIX}"
        assert m.sensor_type[i] == mujoco.mjtSensor.mjSENS_TOUCH
        site = m.sensor_objid[i]
        assert m.site_bodyid[site] == m.body(foot).id


def test_timestep_and_gains_follow_the_params(robot: Robot) -> None:
    m = build_model(robot, PhysicsParams(timestep_s=0.002, kp=(100.0, 200.0, 300.0)))
    assert m.opt.timestep == pytest.approx(0.002)
    # a position actuator's gain is kp, its bias -kp on the joint position
    np.testing.assert_allclose(m.actuator_gainprm[:6, 0], [100, 200, 300, 100, 200, 300])
    np.testing.assert_allclose(m.actuator_biasprm[:3, 1], [-100, -200, -300])


@pytest.mark.parametrize(
    "change",
    [
        {"timestep_s": 0.0},
        {"timestep_s": float("nan")},
        {"kp": (1.0, -2.0, 3.0)},
        {"kp": (1.0, 2.0)},
        {"dampratio": -1.0},
        {"friction": 0.0},
        {"armature": -0.1},
        {"settle_s": float("inf")},
        {"body_check_period_s": -0.001},
        {"foot_radius_m": 0.0},
    ],
)
def test_bad_params_are_refused_by_name(change: dict[str, object]) -> None:
    (name,) = change
    with pytest.raises(PhysicsError, match=re.escape(f"PhysicsParams.{name}")):
        PhysicsParams(**change)  # type: ignore[arg-type]


def test_a_missing_urdf_or_foot_link_is_named(robot: Robot, tmp_path: Path) -> None:
    missing = tmp_path / "nowhere.urdf"
    gone = SimpleNamespace(spec=dataclasses.replace(robot.spec, urdf_path=missing))
    with pytest.raises(RobotError, match=re.escape(str(missing))):
        build_model(gone)  # type: ignore[arg-type]
    foot = robot.spec.legs[0].foot
    text = Path(robot.spec.urdf_path).read_text().replace(f'"{foot}"', '"renamed_foot"')
    urdf = tmp_path / "renamed.urdf"
    urdf.write_text(text)
    renamed = SimpleNamespace(
        spec=dataclasses.replace(robot.spec, urdf_path=urdf),
        joint_names_in_order=robot.joint_names_in_order,
    )
    with pytest.raises(RobotError, match=re.escape(f"renamed.urdf has no foot link '{foot}'")):
        build_model(renamed)  # type: ignore[arg-type]
