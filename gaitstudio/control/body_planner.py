"""When and where the body moves: the predictive body target and CPG holds.

:class:`BodyPlanner` is the scheduling half of the body translation (paper
Section V.C); the geometry (:func:`~gaitstudio.control.body.predictive_target`) and
the PD step (:func:`~gaitstudio.control.body.pd_step`) are in :mod:`gaitstudio.control.body`.
Once per control tick the controller calls :meth:`BodyPlanner.update`, which

- recomputes the target at every keyframe change and every
  ``BodyParams.update_period_s``: the CPG is played forward to the next
  keyframe, the polygon of the feet that stay down is intersected with the
  next keyframe's polygon, and the target is the point the COM should reach
  there, shortened until every supporting foot stays reachable by IK;
- starts a *hold* at a keyframe change (the controller then freezes the CPG
  while the body moves) when the body is far from its new target, the COM
  is near the edge of the next support polygon and no leg is on its way
  through the air, and ends it once the body has settled, the COM is safe,
  or ``max_hold_s`` has passed.

All positions are planar (x, y) in the grasp frame [m]; times in seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from gaitstudio.arrays import read_only
from gaitstudio.control.body import (
    BodyParams,
    BodyTarget,
    BoolArray,
    FloatArray,
    lift_xy,
    predictive_target,
)
from gaitstudio.control.tick_kernel import hold_ends
from gaitstudio.cpg.generator import Cpg, CpgState
from gaitstudio.gait.model import Gait
from gaitstudio.gait.phase import on_ground
from gaitstudio.geometry import convex, convex_kernels
from gaitstudio.geometry.stability import grounded_margin, stability_margin
from gaitstudio.robot import leg_kernels
from gaitstudio.robot.model import Robot

#: A hold ends once the body moves slower than this [m/s] (and is close).
_SETTLED_SPEED_MPS = 0.05
#: Halvings of the reachable fraction of a body target (resolution 1/64).
_BISECTIONS = 6
_NO_LEGS = np.zeros(0, bool)  # an empty mask: the kernel skips that support
#: A predicted leg this close short of (or past) its target phase [rad] is
#: taken at the target: the CPG lands it there on time, but the coarse
#: prediction leaves a landing leg ~10 mrad short of pi, in the air, so the
#: next support and its reach went unchecked (hind: the middle leg landed
#: out of reach, 2026-12-22).
_SNAP_RAD = 0.1


#: A leg in the air this close short of touchdown [rad] at the next keyframe
#: lands soon after it: its touchdown point is kept reachable already.
_LANDING_SOON_RAD = 0.5

_ZERO_XY = read_only(np.zeros(2))


class BodyPlanner:
    """The body target and the hold flag of one controller (one owner: the
    controller's tick). ``task_feet`` maps a CPG state to the feet in the
    grasp frame (N, 3) [m]."""

    def __init__(self, robot: Robot, task_feet: Callable[[CpgState], FloatArray]) -> None:
        self._robot = robot
        self._task_feet = task_feet
        self._nominal = np.asarray(robot.nominal_feet_in_body, float)
        self._target = read_only(np.zeros(2))
        self._geometry: BodyTarget | None = None
        self._holding = False
        self._key = b""  # the target phases of the last retarget, as bytes
        self._kappa: FloatArray | None = None  # the target array last seen
        self._next_update_s = 0.0
        self._hold_start_s = 0.0
        self._next_margin = float("inf")
        self._pred_cache: tuple[bytes, _Prediction] | None = None
        self._home_of: tuple[Gait, FloatArray] | None = None
        self._transitioning = False

    @property
    def target(self) -> FloatArray:
        """Where the body offset is driven to, grasp frame (2,) [m] (read-only)."""
        return self._target

    @property
    def geometry(self) -> BodyTarget | None:
        """The polygons behind the target (None before the first update)."""
        return self._geometry

    @property
    def holding(self) -> bool:
        """The CPG waits for the body."""
        return self._holding

    @property
    def next_update_s(self) -> float:
        """When the next periodic retarget is due [s] (controller time)."""
        return self._next_update_s

    def is_current(self, target_phases: FloatArray, time_s: float) -> bool:
        """No retarget is due at ``time_s`` [s] for the CPG's
        ``target_phases``: the very array of the last update (the CPG's plan
        keeps one per keyframe) and before the next periodic retarget. A
        tick that runs without :meth:`update` (the compiled tick) needs it."""
        return target_phases is self._kappa and time_s < self._next_update_s

    def hold_rule(self, params: BodyParams) -> tuple[float, float, float, float, bool, float]:
        """The constants of the hold's end (:func:`gaitstudio.control.tick_kernel.hold_ends`
        after the target, body state, time left and time): the hold's start [s], the
        longest hold [s], the settle tolerance [m] and speed [m/s], whether
        the COM is safe at the next keyframe, the on-time speed [m/s]."""
        safe = self._next_margin >= params.hold_margin_m + params.settle_tol_m
        return (
            self._hold_start_s, params.max_hold_s, params.settle_tol_m, _SETTLED_SPEED_MPS,
            bool(safe), on_time_fraction(params, self._transitioning) * params.max_speed_mps,
        )  # fmt: skip

    def resume(self, holding: bool) -> None:
        """Take the hold flag ``holding`` from ticks that ran without
        :meth:`update` (the compiled tick ends holds by the same rule)."""
        self._holding = bool(holding)

    def end_hold(self) -> None:
        """End a hold now (a transition request: the hold waited for the old
        plan's keyframe; the next update decides on the new plan's)."""
        self._holding = False

    def invalidate(self) -> None:
        """Recompute the target and the prediction behind it at the next update
        (a new gait or transition: the same target phases can then be reached
        at another time, so the cached prediction is dropped too)."""
        self._key = b""
        self._kappa = None
        self._pred_cache = None

    def update(
        self,
        params: BodyParams,
        cpg: Cpg,
        *,
        time_s: float,
        offset: FloatArray,
        velocity: FloatArray,
        com_xy: FloatArray,
        margin_m: float,
        measured_contacts: BoolArray,
        settling: bool = False,
    ) -> None:
        """Recompute the target when due and start or end holds.

        Args:
            params: the body parameters now (they may change live).
            cpg: the controller's CPG (read only).
            time_s: the controller's clock [s].
            offset, velocity: the body offset [m] and its rate [m/s].
            com_xy: the COM with the body centred, grasp frame [m].
            margin_m: the stability margin of the current stance [m].
            measured_contacts: the backend's foot contacts (N,).
            settling: a transition was requested and its legs have not
                coupled yet, its CPG part running or ended (its holds end
                as a transition's do).
        """
        if not params.enabled:
            self._target = read_only(np.zeros(2))
            self._holding = False
            return
        self._transitioning = settling or cpg.transition_destination is not None
        kappa = cpg.target_phases
        if kappa is self._kappa:  # the same target object as last tick (most ticks)
            key, changed = self._key, False
        else:
            key = kappa.tobytes()
            changed = key != self._key
            self._kappa = kappa
        if changed or time_s >= self._next_update_s:
            self._next_update_s = time_s + params.update_period_s
            self._key = key
            self._retarget(params, cpg, key, offset, com_xy, margin_m, measured_contacts)
            gap = float(np.hypot(*(self._target - offset)))
            if (
                changed
                and not self._holding
                and gap > params.hold_threshold_m
                and gap > on_time_reach(params, cpg.time_left_s, self._transitioning)
                and self._next_margin < params.hold_margin_m
                and not _swinging(cpg.state.theta, kappa)
            ):
                self._holding = True
                self._hold_start_s = time_s
        if self._holding:
            t = self._target
            rule = self.hold_rule(params)
            if hold_ends(t[0], t[1], offset[0], offset[1], velocity[0], velocity[1],
                         cpg.time_left_s, time_s, *rule):  # fmt: skip
                self._holding = False

    def _retarget(
        self,
        p: BodyParams,
        cpg: Cpg,
        key: bytes,
        offset: FloatArray,
        com_xy: FloatArray,
        margin_m: float,
        measured_contacts: BoolArray,
    ) -> None:
        """A new target, its polygons and the next keyframe's margin (``key``:
        the target phases' bytes, the prediction cache's key)."""
        pred = self._predict(cpg, key, cpg.time_left_s)
        home_xy = com_xy + self.home_shift(p, cpg.target_gait)
        now_state = cpg.state
        feet_now = self._task_feet(now_state)
        grounded_now = on_ground(now_state.theta)
        target = predictive_target(
            feet_now[:, :2],
            grounded_now & pred.through,
            pred.feet[:, :2],
            pred.grounded,
            preferred_xy=home_xy if p.target_rule == "nearest" else None,
            margin_m=p.target_margin_m,
        )
        self._geometry = target
        point = target.point
        if p.lookahead and p.target_rule == "nearest":
            ahead = _lookahead(
                cpg, pred, feet_now, grounded_now, target, home_xy, p.target_margin_m
            )
            if ahead is not None:
                point = ahead
        supporting_now = grounded_now & measured_contacts
        if margin_m < p.hold_margin_m:
            # the COM is near the edge of the feet on the ground now: make
            # the current stance safe first (else body and legs can lock:
            # neither may move without reducing the margin)
            point = _safe_point(
                feet_now[:, :2][supporting_now], com_xy + offset, p.target_margin_m, point
            )
        support = ((feet_now, supporting_now), (pred.feet, pred.grounded), *pred.extremes)
        new_target = self._reachable(point - com_xy, support)
        if np.all(np.isfinite(new_target)):  # degenerate geometry never poisons the PD
            self._target = read_only(new_target)
        safe_region = target.region if len(target.region) >= 3 else target.polygon_next
        inside = np.ones(len(safe_region), dtype=bool)
        self._next_margin = grounded_margin(safe_region, inside, com_xy + offset)

    def home_shift(self, params: BodyParams, gait: Gait) -> FloatArray:
        """Where the body is drawn to for ``gait`` (``BodyParams.home_shift``):
        (2,) [m], grasp frame. When the nominal feet of the legs the gait
        walks on do not surround the centre of all nominal feet by
        ``target_margin_m``, the mean of those feet minus that centre; else
        zero (every leg walks, or none does, or the option is off). Hind
        (front legs raised, the centre on the front edge of its feet) draws
        the COM ~0.28 m back, to where its supports' diagonals cross, so
        each diagonal handover is a short move (issue 21: hind held ~0.84 s
        at every other keyframe). Pentapod and the five-legged gaits of a
        failed leg keep the centre 0.25 m inside their feet: no shift (one
        toward their feet cost their raised leg its reach, as an arm and
        when it lands again)."""
        if not params.home_shift:
            return _ZERO_XY
        cached = self._home_of
        if cached is not None and cached[0] is gait:
            return cached[1]
        raised = gait.raised_legs
        shift = np.zeros(2)
        if raised.any() and not raised.all() and raised.shape == (len(self._nominal),):
            xy = self._nominal[:, :2]
            centre = xy.mean(axis=0)
            walking = xy[~raised]
            if len(walking) < 3 or stability_margin(walking, centre) < params.target_margin_m:
                shift = walking.mean(axis=0) - centre
        self._home_of = (gait, read_only(shift))
        return self._home_of[1]

    def _reachable(
        self, offset: FloatArray, support: tuple[tuple[FloatArray, BoolArray], ...]
    ) -> FloatArray:
        """The largest fraction of ``offset`` [m] (bisection, 6 steps) at which
        every supporting foot stays reachable by IK. ``support``: (feet in the
        grasp frame (N, 3), which of them must stay reachable) pairs. The body
        centred is taken as reachable. On Daisy the legs are nearly
        stretched at the nominal stance, so this bound matters. Planar legs
        take one compiled call (:func:`gaitstudio.robot.leg_kernels.reachable_fraction`,
        the same bisection); other legs :meth:`_reachable_generic`."""
        if not np.any(offset):
            return offset
        constants = self._robot.leg_constants
        legs = (self._robot.num_legs, 3)
        # the kernel indexes without bounds checks: only the shapes it expects
        fits = all(f.shape == legs and m.shape == legs[:1] for f, m in support)
        if constants is None or not support or not fits:
            return self._reachable_generic(offset, support)
        # the kernel takes two sets a call; under the bisection's premise
        # (reachable at s, then at every smaller s) the fraction of all the
        # sets is the least of the pairs'
        fraction = 1.0
        for i in range(0, len(support), 2):
            feet_a, mask_a = support[i]
            feet_b, mask_b = support[i + 1] if i + 1 < len(support) else (feet_a, _NO_LEGS)
            fraction = min(
                fraction,
                leg_kernels.reachable_fraction(
                    constants.ik, feet_a, mask_a, feet_b, mask_b, offset[0], offset[1], _BISECTIONS
                ),
            )
        return offset if fraction == 1.0 else fraction * offset

    def _reachable_generic(
        self, offset: FloatArray, support: tuple[tuple[FloatArray, BoolArray], ...]
    ) -> FloatArray:
        """:meth:`_reachable` with the robot's IK, whatever its legs."""

        def ok(scale: float) -> bool:
            for feet, mask in support:
                if not mask.any():
                    continue
                pts = np.where(mask[:, None], feet - lift_xy(scale * offset), self._nominal)
                if np.any(self._robot.ik(pts).clamped & mask):
                    return False
            return True

        if ok(1.0):
            return offset
        lo, hi = 0.0, 1.0
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if ok(mid):
                lo = mid
            else:
                hi = mid
        return lo * offset

    def _predict(self, cpg: Cpg, key: bytes, time_left_s: float) -> _Prediction:
        """The CPG at the next keyframe, by playing it forward (coarse steps,
        at most ~10): its phases, its feet and which of them are on the
        ground, and the legs that stay on the ground from now (or from their
        touchdown) all the way there. Cached per target: they only
        change when it does. A leg in ``through`` that has not landed yet is
        not support now: callers take ``through & on_ground(now)``."""
        if self._pred_cache is not None and self._pred_cache[0] == key:
            return self._pred_cache[1]
        now = cpg.state.theta
        step = max(0.02, time_left_s / 10.0)
        predicted = cpg.predict(time_left_s, dt_s=step)
        theta = snap_to_target(predicted.theta, cpg.target_phases)
        if not np.array_equal(theta, predicted.theta):
            predicted = CpgState.at_phases(theta, predicted.r)
        grounded = on_ground(theta)
        through = _through(now, theta) & grounded
        feet = self._task_feet(predicted)  # its amplitudes too: the stride scales with them
        extremes = self._stance_ends(cpg.state, now, theta, through)
        following = cpg.following_phases if cpg.transition_destination is not None else None
        after = None if following is None else grounded & _through(theta, following)
        for arr in (theta, through, feet, grounded, after):
            if arr is not None:
                arr.flags.writeable = False  # cached: shared by later retargets
        pred = _Prediction(theta, through, feet, grounded, extremes, after)
        self._pred_cache = (key, pred)
        return pred

    def _stance_ends(
        self, state: CpgState, now: FloatArray, then: FloatArray, through: BoolArray
    ) -> tuple[tuple[FloatArray, BoolArray], ...]:
        """The ends of the stance the legs walk before the next keyframe,
        which the feet now and then do not show: the touchdown point (pi,
        the front of the stride) of a leg that lands on the way, and the
        liftoff point (2 pi, the rear) of a leg on the ground now that lifts
        on the way. Each must be reachable when the foot gets there (pentapod's
        start-up landed leg 1 9 cm in front of a body that had gone back
        for the others, clamped for 0.47 s, 2026-12-22). (feet, mask) pairs
        as :meth:`_reachable` takes them; none when no leg does either."""
        down_now = on_ground(now)
        # a leg parked in the air just short of touchdown at the keyframe
        # lands right after it, before the body can come back for it
        landing_next = ~on_ground(then) & (np.mod(np.pi - then, 2 * np.pi) < _LANDING_SOON_RAD)
        landing = (~down_now & through) | landing_next
        lifting = down_now & ~through & ~(np.mod(then - now, 2 * np.pi) < 1e-6)
        ends: list[tuple[FloatArray, BoolArray]] = []
        for mask, phase in ((landing, np.pi), (lifting, 2 * np.pi - 1e-3)):
            if mask.any():
                feet = self._task_feet(CpgState.at_phases(np.where(mask, phase, now), state.r))
                feet.flags.writeable = False
                mask.flags.writeable = False
                ends.append((feet, mask))
        return tuple(ends)


