"""BodyPlanner: when the body target is recomputed, where it points, and holds."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitstudio.control.body import BodyParams, lift_xy
from gaitstudio.control.body_planner import (
    BodyPlanner,
    _safe_point,
    _swinging,
    _through,
    on_time_fraction,
    on_time_reach,
    snap_to_target,
)
from gaitstudio.control.controller import GaitController
from gaitstudio.control.controller_types import ControllerParams
from gaitstudio.cpg.generator import Cpg, CpgParams, CpgState, foot_positions
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import Gait
from gaitstudio.gait.phase import on_ground
from gaitstudio.geometry.stability import stability_margin
from gaitstudio.robot.model import Robot

SQUARE = np.array([[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]])


class _Setup:
    """A planner, a CPG standing at mid-stance, and the standing COM."""

    def __init__(self, robot: Robot, gait: Gait) -> None:
        spec = robot.spec
        nominal = np.asarray(robot.nominal_feet_in_body, float)
        mu = CpgParams().mu

        def task_feet(state: CpgState) -> np.ndarray:
            return foot_positions(state, nominal, spec.stride_length_m, spec.swing_clearance_m, mu)

        self.task_feet = task_feet
        gait = gait.for_robot(robot.leg_names)
        start = CpgState.at_phases(np.full(robot.num_legs, 1.5 * math.pi))
        self.cpg = Cpg(gait, CpgParams(), state=start)
        self.cpg.request_transition(gait, gait.period_s / gait.num_keyframes)
        parts = np.asarray(robot.leg_com_contributions(robot.standing_joint_angles))
        com = (np.asarray(robot.base_com_contribution) + parts.sum(axis=0)) / robot.mass_kg
        self.com_xy = com[:2]
        self.planner = BodyPlanner(robot, task_feet)
        self.contacts = np.ones(robot.num_legs, bool)

    def update(
        self, params: BodyParams, time_s: float, offset: np.ndarray, margin_m: float = 0.5
    ) -> None:
        """One planner update; ``margin_m``: the current stance's margin (Daisy
        standing: ~0.55 m; below ``hold_margin_m`` the target is first made
        safe for the current stance)."""
        self.planner.update(
            params,
            self.cpg,
            time_s=time_s,
            offset=offset,
            velocity=np.zeros(2),
            com_xy=self.com_xy,
            margin_m=margin_m,
            measured_contacts=self.contacts,
        )


def test_disabled_body_translation_targets_the_centre_and_ends_a_hold(
    robot: Robot, library: dict[str, Gait]
) -> None:
    s = _Setup(robot, library["quadruped"])  # its start-up holds (a body shift first)
    s.update(BodyParams(), 0.0, np.zeros(2))
    assert s.planner.holding and np.linalg.norm(s.planner.target) > 1e-3
    s.update(BodyParams(enabled=False), 0.001, np.zeros(2))
    assert not s.planner.holding
    assert np.array_equal(s.planner.target, np.zeros(2))


def test_target_is_read_only(robot: Robot, library: dict[str, Gait]) -> None:
    s = _Setup(robot, library["wave"])
    s.update(BodyParams(), 0.0, np.zeros(2))
    with pytest.raises(ValueError):
        s.planner.target[0] = 1.0
    with pytest.raises(AttributeError):
        s.planner.holding = False  # type: ignore[misc]


def test_target_is_reachable_and_recomputed_only_when_due(
    robot: Robot, library: dict[str, Gait]
) -> None:
    params = BodyParams()
    s = _Setup(robot, library["wave"])
    s.update(params, 0.0, np.zeros(2))
    target, geometry = s.planner.target.copy(), s.planner.geometry
    assert geometry is not None and np.all(np.isfinite(target))
    assert np.linalg.norm(target) > 1e-3  # the wave's first liftoff needs a shift
    # every foot on the ground now stays within reach with the body there
    feet = s.task_feet(s.cpg.state) - lift_xy(target)
    assert not np.any(robot.ik(feet).clamped & on_ground(s.cpg.state.theta))
    # same keyframe, before update_period_s: nothing is recomputed
    s.update(params, 0.5 * params.update_period_s, np.zeros(2))
    assert s.planner.geometry is geometry
    # after invalidate() it is, at once
    s.planner.invalidate()
    s.update(params, 0.5 * params.update_period_s, np.zeros(2))
    assert s.planner.geometry is not geometry
    np.testing.assert_allclose(s.planner.target, target, atol=1e-12)
    # and once the period is over
    geometry = s.planner.geometry
    s.update(params, 2.0 * params.update_period_s, np.zeros(2))
    assert s.planner.geometry is not geometry


def test_reach_bound_shortens_an_offset_until_every_foot_reaches(
    robot: Robot, library: dict[str, Gait]
) -> None:
    s = _Setup(robot, library["wave"])
    feet = s.task_feet(s.cpg.state)
    support = ((feet, np.ones(robot.num_legs, bool)),)
    far = np.array([0.3, 0.3])
    assert robot.ik(feet - lift_xy(far)).clamped.any()  # too far for some foot
    short = s.planner._reachable(far, support)
    scale = float(short[0] / far[0])
    np.testing.assert_allclose(short, scale * far)  # same direction, shorter
    assert 0.0 < scale < 1.0
    assert not robot.ik(feet - lift_xy(short)).clamped.any()
    # the bisection's resolution: 1/64 more is out of reach
    assert robot.ik(feet - lift_xy((scale + 1 / 64) * far)).clamped.any()
    # an offset every foot reaches is kept, and a leg not in support is ignored
    near = np.array([0.01, 0.0])
    np.testing.assert_array_equal(s.planner._reachable(near, support), near)
    nobody = ((feet, np.zeros(robot.num_legs, bool)),)
    np.testing.assert_array_equal(s.planner._reachable(far, nobody), far)


def test_an_unsafe_stance_is_made_safe_first_with_the_measured_contacts(
    robot: Robot, library: dict[str, Gait]
) -> None:
    params = BodyParams()
    s = _Setup(robot, library["wave"])
    # all six feet measured down and the COM safe: the stance needs no move
    s.update(params, 0.0, np.zeros(2), margin_m=0.0)
    np.testing.assert_allclose(s.planner.target, [0.0, 0.0], atol=1e-12)
    # legs 2 and 4 measured in the air: the COM is on the edge of the others
    s = _Setup(robot, library["wave"])
    s.contacts = np.array([True, False, True, False, True, True])
    feet = s.task_feet(s.cpg.state)[:, :2][s.contacts]
    assert stability_margin(feet, s.com_xy) == pytest.approx(0.0, abs=1e-12)
    s.update(params, 0.0, np.zeros(2), margin_m=0.0)
    inside = stability_margin(feet, s.com_xy + s.planner.target)
    assert inside >= params.target_margin_m - 1e-9


def test_hold_starts_far_from_target_and_ends_when_settled_or_timed_out(
    robot: Robot, library: dict[str, Gait]
) -> None:
    params = BodyParams(on_time_fraction=0.0)  # (the on-time end: the next test)
    s = _Setup(robot, library["wave"])
    s.update(params, 0.0, np.zeros(2))
    assert s.planner.holding  # the body is far from a target the COM needs
    target = s.planner.target.copy()
    # still far away: the hold goes on until max_hold_s ...
    s.update(params, 0.5 * params.max_hold_s, np.zeros(2))
    assert s.planner.holding
    s.update(params, params.max_hold_s + 1e-3, np.zeros(2))
    assert not s.planner.holding
    # ... or ends as soon as the body has settled on its target
    s = _Setup(robot, library["wave"])
    s.update(params, 0.0, np.zeros(2))
    assert s.planner.holding
    s.update(params, 0.01, target)
    assert not s.planner.holding
    # a threshold larger than any gap never holds
    s = _Setup(robot, library["wave"])
    s.update(dataclasses.replace(params, hold_threshold_m=10.0), 0.0, np.zeros(2))
    assert not s.planner.holding
    # nor does a periodic recompute within the same keyframe interval
    s = _Setup(robot, library["wave"])
    s.update(dataclasses.replace(params, hold_threshold_m=10.0), 0.0, np.zeros(2))
    s.update(params, 2.0 * params.update_period_s, np.zeros(2))
    assert not s.planner.holding


def test_a_hold_lasts_only_until_the_body_can_arrive_on_time(
    robot: Robot, library: dict[str, Gait]
) -> None:
    """Wave's start-up is a transition: ``transition_on_time_fraction`` rules
    its holds (``on_time_fraction`` is set alike, and left alone by it)."""

    def fractions(f: float) -> BodyParams:
        return BodyParams(on_time_fraction=f, transition_on_time_fraction=f)

    slow = fractions(0.0)
    s = _Setup(robot, library["wave"])
    s.update(slow, 0.0, np.zeros(2))
    target, time_left = s.planner.target.copy(), s.cpg.time_left_s
    gap = float(np.linalg.norm(target))
    full_speed = slow.max_speed_mps * time_left  # [m] the body's way at top speed
    assert 0.0 < gap < full_speed  # wave's start-up: the body can make it
    # a fraction at which the way is twice what the body may go: a hold starts
    half = fractions(0.5 * gap / full_speed)
    assert on_time_reach(half, time_left, True) == pytest.approx(0.5 * gap)
    s = _Setup(robot, library["wave"])
    s.update(half, 0.0, np.zeros(2))
    assert s.planner.holding
    # ... and ends once the rest of the way (0.45 gap) is within reach, far
    # from settled (and well before max_hold_s)
    s.update(half, 0.01, 0.55 * target)
    assert not s.planner.holding
    # a fraction at which the body arrives in time: no hold at all
    s = _Setup(robot, library["wave"])
    s.update(fractions(1.0), 0.0, np.zeros(2))
    assert not s.planner.holding
    # ... and only the transition's fraction counts in a transition
    s = _Setup(robot, library["wave"])
    s.update(dataclasses.replace(slow, on_time_fraction=1.0), 0.0, np.zeros(2))
    assert s.planner.holding
    assert on_time_reach(slow, -1.0) == 0.0  # (past the keyframe: no way left)


def test_on_time_fraction_is_the_transitions_in_a_transition() -> None:
    params = BodyParams(on_time_fraction=0.1, transition_on_time_fraction=0.7)
    assert on_time_fraction(params, True) == 0.7
    assert on_time_fraction(params, False) == 0.1
    assert on_time_reach(params, 2.0, True) == pytest.approx(0.7 * params.max_speed_mps * 2.0)
    assert on_time_reach(params, 2.0) == pytest.approx(0.1 * params.max_speed_mps * 2.0)
    with pytest.raises(ControllerError, match="transition_on_time_fraction"):
        BodyParams(transition_on_time_fraction=1.5)


def test_safe_point_is_inside_the_shrunk_polygon_nearest_the_com() -> None:
    fallback = np.array([9.0, 9.0])
    # COM outside, right of the square: nearest point of the square shrunk by 2 cm
    p = _safe_point(SQUARE, np.array([0.3, 0.0]), 0.02, fallback)
    np.testing.assert_allclose(p, [0.08, 0.0], atol=1e-9)
    # a COM already deep inside stays where it is
    np.testing.assert_allclose(_safe_point(SQUARE, np.zeros(2), 0.02, fallback), [0, 0])
    # fewer than 3 feet: no polygon, the fallback
    assert np.array_equal(_safe_point(SQUARE[:2], np.zeros(2), 0.02, fallback), fallback)


def test_swinging_means_in_the_air_and_not_yet_at_the_target() -> None:
    stance = np.full(3, 1.5 * math.pi)
    assert not _swinging(stance, stance + 0.3)
    air = np.array([0.5 * math.pi, 1.5 * math.pi, 1.5 * math.pi])
    assert _swinging(air, air + np.array([0.5, 0.0, 0.0]))  # on its way
    assert not _swinging(air, air)  # a raised leg at its target
    assert not _swinging(air, air + 2 * math.pi)  # same target one cycle on


def test_invalidate_replays_the_prediction(
    robot: Robot, library: dict[str, Gait], monkeypatch: pytest.MonkeyPatch
) -> None:
    params = BodyParams()
    s = _Setup(robot, library["wave"])
    calls = []
    predict = s.cpg.predict
    monkeypatch.setattr(s.cpg, "predict", lambda *a, **k: calls.append(1) or predict(*a, **k))
    s.update(params, 0.0, np.zeros(2))
    s.update(params, 2.0 * params.update_period_s, np.zeros(2))
    assert len(calls) == 1  # same target phases: the prediction is cached
    s.planner.invalidate()  # e.g. a new transition to the same phases, later
    s.update(params, 2.0 * params.update_period_s, np.zeros(2))
    assert len(calls) == 2


@settings(max_examples=150, deadline=None)
@given(
    st.lists(st.floats(0.0, 2 * math.pi), min_size=6, max_size=6),
    st.lists(st.booleans(), min_size=12, max_size=12),
    st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3)),
)
def test_compiled_reach_bound_equals_the_generic_one(
    robot: Robot,
    library: dict[str, Gait],
    theta: list[float],
    flags: list[bool],
    offset: tuple[float, float],
) -> None:
    s = _Setup(robot, library["wave"])
    feet_now = s.task_feet(CpgState.at_phases(np.array(theta)))
    feet_next = s.task_feet(CpgState.at_phases(np.array(theta) + 0.7))
    mask = np.array(flags)
    support = ((feet_now, mask[:6]), (feet_next, mask[6:]))
    off = np.array(offset)
    assert robot.leg_constants is not None  # Daisy's legs take the compiled path
    compiled = s.planner._reachable(off, support)
    np.testing.assert_array_equal(compiled, s.planner._reachable_generic(off, support))
    np.testing.assert_array_equal(
        s.planner._reachable(off, support[:1]), s.planner._reachable_generic(off, support[:1])
    )


def test_through_counts_legs_that_stay_down_from_now_or_from_touchdown() -> None:
    pi = math.pi
    now = np.array([4.7, 5.9, 3.14, 0.5, 3.0, 3.8, 1.57, 0.3])
    then = np.array([5.6, 0.3, 4.7, 4.0, 0.5, 3.8, 1.57, 0.9])
    # stays in stance; lifts off on the way (wraps past 2pi); lands (1.6
    # mrad short of pi now) and stays; lands later and stays; lands and
    # lifts off again; no travel; a raised leg held; in the air throughout
    np.testing.assert_array_equal(_through(now, then), [1, 0, 1, 1, 0, 1, 0, 0])
    assert _through(np.array([pi]), np.array([pi]))[0]  # at touchdown, held there


@pytest.mark.parametrize(("dt", "lam"), [(0.001, 2.0), (0.005, 2.0), (0.001, 25.0), (0.005, 25.0)])
def test_tripod_keeps_the_body_centred_when_landings_fall_short(
    robot: Robot, library: dict[str, Gait], dt: float, lam: float
) -> None:
    """At 200 Hz (1.6 mrad) and with strong coupling (lambda 25, up to 35
    mrad) the CPG leaves tripod's landing legs short of pi at the keyframe;
    the planner then saw no leg staying on the ground for the whole next
    step and sent the body 14-16 cm sideways, toward one tripod (the
    stance's IK clamped and the search held legs). Tripod needs no
    translation: the body stays within 1.5 cm."""
    params = ControllerParams(cpg=CpgParams(lam=lam))
    controller = GaitController(robot, library["tripod"], params)
    worst = 0.0
    for _ in range(round(4.0 / dt)):
        snap = controller.step(dt)
        worst = max(worst, float(np.hypot(*snap.body_offset_m)))
    assert worst < 0.015
    assert controller.ik_clamped_count == 0
    assert controller.search_stats.first_arrangement_pct >= (100.0 if lam < 10 else 99.0)
    assert controller.unstable_steps == 0


@settings(max_examples=200, deadline=None)
@given(
    kappa=st.floats(0.0, 2 * math.pi, exclude_max=True),
    gap=st.floats(-0.3, 0.3),
)
def test_snap_lands_a_leg_just_short_of_its_ground_target_and_nothing_else(
    kappa: float, gap: float
) -> None:
    theta = np.mod(np.array([kappa - gap]), 2 * math.pi)
    snapped = snap_to_target(theta, np.array([kappa]), tol_rad=0.1)
    landing = 0.0 < gap < 0.0999 and on_ground(np.array([kappa]))[0]
    if landing and not on_ground(theta)[0]:
        assert snapped[0] == kappa  # short of it, across 0 / 2pi too
    elif not 0.0 < gap < 0.1001:
        assert snapped[0] == theta[0]  # past it, or farther: left where it is


def test_a_landing_leg_short_of_pi_counts_as_landed_in_the_prediction() -> None:
    # the coarse prediction leaves a landing leg ~10 mrad short of pi: it is
    # in the air there, so its landing (and its reach) went unchecked
    pi = math.pi
    kappa = np.array([pi, 0.0, 1.5 * pi, pi, pi / 2])
    theta = np.array([pi - 0.012, 2 * pi - 0.05, 1.0, pi + 0.05, pi / 2 - 0.01])
    snapped = snap_to_target(theta, kappa)
    assert snapped[0] == pi and on_ground(snapped)[0] and not on_ground(theta)[0]
    # on the ground already, far short of it, past it, an air target: unchanged
    np.testing.assert_array_equal(snapped[1:], theta[1:])


@pytest.mark.parametrize("src", ["tripod", "wave", "pentapod"])
def test_into_hind_the_body_starts_for_hinds_first_support_in_the_transition(
    robot: Robot, library: dict, src: str
) -> None:
    """``BodyParams.lookahead`` and ``BodyParams.home_shift``: in a
    transition into hind the body heads for hind's home and the support of
    its keyframe after the transition's end while the legs still move, so
    the CPG is held less (measured 2026-12-25 at 1.5 source periods: from
    tripod 0.44 s held against 0.92 s with both off, wave 0.58 / 0.98,
    pentapod 0.58 / 0.86). The legs couple up to 0.3 s later, as the default
    transition now lasts as long as the body's way (1.1 s, not 0.6 s); both
    stay stable. Both at the held speed of those measurements (0.25 m/s; the
    default 0.35 m/s shortens both holds)."""
    outcomes = []
    slow = BodyParams(hold_speed_mps=0.25)
    for body in (slow, dataclasses.replace(slow, lookahead=False, home_shift=False)):
        controller = GaitController(robot, library[src], ControllerParams(body=body))
        at = int(1000 * library[src].period_s * 1.5)
        for tick in range(at + 6000):
            if tick == at:
                controller.request_transition(library["hind"])
            controller.step(0.001)
        status = controller.transition
        assert status is not None and status.coupled and controller.unstable_steps == 0
        outcomes.append(status.held_s)
    held, held_without = outcomes
    assert held < held_without - 0.25


def _walking_shift(nominal: np.ndarray, raised: np.ndarray, margin_m: float) -> np.ndarray:
    if not raised.any() or raised.all():
        return np.zeros(2)
    walking, centre = nominal[~raised, :2], nominal[:, :2].mean(axis=0)
    if len(walking) >= 3 and stability_margin(walking, centre) >= margin_m:
        return np.zeros(2)  # the walking feet surround the centre well
    return walking.mean(axis=0) - centre


@settings(max_examples=40, deadline=None)
@given(raised=st.lists(st.booleans(), min_size=6, max_size=6), period=st.floats(0.5, 4.0))
def test_home_shift_is_the_centre_of_the_feet_the_gait_walks_on(
    robot: Robot, raised: list[bool], period: float
) -> None:
    """Any set of raised legs (held at pi/2 in every keyframe; the others
    walk a wave): the home shift is the mean of the walking legs' nominal
    feet minus the mean of all when those feet do not surround that centre
    by the target margin; zero when they do, when every leg walks or none
    does, and with the option off."""
    mask = np.array(raised)
    keyframes = np.array([[np.pi / 2 if r else (np.pi + k * np.pi / 3 + i) % (2 * np.pi)
                           for i, r in enumerate(mask)] for k in range(6)])  # fmt: skip
    gait = Gait(name="g", keyframes=keyframes, period_s=period)
    planner = BodyPlanner(robot, lambda state: foot_positions(robot, state))
    nominal = np.asarray(robot.nominal_feet_in_body, float)
    assert np.array_equal(gait.raised_legs, mask)
    shift = planner.home_shift(BodyParams(), gait)
    expected = _walking_shift(nominal, mask, BodyParams().target_margin_m)
    assert np.allclose(shift, expected, atol=1e-12)
    assert np.array_equal(planner.home_shift(BodyParams(home_shift=False), gait), np.zeros(2))


def test_hinds_home_is_behind_the_body_where_its_diagonals_cross(
    robot: Robot, library: dict
) -> None:
    """Hind walks on legs 3-6, the centre on their front edge: its home is
    ~0.28 m back on the body's axis (the wrong sign or the mean of all feet
    would put it ahead or at 0); pentapod's five feet surround the centre
    by 0.25 m, and every gait that walks on all six legs has none."""
    planner = BodyPlanner(robot, lambda state: foot_positions(robot, state))
    x, y = planner.home_shift(BodyParams(), library["hind"])
    assert -0.30 < x < -0.25 and abs(y) < 1e-9
    for name in ("tripod", "wave", "tetrapod", "pentapod"):
        assert np.array_equal(planner.home_shift(BodyParams(), library[name]), np.zeros(2))


def test_a_transitions_default_duration_covers_the_bodys_way(robot: Robot, library: dict) -> None:
    """The default duration is the destination's period / keyframes, or the
    time the body needs to reach the destination's home at its speed bound
    when that is longer: tripod -> hind 0.28 m at 0.25 m/s, 1.1 s; tripod ->
    wave keeps the paper's advice; without the home shift, the advice."""
    for body, hind_s in ((BodyParams(), None), (BodyParams(home_shift=False), 0.6)):
        controller = GaitController(robot, library["tripod"], ControllerParams(body=body))
        for _ in range(1500):
            controller.step(0.001)
        offset = controller.snapshot().body_offset_m
        way = float(np.hypot(*(BodyPlanner(robot, lambda s: s).home_shift(body, library["hind"])
                               - offset)))  # fmt: skip
        expected = max(0.6, way / body.max_speed_mps) if hind_s is None else hind_s
        controller.request_transition(library["hind"])
        status = controller.transition
        assert status is not None and status.requested_s == pytest.approx(expected, abs=1e-9)
        if hind_s is None:
            assert status.requested_s > 1.0
    wave = library["wave"]
    controller = GaitController(robot, library["tripod"])
    controller.request_transition(wave)
    status = controller.transition
    assert status is not None
    assert status.requested_s == pytest.approx(wave.period_s / wave.num_keyframes)


