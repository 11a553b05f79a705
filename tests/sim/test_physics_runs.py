"""Headless physics runs (MuJoCo) against the kinematic ones (issue 4).

In physics the support polygon is the one of the *measured* contacts (feet
carrying more than 0.5 N or within 1 mm of the floor) and the COM is MuJoCo's. A position-controlled
robot standing on three stretched legs rocks a little when a foot lands
later than its target says (actuator lag, compliance), so a few ticks can
have the measured COM outside the measured contacts although the
controller's model is stable; the controller then keeps the other legs down
until the landing is measured (``GaitController.observe``). These tests
bound those ticks (see MAX_UNSTABLE_FRACTION) and require no fall.
"""

from __future__ import annotations

import itertools

import pytest

from gaitstudio.robot.model import Robot
from gaitstudio.sim.runner import RunConfig, run

GAITS = ("tripod", "wave", "tetrapod", "quadruped", "hind")
#: of all ticks, measured COM outside measured contacts (measured at the
#: default gains, 2026-12-18: 0 in four gaits, 9 of 10000 in hind)
MAX_UNSTABLE_FRACTION = 0.001
#: around a transition the body rocks more (measured 2026-12-18: 162 ticks
#: over the 40 runs, worst quadruped -> wave at 0.75: 35 of 5307 ticks =
#: 0.66 %); none falls
MAX_TRANSITION_UNSTABLE_FRACTION = 0.02
#: known exceptions, each with the run's own bound (none since physics
#: controllers search with a 2 cm margin, ControllerParams.for_physics,
#: 2026-12-25, sixth stop: over the 40 runs of this set no tick has the
#: COM outside, where with 5 mm hind -> tripod at phase 0.75 had 149 of
#: 6340 ticks, and certify's 180 physics runs have none, 4 runs before)
KNOWN_ROCKING: dict[tuple[str, str, float], float] = {}


@pytest.mark.parametrize("name", GAITS)
def test_physics_gait_walks_like_the_kinematic_one(robot: Robot, library: dict, name: str) -> None:
    gait = library[name]
    duration = max(10.0, 5.0 * gait.period_s)
    kin = run(RunConfig(gait=name, duration_s=duration), robot=robot, gaits=(gait, None))
    phy = run(
        RunConfig(gait=name, duration_s=duration, physics=True), robot=robot, gaits=(gait, None)
    )
    info = phy.as_json_dict()
    assert info["mode"] == "physics"
    assert not phy.fell, info
    # after the start-up: hind's first 2.5 s take its body 0.28 m back, to
    # its home over the legs it walks on (BodyParams.home_shift)
    start = round(2.5 / 0.001)
    walked = [float(r.trace.base_x_m[-1] - r.trace.base_x_m[start]) for r in (kin, phy)]
    assert walked[1] >= 0.5 * walked[0] > 0, (walked, info)
    assert phy.unstable_steps <= MAX_UNSTABLE_FRACTION * duration / 0.001, info


@pytest.mark.slow
@pytest.mark.parametrize(("src", "dst"), list(itertools.permutations(GAITS, 2)))
def test_physics_transitions_do_not_fall(robot: Robot, library: dict, src: str, dst: str) -> None:
    a, b = library[src], library[dst]
    for phase in (0.25, 0.75):
        at = a.period_s * (1.0 + phase)
        cfg = RunConfig(
            gait=src,
            to=dst,
            at_s=at,
            duration_s=at + 3.0 * b.period_s + 4.0,
            physics=True,
            stop_after_coupled_s=0.5 * b.period_s,
        )
        result = run(cfg, robot=robot, gaits=(a, b))
        info = result.as_json_dict()
        assert not result.fell, (phase, info)
        bound = KNOWN_ROCKING.get((src, dst, phase), MAX_TRANSITION_UNSTABLE_FRACTION)
        assert result.unstable_steps <= bound * len(result.trace.time_s), info
        assert result.transition is not None and result.transition.coupled, (phase, info)


def _without_times(data: dict) -> dict:
    return {k: v for k, v in data.items() if k != "step_time_us"}


def test_hind_to_pentapod_at_a_third_of_the_cycle_couples(robot: Robot, library: dict) -> None:
    """Physics hind -> pentapod at phase 1/3 (8.171 s, lambda 2) locked
    while a home shift was tried for every raised leg (2026-12-25): the COM
    pinned at the search margin, the reach of the front feet still to land
    scaled the near-edge target 0.27 m forward, outside the feet down, and
    neither body nor legs could move. With the shift for hind alone it
    couples within 3 periods (a rule binding such a target by the feet down
    was tried for it, and dropped: 4 -> 8 physics runs outside). Since
    physics searches with a 2 cm margin it locked again, the margin pinned
    and the search taking the mask of raised leg 1 alone, which moves
    nothing (80 % stoppage); it couples since such a candidate counts as
    "no leg moves" (the test fails without that rule, 2026-12-25)."""
    result = run(
        RunConfig(gait="hind", to="pentapod", at_s=8.171, duration_s=16.671, lam=2.0,
                  physics=True, stop_after_coupled_s=0.5),
        robot=robot, gaits=(library["hind"], library["pentapod"]),
    )  # fmt: skip
    assert not result.fell
    status = result.transition
    assert status is not None and status.coupled and status.coupled_after_s is not None
    assert status.coupled_after_s <= 3 * library["pentapod"].period_s


def test_seed_pushes_the_physics_start_reproducibly(robot: Robot) -> None:
    """``run --physics --seed S``: the settled robot is pushed at the start
    by a velocity drawn from S; the same seed gives the same run, another
    seed another run, no seed the nominal start (no push)."""
    import numpy as np

    from gaitstudio.sim.physics import MujocoBackend, PhysicsParams

    def push(seed: int | None) -> np.ndarray:
        backend = MujocoBackend(robot, seed=seed)
        backend.reset(robot.standing_joint_angles)
        return np.array(backend.data.qvel[:6])

    assert np.array_equal(push(7), push(7))
    assert not np.allclose(push(7), push(8))
    nominal = push(None)
    assert np.abs(nominal).max() < 1e-3  # settled, at rest
    assert 0 < np.hypot(*push(7)[:2]) <= PhysicsParams().push_speed_mps + 1e-12

    def result(seed: int | None) -> dict:
        config = RunConfig(gait="tripod", duration_s=1.5, physics=True, seed=seed)
        return _without_times(run(config, robot=robot).as_json_dict())

    a, again, other, none = result(1), result(1), result(2), result(None)
    assert a == again
    assert a["seed"] == 1 and none["seed"] is None
    assert not a["fell"] and not other["fell"]
    for x, y in ((a, other), (a, none)):
        differ = {k for k in ("distance_m", "min_stability_margin_m") if x[k] != y[k]}
        assert differ, (x, y)


def test_seed_without_physics_is_refused() -> None:
    from gaitstudio.errors import GaitstudioError

    with pytest.raises(GaitstudioError, match=r"--seed .* --physics"):
        RunConfig(seed=0)
    assert RunConfig(seed=0, physics=True).seed == 0