class _Prediction(NamedTuple):
    """The CPG at the next keyframe (see :meth:`BodyPlanner._predict`)."""

    theta: FloatArray  #: (N,) phases [rad]
    through: BoolArray  #: (N,) legs on the ground from now (or touchdown) all the way there
    feet: FloatArray  #: (N, 3) task-space feet [m], grasp frame
    grounded: BoolArray  #: (N,) legs on the ground then
    #: (feet (N, 3), mask (N,)) pairs: stance ends walked on the way
    extremes: tuple[tuple[FloatArray, BoolArray], ...]
    #: (N,) in a transition, legs down then that stay down all the way to the
    #: destination's keyframe after its end (``BodyParams.lookahead``); else None
    after: BoolArray | None = None


def _lookahead(
    cpg: Cpg,
    pred: _Prediction,
    feet_now: FloatArray,
    grounded_now: BoolArray,
    target: BodyTarget,
    com_xy: FloatArray,
    margin_m: float,
) -> FloatArray | None:
    """In a transition, the target cut by the support of the destination's
    keyframe after the transition's end (``pred.after``: the legs on the
    ground at the end that stay down all the way to that keyframe;
    ``BodyParams.lookahead``), or None (a steady gait, fewer than three such
    feet, or no room: :func:`~gaitstudio.control.body.lookahead_target`,
    whose kernel this calls with the planner's own arrays: it runs at every
    retarget of a prediction)."""
    after = pred.after
    if cpg.transition_destination is None or after is None or len(target.region) < 3:
        return None
    if np.count_nonzero(after) < 3:
        return None
    nxt = pred.feet[:, :2]
    sx, sy = convex_kernels.mean_shift(
        feet_now[:, :2], grounded_now & pred.through, nxt, pred.grounded
    )
    found, x, y = convex_kernels.lookahead_point(
        target.region, nxt, after, sx, sy, float(com_xy[0]), float(com_xy[1]), margin_m
    )
    return np.array((x, y)) if found else None


