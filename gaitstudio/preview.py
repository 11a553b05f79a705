"""Previews for the gait editor: CPG convergence, static stability, footfall.

Pure functions of a gait (and a robot); no GUI code. The browser calls them
on every edit, so each is kept well under 150 ms for a 6-leg gait with a few
keyframes (measured numbers in ``tests/test_preview.py`` and below). Every
result is a frozen dataclass whose arrays are read-only.

Conventions (paper ERRATA): phases increase with time; swing [0, pi],
stance [pi, 2pi]; 0 = liftoff, pi = touchdown. User-facing messages number
keyframes from 1.

Measured on the 2-core development machine (Daisy, library gaits, CPU time;
wall time was up to 2x more while other jobs loaded the machine):

- :func:`convergence_preview` (3 seeds, 3 cycles, default step): 55-70 ms
  (Cpg.step costs ~40-50 us, ~1650 steps).
- :func:`stability_preview` ``method="fast"`` (120 samples): 80-95 ms.
  ``method="controller"`` runs the real :class:`GaitController` (2 cycles
  of start-up + 1 recorded): 0.7-3 s per gait at a 5 ms tick (2.5-6 s at
  2 ms), far too slow for every edit, hence the fast approximation is the
  default.
- :func:`footfall_data`: ~20 ms.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from gaitstudio.body import predictive_target
from gaitstudio.controller import ControllerParams, GaitController
from gaitstudio.cpg import Cpg, CpgParams, CpgState, foot_positions, phases_at_many, wrap_to_pi
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait import BoolArray, FloatArray, Gait
from gaitstudio.phase import on_ground
from gaitstudio.robot import Robot
from gaitstudio.stability import batch_margins, stability_margin

COUPLING_TOL_RAD = 0.05
"""[rad] max wrapped phase error below which a run counts as coupled."""
MIN_STEPS_PER_CYCLE = 60
"""Fewest CPG steps per gait cycle of a convergence preview."""
FAST = "fast"
CONTROLLER = "controller"


class PreviewError(GaitstudioError):
    """Programming misuse of a preview function (bad shapes, bad arguments)."""


def _ro(array: object, dtype: type = float) -> Any:
    out: np.ndarray = np.array(array, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


# ---------------------------------------------------------------- convergence


@dataclass(frozen=True, eq=False)
class ConvergencePreview:
    """The CPG alone, from random initial phases, following a gait.

    Attributes:
        time_s: (T,) sample times [s], from 0 (the initial state) to
            ``cycles * period`` in steps of ``dt_s``.
        phases: (S, T, N) oscillator phases [rad] in [0, 2pi) per seed.
        target_times_s: (Q,) times [s] of the keyframes over the run
            (keyframe k of cycle c at (c + times[k]) * period), including the
            end of the run.
        target_phases: (Q, N) the keyframe phases [rad] at those times.
        target_keyframes: (Q,) keyframe index (0-based) of each target.
        reference_phases: (T, N) the coupled cycle [rad]: what the CPG does
            once locked to the gait (a run from keyframe 0's phases at clock
            0, feedforward on, its second cycle tiled over the run). Errors
            are measured against this.
        nominal_phases: (T, N) ``gait.phases_at(clock)`` [rad] (linear in
            phase between keyframes). Not the error reference: eq. (8)
            makes the stance phase rate non-uniform (constant ground speed)
            and Kuramoto feedback bends swing, so even a perfectly coupled
            CPG is up to ~0.3 rad away from it between keyframes (measured
            on the tripod), while it meets it at every keyframe.
        max_error_rad: (S, T) max over legs of the wrapped phase error
            |theta - reference| [rad] (in [0, pi]).
        coupling_time_s: per seed, the first sample time after which
            ``max_error_rad`` stays below ``tol_rad`` until the end, or None
            when it is not below it at the end.
        seeds: the seeds, one per row of ``phases``.
        dt_s: the integration step [s]; tol_rad: the coupling tolerance.
    """

    time_s: FloatArray
    phases: FloatArray
    target_times_s: FloatArray
    target_phases: FloatArray
    target_keyframes: np.ndarray
    reference_phases: FloatArray
    nominal_phases: FloatArray
    max_error_rad: FloatArray
    coupling_time_s: tuple[float | None, ...]
    seeds: tuple[int, ...]
    dt_s: float
    tol_rad: float

    @property
    def all_coupled(self) -> bool:
        """True when every seed coupled."""
        return all(t is not None for t in self.coupling_time_s)


def initial_phases(seed: int, num_legs: int) -> FloatArray:
    """Random initial phases [rad] of a preview run: ``default_rng(seed)``,
    uniform in [0, 2pi)."""
    return np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, num_legs)


def coupling_time(time_s: FloatArray, error_rad: FloatArray, tol_rad: float) -> float | None:
    """First time after which ``error_rad`` stays < ``tol_rad`` to the end.

    0.0 when it is below from the start; None when the last sample is not.
    """
    err = np.asarray(error_rad, dtype=float)
    above = np.flatnonzero(~(err < tol_rad))
    if above.size == 0:
        return 0.0
    last = int(above[-1])
    if last + 1 >= err.size:
        return None
    return float(time_s[last + 1])


def _run_cpg(
    gait: Gait, params: CpgParams, theta0: FloatArray, r: float, dt: float, steps: int
) -> FloatArray:
    """(steps + 1, N) phases [rad] of :meth:`Cpg.step` runs from ``theta0``, clock 0."""
    cpg = Cpg(gait, params, state=CpgState.at_phases(np.asarray(theta0, float), r))
    out = np.empty((steps + 1, gait.num_legs))
    out[0] = cpg.state.theta
    step = cpg.step
    for j in range(1, steps + 1):
        out[j] = step(dt).theta
    return out


def convergence_preview(
    gait: Gait,
    params: CpgParams | None = None,
    cycles: int = 3,
    seeds: Sequence[int] = (0, 1, 2),
    dt_s: float = 0.005,
    tol_rad: float = COUPLING_TOL_RAD,
    max_steps_per_cycle: int = 150,
) -> ConvergencePreview:
    """Run the CPG alone (no robot: :meth:`Cpg.step`, every leg enabled) from
    seeded random initial phases (``numpy.random.default_rng(seed)``, uniform
    in [0, 2pi); amplitude r = sqrt(mu) = 1) over ``cycles`` periods of
    ``gait``, the gait clock starting at 0, and measure when each run couples
    (max wrapped phase error to the coupled cycle, see
    :class:`ConvergencePreview`, below ``tol_rad`` until the end).

    The step is coarse for speed: ``dt_s`` (5 ms) rounded so that a cycle
    has a whole number of steps, at least 60 and at most
    ``max_steps_per_cycle`` (150: 8 ms for the 1.2 s tripod, 16 ms for a
    2.4 s gait), whereas the controller runs at 1 ms. The feedforward still
    lands each leg on its keyframe on time, and the coupling time agrees with
    a 1 ms run to within about one coarse step (tested). Pass ``dt_s=0.001,
    max_steps_per_cycle=10**6`` for a reference run.

    Raises:
        PreviewError: cycles < 1, dt_s not finite > 0, no seeds.
    """
    params = CpgParams() if params is None else params
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 1:
        raise PreviewError(f"cycles must be an int >= 1, got {cycles!r}")
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
        raise PreviewError(f"dt_s must be finite and > 0 [s], got {dt_s!r}")
    if isinstance(max_steps_per_cycle, bool) or not isinstance(max_steps_per_cycle, int):
        raise PreviewError(f"max_steps_per_cycle must be an int, got {max_steps_per_cycle!r}")
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise PreviewError("give at least one seed")
    period = gait.period_s
    per_cycle = max(MIN_STEPS_PER_CYCLE, round(period / dt_s))
    per_cycle = min(per_cycle, max(MIN_STEPS_PER_CYCLE, max_steps_per_cycle))
    dt = period / per_cycle
    steps = cycles * per_cycle
    time_s: FloatArray = np.arange(steps + 1, dtype=float) * dt
    n = gait.num_legs
    r = math.sqrt(params.mu)
    phases = np.empty((len(seeds), steps + 1, n))
    for s, seed in enumerate(seeds):
        phases[s] = _run_cpg(gait, params, initial_phases(seed, n), r, dt, steps)
    # the coupled cycle: from keyframe 0 at clock 0, feedforward on; the
    # second cycle is kept (the first can carry a small start transient)
    locked = dataclasses.replace(params, feedforward=True)
    cycle = _run_cpg(gait, locked, gait.keyframes[0], r, dt, 2 * per_cycle)[per_cycle:]
    reference = cycle[np.arange(steps + 1) % per_cycle]
    nominal = phases_at_many(gait, time_s / period)
    error = np.abs(wrap_to_pi(phases - reference[None, :, :])).max(axis=2)
    coupling = tuple(coupling_time(time_s, error[s], tol_rad) for s in range(len(seeds)))
    target_t: list[float] = []
    target_k: list[int] = []
    for c in range(cycles):
        for k, frac in enumerate(gait.times):
            target_t.append((c + float(frac)) * period)
            target_k.append(k)
    target_t.append(cycles * period)
    target_k.append(0)
    return ConvergencePreview(
        time_s=_ro(time_s),
        phases=_ro(phases),
        target_times_s=_ro(target_t),
        target_phases=_ro(gait.keyframes[np.array(target_k)]),
        target_keyframes=_ro(target_k, int),
        reference_phases=_ro(reference),
        nominal_phases=_ro(nominal),
        max_error_rad=_ro(error),
        coupling_time_s=coupling,
        seeds=seeds,
        dt_s=float(dt),
        tol_rad=float(tol_rad),
    )


# ---------------------------------------------------------------- stability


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
        body_free_margin_m: (K,) the margin with the body centred and no
            search: what the gait would do without the stabilisers.
        body_offset_m: (K, 2) body offset [m] used for ``margin_m``.
        unstable_intervals: (start, end) cycle fractions where ``margin_m``
            < 0 (an interval running past the end of the cycle is split at
            1 -> 0).
        body_free_unstable_intervals: the same for ``body_free_margin_m``.
        warnings: one message per unstable interval, e.g. ``"unstable from
            23% to 31% of the cycle (keyframe 2 -> 3): min margin -0.041 m"``.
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
        """(N, 3) task-space feet in the body frame [m] (r = sqrt(mu))."""
        state = CpgState.at_phases(theta, math.sqrt(self.mu))
        return foot_positions(state, self.nominal, self.stride, self.clearance, self.mu)

    def com(self, feet_in_body: FloatArray) -> FloatArray:
        """(3,) COM in the body frame [m] with the legs reaching ``feet_in_body``."""
        angles = self.robot.ik(feet_in_body).joint_angles
        parts = np.asarray(self.robot.leg_com_contributions(angles), float)
        return np.asarray((self.base + parts.sum(axis=0)) / self.mass)


def _intervals(fraction: FloatArray, bad: BoolArray) -> tuple[tuple[float, float], ...]:
    """Runs of ``bad`` samples as (start, end) cycle fractions; a sample k
    covers [k/K, (k+1)/K)."""
    k = len(fraction)
    step = 1.0 / k
    out: list[tuple[float, float]] = []
    start: int | None = None
    for j in range(k + 1):
        flag = bool(bad[j]) if j < k else False
        if flag and start is None:
            start = j
        elif not flag and start is not None:
            out.append((float(start * step), float(min(j * step, 1.0))))
            start = None
    return tuple(out)


def _interval_runs(bad: BoolArray) -> list[tuple[int, int]]:
    runs: list[tuple[int, int]] = []
    start: int | None = None
    for j, flag in enumerate([*bad.tolist(), False]):
        if flag and start is None:
            start = j
        elif not flag and start is not None:
            runs.append((start, j))
            start = None
    return runs


def _warnings(
    gait: Gait, fraction: FloatArray, margin: FloatArray, what: str = "unstable"
) -> tuple[str, ...]:
    k = len(fraction)
    out = []
    for a, b in _interval_runs(margin < 0.0):
        seg_a = gait.segment_at(float(fraction[a]))[0]
        seg_b = gait.segment_at(float(fraction[b - 1]))[0]
        m = gait.num_keyframes
        if seg_a == seg_b:
            where = f"keyframe {seg_a + 1} -> {(seg_a + 1) % m + 1}"
        else:
            where = f"keyframes {seg_a + 1} -> {(seg_b + 1) % m + 1}"
        low = float(np.min(margin[a:b]))
        low_text = "fewer than 3 feet down" if low == -math.inf else f"min margin {low:.3f} m"
        out.append(
            f"{what} from {100 * a / k:.0f}% to {100 * b / k:.0f}% of the cycle ({where}): "
            f"{low_text}"
        )
    return tuple(out)


def body_free_margins(
    robot: Robot, gait: Gait, fraction: FloatArray, mu: float = 1.0
) -> FloatArray:
    """(K,) margins [m] at cycle fractions with the body centred and no
    search: feet from ``gait.phases_at`` via :func:`~gaitstudio.cpg.foot_positions`,
    joint angles by ``robot.ik``, COM from the robot's mass properties,
    grounded feet by :func:`~gaitstudio.phase.on_ground`."""
    gait = gait.for_robot(robot.leg_names)
    kin = _Kinematics(robot, mu)
    theta = phases_at_many(gait, np.asarray(fraction, float))
    feet = np.array([kin.feet(t) for t in theta])
    com = np.array([kin.com(f) for f in feet])
    return np.asarray(batch_margins(feet[:, :, :2], on_ground(theta), com[:, :2]))


def _exact_margins(feet_xy: FloatArray, grounded: BoolArray, com_xy: FloatArray) -> FloatArray:
    """Margins whose negative values are real distances (batch_margins' sign only)."""
    fast = np.asarray(batch_margins(feet_xy, grounded, com_xy), float)
    for j in np.flatnonzero((fast < 0.0) & np.isfinite(fast)):
        fast[j] = stability_margin(feet_xy[j][grounded[j]], com_xy[j])
    return fast


def _fast_stability(
    robot: Robot, gait: Gait, params: ControllerParams, fraction: FloatArray
) -> tuple[FloatArray, BoolArray, FloatArray, FloatArray]:
    """The quasi-static approximation of the controller (see stability_preview)."""
    kin = _Kinematics(robot, params.cpg.mu)
    body = params.body
    theta = phases_at_many(gait, fraction)
    feet = np.array([kin.feet(t) for t in theta])
    grounded = on_ground(theta)
    m = gait.num_keyframes
    key_feet = np.array([kin.feet(row) for row in gait.keyframes])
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
        sample_dt = period / k_count
        sub = max(1, math.ceil(sample_dt / 0.005))
        h = sample_dt / sub
        offset = targets[0].copy()
        velocity = np.zeros(2)
        for _cycle in range(2):  # one cycle to settle, one recorded
            for j in range(k_count):
                new_segment = j == 0 or seg[j] != seg[j - 1]
                if new_segment:
                    gap = float(np.hypot(*(targets[j] - offset)))
                    region = regions[j]
                    next_margin = (
                        stability_margin(region, com0 + offset) if len(region) else -math.inf
                    )
                    if gap > body.hold_threshold_m and next_margin < body.hold_margin_m:
                        offset, velocity = targets[j].copy(), np.zeros(2)
                        held[j] = _cycle == 1
                offsets[j] = offset
                for _ in range(sub):
                    accel = body.kp * (targets[j] - offset) - body.kd * velocity
                    velocity = velocity + accel * h
                    speed = float(np.hypot(*velocity))
                    if speed > body.max_speed_mps:
                        velocity = velocity * (body.max_speed_mps / speed)
                    offset = offset + velocity * h
    lifted = np.concatenate((offsets, np.zeros((k_count, 1))), axis=1)
    feet_body = feet - lifted[:, None, :]
    com = np.array([kin.com(f) for f in feet_body])
    margins = _exact_margins(feet_body[:, :, :2], grounded, com[:, :2])
    return margins, held, offsets, feet


def _controller_stability(
    robot: Robot, gait: Gait, params: ControllerParams, fraction: FloatArray, tick_s: float
) -> tuple[FloatArray, BoolArray, FloatArray]:
    """Run the real controller: 2 cycles of start-up, then bin one cycle of
    the gait clock into the samples (min margin per bin, held if any tick was)."""
    controller = GaitController(robot, gait, params)
    period = gait.period_s
    k_count = len(fraction)
    margins = np.full(k_count, np.inf)
    held = np.zeros(k_count, bool)
    offsets = np.zeros((k_count, 2))
    seen = np.zeros(k_count, bool)
    cpg = controller._cpg  # the gait clock is not in the snapshot
    t_limit = 20.0 * period + 10.0
    while controller.time_s < 2.0 * period and controller.time_s < t_limit:
        controller.step(tick_s)
    # wait for the clock to wrap to the cycle start, then record one cycle
    previous = cpg.clock_s
    started = False
    while controller.time_s < t_limit:
        snap = controller.step(tick_s)
        clock = cpg.clock_s
        wrapped = clock < previous - 0.5 * period
        previous = clock
        if wrapped and started:
            break
        if wrapped:
            started = True
        if not started:
            continue
        j = min(int(clock / period * k_count), k_count - 1)
        margins[j] = min(margins[j], snap.margin_m)
        held[j] |= snap.held
        offsets[j] = snap.body_offset_m
        seen[j] = True
    # bins no tick fell in (tick longer than a bin) take the previous bin's values
    for j in range(k_count):
        if not seen[j]:
            margins[j] = margins[j - 1]
            offsets[j] = offsets[j - 1]
    return margins, held, offsets


def stability_preview(
    robot: Robot,
    gait: Gait,
    params: ControllerParams | None = None,
    samples: int = 120,
    method: str = FAST,
    tick_s: float = 0.005,
) -> StabilityPreview:
    """Predicted static stability margin over one cycle of ``gait`` once walking.

    ``method="fast"`` (default, 80-95 ms): running the real controller takes
    1-6 s per gait (measured, see the module docstring), too slow for every
    edit. The fast method assumes the CPG is coupled (phases =
    ``gait.phases_at``) and models the controller's body translation
    quasi-statically: at each sample the body target is the controller's
    predictive target (centroid of the polygon of the feet that stay down
    until the next keyframe intersected with the next keyframe's polygon,
    :func:`gaitstudio.body.predictive_target`); the body follows it with the
    controller's PD gains and speed bound over two cycles (the first to
    settle), and at each keyframe change where the body is farther than
    ``hold_threshold_m`` from its target while the COM is less than
    ``hold_margin_m`` inside the target region, the CPG is held until the
    body gets there (``held``; the hold takes no cycle time). Not modelled:
    the stable-arrangement search (the controller delays a liftoff that
    would be unstable, so brief small dips below 0 just after a liftoff can
    show here that the real run does not have: hind, -0.003 m at one
    sample), CPG
    transients and the CPG's non-uniform stance phase rate (eq. 8), the
    hold's time limit, the COM shift of the legs in the body target.

    ``method="controller"``: run :class:`GaitController` kinematically at
    ``tick_s`` for two cycles to get past the start-up, then record one cycle
    of the gait clock, binned into the samples (min margin per bin).

    Raises:
        PreviewError: samples < 8, an unknown method.
    """
    params = ControllerParams() if params is None else params
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 8:
        raise PreviewError(f"samples must be an int >= 8, got {samples!r}")
    gait = gait.for_robot(robot.leg_names)
    fraction = np.arange(samples) / samples
    free = body_free_margins(robot, gait, fraction, params.cpg.mu)
    if method == FAST:
        margin, held, offsets, _ = _fast_stability(robot, gait, params, fraction)
    elif method == CONTROLLER:
        margin, held, offsets = _controller_stability(robot, gait, params, fraction, tick_s)
    else:
        raise PreviewError(f"method must be {FAST!r} or {CONTROLLER!r}, got {method!r}")
    return StabilityPreview(
        fraction=_ro(fraction),
        margin_m=_ro(margin),
        held=_ro(held, bool),
        body_free_margin_m=_ro(free),
        body_offset_m=_ro(offsets),
        unstable_intervals=_intervals(fraction, margin < 0.0),
        body_free_unstable_intervals=_intervals(fraction, free < 0.0),
        warnings=_warnings(gait, fraction, margin),
        method=method,
    )


# ---------------------------------------------------------------- footfall


@dataclass(frozen=True)
class Footfall:
    """Ground-contact intervals per leg, for a footfall diagram.

    Attributes:
        legs: leg names (one row of the diagram each).
        intervals_s: per leg, (start, end) contact intervals [s].
        duration_s: length of the time axis [s] (one period for a gait).
        start_s: start of the time axis [s] (0 for a gait).
        window: (start, end) [s] to mark (e.g. a transition), or None.
    """

    legs: tuple[str, ...]
    intervals_s: tuple[tuple[tuple[float, float], ...], ...]
    duration_s: float
    start_s: float = 0.0
    window: tuple[float, float] | None = None

    @property
    def duty_factors(self) -> tuple[float, ...]:
        """Per leg, the fraction of the time axis on the ground."""
        d = self.duration_s
        return tuple(sum(b - a for a, b in leg) / d if d > 0 else 0.0 for leg in self.intervals_s)


def footfall_data(gait: Gait, samples: int = 720) -> Footfall:
    """Contact intervals per leg over one cycle [s], from ``gait.footfall()``."""
    period = gait.period_s
    intervals = tuple(
        tuple((a * period, b * period) for a, b in leg) for leg in gait.footfall(samples)
    )
    return Footfall(tuple(gait.legs), intervals, period)


def footfall_from_trace(
    time_s: FloatArray,
    grounded: BoolArray,
    window: tuple[float, float] | None = None,
    legs: Sequence[str] | None = None,
) -> Footfall:
    """Contact intervals per leg from a recorded run.

    Args:
        time_s: (T,) increasing sample times [s].
        grounded: (T, N) True where a foot is on the ground; sample j holds
            until sample j + 1, so a contact starting at sample a and ending
            (first False) at sample b is [time_s[a], time_s[b]); one still on
            at the end closes at time_s[-1].
        window: (start, end) [s] to mark, e.g. the transition.
        legs: leg names; default "1".."N".

    Raises:
        PreviewError: shapes that do not fit, non-increasing times.
    """
    t = np.asarray(time_s, dtype=float)
    g = np.asarray(grounded, dtype=bool)
    if t.ndim != 1 or t.size == 0 or g.ndim != 2 or g.shape[0] != t.size:
        raise PreviewError(f"time_s (T,) and grounded (T, N) do not fit: {t.shape}, {g.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise PreviewError("time_s must be finite and strictly increasing")
    n = g.shape[1]
    names = tuple(str(i + 1) for i in range(n)) if legs is None else tuple(legs)
    if len(names) != n:
        raise PreviewError(f"{len(names)} leg names for {n} columns")
    if window is not None:
        if len(window) != 2 or not window[0] <= window[1]:
            raise PreviewError(f"window must be (start, end) with start <= end, got {window!r}")
        window = (float(window[0]), float(window[1]))
    out = []
    padded = np.vstack((np.zeros((1, n), bool), g, np.zeros((1, n), bool)))
    edges = np.diff(padded.astype(np.int8), axis=0)
    for i in range(n):
        starts = np.flatnonzero(edges[:, i] == 1)
        ends = np.flatnonzero(edges[:, i] == -1)
        leg = []
        for a, b in zip(starts, ends, strict=True):
            end = float(t[b]) if b < t.size else float(t[-1])
            if end > t[a]:
                leg.append((float(t[a]), end))
        out.append(tuple(leg))
    return Footfall(names, tuple(out), float(t[-1] - t[0]), float(t[0]), window)


__all__ = [
    "COUPLING_TOL_RAD",
    "ConvergencePreview",
    "Footfall",
    "PreviewError",
    "StabilityPreview",
    "body_free_margins",
    "convergence_preview",
    "coupling_time",
    "footfall_data",
    "footfall_from_trace",
    "initial_phases",
    "stability_preview",
]
