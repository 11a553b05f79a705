"""GaitController on Daisy, kinematically: stability in gaits and transitions."""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.controller import ControllerParams, GaitController
from gaitstudio.control.stance_evaluator import margin_of
from gaitstudio.control.transition_target import CHOICES, STABLE_MARGIN_M
from gaitstudio.cpg.generator import CpgParams, closest_point
from gaitstudio.errors import ControllerError
from gaitstudio.gait.phase import on_ground
from gaitstudio.robot.model import Robot
from gaitstudio.sim.runner import RunConfig, run

GAITS = ("tripod", "wave", "tetrapod", "quadruped", "hind")


@pytest.mark.parametrize("name", GAITS)
def test_library_gait_walks_stably(robot: Robot, library: dict, name: str) -> None:
    gait = library[name]
    cfg = RunConfig(gait=name, duration_s=5 * gait.period_s + 1.0)
    result = run(cfg, robot=robot, gaits=(gait, None))
    assert result.unstable_steps == 0, result.as_json_dict()
    assert result.min_margin_m >= 0.0
    # forward progress; hind and quadruped hold for the body at every
    # keyframe, so they cover less than a stride per cycle
    assert result.distance_m > 0.2 * 5 * robot.spec.stride_length_m


def _request_run(robot: Robot, library: dict, src: str, dst: str, at_s: float, **kw):
    """``src`` with ``dst`` requested at ``at_s`` [s], run for three
    destination periods and 4 s more (``kw``: other RunConfig fields)."""
    a, b = library[src], library[dst]
    cfg = RunConfig(gait=src, to=dst, at_s=at_s, duration_s=at_s + 3.0 * b.period_s + 4.0, **kw)
    return run(cfg, robot=robot, gaits=(a, b))


def _transition_run(robot: Robot, library: dict, src: str, dst: str, phase: float, **kw):
    at = library[src].period_s * (1.0 + phase)
    period = library[dst].period_s
    return _request_run(robot, library, src, dst, at, stop_after_coupled_s=period, **kw)


PAIRS = [(s, d) for s, d in itertools.permutations(GAITS, 2)]


@pytest.mark.parametrize(("src", "dst"), PAIRS)
def test_all_transitions_stay_stable_and_couple(
    robot: Robot, library: dict, src: str, dst: str
) -> None:
    for phase in (0.0, 0.23, 0.5, 0.77):
        result = _transition_run(robot, library, src, dst, phase)
        info = result.as_json_dict()
        assert result.unstable_steps == 0, (phase, info)
        assert result.transition is not None and result.transition.coupled, (phase, info)


LIBRARY = ("tripod", "wave", "tetrapod", "quadruped", "pentapod", "hind")


@settings(max_examples=12, deadline=None)
@given(
    pair=st.sampled_from(list(itertools.permutations(LIBRARY, 2))),
    cycles=st.floats(0.0, 3.0),
    lam=st.floats(0.0, 25.0),
    target=st.sampled_from(CHOICES),
)
def test_a_transition_at_any_moment_stays_statically_stable_and_couples(
    robot: Robot, library: dict, pair: tuple[str, str], cycles: float, lam: float, target: str
) -> None:
    """The promise over its whole space: any ordered pair of the library,
    requested at any moment of the source's first three cycles (its
    start-up included), with any lambda and target rule, keeps every tick
    statically stable on three or more feet and couples within three
    destination periods (and 4 s). Drawn afresh each run, so each CI run
    checks moments no earlier run did. Before this test only the four
    phases of test_all_transitions_stay_stable_and_couple were checked.

    Coupling is asserted since the liveness supervisor
    (``ControllerParams.replan_after_s``, 2026-12-25): 600 draws like this
    one had 0 unstable ticks and 0 runs that did not couple. Before it, 2-6
    of every 300 draws did not couple (all with hind; the ones found are
    pinned below)."""
    src, dst = pair
    at = round(cycles * library[src].period_s, 3)
    result = _request_run(
        robot, library, src, dst, at, lam=lam, target=target, stop_after_coupled_s=0.5
    )
    info = result.as_json_dict()
    assert result.unstable_steps == 0, info
    # -inf: a tick on fewer than three feet (no support polygon)
    assert result.min_margin_m >= 0.0, info
    assert result.transition is not None and result.transition.coupled, info