def on_time_fraction(params: BodyParams, transitioning: bool) -> float:
    """``BodyParams.transition_on_time_fraction`` in a transition, else
    ``BodyParams.on_time_fraction``."""
    return params.transition_on_time_fraction if transitioning else params.on_time_fraction


def on_time_reach(params: BodyParams, time_left_s: float, transitioning: bool = False) -> float:
    """How far [m] the body can still go before the next keyframe,
    ``time_left_s`` [s] away, at :func:`on_time_fraction` of its top speed:
    a hold ends (or does not start) once the body's way to its target is no
    longer than that."""
    fraction = on_time_fraction(params, transitioning)
    return fraction * params.max_speed_mps * max(time_left_s, 0.0)


def snap_to_target(theta: FloatArray, kappa: FloatArray, tol_rad: float = _SNAP_RAD) -> FloatArray:
    """``theta`` (N,) [rad] with each leg still in the air less than
    ``tol_rad`` short of a target ``kappa`` on the ground replaced by the
    target: where the played-forward CPG lands it at the keyframe. Other
    legs keep their phase (a leg past its target has not gone round)."""
    theta = np.array(theta, float)
    kappa = np.asarray(kappa, float)
    gap = np.mod(kappa - theta, 2 * np.pi)
    landing = (gap < tol_rad) & on_ground(kappa) & ~on_ground(theta)
    theta[landing] = kappa[landing]
    return theta


