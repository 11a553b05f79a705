"""Predicted static stability of a gait over one cycle, for the gait editor.

:func:`stability_preview` answers "does this gait stay statically stable
once walking, with the controller's body translation?" for every edit. The
default ``controller`` method runs the real
:class:`~gaitstudio.control.controller.GaitController` on a kinematic
backend at the controller's 1 ms tick, as ``gaitstudio run`` does: the
preview is the robot's own kinematic run (0.15-0.85 s for the library's
gaits, 2026-12-24; ``tests/studio/test_stability_preview.py`` holds it
equal to ``gaitstudio run``). The ``fast`` method (~6 ms) is a quasi-static
model of the controller, for searches that score many gaits (``gaitstudio
synthesize`` pre-filters with it) and for periods over
:data:`MAX_CONTROLLER_PERIOD_S`, where running the controller would take
too long; it has drifted from the controller (quadruped: 20.8 cm of least
margin against the controller's 4.1 cm). Margins in metres, cycle
positions as fractions in [0, 1); user-facing messages number keyframes
from 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitstudio.arrays import read_only
from gaitstudio.control.body import BodyParams, _clip_norm, predictive_target
from gaitstudio.control.controller import ControllerParams, GaitController
from gaitstudio.cpg.generator import phases_at_many
from gaitstudio.cpg.state import foot_positions_at_phases
from gaitstudio.defaults import DEFAULT_DT_S
from gaitstudio.gait.model import BoolArray, FloatArray, Gait
from gaitstudio.gait.phase import on_ground
from gaitstudio.geometry.intervals import true_runs
from gaitstudio.geometry.stability import batch_margins, stability_margin
from gaitstudio.robot.model import Robot
from gaitstudio.sim.backend import KinematicBackend
from gaitstudio.studio.preview import PreviewError
from gaitstudio.studio.transition_preview import advance_kinematically

FAST = "fast"
CONTROLLER = "controller"
#: Above this period [s] the default preview uses the ``fast`` model: the
#: controller's run costs ~0.1-0.35 s per second of period at 1 ms.
MAX_CONTROLLER_PERIOD_S = 10.0


@dataclass(frozen=True, eq=False)
class StabilityPreview:
    """Predicted static stability over one cycle of a gait, once walking.

    Attributes:
        fraction: (K,) cycle fractions k / K of the samples.
        margin_m: (K,) stability margin [m] with the stabilisers (body
            translation and, for ``method="controller"``, the leg search):
            signed distance of the COM to the support polygon's edge,
            positive inside; ``-inf`` with fewer than 3 feet down.
        held: (K,) True where the controller pauses the CPG to move the
            body (at keyframe changes).
        kept_back: (K,) True where the controller's leg search keeps legs
            from moving (not a hold): the gait as drawn would lose static
            stability there, so the robot does not walk it as drawn (never
            with the ``fast`` model, which has no search).
        body_free_margin_m: (K,) the margin with the body centred and no
            search: what the gait would do without the stabilisers.
        body_offset_m: (K, 2) body offset [m] used for ``margin_m``.
        unstable_intervals: (start, end) cycle fractions where ``margin_m``
            < 0 (an interval running past the end of the cycle is split at
            1 -> 0).
        body_free_unstable_intervals: the same for ``body_free_margin_m``.
        kept_back_intervals: the same for ``kept_back``.
        warnings: one message per unstable interval, e.g. ``"unstable from
            23% to 31% of the cycle (keyframe 2 -> 3): min margin -0.041 m"``,
            then one per kept-back interval.
        method: ``"fast"`` or ``"controller"``.
    """

    fraction: FloatArray
    margin_m: FloatArray
    held: BoolArray
    body_free_margin_m: FloatArray
    body_offset_m: FloatArray
    unstable_intervals: tuple[tuple[float, float], ...]
    body_free_unstable_intervals: tuple[tuple[float, float], ...]
    warnings: tuple[str, ...]
    method: str
    kept_back: BoolArray
    kept_back_intervals: tuple[tuple[float, float], ...]

    @property
    def min_margin_m(self) -> float:
        """Smallest stabilised margin over the cycle [m]."""
        return float(np.min(self.margin_m))

    @property
    def min_body_free_margin_m(self) -> float:
        """Smallest body-free margin over the cycle [m]."""
        return float(np.min(self.body_free_margin_m))


class _Kinematics:
    """Task-space feet, IK and COM of a robot at many CPG phases (vectorised over K)."""

    def __init__(self, robot: Robot, mu: float) -> None:
        self.robot = robot
        self.mu = mu
        self.nominal = np.asarray(robot.nominal_feet_in_body, float)
        self.stride = float(robot.spec.stride_length_m)
        self.clearance = float(robot.spec.swing_clearance_m)
        self.mass = float(robot.mass_kg)
        self.base = np.asarray(robot.base_com_contribution, float)

    def feet(self, theta: FloatArray) -> FloatArray:
        """(..., N, 3) task-space feet in the body frame [m] of phases
        (..., N) [rad] (r = sqrt(mu))."""
        return foot_positions_at_phases(theta, self.nominal, self.stride, self.clearance, self.mu)

    def com(self, feet_in_body: FloatArray) -> FloatArray:
        """(3,) COM in the body frame [m] with the legs reaching ``feet_in_body``."""
        _, parts = self.robot.ik_with_com(feet_in_body)
        return np.asarray((self.base + parts.sum(axis=0)) / self.mass)


def _intervals(fraction: FloatArray, bad: BoolArray) -> tuple[tuple[float, float], ...]:
    """Runs of ``bad`` samples as (start, end) cycle fractions; a sample k
    covers [k/K, (k+1)/K)."""
    step = 1.0 / len(fraction)
    return tuple(
        (float(start * step), float(min(end * step, 1.0))) for start, end in true_runs(bad)
    )


def _warnings(
    gait: Gait,
    fraction: FloatArray,
    margin: FloatArray,
    kept_back: BoolArray | None = None,
    what: str = "unstable",
) -> tuple[str, ...]:
    k = len(fraction)
    m = gait.num_keyframes

    def where(a: int, b: int) -> str:
        if a == 0 and b == k:
            return "all keyframes"
        seg_a = gait.segment_at(float(fraction[a]))[0]
        seg_b = gait.segment_at(float(fraction[b - 1]))[0]
        if seg_a == seg_b:
            return f"keyframe {seg_a + 1} -> {(seg_a + 1) % m + 1}"
        return f"keyframes {seg_a + 1} -> {(seg_b + 1) % m + 1}"

    out = []
    for a, b in true_runs(margin < 0.0):
        low = float(np.min(margin[a:b]))
        low_text = "fewer than 3 feet down" if low == -math.inf else f"min margin {low:.3f} m"
        out.append(
            f"{what} from {100 * a / k:.0f}% to {100 * b / k:.0f}% of the cycle "
            f"({where(a, b)}): {low_text}"
        )
    for a, b in true_runs(kept_back) if kept_back is not None else ():
        out.append(
            f"{what} as drawn from {100 * a / k:.0f}% to {100 * b / k:.0f}% of the cycle "
            f"({where(a, b)}): the controller keeps legs from moving there to stay stable"
        )
    return tuple(out)


def body_free_margins(
    robot: Robot, gait: Gait, fraction: FloatArray, mu: float = 1.0
) -> FloatArray:
    """(K,) margins [m] at cycle fractions with the body centred and no
    search: feet from ``gait.phases_at`` via :func:`~gaitstudio.cpg.generator.foot_positions`,
    joint angles by ``robot.ik``, COM from the robot's mass properties,
    grounded feet by :func:`~gaitstudio.gait.phase.on_ground`."""
    gait = gait.for_robot(robot.leg_names)
    kin = _Kinematics(robot, mu)
    theta = phases_at_many(gait, np.asarray(fraction, float))
    feet = kin.feet(theta)
    com = np.array([kin.com(f) for f in feet])
    return np.asarray(batch_margins(feet[:, :, :2], on_ground(theta), com[:, :2]))


def _exact_margins(feet_xy: FloatArray, grounded: BoolArray, com_xy: FloatArray) -> FloatArray:
    """Margins whose negative values are real distances (batch_margins' sign only)."""
    fast = np.asarray(batch_margins(feet_xy, grounded, com_xy), float)
    for j in np.flatnonzero((fast < 0.0) & np.isfinite(fast)):
        fast[j] = stability_margin(feet_xy[j][grounded[j]], com_xy[j])
    return fast


def pd_settle_s(body: BodyParams) -> float:
    """Time [s] within which the body's PD has settled, from rest anywhere in
    its reach: the speed-bounded travel across it (2 ``max_offset_m`` at
    ``max_speed_mps``) plus 20 time constants of the slower mode of
    s^2 + kd s + kp (its error then below ~5e-8 of the start: (1 + 20) e^-20
    for the critically damped default).
    Defaults: 3.6 + 2.2 s."""
    disc = body.kd * body.kd - 4.0 * body.kp
    rate = (body.kd - math.sqrt(disc)) / 2.0 if disc > 0.0 else body.kd / 2.0
    return 2.0 * body.max_offset_m / body.max_speed_mps + 20.0 / rate


def _fast_stability(
    robot: Robot,
    gait: Gait,
    params: ControllerParams,
    fraction: FloatArray,
    pd_horizon_s: float | None = None,
) -> tuple[FloatArray, BoolArray, FloatArray, FloatArray]:
    """The quasi-static approximation of the controller (see stability_preview).

    Between two samples the body's PD is integrated for at most
    ``pd_horizon_s`` (default :func:`pd_settle_s`): after that it rests at its
    target, so the work does not grow with the period (a typo such as a
    1e6 s period once took minutes)."""
    kin = _Kinematics(robot, params.cpg.mu)
    body = params.body
    theta = phases_at_many(gait, fraction)
    feet = kin.feet(theta)
    grounded = on_ground(theta)
    m = gait.num_keyframes
    key_feet = kin.feet(gait.keyframes)
    key_ground = on_ground(gait.keyframes)
    seg = np.array([gait.segment_at(float(f))[0] for f in fraction])
    k_count = len(fraction)
    # body target per sample: the controller's predictive target, from the
    # feet now and at the next keyframe (feet staying down all the way)
    com0 = kin.com(kin.nominal)[:2]
    targets = np.zeros((k_count, 2))
    regions: list[FloatArray] = [np.zeros((0, 2))] * k_count
    if body.enabled:
        for j in range(k_count):
            nxt = (int(seg[j]) + 1) % m
            now_theta = theta[j]
            nxt_theta = gait.keyframes[nxt]
            travel = np.mod(nxt_theta - now_theta, 2 * math.pi)
            travel = np.where(travel > 2 * math.pi - 1e-3, 0.0, travel)
            stays = (travel < 1e-6) | (
                (now_theta >= math.pi - 1e-3) & (now_theta + travel <= 2 * math.pi + 1e-3)
            )
            through = grounded[j] & key_ground[nxt] & stays
            target = predictive_target(
                feet[j, :, :2], through, key_feet[nxt, :, :2], key_ground[nxt]
            )
            targets[j] = target.point - com0
            regions[j] = target.region if len(target.region) >= 3 else target.polygon_next
        norms = np.hypot(targets[:, 0], targets[:, 1])
        scale = np.where(norms > body.max_offset_m, body.max_offset_m / np.maximum(norms, 1e-12), 1)
        targets = targets * scale[:, None]
    # PD of the body along the cycle (time = fraction * period), holds at
    # keyframe changes modelled as "the body reaches the target first"
    offsets = np.zeros((k_count, 2))
    held = np.zeros(k_count, bool)
    if body.enabled:
        period = gait.period_s
        horizon = pd_settle_s(body) if pd_horizon_s is None else pd_horizon_s
        span = min(period / k_count, horizon)  # the PD's time per sample [s]
        sub = max(1, math.ceil(span / 0.005))
        h = span / sub
        ox, oy = (float(v) for v in targets[0])
        vx = vy = 0.0
        for _cycle in range(2):  # one cycle to settle, one recorded
            for j in range(k_count):
                tx, ty = float(targets[j, 0]), float(targets[j, 1])
                new_segment = j == 0 or seg[j] != seg[j - 1]
                if new_segment:
                    gap = math.hypot(tx - ox, ty - oy)
                    region = regions[j]
                    next_margin = (
                        stability_margin(region, com0 + (ox, oy)) if len(region) else -math.inf
                    )
                    if gap > body.hold_threshold_m and next_margin < body.hold_margin_m:
                        ox, oy, vx, vy = tx, ty, 0.0, 0.0
                        held[j] = _cycle == 1
                offsets[j] = ox, oy
                ox, oy, vx, vy = _follow(ox, oy, vx, vy, tx, ty, sub, h, body)
    lifted = np.concatenate((offsets, np.zeros((k_count, 1))), axis=1)
    feet_body = feet - lifted[:, None, :]
    com = np.array([kin.com(f) for f in feet_body])
    margins = _exact_margins(feet_body[:, :, :2], grounded, com[:, :2])
    return margins, held, offsets, feet


def _follow(
    ox: float, oy: float, vx: float, vy: float, tx: float, ty: float, steps: int, h: float,
    body: BodyParams,
) -> tuple[float, float, float, float]:  # fmt: skip
    """``steps`` PD steps of ``h`` [s] of the body offset (ox, oy) [m] at rate
    (vx, vy) [m/s] toward (tx, ty), speed bounded (plain floats: on (2,)
    vectors numpy's per-call cost is most of the work)."""
    kp, kd, vmax = body.kp, body.kd, body.max_speed_mps
    for _ in range(steps):
        vx += (kp * (tx - ox) - kd * vx) * h
        vy += (kp * (ty - oy) - kd * vy) * h
        vx, vy = _clip_norm(vx, vy, vmax)
        ox += vx * h
        oy += vy * h
    return ox, oy, vx, vy


def _controller_stability(
    robot: Robot, gait: Gait, params: ControllerParams, fraction: FloatArray, tick_s: float
) -> tuple[FloatArray, BoolArray, FloatArray, BoolArray]:
    """Run the real controller on a kinematic backend, tick by tick as
    ``gaitstudio run`` does: 2 cycles of start-up, then bin one cycle of the
    gait clock (from its next wrap to the one after) into the samples (min
    margin per bin, held if any tick was, kept back if any tick kept legs
    from moving without a hold)."""
    controller = GaitController(robot, gait, params)
    backend = KinematicBackend(robot)
    backend.reset(controller.standing_joint_angles)
    period = gait.period_s
    k_count = len(fraction)
    margins = np.full(k_count, np.inf)
    held = np.zeros(k_count, bool)
    offsets = np.zeros((k_count, 2))
    seen = np.zeros(k_count, bool)
    kept = np.zeros(k_count, bool)
    t_limit = 20.0 * period + 10.0

    previous = 0.0
    while controller.time_s < 2.0 * period and controller.time_s < t_limit:
        advance_kinematically(controller, backend, tick_s)
        previous = controller.clock_s
    # wait for the clock to wrap to the cycle start, then record one cycle
    started = False
    while controller.time_s < t_limit:
        advance_kinematically(controller, backend, tick_s)
        clock = controller.clock_s
        wrapped = clock < previous - 0.5 * period
        previous = clock
        if wrapped and started:
            break
        if wrapped:
            started = True
        if not started:
            continue
        j = min(int(clock / period * k_count), k_count - 1)
        margins[j] = min(margins[j], controller.margin_m)
        held[j] |= controller.held
        kept[j] |= not controller.held and not controller.enabled.all()
        offsets[j] = controller.body_offset_m
        seen[j] = True
    # bins no tick fell in (tick longer than a bin) take the previous bin's values
    for j in range(k_count):
        if not seen[j]:
            margins[j] = margins[j - 1]
            offsets[j] = offsets[j - 1]
    return margins, held, offsets, kept


def stability_preview(
    robot: Robot,
    gait: Gait,
    params: ControllerParams | None = None,
    samples: int = 120,
    method: str = CONTROLLER,
    tick_s: float = DEFAULT_DT_S,
) -> StabilityPreview:
    """Predicted static stability margin over one cycle of ``gait`` once walking.

    ``method="controller"`` (default): run :class:`GaitController` on a
    kinematic backend at ``tick_s`` (default the controller's 1 ms) for two
    cycles to get past the start-up, then record one cycle of the gait
    clock, binned into the samples (min margin per bin). A gait whose period
    exceeds :data:`MAX_CONTROLLER_PERIOD_S` gets the ``fast`` model instead
    (the result's ``method`` says which).

    ``method="fast"`` (~6 ms) assumes the CPG is coupled (phases =
    ``gait.phases_at``) and models the controller's body translation
    quasi-statically: at each sample the body target is the centroid of the
    polygon of the feet that stay down until the next keyframe intersected
    with the next keyframe's polygon
    (:func:`gaitstudio.control.body.predictive_target`); the body follows it
    with the controller's PD gains and speed bound over two cycles (the
    first to settle), and at each keyframe change where the body is farther
    than ``hold_threshold_m`` from its target while the COM is less than
    ``hold_margin_m`` inside the target region, the CPG is held until the
    body gets there (``held``; the hold takes no cycle time). Not modelled:
    the controller's "nearest" target rule and reach bounds, the
    stable-arrangement search and the reach wait, CPG transients and the
    CPG's non-uniform stance phase rate (eq. 8), the hold's time limit, the
    COM shift of the legs in the body target.

    Raises:
        PreviewError: samples < 8, an unknown method.
    """
    params = ControllerParams() if params is None else params
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 8:
        raise PreviewError(f"samples must be an int >= 8, got {samples!r}")
    gait = gait.for_robot(robot.leg_names)
    fraction = np.arange(samples) / samples
    free = body_free_margins(robot, gait, fraction, params.cpg.mu)
    if method == CONTROLLER and gait.period_s > MAX_CONTROLLER_PERIOD_S:
        method = FAST
    if method == FAST:
        margin, held, offsets, _ = _fast_stability(robot, gait, params, fraction)
        kept = np.zeros(samples, bool)
    elif method == CONTROLLER:
        margin, held, offsets, kept = _controller_stability(robot, gait, params, fraction, tick_s)
    else:
        raise PreviewError(f"method must be {FAST!r} or {CONTROLLER!r}, got {method!r}")
    return StabilityPreview(
        fraction=read_only(fraction),
        margin_m=read_only(margin),
        held=read_only(held, bool),
        body_free_margin_m=read_only(free),
        body_offset_m=read_only(offsets),
        unstable_intervals=_intervals(fraction, margin < 0.0),
        body_free_unstable_intervals=_intervals(fraction, free < 0.0),
        warnings=_warnings(gait, fraction, margin, kept),
        method=method,
        kept_back=read_only(kept, bool),
        kept_back_intervals=_intervals(fraction, kept),
    )


__all__ = [
    "CONTROLLER",
    "FAST",
    "MAX_CONTROLLER_PERIOD_S",
    "StabilityPreview",
    "body_free_margins",
    "stability_preview",
]