def test_a_request_whose_front_legs_waited_at_liftoff_couples(robot: Robot, library: dict) -> None:
    """Found by the random draw (2026-12-24), an xfail until holds ended at
    a 3 cm margin (2026-12-25): wave -> quadruped at 0.526 s (lambda 0)
    never coupled; the front legs waited at liftoff for ever (the search
    refused each liftoff, lambda 0 has no pull, and the body did not move
    for them)."""
    result = _request_run(
        robot, library, "wave", "quadruped", 0.526, lam=0.0, target="auto",
        stop_after_coupled_s=0.5,
    )  # fmt: skip
    assert result.unstable_steps == 0
    assert result.transition is not None and result.transition.coupled


def test_a_request_that_hung_with_feet_clamped_above_the_ground_couples(
    robot: Robot, library: dict
) -> None:
    """Found by the random draw (2026-12-24), an xfail until the IK kept
    clamped feet at their height: hind -> pentapod at 4.633 s (lambda 23.5)
    never coupled, the landing front feet clamped toward the shoulders,
    above the ground, so the body could not come for them."""
    result = _request_run(
        robot, library, "hind", "pentapod", 4.633, lam=23.518363056225,
        target="closest-point", stop_after_coupled_s=0.5,
    )  # fmt: skip
    assert result.unstable_steps == 0
    assert result.transition is not None and result.transition.coupled


def test_wave_to_quadruped_at_the_cycle_start_couples_in_reach(robot: Robot, library: dict) -> None:
    """Found by certify's full sweep (2026-12-25): wave -> quadruped at
    4.092 s (lambda 0) never coupled and had 86 clamped support ticks under
    a rule, tried and dropped, that bound the near-edge body target by the
    feet down now whenever the reach of all feet made it less stable."""
    result = run(
        RunConfig(gait="wave", to="quadruped", at_s=4.092, duration_s=11.092, lam=0.0,
                  stop_after_coupled_s=0.5),
        robot=robot, gaits=(library["wave"], library["quadruped"]),
    )  # fmt: skip
    assert result.unstable_steps == 0 and result.clamped_support_ticks == 0
    assert result.transition is not None and result.transition.coupled


def test_ablation_without_stabilisers_goes_unstable(robot: Robot, library: dict) -> None:
    unstable = 0
    for src, dst in [("tripod", "hind"), ("tripod", "quadruped"), ("tetrapod", "hind")]:
        for phase in (0.0, 0.5):
            result = _transition_run(
                robot, library, src, dst, phase, leg_search=False, body_translation=False
            )
            unstable += result.unstable_steps
    assert unstable > 0


def test_snapshot_is_consistent(robot: Robot, library: dict) -> None:
    c = GaitController(robot, library["tripod"])
    for _ in range(1500):
        snap = c.step(0.001)
    assert snap.phases.shape == (6,)
    assert snap.joint_targets.shape == (6, 3)
    fk = robot.foot_positions_in_body(snap.joint_targets)
    np.testing.assert_allclose(fk, snap.foot_targets_in_body, atol=1e-6)
    np.testing.assert_allclose(snap.com_in_body, robot.com_in_body(snap.joint_targets), atol=1e-9)
    assert snap.support_polygon_in_body.shape[1] == 2
    assert snap.margin_m >= 0
    assert not snap.ik_clamped.any() and c.ik_clamped_count == 0  # the gaits stay in reach


def test_snapshot_without_a_tick_is_the_standing_pose(robot: Robot, library: dict) -> None:
    c = GaitController(robot, library["tripod"])
    snap = c.snapshot()
    assert snap.tick == 0 and snap.time_s == 0.0 and snap.step_time_s == 0.0
    np.testing.assert_allclose(snap.phases, np.full(6, 1.5 * np.pi))
    assert snap.grounded.all() and snap.enabled.all() and snap.margin_m > 0.1
    np.testing.assert_allclose(snap.joint_targets, c.standing_joint_angles)
    c.step(0.001)
    assert c.snapshot().tick == 1  # the state after the last tick, unchanged by asking
    assert c.snapshot().tick == 1


