"""GaitController: CPG + stable-arrangement search + body translation + IK.

One control tick (DESIGN.md "Data flow"):

1. the body offset takes one PD step toward its predictive target (rejected
   if it would make the current stance less stable than allowed);
2. the CPG proposes its full update; the feet it implies are turned into
   joint angles (IK) and per-leg centre-of-mass parts;
3. the stable-arrangement search picks the enable mask with the most legs
   whose predicted state keeps the COM inside the support polygon (with the
   paper's fallback), and only those oscillators are committed;
4. the snapshot (immutable) carries everything a runner or the GUI needs.

At keyframe changes the CPG is *held* (clock and legs frozen) while the body
moves, when the body is far from its new target (paper: "pauses in the CPG
update at keyframe changes"). Every run starts with all feet on the ground
at their nominal positions (all oscillators at 3pi/2) and a start-up
transition into the gait, whose first hold places the body before the first
liftoff.

The controller contains no randomness: a run is a pure function of its
inputs (the ``seed`` of the command line only perturbs physics).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gaitstudio import convex
from gaitstudio.backend import BackendState
from gaitstudio.body import BodyParams, BodyTarget, pd_step, predictive_target
from gaitstudio.cpg import Cpg, CpgParams, CpgState, foot_positions
from gaitstudio.errors import ControllerError
from gaitstudio.gait import Gait
from gaitstudio.metrics import TransitionRecorder, TransitionStatus, phase_error
from gaitstudio.robot import Robot
from gaitstudio.stability import (
    SearchResult,
    SearchStats,
    grounded_margin,
    search_arrangement,
    stability_margin,
    support_polygon,
)

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

START_PHASE = 1.5 * np.pi  #: every oscillator starts at mid-stance [rad]
GROUND_SIN_TOL = 1e-3  #: a foot with sin(theta) below this is on the ground


def on_ground(theta: FloatArray) -> BoolArray:
    """Feet on the ground: stance (sin theta <= 0) or within GROUND_SIN_TOL of
    it, i.e. less than ~0.1 mm above the ground for an 8 cm clearance. A leg
    that lands exactly at a keyframe's pi must count as landed even when the
    integration overshoots it by a rounding error."""
    return np.asarray(np.sin(theta) <= GROUND_SIN_TOL)


@dataclass(frozen=True)
class ControllerParams:
    """Controller parameters (defaults are the project's documented choices).

    Attributes:
        cpg: CPG parameters (lambda, alpha, beta, mu, gamma, omega bound...).
        body: body translation parameters.
        leg_search: run the stable-arrangement search (off: every leg always
            updates; used for the ablation).
        search_margin_m: a candidate is stable when the COM is at least this
            far inside the predicted support polygon [m].
        coupling_tol_rad: phase tolerance for "coupled to the gait" [rad].
        transition_target: "auto" (the paper: closest point when the
            destination is stable there, else the closest stable keyframe),
            "closest-point", or "keyframe" (closest keyframe).
    """

    cpg: CpgParams = field(default_factory=CpgParams)
    body: BodyParams = field(default_factory=BodyParams)
    leg_search: bool = True
    search_margin_m: float = 0.005
    coupling_tol_rad: float = 0.02
    transition_target: str = "auto"

    def __post_init__(self) -> None:
        if self.search_margin_m < 0:
            raise ControllerError("ControllerParams.search_margin_m must be >= 0")
        if self.coupling_tol_rad <= 0:
            raise ControllerError("ControllerParams.coupling_tol_rad must be > 0")
        if self.transition_target not in ("auto", "closest-point", "keyframe"):
            raise ControllerError(
                "ControllerParams.transition_target must be auto, closest-point or keyframe"
            )


@dataclass(frozen=True)
class ControllerSnapshot:
    """The controller's state after one tick. Frames: ``*_in_body`` is the
    body frame; ``body_offset_m`` / ``body_target_m`` are in the grasp frame.
    Polygons are computed on first access (most ticks nobody looks)."""

    time_s: float
    tick: int
    gait_name: str
    destination_name: str | None
    transition: TransitionStatus | None
    phases: FloatArray
    amplitudes: FloatArray
    target_phases: FloatArray
    target_keyframe: int
    grounded: BoolArray
    enabled: BoolArray
    arrangements_checked: int
    fallback: bool
    held: bool
    foot_targets_in_body: FloatArray
    joint_targets: FloatArray
    ik_clamped: BoolArray
    body_offset_m: FloatArray
    body_target_m: FloatArray
    com_in_body: FloatArray
    margin_m: float
    step_time_s: float
    _target: BodyTarget | None

    @classmethod
    def _of(cls, **fields: Any) -> ControllerSnapshot:
        """Build without the frozen ``__init__`` (one ``object.__setattr__``
        per field: ~10 us of a 100 us tick). Same fields, still frozen."""
        if fields.keys() != _SNAPSHOT_FIELDS:
            raise ControllerError(f"snapshot fields differ: {set(fields) ^ _SNAPSHOT_FIELDS}")
        snap = object.__new__(cls)
        snap.__dict__.update(fields)
        return snap

    @cached_property
    def support_polygon_in_body(self) -> FloatArray:
        """(H, 2) ccw hull of the grounded feet in the body frame [m]."""
        return support_polygon(self.foot_targets_in_body[self.grounded, :2])

    @cached_property
    def next_polygon_in_body(self) -> FloatArray:
        """(H, 2) predicted polygon at the next keyframe, body frame [m]."""
        if self._target is None:
            return np.zeros((0, 2))
        return self._target.polygon_next - self.body_offset_m

    @cached_property
    def target_region_in_body(self) -> FloatArray:
        """(H, 2) intersection the body moves toward, body frame [m]."""
        if self._target is None:
            return np.zeros((0, 2))
        return self._target.region - self.body_offset_m


#: A clamped foot more than this above its ground target is in the air [m].
_GROUND_TOL_M = 2e-3

_SNAPSHOT_FIELDS = frozenset(f.name for f in dataclasses.fields(ControllerSnapshot))


class GaitController:
    """Drives a robot's legs through a gait and through live transitions."""

    def __init__(self, robot: Robot, gait: Gait, params: ControllerParams | None = None) -> None:
        self.robot = robot
        self.params = params if params is not None else ControllerParams()
        self._mass = float(robot.mass_kg)
        self._base_part = np.asarray(robot.base_com_contribution, float)
        self._nominal = np.asarray(robot.nominal_feet_in_body, float)
        spec = robot.spec
        self._stride = float(spec.stride_length_m)
        self._clearance = float(spec.swing_clearance_m)
        self.standing_joint_angles = np.asarray(robot.standing_joint_angles, float)
        gait = gait.for_robot(robot.leg_names)
        start = CpgState.at_phases(np.full(robot.num_legs, START_PHASE))
        self._cpg = Cpg(gait, self.params.cpg, state=start)
        self._time = 0.0
        self._tick = 0
        self._offset = np.zeros(2)
        self._velocity = np.zeros(2)
        self._body_target = np.zeros(2)
        self._target_geom: BodyTarget | None = None
        self._target_key: bytes = b""
        self._next_update_s = 0.0
        self._holding = False
        self._hold_start = 0.0
        self._measured_contacts = np.ones(robot.num_legs, bool)
        self._next_margin = float("inf")
        self._pred_cache: tuple[bytes, FloatArray, BoolArray] | None = None
        q = self.standing_joint_angles
        self._q = q.copy()
        self._parts = np.asarray(robot.leg_com_contributions(q), float)
        self._feet = self._task_feet(self._cpg.state) - self._offset3()
        self._grounded = on_ground(self._cpg.state.theta)
        self._margin = self._margin_of(self._feet, self._grounded, self._com(self._parts))
        self._clamped = np.zeros(robot.num_legs, bool)  # legs whose IK target was clamped
        self._recorder: TransitionRecorder | None = None
        self.search_stats = SearchStats()
        self.unstable_steps = 0
        self.min_margin_m = float("inf")
        self.ik_clamped_count = 0
        self.held_s = 0.0
        self._begin(gait, startup=True)

    # ------------------------------------------------------------------ API
    @property
    def time_s(self) -> float:
        return self._time

    @property
    def gait(self) -> Gait:
        """The gait the CPG follows now (the destination once a transition ends)."""
        return self._cpg.gait

    @property
    def transition(self) -> TransitionStatus | None:
        return self._recorder.status() if self._recorder is not None else None

    def observe(self, state: BackendState) -> None:
        """Take the backend's measured foot contacts into account.

        A foot the CPG puts on the ground but that does not touch it yet (a
        physics landing that lags its target) does not count as support, so
        the stable-arrangement search keeps the other legs down until it
        lands. Kinematically the contacts are the CPG's own, so nothing
        changes there.
        """
        contacts = np.asarray(state.foot_contacts, bool)
        if contacts.shape == self._measured_contacts.shape:
            self._measured_contacts = contacts.copy()

    def request_transition(
        self, gait: Gait, duration_s: float | None = None, target: str | int | None = None
    ) -> None:
        """Start a transition to ``gait`` now; replaces one in progress.

        Args:
            gait: destination gait (legs must match the robot's).
            duration_s: requested duration [s]; default period / keyframes.
            target: "auto", "closest-point", "keyframe" or a keyframe index;
                default ``params.transition_target``.
        """
        gait = gait.for_robot(self.robot.leg_names)
        self._begin(gait, startup=False, duration_s=duration_s, target=target)

    def set_gait(self, gait: Gait) -> None:
        """Switch gaits at once, keeping the cycle fraction (no transition)."""
        self._cpg.set_gait(gait.for_robot(self.robot.leg_names))
        self._target_key = b""

    def set_params(self, **changes: object) -> None:
        """Change parameters live. Keys: ControllerParams fields, CpgParams
        fields (e.g. ``lam``), or BodyParams fields prefixed ``body_``
        (``body_enabled=False`` switches body translation off)."""
        p = self.params
        cpg_fields = {f.name for f in dataclasses.fields(CpgParams)}
        body_fields = {f.name for f in dataclasses.fields(BodyParams)}
        own = {f.name for f in dataclasses.fields(ControllerParams)} - {"cpg", "body"}
        cpg_changes, body_changes, own_changes = {}, {}, {}
        for key, value in changes.items():
            if key in own:
                own_changes[key] = value
            elif key in cpg_fields:
                cpg_changes[key] = value
            elif key.startswith("body_") and key[5:] in body_fields:
                body_changes[key[5:]] = value
            else:
                raise ControllerError(f"unknown controller parameter {key!r}")
        new = dataclasses.replace(
            p,
            cpg=dataclasses.replace(p.cpg, **cpg_changes),  # type: ignore[arg-type]
            body=dataclasses.replace(p.body, **body_changes),  # type: ignore[arg-type]
            **own_changes,  # type: ignore[arg-type]
        )
        self.params = new
        self._cpg.params = new.cpg

    # ----------------------------------------------------------- the tick
    def step(self, dt: float) -> ControllerSnapshot:
        """Advance the controller by ``dt`` [s] and return its snapshot."""
        if not dt > 0:
            raise ControllerError("dt must be > 0")
        t_start = time.perf_counter()
        p = self.params
        cpg = self._cpg
        self._update_body_target(dt)

        # 1. body PD step (undone below if it makes the stance worse than allowed)
        old_offset = self._offset
        offset, velocity = self._offset, self._velocity
        if p.body.enabled:
            offset, velocity = pd_step(self._offset, self._velocity, self._body_target, dt, p.body)
        moved = offset is not old_offset
        theta_before = cpg.state.theta
        keyframe_before, kappa_before = cpg.target_keyframe, cpg.target_phases
        measured = self._measured_contacts
        grounded_now = on_ground(theta_before) & measured
        num = self.robot.num_legs
        result: SearchResult | None = None

        if self._holding:
            # the CPG is held: only the body moves
            mask = np.zeros(num, bool)
            feet, q, parts, clamped = self._feet, self._q, self._parts, self._clamped
            margin = self._margin
            if moved:
                cand = self._stance(cpg.state, offset, grounded_now)
                if cand[4] >= min(p.search_margin_m, self._margin) or cand[4] >= self._margin:
                    feet, q, parts, clamped, margin = cand
                else:
                    offset, velocity = old_offset, np.zeros(2)
            grounded = grounded_now
            cpg.commit(cpg.state, dt, advance_clock=False)
            self.held_s += dt
        else:
            # 2. the CPG's full update, as joint angles and COM parts
            proposal = cpg.propose(dt)
            grounded_next = on_ground(proposal.theta) & measured
            feet_next, q_next, parts_next, clamped_next, margin_all = self._stance(
                proposal, offset, grounded_next
            )
            if not p.leg_search or margin_all >= p.search_margin_m:
                # fast path: updating every leg is stable (most ticks)
                mask = np.ones(num, bool)
                feet, q, parts, clamped = feet_next, q_next, parts_next, clamped_next
                margin = margin_all
                if p.leg_search:
                    result = SearchResult(mask, 1, False, margin_all)
            else:
                # 3. the search needs the current stance under the moved body
                if moved:
                    feet_now, q_now, parts_now, clamped_now, _ = self._stance(
                        cpg.state, offset, grounded_now
                    )
                else:
                    feet_now, q_now, parts_now = self._feet, self._q, self._parts
                    clamped_now = self._clamped
                result = self._search(
                    feet_now, feet_next, grounded_now, grounded_next, parts_now, parts_next
                )
                if moved and result.margin_m < min(p.search_margin_m, self._margin):
                    # the body move itself hurts: search again without it
                    offset, velocity = old_offset, np.zeros(2)
                    feet_now, q_now, parts_now = self._feet, self._q, self._parts
                    clamped_now = self._clamped
                    feet_next, q_next, parts_next, clamped_next, _ = self._stance(
                        proposal, offset, grounded_next
                    )
                    result = self._search(
                        feet_now, feet_next, grounded_now, grounded_next, parts_now, parts_next
                    )
                mask = np.asarray(result.mask, bool)
                m3 = mask[:, None]
                feet = np.where(m3, feet_next, feet_now)
                q = np.where(m3, q_next, q_now)
                parts = np.where(m3, parts_next, parts_now)
                clamped = np.where(mask, clamped_next, clamped_now)
                margin = float(result.margin_m)
            if result is not None:
                self.search_stats.add(result)
            cur = cpg.state
            if mask.all():
                committed = proposal
            else:
                committed = CpgState(
                    x=np.where(mask, proposal.x, cur.x), y=np.where(mask, proposal.y, cur.y)
                )
            cpg.commit(committed, dt, advance_clock=True)
            grounded = np.where(mask, grounded_next, grounded_now)
        if clamped.any():  # a clamped foot that does not reach the ground is not support
            grounded = grounded & ~self._off_ground(feet, clamped)
        self._offset, self._velocity, self._clamped = offset, velocity, clamped
        self.ik_clamped_count += int(np.count_nonzero(clamped))
        self._feet, self._q, self._parts, self._grounded, self._margin = (
            feet,
            q,
            parts,
            grounded,
            margin,
        )
        self._time += dt
        self._tick += 1

        # 4. metrics
        if margin < 0:
            self.unstable_steps += 1
        self.min_margin_m = min(self.min_margin_m, margin)
        if self._recorder is not None:
            dest = self._recorder.destination
            over = cpg.transition_destination is None and cpg.gait.name == dest
            # coupling is judged where the gait is defined: at the keyframes
            reached = keyframe_before is not None and cpg.target_keyframe != keyframe_before
            err = phase_error(cpg.state.theta, kappa_before) if over and reached else np.inf
            self._recorder.update(
                self._time,
                dt,
                on_ground(theta_before),
                on_ground(cpg.state.theta),
                mask,
                self._holding,
                over,
                float(err),
            )
        return self._snapshot(mask, result, time.perf_counter() - t_start)

    # ------------------------------------------------------------ helpers
    def _begin(
        self,
        gait: Gait,
        startup: bool,
        duration_s: float | None = None,
        target: str | int | None = None,
    ) -> None:
        duration = gait.period_s / gait.num_keyframes if duration_s is None else float(duration_s)
        if not duration > 0:
            raise ControllerError("transition duration must be > 0")
        kind, cpg_target = self._choose_target(gait, target)
        source = self._cpg.gait.name
        self._cpg.request_transition(gait, duration, target=cpg_target)
        status = self._cpg.transition
        fraction = float(status.tau) if status is not None else 0.0
        self._target_key = b""
        if not startup:
            self._recorder = TransitionRecorder(
                source=source,
                destination=gait.name,
                start_s=self._time,
                requested_s=duration,
                target_kind=kind,
                target_fraction=fraction,
                tol_rad=self.params.coupling_tol_rad,
            )

    def _choose_target(self, gait: Gait, target: str | int | None) -> tuple[str, str | int]:
        """The paper's choice: the closest point of the destination cycle when
        the robot is stable there, else the closest stable keyframe."""
        choice = self.params.transition_target if target is None else target
        if isinstance(choice, (int, np.integer)):
            if not 0 <= int(choice) < gait.num_keyframes:
                raise ControllerError(f"keyframe {choice} out of range for gait {gait.name!r}")
            return "keyframe", int(choice)
        if choice == "closest-point":
            return "closest-point", "closest-point"
        theta = self._cpg.state.theta
        fractions = np.linspace(0.0, 1.0, 360, endpoint=False)
        costs = np.array([_forward_cost(theta, gait.phases_at(f)) for f in fractions])
        best = float(fractions[int(np.argmin(costs))])
        if choice == "auto" and self._standing_margin(gait.phases_at(best)) >= 0.02:
            return "closest-point", "closest-point"
        order = np.argsort(
            [_forward_cost(theta, gait.keyframes[k]) for k in range(gait.num_keyframes)]
        )
        for k in order:
            if self._standing_margin(gait.keyframes[k]) >= 0.02:
                return "keyframe", int(k)
        return "keyframe", int(order[0])

    def _standing_margin(self, phases: FloatArray) -> float:
        """Margin of the nominal COM in the polygon of the feet at ``phases``."""
        state = CpgState.at_phases(np.asarray(phases, float))
        feet = self._task_feet(state)
        com = self._com(np.asarray(self.robot.leg_com_contributions(self.standing_joint_angles)))
        return self._margin_of(feet, on_ground(state.theta), com)

    def _update_body_target(self, dt: float) -> None:
        """Recompute the predictive body target (on keyframe changes and every
        ``update_period_s``) and start or end holds."""
        p = self.params.body
        if not p.enabled:
            self._body_target = np.zeros(2)
            self._holding = False
            return
        cpg = self._cpg
        kappa, time_left = cpg.target_phases, cpg.time_left_s
        key = kappa.tobytes()
        changed = key != self._target_key
        if changed or self._time >= self._next_update_s:
            self._next_update_s = self._time + p.update_period_s
            self._target_key = key
            pred_theta, through = self._predict(key, time_left)
            now_state = cpg.state
            feet_now = self._task_feet(now_state)
            feet_pred = self._task_feet(CpgState.at_phases(pred_theta))
            com_rel = self._com(self._parts)[:2]
            nearest = p.target_rule == "nearest"
            target = predictive_target(
                feet_now[:, :2],
                on_ground(now_state.theta) & through,
                feet_pred[:, :2],
                on_ground(pred_theta),
                preferred_xy=com_rel if nearest else None,
                margin_m=p.target_margin_m,
            )
            self._target_geom = target
            point = target.point
            if self._margin < p.hold_margin_m:
                # the COM is near the edge of the feet on the ground now: make
                # the current stance safe first (else body and legs can lock:
                # neither may move without reducing the margin)
                point = _safe_point(
                    feet_now[:, :2][on_ground(now_state.theta) & self._measured_contacts],
                    com_rel + self._offset,
                    p.target_margin_m,
                    point,
                )
            support = (
                (feet_now, on_ground(now_state.theta) & self._measured_contacts),
                (feet_pred, on_ground(pred_theta)),
            )
            new_target = self._reachable(point - com_rel, support)
            if np.all(np.isfinite(new_target)):  # degenerate geometry never poisons the PD
                self._body_target = new_target
            safe_region = target.region if len(target.region) >= 3 else target.polygon_next
            self._next_margin = float(stability_margin(safe_region, com_rel + self._offset))
            gap = float(np.hypot(*(self._body_target - self._offset)))
            if (
                changed
                and not self._holding
                and gap > p.hold_threshold_m
                and self._next_margin < p.hold_margin_m
                and not self._swinging(kappa)
            ):
                self._holding = True
                self._hold_start = self._time
        if self._holding:
            gap = float(np.hypot(*(self._body_target - self._offset)))
            speed = float(np.hypot(*self._velocity))
            settled = gap < p.settle_tol_m and speed < 0.05
            safe = self._next_margin >= p.hold_margin_m + p.settle_tol_m
            if settled or safe or self._time - self._hold_start >= p.max_hold_s:
                self._holding = False

    def _reachable(
        self, offset: FloatArray, support: tuple[tuple[FloatArray, BoolArray], ...]
    ) -> FloatArray:
        """The largest fraction of ``offset`` [m] (bisection, 6 steps) at which
        every supporting foot stays reachable by IK. ``support``: (feet in the
        grasp frame (N, 3), which of them must stay reachable) pairs. The body
        centred is taken as reachable. On Daisy the legs are nearly
        stretched at the nominal stance, so this bound matters."""
        if not np.any(offset):
            return offset

        def ok(scale: float) -> bool:
            for feet, mask in support:
                if not mask.any():
                    continue
                pts = np.where(mask[:, None], feet - _lift(scale * offset), self._nominal)
                if np.any(self.robot.ik(pts).clamped & mask):
                    return False
            return True

        if ok(1.0):
            return offset
        lo, hi = 0.0, 1.0
        for _ in range(6):
            mid = 0.5 * (lo + hi)
            if ok(mid):
                lo = mid
            else:
                hi = mid
        return lo * offset

    def _swinging(self, kappa: FloatArray) -> bool:
        """A leg is in the air on its way somewhere (not a raised leg at its
        target). Holding the CPG then would freeze it mid-air, possibly with
        the COM on the edge of the remaining support, so no hold starts."""
        theta = self._cpg.state.theta
        ahead = np.mod(kappa - theta, 2 * np.pi)
        moving = (ahead > 0.05) & (ahead < 2 * np.pi - 0.05)
        return bool(np.any(~on_ground(theta) & moving))

    def _predict(self, key: bytes, time_left_s: float) -> tuple[FloatArray, BoolArray]:
        """Phases at the next keyframe, by playing the CPG forward (coarse
        steps, at most ~10), and the legs that stay on the ground all the way
        there (on the ground now and then, without passing through swing).
        Cached per target: they only change when it does."""
        if self._pred_cache is not None and self._pred_cache[0] == key:
            return self._pred_cache[1], self._pred_cache[2]
        now = self._cpg.state.theta
        step = max(0.02, time_left_s / 10.0)
        theta = np.asarray(self._cpg.predict(time_left_s, dt_s=step).theta, float)
        travel = np.mod(theta - now, 2 * np.pi)
        travel = np.where(travel > 2 * np.pi - 1e-3, 0.0, travel)
        stays = (travel < 1e-6) | ((now >= np.pi - 1e-3) & (now + travel <= 2 * np.pi + 1e-3))
        through = on_ground(now) & on_ground(theta) & stays
        self._pred_cache = (key, theta, through)
        return theta, through

    def _stance(
        self, state: CpgState, offset: FloatArray, grounded: BoolArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray, float]:
        """Feet in the body frame, joint angles (IK), COM parts, which legs
        IK clamped, and the margin of a CPG state with the body at ``offset``
        and these feet on the ground."""
        feet = self._task_feet(state) - _lift(offset)
        ik, parts = self.robot.ik_with_com(feet, seed=self._q)
        if ik.num_clamped:
            # out of reach: the feet go where the clamped angles put them, and
            # a foot that no longer reaches the ground gives no support
            reached = np.asarray(self.robot.foot_positions_in_body(ik.joint_angles))
            feet = np.where(ik.clamped[:, None], reached, feet)
            grounded = grounded & ~self._off_ground(feet, ik.clamped)
        margin = self._margin_of(feet, grounded, self._com(parts))
        return feet, ik.joint_angles, parts, ik.clamped, margin

    def _off_ground(self, feet: FloatArray, clamped: BoolArray) -> BoolArray:
        """Clamped legs whose foot is above the ground (> _GROUND_TOL_M)."""
        return clamped & (feet[:, 2] > self._nominal[:, 2] + _GROUND_TOL_M)

    def _search(
        self,
        feet_now: FloatArray,
        feet_next: FloatArray,
        grounded_now: BoolArray,
        grounded_next: BoolArray,
        parts_now: FloatArray,
        parts_next: FloatArray,
    ) -> SearchResult:
        return search_arrangement(
            feet_now[:, :2],
            feet_next[:, :2],
            grounded_now,
            grounded_next,
            self._com(parts_now)[:2],
            (parts_next - parts_now)[:, :2] / self._mass,
            ~grounded_now,
            margin_m=self.params.search_margin_m,
        )

    def _task_feet(self, state: CpgState) -> FloatArray:
        return foot_positions(
            state, self._nominal, self._stride, self._clearance, self.params.cpg.mu
        )

    def _offset3(self) -> FloatArray:
        return _lift(self._offset)

    def _com(self, parts: FloatArray) -> FloatArray:
        return (self._base_part + parts.sum(axis=0)) / self._mass

    @staticmethod
    def _margin_of(feet: FloatArray, grounded: BoolArray, com: FloatArray) -> float:
        return grounded_margin(feet, grounded, com)

    def _snapshot(
        self, mask: BoolArray, result: SearchResult | None, step_time_s: float
    ) -> ControllerSnapshot:
        cpg = self._cpg
        status = self.transition
        dest = None
        running = cpg.transition_destination
        if running is not None:
            dest = running
        elif status is not None and not status.coupled:
            dest = status.destination
        return ControllerSnapshot._of(
            time_s=self._time,
            tick=self._tick,
            gait_name=cpg.gait.name if running is None else self._source_name(),
            destination_name=dest,
            transition=status,
            phases=cpg.state.theta,
            amplitudes=cpg.state.r,
            target_phases=cpg.target_phases,
            target_keyframe=-1 if cpg.target_keyframe is None else int(cpg.target_keyframe),
            grounded=self._grounded,
            enabled=mask,
            arrangements_checked=0 if result is None else int(result.checked),
            fallback=bool(result.fallback) if result is not None else False,
            held=self._holding,
            foot_targets_in_body=self._feet,
            joint_targets=self._q,
            ik_clamped=self._clamped,
            body_offset_m=self._offset.copy(),
            body_target_m=self._body_target.copy(),
            com_in_body=self._com(self._parts),
            margin_m=self._margin,
            step_time_s=step_time_s,
            _target=self._target_geom,
        )

    def _source_name(self) -> str:
        if self._recorder is not None:
            return self._recorder.source
        return self._cpg.gait.name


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


def _lift(offset_xy: FloatArray) -> FloatArray:
    return np.array([offset_xy[0], offset_xy[1], 0.0])


def _forward_cost(theta: FloatArray, phases: FloatArray) -> float:
    """Sum of squared forward phase distances from theta to phases [rad^2]."""
    d = np.mod(np.asarray(phases) - np.asarray(theta), 2 * np.pi)
    d = np.where(d > 2 * np.pi - 0.05, 0.0, d)
    return float(np.sum(d * d))