def test_steady_hind_never_holds_half_a_second(robot: Robot, library: dict) -> None:
    """Hind's diagonal handovers with the body at home: after its start-up no
    hold reaches the 0.5 s stall bound of issue 21 (0.36 s measured
    2026-12-25 at a held speed of 0.25 m/s); drawn to the centre of all
    feet it held 0.84 s (0.65 s at the held speed of 0.35 m/s)."""
    longest = []
    for body in (BodyParams(), BodyParams(home_shift=False)):
        controller = GaitController(robot, library["hind"], ControllerParams(body=body))
        stall = worst = 0
        for tick in range(9000):
            before = controller.snapshot().phases.copy()
            snap = controller.step(0.001)
            stall = stall + 1 if np.array_equal(before, snap.phases) else 0
            if tick >= 2500:  # past the start-up's first hold
                worst = max(worst, stall)
        assert controller.unstable_steps == 0
        longest.append(worst / 1000.0)
    assert longest[0] < 0.45 < 0.6 < longest[1]


def _transition_stall(
    robot: Robot, library: dict, src: str, dst: str, at_s: float, held_before: bool = False
) -> float:
    """The longest run [s] of ticks in which no leg moved, from a request of
    ``dst`` at ``at_s`` [s] of ``src`` (1 ms ticks) until it couples;
    ``held_before``: the premise that the CPG is held at the request."""
    controller = GaitController(robot, library[src], ControllerParams())
    for _ in range(round(at_s * 1000)):
        controller.step(0.001)
    assert controller.held or not held_before, "the premise: a hold under way"
    controller.request_transition(library[dst])
    stall = worst = 0
    for _ in range(6000):
        before = controller.snapshot().phases.copy()
        snap = controller.step(0.001)
        stall = stall + 1 if np.array_equal(before, snap.phases) else 0
        worst = max(worst, stall)
        status = controller.transition
        if status is not None and status.coupled:
            break
    assert status is not None and status.coupled and controller.unstable_steps == 0
    return worst / 1000.0