def test_snapshot_flags_legs_whose_targets_were_clamped(robot: Robot, library: dict) -> None:
    far = Robot(dataclasses.replace(robot.spec, stride_length_m=1.2))  # far out of reach
    c = GaitController(far, library["tripod"], ControllerParams(reach_wait_s=0.0))
    flagged = np.zeros(6, bool)
    for _ in range(1200):
        snap = c.step(0.001)
        flagged |= snap.ik_clamped
    assert flagged.any() and c.ik_clamped_count > 0


def test_request_during_transition_replaces_it(robot: Robot, library: dict) -> None:
    c = GaitController(robot, library["tripod"])
    for _ in range(2000):
        c.step(0.001)
    c.request_transition(library["wave"], 0.4)
    for _ in range(100):
        c.step(0.001)
    c.request_transition(library["tetrapod"], 0.5)
    for _ in range(5000):
        snap = c.step(0.001)
    assert c.gait.name == "tetrapod"
    assert snap.transition is not None and snap.transition.destination == "tetrapod"
    assert snap.transition.coupled


def test_deterministic(robot: Robot, library: dict) -> None:
    def go() -> np.ndarray:
        c = GaitController(robot, library["wave"])
        for k in range(3000):
            if k == 1000:
                c.request_transition(library["tripod"])
            s = c.step(0.001)
        return np.concatenate([s.phases, s.joint_targets.ravel(), s.body_offset_m])

    np.testing.assert_array_equal(go(), go())


def test_set_params_live_and_refuses_unknown(robot: Robot, library: dict) -> None:
    c = GaitController(robot, library["tripod"])
    c.set_params(lam=5.0, body_enabled=False, search_margin_m=0.01)
    assert c.params.cpg.lam == 5.0 and not c.params.body.enabled
    with pytest.raises(ControllerError):
        c.set_params(peroid=1.0)
    with pytest.raises(ControllerError):
        ControllerParams(search_margin_m=-1)


def test_feet_are_where_the_joints_put_them_and_support_touches_the_ground(
    robot: Robot, library: dict
) -> None:
    # out of hind the raised front legs touch down far ahead of a body shifted
    # back: targets out of reach, clamped (found by review: up to 0.24 m off)
    c = GaitController(robot, library["hind"])
    ground_z = np.asarray(robot.nominal_feet_in_body)[:, 2]
    clamped_ticks = 0
    for k in range(4500):
        if k == 2000:
            c.request_transition(library["tripod"])
        snap = c.step(0.001)
        clamped_ticks += bool(snap.ik_clamped.any())
        fk = robot.foot_positions_in_body(snap.joint_targets)
        np.testing.assert_allclose(fk, snap.foot_targets_in_body, atol=1e-6)
        g = snap.grounded
        assert np.all(np.abs(snap.foot_targets_in_body[g, 2] - ground_z[g]) < 2e-3), k
    assert clamped_ticks > 0  # the case is exercised
    assert c.unstable_steps == 0


@pytest.mark.parametrize(
    ("wait_s", "adapt"),
    [(0.0, False), (ControllerParams().reach_wait_s, False), (0.0, True)],
)
def test_a_leg_waits_for_the_body_rather_than_land_out_of_reach(
    robot: Robot, library: dict, wait_s: float, adapt: bool
) -> None:
    """Hind -> wave 0.2 s after hind's clock first wraps (its hold at the
    cycle's start): the body has gone back for hind's raised front legs,
    and the legs that land or walk on reach past IK's bounds. With neither
    the wait nor foothold adaptation, feet on the ground by phase are
    clamped for hundreds of ticks; with the wait, each waits (at most
    ``reach_wait_s``) until the body has come, and none is clamped; with
    the adaptation alone, a foot that lands out of reach stands where it
    reached, and none is clamped either. The transition couples in each
    case. (The moment is set by hind's clock, not by time: shorter holds
    moved the old 1.84 periods out of that hold, 2026-12-25.)"""
    hind, wave = library["hind"], library["wave"]
    params = ControllerParams(reach_wait_s=wait_s, foothold_adaptation=adapt)
    controller = GaitController(robot, hind, params)
    at, clock = None, 0.0
    clamped_ticks, waiting = 0, 0
    for tick in range(12000):
        if at is None and controller.clock_s < clock:
            at = tick + 200
        clock = controller.clock_s
        if tick == at:
            controller.request_transition(wave)
        snap = controller.step(0.001)
        clamped_ticks += bool((snap.ik_clamped & on_ground(snap.phases)).any())
        waiting += at is not None and tick >= at and not snap.enabled.all()
        if at is not None and tick == at + 4000:
            break
    assert at is not None and tick == at + 4000
    status = controller.transition
    assert status is not None and status.coupled
    assert controller.unstable_steps == 0
    if wait_s > 0:
        assert clamped_ticks == 0 and waiting > 0
    elif adapt:
        assert clamped_ticks == 0
    else:
        assert clamped_ticks > 100