def _through(now: FloatArray, then: FloatArray) -> BoolArray:
    """(N,) legs on the ground all the way from phases ``now`` to ``then``
    [rad], or from their touchdown (pi) when in the air now, without
    passing through swing (``then`` itself is not checked). A leg in the air
    counts once it has landed (callers AND with ``on_ground``): at coarse
    control ticks, or with strong Kuramoto coupling, the CPG leaves a
    landing leg a little short of pi at a keyframe (1.6 mrad at 200 Hz,
    35 mrad at lambda 25), and it stays down for the whole step."""
    start = np.where(on_ground(now), now, np.pi)
    travel = np.mod(then - start, 2 * np.pi)
    travel = np.where(travel > 2 * np.pi - 1e-3, 0.0, travel)
    stays = (travel < 1e-6) | ((start >= np.pi - 1e-3) & (start + travel <= 2 * np.pi + 1e-3))
    return np.asarray(stays)


def _swinging(theta: FloatArray, kappa: FloatArray) -> bool:
    """A leg is in the air on its way somewhere (not a raised leg at its
    target). Holding the CPG then would freeze it mid-air, possibly with the
    COM on the edge of the remaining support, so no hold starts."""
    ahead = np.mod(kappa - theta, 2 * np.pi)
    moving = (ahead > 0.05) & (ahead < 2 * np.pi - 0.05)
    return bool(np.any(~on_ground(theta) & moving))


def _safe_point(
    feet_xy: FloatArray, com_xy: FloatArray, margin_m: float, fallback: FloatArray
) -> FloatArray:
    """Point of the support polygon of ``feet_xy`` shrunk by ``margin_m`` (or
    by half of it, if that leaves nothing) nearest to ``com_xy``."""
    if len(feet_xy) < 3:
        return fallback
    hull = convex.convex_hull(convex.points(feet_xy))
    if len(hull) < 3:
        return fallback
    x, y = np.asarray(com_xy, float).tolist()
    for shrink in (margin_m, 0.5 * margin_m):
        near = convex.nearest_inside(hull, (x, y), shrink)
        if near is not None:
            return np.array(near)
    return np.array(convex.centroid(hull))


__all__ = ["BodyPlanner", "on_time_fraction", "on_time_reach", "snap_to_target"]