def test_a_request_during_a_hold_ends_that_hold(robot: Robot, library: dict) -> None:
    """Hind -> pentapod requested in hind's hold at 7.323 s (certify, phase
    1/12): the hold waited for hind's keyframe while the body went 0.25 m
    forward to pentapod's home, which needs the front foot down that the
    hold kept up; it lasted its 2 s limit (a 1.8 s stall, 2026-12-25;
    0.48 s with ``transition_on_time_fraction`` alone).
    ``BodyPlanner.end_hold`` at the request: no stall."""
    assert _transition_stall(robot, library, "hind", "pentapod", 7.323, held_before=True) < 0.1


def test_a_transitions_hold_ends_once_the_body_can_arrive(robot: Robot, library: dict) -> None:
    """Tetrapod -> hind at 4.016 s (certify, phase 2/3): the hold at the
    transition's first keyframe waited for all of a 0.15 m move (0.69 s
    measured 2026-12-25); ``transition_on_time_fraction`` ends it at 0.21 s."""
    assert _transition_stall(robot, library, "tetrapod", "hind", 4.016) < 0.4


def test_a_hold_after_the_cpgs_transition_ends_as_a_transitions_does(
    robot: Robot, library: dict
) -> None:
    """Tetrapod -> hind at 3.016 s (certify, phase 0): the CPG's transition
    ends before the legs couple, and the hold at hind's first keyframe then
    waited for all of a 0.14 m move (0.54 s measured 2026-12-25); it ends on
    time since the controller tells the planner it is still ``settling``."""
    assert _transition_stall(robot, library, "tetrapod", "hind", 3.016) < 0.45