def test_the_margin_is_over_the_feet_that_carry_the_robot(robot: Robot, library: dict) -> None:
    """A clamped foot lifted off the ground carries nothing: the search and
    the reported margin must weigh the support the controller publishes.
    (Wave -> pentapod at 1.23 periods clamped a landing leg ~3 mm short; the
    search used to count it by its phase and report +9 cm where the COM was
    16 cm outside. Since landings are predicted at their target, that case
    no longer clamps; hind -> wave at 1.84 periods clamps feet on the ground
    by phase for ~0.76 s without the reach wait and foothold adaptation,
    which this test turns off.)"""
    hind, wave = library["hind"], library["wave"]
    params = ControllerParams(reach_wait_s=0.0, foothold_adaptation=False)
    controller = GaitController(robot, hind, params)
    at = int(1000 * hind.period_s * 1.84)
    clamped_ticks = 0
    for tick in range(at + 4000):
        if tick == at:
            controller.request_transition(wave)
        snap = controller.step(0.001)
        clamped_ticks += bool((snap.ik_clamped & on_ground(snap.phases)).any())
        if tick < at:
            continue
        over_support = margin_of(snap.foot_targets_in_body, snap.grounded, snap.com_in_body)
        assert snap.margin_m == pytest.approx(over_support, abs=1e-9), tick
    assert clamped_ticks > 0  # the case the test is about did happen
    assert controller.unstable_steps == 0


@pytest.mark.parametrize("source", ["tripod", "wave", "tetrapod"])
def test_auto_heads_for_the_point_whose_stability_it_checked(
    robot: Robot, library: dict, source: str
) -> None:
    """A live "auto" transition: a closest-point target is one the robot
    stands stably at, as the choice checked (it once checked another
    sampling of the cycle than the CPG's); else a keyframe."""
    names = ("tripod", "wave", "tetrapod", "quadruped", "hind", "pentapod")
    gait = library[source]
    controller = GaitController(robot, gait)
    for tick in range(int(3000 * gait.period_s)):
        controller.step(0.001)
        if tick % 97 or tick < 1000 * gait.period_s:
            continue
        for name in names:
            dest = library[name]
            kind, target = controller._choose_target(dest, "auto")
            if kind == "closest-point":
                tau = closest_point(dest, controller._cpg.state.theta, 0.05)[0]
                margin = controller._standing_margin(dest.phases_at(tau))
                assert margin >= STABLE_MARGIN_M, (name, tick, tau, margin)
            else:
                assert isinstance(target, int)


def test_the_start_up_takes_the_closest_point(robot: Robot, library: dict) -> None:
    for name in ("tripod", "wave", "quadruped", "hind", "pentapod"):
        target = GaitController(robot, library[name])._cpg.transition
        assert target is not None and target.target == "closest-point", name


def test_mu_sets_the_start_amplitude_and_the_planner_prediction(
    robot: Robot, library: dict
) -> None:
    """With mu != 1 the oscillators start on their limit cycle (r = sqrt(mu))
    and the body planner predicts the feet of the predicted state, whose
    stride the task map scales by r / sqrt(mu)."""
    params = ControllerParams(cpg=CpgParams(mu=4.0))
    controller = GaitController(robot, library["tripod"], params)
    np.testing.assert_allclose(controller._cpg.state.r, 2.0)
    for _ in range(500):
        controller.step(0.001)
    cpg, planner = controller._cpg, controller._planner
    left = cpg.time_left_s
    key = cpg.target_phases.tobytes()
    predicted = planner._predict(cpg, key, left)
    expected = controller._stances.task_feet(cpg.predict(left, dt_s=max(0.02, left / 10.0)))
    np.testing.assert_allclose(predicted.feet, expected, atol=1e-12)


def test_a_one_keyframe_gait_couples(robot: Robot, library: dict) -> None:
    """With one keyframe the target keyframe never changes: coupling is
    judged each time the gait clock wraps (the app showed "100% (coupling)"
    for good after applying one)."""
    from gaitstudio.gait.model import Gait

    tripod = library["tripod"]
    stand = Gait("stand", np.full((1, 6), 1.5 * np.pi), 1.0, np.zeros(0), tripod.legs, "")
    controller = GaitController(robot, tripod)
    for _ in range(1500):
        controller.step(0.001)
    controller.request_transition(stand)
    for _ in range(4000):
        controller.step(0.001)
        status = controller.transition
        if status is not None and status.coupled:
            break
    assert status is not None and status.coupled, status
    assert controller.unstable_steps == 0


@pytest.mark.parametrize("at_s", [1.3, 1.37, 1.4, 2.6])
def test_wave_to_tripod_keeps_three_feet_at_the_moments_that_lost_them(
    robot: Robot, library: dict, at_s: float
) -> None:
    """Issue 21: requested at these moments (not the tests' four phases),
    wave -> tripod had 48-126 ticks on two feet: a stance foot was dragged
    out of reach and lost contact. The body target now keeps every stance
    end walked before the next keyframe reachable (BodyPlanner._stance_ends)."""
    cfg = RunConfig(gait="wave", to="tripod", at_s=at_s, duration_s=at_s + 4.0)
    result = run(cfg, robot=robot, gaits=(library["wave"], library["tripod"]))
    assert result.unstable_steps == 0, result.as_json_dict()
    assert result.min_margin_m is not None
    assert result.min_margin_m >= ControllerParams().search_margin_m - 1e-9
    assert result.clamped_support_ticks == 0
    assert result.transition is not None and result.transition.coupled


@pytest.mark.parametrize("name", ["wave", "tripod", "tetrapod", "quadruped", "pentapod", "hind"])
def test_library_gaits_start_and_walk_without_a_foot_out_of_reach(
    robot: Robot, library: dict, name: str
) -> None:
    """Issue 21 item 2: the start-up and steady walking keep every foot on
    the ground by phase inside IK reach. Before the planner checked the
    stance ends (touchdown of a leg parked short of it, liftoff of a leg
    lifting), pentapod's start-up landed leg 1 9 cm ahead of the body for
    471 ticks and quadruped's for 127."""
    gait = library[name]
    cfg = RunConfig(gait=name, duration_s=2.0 + 2.0 * gait.period_s)
    result = run(cfg, robot=robot, gaits=(gait, None))
    assert result.clamped_support_ticks == 0, result.as_json_dict()
    assert result.unstable_steps == 0


def test_a_raised_leg_used_as_an_arm_moves_its_joints_and_the_com(robot: Any, library: Any) -> None:
    """Drag the raised foot of pentapod's leg 1 5 cm forward: its joint
    targets follow, the COM moves forward by the leg's mass share, and
    the other legs walk on; out of reach or on a walking leg it is refused;
    a transition releases it."""
    c = GaitController(robot, library["pentapod"])
    for _ in range(3000):  # past the start-up
        c.step(0.001)
    before = c.snapshot()
    foot = before.foot_targets_in_body[0].copy()
    moved = foot + np.array([0.05, 0.0, 0.0])
    with pytest.raises(ControllerError, match="cannot reach"):
        c.set_arm_target("1", foot + np.array([1.0, 0.0, 0.0]))
    with pytest.raises(ControllerError, match="not held raised"):
        c.set_arm_target("2", before.foot_targets_in_body[1])
    with pytest.raises(ControllerError, match="3 finite"):
        c.set_arm_target(0, [0.1, np.nan, 0.0])
    assert c.arms == ()
    c.set_arm_target("1", moved)
    assert c.arms == (0,)
    snap = c.step(0.001)
    grasp_before = foot + np.array([*before.body_offset_m, 0.0])
    grasp_now = snap.foot_targets_in_body[0] + np.array([*snap.body_offset_m, 0.0])
    np.testing.assert_allclose(grasp_now - grasp_before, [0.05, 0.0, 0.0], atol=2e-3)
    assert not snap.ik_clamped[0]
    assert np.abs(snap.joint_targets[:3] - before.joint_targets[:3]).max() > 0.02  # leg 1's joints
    # the COM moves with the leg's mass: compare the leg's own part
    q_before = robot.leg_com_contributions(before.joint_targets)[0]
    q_after = robot.leg_com_contributions(snap.joint_targets)[0]
    expected_dx = (q_after - q_before)[0] / robot.mass_kg
    assert expected_dx > 0.001  # forward, by the leg's share of 5 cm
    # the controller's own COM (what the search and the body use) moved so
    # (the other legs moved for 1 ms too)
    assert snap.com_in_body[0] - before.com_in_body[0] == pytest.approx(expected_dx, abs=5e-4)
    for _ in range(200):
        snap = c.step(0.001)
    grasp_now = snap.foot_targets_in_body[0] + np.array([*snap.body_offset_m, 0.0])
    np.testing.assert_allclose(grasp_now - grasp_before, [0.05, 0.0, 0.0], atol=2e-3)
    assert c.unstable_steps == 0
    c.request_transition(library["tripod"])
    assert c.arms == ()
    np.testing.assert_array_equal(c._stances.nominal, robot.nominal_feet_in_body)


def test_advance_is_step_without_the_snapshot(robot: Robot, library: dict) -> None:
    """Two controllers, one ticked by step + observe, one by advance +
    observe_contacts on the backend's advance, stay equal to the last bit
    through a transition; the cheap readers say what the snapshot says."""
    import copy

    from gaitstudio.sim.backend import KinematicBackend

    a = GaitController(robot, library["tetrapod"])
    b = copy.deepcopy(a, memo={id(robot): robot})
    ka, kb = KinematicBackend(robot), KinematicBackend(robot)
    for k in range(1600):
        if k == 700:
            a.request_transition(library["wave"], 0.3)
            b.request_transition(library["wave"], 0.3)
        snap = a.step(0.001)
        a.observe(ka.step(snap.joint_targets, 0.001))
        b.advance(0.001)
        contacts = kb.advance(b.joint_targets, 0.001)
        assert not contacts.flags.writeable and not b.joint_targets.flags.writeable
        b.observe_contacts(contacts)
        assert np.array_equal(b.joint_targets, snap.joint_targets)
        assert b.margin_m == snap.margin_m
        assert b.transition_coupled == (snap.transition is not None and snap.transition.coupled)
    assert b.transition_coupled  # (the transition did couple)
    assert b.snapshot().phases.tolist() == a.snapshot().phases.tolist()
    sa, sb = ka.state(), kb.state()
    assert np.array_equal(sa.base_position_in_world, sb.base_position_in_world)
    assert np.array_equal(sa.com_in_world, sb.com_in_world)
    assert kb.state() is sb  # built once, when asked


def test_a_transition_whose_legs_wait_at_liftoff_is_re_planned_and_couples() -> None:
    """Pentapod -> hind at 5.829 s (certify, phase 0.54, lambda 0): after the
    CPG's part, legs 3 and 4 both wait at liftoff while 5 and 6 keep hind's
    schedule, and it never coupled (issue 21). The liveness supervisor
    re-plans from the present phases after 1.5 s of such a wait."""
    from gaitstudio.sim.runner import RunLoop

    cfg = RunConfig(gait="pentapod", to="hind", at_s=5.829, duration_s=14.129, lam=0.0,
                    stop_after_coupled_s=0.5)  # fmt: skip
    outcomes = []
    for wait in (1.5, 0.0):  # the default, and no supervisor
        loop = RunLoop(cfg)
        loop.controller.set_params(replan_after_s=wait)
        loop.advance(loop.ticks)
        c = loop.controller
        status = c.transition
        assert status is not None and c.unstable_steps == 0
        outcomes.append((status.coupled_after_s, c.replans))
    (coupled, replans), (never, _) = outcomes
    assert coupled is not None and coupled < 3 * 2.4 and replans >= 1  # hind's three periods
    assert never is None


def test_replan_after_must_not_be_negative() -> None:
    with pytest.raises(ControllerError, match="replan_after_s"):
        ControllerParams(replan_after_s=-1.0)
