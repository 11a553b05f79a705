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

Steps 1-3 are one compiled call for robots whose legs have the closed
form (:func:`gaitstudio.control.tick_kernel.control_tick`); the body
planner's update runs before it in Python when a retarget is due or a
transition runs. The Python tick below is the path of other robots and the
reference the kernel is held to (``tests/control/test_tick_kernel.py``).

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

import math
import time

import numpy as np
from numpy.typing import NDArray

from gaitstudio.arrays import build_frozen, read_only
from gaitstudio.control.arrangement import SearchResult, arrangement_masks, search_arrangement
from gaitstudio.control.body import lift_xy, pd_step
from gaitstudio.control.body_planner import BodyPlanner
from gaitstudio.control.compiled_tick import CompiledTick, TickState, pack
from gaitstudio.control.controller_types import ControllerParams, ControllerSnapshot
from gaitstudio.control.foothold import landed, landing_point, landing_shift, shift_weight
from gaitstudio.control.full_update import FullUpdate, full_update, full_update_steps
from gaitstudio.control.metrics import TransitionRecorder, TransitionStatus, phase_error
from gaitstudio.control.search_stats import SearchStats
from gaitstudio.control.stance import Stance
from gaitstudio.control.stance_evaluator import StanceEvaluator, margin_of
from gaitstudio.control.tick_kernel import (
    MASK_ALL,
    MASK_NONE,
    T_ADVANCES,
    TICK_PYTHON,
    control_tick,
    note_waits,
    reach_wait,
)
from gaitstudio.control.transition_target import choose_target
from gaitstudio.cpg.generator import CLOSEST_POINT, Cpg, CpgState
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import Gait
from gaitstudio.gait.phase import TWO_PI, forward_phase_distance, on_ground
from gaitstudio.robot.model import Robot
from gaitstudio.sim.backend import BackendState

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

START_PHASE = 1.5 * np.pi  #: every oscillator starts at mid-stance [rad]

#: A margin within this of the search margin [m] pins the body: no leg
#: waits for it then (:meth:`GaitController._reach_wait`).
_PINNED_M = 0.001
_ZERO2 = np.zeros(2)
_ZERO2.flags.writeable = False


#: A leg on the ground this close short of liftoff [rad] is at liftoff, and
#: it waits to swing when its target lies this far past liftoff [rad]
#: (``GaitController._supervise``).
_AT_LIFTOFF_RAD = 0.05
_PAST_LIFTOFF_RAD = 1e-3


def _keyframe_interval_s(gait: Gait) -> float:
    """The paper's advice for a transition's time [s]: the gait's period /
    keyframes."""
    return gait.period_s / gait.num_keyframes


class GaitController:
    """Drives a robot's legs through a gait and through live transitions."""

    def __init__(self, robot: Robot, gait: Gait, params: ControllerParams | None = None) -> None:
        self.robot = robot
        self.params = params if params is not None else ControllerParams()
        self.standing_joint_angles = np.asarray(robot.standing_joint_angles, float)
        self._stances = StanceEvaluator(robot, self.params.cpg.mu)
        gait = gait.for_robot(robot.leg_names)
        # on the limit cycle (r = sqrt(mu)), where the task map puts the feet
        # on the nominal stride
        start = CpgState.at_phases(
            np.full(robot.num_legs, START_PHASE), math.sqrt(self.params.cpg.mu)
        )
        self._cpg = Cpg(gait, self.params.cpg, state=start)
        self._time = 0.0
        self._tick = 0
        self._offset = _ZERO2
        self._velocity = _ZERO2
        self._planner = BodyPlanner(robot, self._stances.task_feet)
        self._measured_contacts = np.ones(robot.num_legs, bool)
        q = self.standing_joint_angles
        self._q = q.copy()
        self._parts = np.asarray(robot.leg_com_contributions(q), float)
        self._com_now = self._stances.com(self._parts)  # the COM of _parts, once per tick
        self._feet = self._stances.task_feet(self._cpg.state) - lift_xy(self._offset)
        self._grounded = on_ground(self._cpg.state.theta)
        self._margin = margin_of(self._feet, self._grounded, self._com_now)
        self._clamped = np.zeros(robot.num_legs, bool)  # legs whose IK target was clamped
        # legs kept from a clamped support by _reach_wait: since when [s] and
        # the last tick they waited (a wait goes on only from the tick before)
        self._wait_since = np.zeros(robot.num_legs)
        self._wait_tick = np.full(robot.num_legs, -2, np.int64)
        self._all_legs = np.ones(robot.num_legs, bool)
        self._all_legs.flags.writeable = False
        self._no_legs = np.zeros(robot.num_legs, bool)
        self._no_legs.flags.writeable = False
        self._enabled = self._all_legs  # the last tick's enable mask (read-only)
        self._liftoff_since: FloatArray | None = None  # [s] per leg (see _supervise)
        self.replans = 0  # transitions re-planned by the liveness supervisor (_supervise)
        #: the last tick's mask, arrangements checked, fallback and seconds (its snapshot's)
        self._last_tick: tuple[BoolArray, int, bool, float] = (self._all_legs, 0, False, 0.0)
        self._recorder: TransitionRecorder | None = None
        self.search_stats = SearchStats()
        self.unstable_steps = 0
        self.min_margin_m = float("inf")
        self.ik_clamped_count = 0
        self.held_s = 0.0
        self._arms: set[int] = set()  # legs held at an arm target
        # the compiled tick where it can run (tests turn it off: the Python
        # tick, the reference it is held to)
        self._use_kernel = True
        self._masks = arrangement_masks(robot.num_legs)  # the search's order
        self._mask_out = np.empty(robot.num_legs, bool)  # the compiled tick's mask (a buffer)
        # adapted footholds (foothold.py): each leg's shift of its nominal
        # foot [m], faded by its phase into the stance evaluator's nominal feet
        self._robot_nominal = np.array(robot.nominal_feet_in_body, float)
        self._foothold_shift = np.zeros((robot.num_legs, 2))
        self._footholds_shifted = False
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

    @property
    def transition_running(self) -> bool:
        """The CPG is in a transition now (its destination not reached yet;
        the recorder's ``coupled`` may come later)."""
        return self._cpg.transition_destination is not None

    @property
    def transition_coupled(self) -> bool:
        """Whether a transition was requested and has coupled (cheaper than
        :attr:`transition`)."""
        return self._recorder is not None and self._recorder.coupled

    @property
    def joint_targets(self) -> FloatArray:
        """(N, 3) the last tick's joint targets [rad] (read-only view)."""
        q = self._q.view()
        q.flags.writeable = False
        return q

    @property
    def margin_m(self) -> float:
        """The last tick's stability margin of the controller's stance [m]."""
        return self._margin

    @property
    def clock_s(self) -> float:
        """The followed gait's clock [s], in [0, period) (as the snapshot's)."""
        return self._cpg.clock_s

    @property
    def enabled(self) -> BoolArray:
        """(N,) the oscillators the last tick updated (as the snapshot's)."""
        return self._last_tick[0]

    @property
    def held(self) -> bool:
        """The CPG waits for the body (as the snapshot's ``held``)."""
        return self._planner.holding

    @property
    def body_offset_m(self) -> FloatArray:
        """(2,) the body offset in the grasp frame [m] (read-only)."""
        return self._offset

    def observe(self, state: BackendState) -> None:
        """Take the backend's measured foot contacts into account.

        A foot the CPG puts on the ground but that does not touch it yet (a
        physics landing that lags its target) does not count as support, so
        the stable-arrangement search keeps the other legs down until it
        lands. Kinematically the contacts are the CPG's own, so nothing
        changes there.
        """
        self.observe_contacts(state.foot_contacts)

    def observe_contacts(self, foot_contacts: BoolArray) -> None:
        """:meth:`observe` of only the measured foot contacts (N,)."""
        contacts = np.array(foot_contacts, bool)  # a copy: ours alone
        if contacts.shape == self._measured_contacts.shape:
            self._measured_contacts = contacts

    def request_transition(
        self, gait: Gait, duration_s: float | None = None, target: str | int | None = None
    ) -> None:
        """Start a transition to ``gait`` now; replaces one in progress.

        Args:
            gait: destination gait (legs must match the robot's).
            duration_s: requested duration [s]; default period / keyframes, or
                longer when the body has far to go (:meth:`_default_duration`).
            target: "auto", "closest-point", "keyframe" or a keyframe index;
                default ``params.transition_target``.
        """
        gait = gait.for_robot(self.robot.leg_names)
        self._release_arms()
        self._begin(gait, startup=False, duration_s=duration_s, target=target)

    def set_gait(self, gait: Gait) -> None:
        """Switch gaits at once, keeping the cycle fraction (no transition)."""
        self._release_arms()
        self._cpg.set_gait(gait.for_robot(self.robot.leg_names))
        self._planner.invalidate()
        self._liftoff_since = None

    @property
    def arms(self) -> tuple[int, ...]:
        """Legs whose raised foot is held at an arm target (see :meth:`set_arm_target`)."""
        return tuple(sorted(self._arms))

    def set_arm_target(self, leg: int | str, foot_in_body: FloatArray | None) -> None:
        """Use raised leg ``leg`` (index or name) as an arm: its foot goes to
        ``foot_in_body`` (body frame [m], taken at the present body offset and
        then held fixed in the grasp frame, so it stays put while the body
        translates). The leg's mass moves the COM, and the search, the body
        target and the support polygon see it, as for any foot. None: back to
        the gait's own raised position. A new gait or transition releases
        every arm.

        Raises:
            ControllerError: not a leg the running gait keeps raised (one
                phase in (0, pi) in every keyframe, no transition under way),
                a target that is not 3 finite numbers, or one out of IK reach
                (then nothing changes).
        """
        names = tuple(self.robot.leg_names)
        i = names.index(leg) if isinstance(leg, str) and leg in names else leg
        if not isinstance(i, (int, np.integer)) or not 0 <= int(i) < len(names):
            raise ControllerError(f"arm: unknown leg {leg!r}; legs are {', '.join(names)}")
        i = int(i)
        if foot_in_body is None:
            self._stances.set_nominal_foot(i, None)
            self._arms.discard(i)
            self._planner.invalidate()
            return
        column = self._cpg.gait.keyframes[:, i]
        raised = bool(np.all(column == column[0]) and 0.0 < column[0] < math.pi)
        if not raised or self._cpg.transition_destination is not None:
            raise ControllerError(
                f"arm: leg {names[i]} is not held raised by gait {self._cpg.gait.name}"
                + (" (a transition is under way)" if raised else "")
            )
        target = np.asarray(foot_in_body, float).reshape(-1)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise ControllerError(
                f"arm: the foot target must be 3 finite numbers [m], got {target}"
            )
        feet = np.array(self._feet, float)
        feet[i] = target
        if bool(self.robot.ik(feet).clamped[i]):
            raise ControllerError(
                f"arm: leg {names[i]} cannot reach ({target[0]:.3f}, {target[1]:.3f}, "
                f"{target[2]:.3f}) m"
            )
        state = self._cpg.state
        lift = self._stances.task_feet(state)[i] - self._stances.nominal[i]  # the task map's part
        self._stances.set_nominal_foot(i, target + lift_xy(self._offset) - lift)
        self._arms.add(i)
        self._planner.invalidate()

    def _release_arms(self) -> None:
        for i in tuple(self._arms):
            self._stances.set_nominal_foot(i, None)
        self._arms.clear()

    def set_params(self, **changes: object) -> None:
        """Change parameters live. Keys: ControllerParams fields, CpgParams
        fields (e.g. ``lam``), or BodyParams fields prefixed ``body_``
        (``body_enabled=False`` switches body translation off); see
        :meth:`ControllerParams.with_changes`."""
        new = self.params.with_changes(**changes)
        self.params = new
        self._cpg.params = new.cpg
        self._stances.set_mu(new.cpg.mu)

    # ----------------------------------------------------------- the tick
    def step(self, dt: float) -> ControllerSnapshot:
        """Advance the controller by ``dt`` [s] and return its snapshot."""
        self.advance(dt)
        return self._snapshot(*self._last_tick)

    def advance(self, dt: float) -> None:
        """Advance the controller by ``dt`` [s] without building a snapshot
        (for loops that read only :attr:`joint_targets`, :attr:`margin_m`
        and :attr:`transition_coupled`; :meth:`step` is this plus the
        snapshot)."""
        if not dt > 0:
            raise ControllerError("dt must be > 0")
        t_start = time.perf_counter()
        if self._footholds_shifted:
            self._fade_footholds()
        p = self.params
        cpg = self._cpg
        planner = self._planner
        theta_before = cpg.state.theta
        # (what the transition recorder compares the tick with, while it records)
        keyframe_before, kappa_before, clock_before = None, None, 0.0
        if self._recorder is not None and not self._recorder.coupled:
            keyframe_before, kappa_before = cpg.target_keyframe, cpg.target_phases
            clock_before = cpg.clock_s
        # the compiled tick (tick_kernel.control_tick) when it can run; on a
        # retarget or in a transition the planner's update comes first, in Python
        tick = self.compiled_tick(dt) if self._use_kernel else None
        planned = tick is None
        if planned:
            self._plan_body()
            if self._stances.model is not None and self._use_kernel:
                tick = self._pack(dt)
        if tick is not None and control_tick(*tick.kernel_args(dt)) != TICK_PYTHON:
            full = tick.totals[T_ADVANCES] != 0.0
            cpg.commit(
                CpgState.from_block(tick.block) if full else cpg.state, dt, advance_clock=full
            )
            self._commit(tick, 1)
            # (no foot landed: with footholds on, the kernel hands every
            # landing to the Python tick below, which adapts them)
            mask = self._enabled
            self._record(dt, theta_before, keyframe_before, kappa_before, clock_before, mask,
                         not full)  # fmt: skip
            self._last_tick = (*self._last_tick[:3], time.perf_counter() - t_start)
            return
        # the Python tick: the search (and every tick of legs without the closed form)
        if not planned:
            self._plan_body()
        holding = planner.holding
        old_offset = self._offset
        moved = p.body.enabled  # pd_step's offset is a new array
        measured = self._measured_contacts
        checked, fallback = 0, False  # arrangements the search checked; its fallback

        if holding:
            # the CPG is held: only the body moves (1. its PD step, undone if
            # it makes the stance worse than allowed)
            offset, velocity = old_offset, self._velocity
            if moved:
                offset, velocity = pd_step(
                    old_offset, velocity, planner.target, dt, p.body, holding=True
                )
            grounded_now = on_ground(theta_before) & measured
            mask = self._no_legs
            feet, q, parts, clamped = self._feet, self._q, self._parts, self._clamped
            margin, com = self._margin, self._com_now
            if moved:
                cand = self._stance(cpg.state, offset, grounded_now)
                m = cand.margin_m
                if m >= min(p.search_margin_m, self._margin) or m >= self._margin:
                    feet, q, parts, clamped, margin, com, _ = cand
                else:
                    offset, velocity = old_offset, _ZERO2
            grounded = self._support(feet, clamped, grounded_now)
            cpg.commit(cpg.state, dt, advance_clock=False)
            self.held_s += dt
        else:
            # 1. the body's PD step and 2. the CPG's full update, as joint
            # angles and COM parts under the moved body
            proposal, offset, velocity, grounded_next, full = self._full_update(dt)
            feet_next, q_next, parts_next, clamped_next, margin_all, _, support_next = full
            frozen = self._reach_wait(theta_before, proposal.theta, clamped_next)
            if not p.leg_search or (margin_all >= p.search_margin_m and not frozen.any()):
                # fast path: updating every leg is stable (most ticks)
                mask = self._all_legs
                feet, q, parts, clamped, margin, com, grounded = full
                if p.leg_search:
                    self.search_stats.add_first()
                    checked = 1
            else:
                grounded_now = on_ground(theta_before) & measured
                # 3. the search needs the current stance under the moved body;
                # it weighs the feet that carry the robot (a clamped foot in
                # the air is no support, whatever its phase)
                if moved:
                    feet_now, q_now, parts_now, clamped_now, _, _, support_now = self._stance(
                        cpg.state, offset, grounded_now
                    )
                else:
                    feet_now, q_now, parts_now = self._feet, self._q, self._parts
                    clamped_now = self._clamped
                    support_now = self._support(feet_now, clamped_now, grounded_now)
                result = self._search(
                    feet_now, feet_next, support_now, support_next, parts_now, parts_next, frozen
                )
                if moved and result.margin_m < min(p.search_margin_m, self._margin):
                    # the body move itself hurts: search again without it
                    offset, velocity = old_offset, _ZERO2
                    feet_now, q_now, parts_now = self._feet, self._q, self._parts
                    clamped_now = self._clamped
                    support_now = self._support(feet_now, clamped_now, grounded_now)
                    feet_next, q_next, parts_next, clamped_next, _, _, support_next = self._stance(
                        proposal, offset, grounded_next
                    )
                    frozen = self._reach_wait(theta_before, proposal.theta, clamped_next)
                    result = self._search(
                        feet_now, feet_next, support_now, support_next, parts_now, parts_next,
                        frozen,
                    )  # fmt: skip
                mask = np.asarray(result.mask, bool)
                if frozen.any():
                    note_waits(frozen, self._tick, self._time, self._wait_since, self._wait_tick)
                m3 = mask[:, None]
                feet = np.where(m3, feet_next, feet_now)
                q = np.where(m3, q_next, q_now)
                parts = np.where(m3, parts_next, parts_now)
                clamped = np.where(mask, clamped_next, clamped_now)
                margin = float(result.margin_m)
                com = self._stances.com(parts)
                grounded = self._support(feet, clamped, np.where(mask, grounded_next, grounded_now))
                self.search_stats.add(result)
                checked, fallback = int(result.checked), bool(result.fallback)
            cur = cpg.state
            if mask is self._all_legs or mask.all():
                committed = proposal
            else:
                # the legs kept keep their state, the others take the proposal's
                committed = CpgState.from_block(np.where(mask, proposal.block(), cur.block()))
            cpg.commit(committed, dt, advance_clock=True)
        self._offset, self._velocity, self._clamped = offset, velocity, clamped
        self.ik_clamped_count += int(np.count_nonzero(clamped))
        self._feet, self._q, self._parts, self._grounded, self._margin = (
            feet,
            q,
            parts,
            grounded,
            margin,
        )
        self._com_now = com
        self._time += dt
        self._tick += 1

        # 4. metrics
        if margin < 0:
            self.unstable_steps += 1
        self.min_margin_m = min(self.min_margin_m, margin)
        self._adapt_footholds(theta_before)
        self._record(dt, theta_before, keyframe_before, kappa_before, clock_before, mask, holding)
        self._enabled = mask
        self._last_tick = (mask, checked, fallback, time.perf_counter() - t_start)

    def _supervise(self) -> None:
        """Liveness: after a transition's CPG part has ended and before its
        legs couple, a leg the search keeps at liftoff (its target past
        liftoff, not updated, no hold) for ``ControllerParams.replan_after_s``
        re-plans the way into the gait, from the present phases (its
        closest point, over the destination's period / keyframes)."""
        rec = self._recorder
        cpg = self._cpg
        wait = self.params.replan_after_s
        if (
            rec is None
            or rec.coupled
            or cpg.transition_destination is not None
            or cpg.gait.name != rec.destination  # (a set_gait since: not this transition's)
            or wait <= 0
            or self._planner.holding  # (a hold stops every leg: no leg is refused)
        ):
            self._liftoff_since = None
            return
        theta = cpg.state.theta
        to_liftoff = forward_phase_distance(theta, np.full_like(theta, TWO_PI))
        to_target = forward_phase_distance(theta, cpg.target_phases)
        at_liftoff = on_ground(theta) & (to_liftoff <= _AT_LIFTOFF_RAD)
        refused = at_liftoff & (to_target > to_liftoff + _PAST_LIFTOFF_RAD) & ~self._enabled
        since = self._liftoff_since
        if since is None:
            since = np.full(len(theta), np.inf)
        since = np.where(refused, np.minimum(since, self._time), np.inf)
        self._liftoff_since = since
        if np.any(self._time - since >= wait):
            gait = cpg.gait
            _, cpg_target = self._choose_target(gait, CLOSEST_POINT)
            cpg.request_transition(gait, _keyframe_interval_s(gait), target=cpg_target)
            self._planner.invalidate()
            self._planner.end_hold()
            self._liftoff_since = None
            self.replans += 1

    def _plan_body(self) -> None:
        """The body planner's update of this tick: retargets, holds."""
        self._supervise()
        self._planner.update(
            self.params.body,
            self._cpg,
            time_s=self._time,
            offset=self._offset,
            velocity=self._velocity,
            com_xy=self._com_now[:2],
            margin_m=self._margin,
            # (the planner counts a clamped foot lifted off the ground as
            # support; excluding it, as the search does, was tried: hind in
            # physics went from 9 to 632 ticks with the COM outside)
            measured_contacts=self._measured_contacts,
            settling=self._recorder is not None and not self._recorder.coupled,
        )

    def _record(
        self,
        dt: float,
        theta_before: FloatArray,
        keyframe_before: int | None,
        kappa_before: FloatArray | None,
        clock_before: float,
        mask: BoolArray,
        holding: bool,
    ) -> None:
        """The transition recorder's update after a tick (a no-op once coupled)."""
        if self._recorder is None or self._recorder.coupled or kappa_before is None:
            return
        cpg = self._cpg
        dest = self._recorder.destination
        over = cpg.transition_destination is None and cpg.gait.name == dest
        # coupling is judged where the gait is defined: at the keyframes
        # (one keyframe: it is reached each time the gait clock wraps)
        one = cpg.gait.num_keyframes == 1
        reached = keyframe_before is not None and (
            cpg.target_keyframe != keyframe_before or (one and cpg.clock_s < clock_before)
        )
        err = phase_error(cpg.state.theta, kappa_before) if over and reached else np.inf
        self._recorder.update(
            self._time,
            dt,
            on_ground(theta_before),
            on_ground(cpg.state.theta),
            mask,
            holding,
            over,
            float(err),
            self._margin,
        )

    def _pack(self, dt: float) -> CompiledTick:
        """The next tick of ``dt`` [s] packed for the compiled tick, from the
        controller's own arrays (closed-form legs only)."""
        p, model = self.params, self._stances.model
        assert model is not None
        state = TickState(
            self._time, self._tick, self._offset, self._velocity, self._margin, self._com_now,
            self.held_s, self._planner.holding, self._measured_contacts, self._feet, self._q,
            self._parts, self._clamped, self._grounded, self._wait_since, self._wait_tick,
            self._masks, self._mask_out,
        )  # fmt: skip
        # (footholds: 0 off; 1 on; 2 on with shifts standing, whose liftoff
        # the compiled tick hands to Python, where they fade)
        footholds = (1 + self._footholds_shifted) * p.foothold_adaptation
        search = (p.search_margin_m, p.leg_search, p.reach_wait_s, _PINNED_M, footholds)
        return pack(state, self._cpg, self._planner, p.body, model, search, dt)

    def compiled_ready(self) -> bool:
        """The next tick can be a compiled one (:meth:`compiled_tick` packs it)."""
        cpg = self._cpg
        if self._stances.model is None or cpg.transition_destination is not None:
            return False
        if cpg.hold_clock or (self._recorder is not None and not self._recorder.coupled):
            return False
        if self._footholds_shifted and self._fading():  # (shifts fade tick by tick, in Python)
            return False
        return not self.params.body.enabled or self._planner.is_current(
            cpg.target_phases, self._time
        )

    @property
    def next_retarget_s(self) -> float:
        """When the body planner retargets next [s] (inf with the body off):
        a compiled loop stops before it."""
        return self._planner.next_update_s if self.params.body.enabled else math.inf

    def clock_plans(self, dt: float, steps: int) -> tuple[FloatArray, np.ndarray, FloatArray]:
        """The gait clock and plan over ``steps`` ticks of ``dt`` [s] (no
        transition): ``Cpg.clock_plans``."""
        return self._cpg.clock_plans(dt, steps)

    def compiled_tick(self, dt: float) -> CompiledTick | None:
        """The next tick of ``dt`` [s] packed for the compiled tick
        (:func:`gaitstudio.control.tick_kernel.control_tick`), or None when
        it needs the Python controller: legs without the closed form, a
        transition under way (or not coupled yet), the CPG clock held, or a
        retarget of the body target due. The kernel may still hand the tick
        back (a non-finite stance); :meth:`advance` runs it either way,
        the physics batch loops it (then :meth:`commit_compiled`)."""
        if not self.compiled_ready():
            return None
        if not self.params.body.enabled:  # what the planner does every tick then (idempotent)
            self._plan_body()
        return self._pack(dt)

    def commit_compiled(self, tick: CompiledTick, ticks: int, dt: float, clock_s: float) -> None:
        """Take back ``ticks`` >= 1 compiled ticks of ``dt`` [s] run from
        :meth:`compiled_tick`'s ``tick`` (by the physics batch), the gait
        clock then at ``clock_s`` [s] (``Cpg.clock_plans``): the controller
        is where the same ticks one by one would have left it."""
        advanced = tick.totals[T_ADVANCES] != 0.0  # (held ticks keep the CPG state)
        self._cpg.commit_ticks(tick.block if advanced else None, ticks, dt, clock_s)
        self._commit(tick, ticks)

    def _commit(self, tick: CompiledTick, ticks: int) -> None:
        """The controller's part of taking back compiled ticks (the CPG's is
        the caller's); the measured contacts are the tick's (the batch
        updates them)."""
        (time_s, clamped, least, unstable, cx, cy, cz, margin, held_s, holding, _, count,
         steps, first, within_5, within_10, most, fallbacks, checked, fallback, kind) = (
            tick.totals.tolist()
        )  # fmt: skip
        for arr in (tick.feet, tick.joint_angles, tick.parts, tick.clamped, tick.support,
                    tick.body):  # fmt: skip
            arr.flags.writeable = False
        if self.params.body.enabled:
            body = tick.body
            self._offset, self._velocity = body[:2], body[2:]
        self._feet, self._q, self._parts = tick.feet, tick.joint_angles, tick.parts
        self._clamped, self._grounded = tick.clamped, tick.support
        self._margin = margin
        com = np.array((cx, cy, cz))
        com.flags.writeable = False
        self._com_now = com
        self._time = time_s
        self._tick = int(count)
        self.held_s = held_s
        self.ik_clamped_count += int(clamped)
        self.unstable_steps += int(unstable)
        if least < self.min_margin_m:
            self.min_margin_m = least
        if steps:
            self.search_stats.add_counts(
                int(steps), int(first), int(within_5), int(within_10), int(most), int(fallbacks)
            )
        held = holding != 0.0  # (the hold ends at the top of a tick)
        self._planner.resume(held)
        if kind == MASK_ALL:
            mask = self._all_legs
        elif kind == MASK_NONE:
            mask = self._no_legs
        else:
            mask = tick.mask.copy()  # (the buffer is the next tick's)
            mask.flags.writeable = False
        self._enabled = mask
        self._last_tick = (mask, int(checked), fallback != 0.0, 0.0)
        if tick.measured is not self._measured_contacts:  # (the batch's measurements)
            tick.measured.flags.writeable = False
            self._measured_contacts = tick.measured

    def snapshot(self) -> ControllerSnapshot:
        """The controller's state now, without a tick (e.g. right after
        construction: the standing pose; ``enabled`` is the last tick's mask,
        ``arrangements_checked`` 0 and ``step_time_s`` 0)."""
        return self._snapshot(self._enabled, 0, False, 0.0)

    # ------------------------------------------------------------ helpers
    def _begin(
        self,
        gait: Gait,
        startup: bool,
        duration_s: float | None = None,
        target: str | int | None = None,
    ) -> None:
        duration = self._default_duration(gait) if duration_s is None else float(duration_s)
        if not duration > 0:
            raise ControllerError("transition duration must be > 0")
        if startup:
            # from standing on every foot the start-up takes the least travel
            # into the gait; the search and the body keep each tick stable on
            # the way. (The paper's rule, a stable keyframe when the closest
            # point is not, sends quadruped, hind and pentapod to keyframe 0,
            # some legs ~a cycle away: in physics quadruped then rocks onto
            # two feet for 44 ms and hind walks a tenth as far. Measured
            # 2026-12-17; tests/control/test_controller.py.)
            target = CLOSEST_POINT
        kind, cpg_target = self._choose_target(gait, target)
        source = self._cpg.gait.name
        self._cpg.request_transition(gait, duration, target=cpg_target)
        status = self._cpg.transition
        fraction = float(status.tau) if status is not None else 0.0
        self._planner.invalidate()
        self._planner.end_hold()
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

    def _default_duration(self, gait: Gait) -> float:
        """The paper's advice, the destination's period / keyframes [s], or
        longer when the body has farther to go to the destination's home
        (:meth:`BodyPlanner.home_shift`) than it covers in that at
        ``BodyParams.max_speed_mps``: into and out of hind the body moves
        ~0.3 m, and legs that arrive before it land out of reach."""
        advice = _keyframe_interval_s(gait)
        body = self.params.body
        if not body.enabled or not body.home_shift:
            return advice
        way = float(np.hypot(*(self._planner.home_shift(body, gait) - self._offset)))
        return max(advice, way / body.max_speed_mps)

    def _choose_target(self, gait: Gait, target: str | int | None) -> tuple[str, str | int]:
        """The paper's choice (:func:`gaitstudio.control.transition_target.choose_target`)."""
        choice = self.params.transition_target if target is None else target
        return choose_target(
            self._cpg.state.theta,
            gait,
            choice,
            self._standing_margin,
            tol=self.params.cpg.overshoot_tol,
            signed=self.params.cpg.feedforward == "signed",
        )

    def _standing_margin(self, phases: FloatArray) -> float:
        """Margin of the nominal COM in the polygon of the feet at ``phases``."""
        state = CpgState.at_phases(np.asarray(phases, float), math.sqrt(self.params.cpg.mu))
        stances = self._stances
        feet = stances.task_feet(state)
        com = stances.com(np.asarray(self.robot.leg_com_contributions(self.standing_joint_angles)))
        return margin_of(feet, on_ground(state.theta), com)

    def _full_update(self, dt: float) -> FullUpdate:
        """Steps 1 and 2 of a tick that moves the legs
        (:func:`gaitstudio.control.full_update.full_update`)."""
        return full_update(
            self._cpg, self._stances, self.params.body, self._offset, self._velocity,
            self._planner.target, self._measured_contacts, self._q, dt,
        )  # fmt: skip

    def _full_update_steps(self, dt: float) -> FullUpdate:
        """:meth:`_full_update` one step at a time (the reference)."""
        return full_update_steps(
            self._cpg, self._stances, self.params.body, self._offset, self._velocity,
            self._planner.target, self._measured_contacts, self._q, dt,
        )  # fmt: skip

    def _adapt_footholds(self, theta_before: FloatArray) -> None:
        """Foothold adaptation (``ControllerParams.foothold_adaptation``,
        :mod:`gaitstudio.control.foothold`): each leg that touched down this
        tick (from phases ``theta_before``) at a clamped IK target (or one
        that clamps once on the ground) stands
        where it can reach: its nominal foot shifts so that its target is
        the farthest reachable point on its track toward the target
        (:func:`~gaitstudio.control.foothold.landing_point`), and the tick's
        stance is evaluated again with it. If that point leaves the COM less
        far inside than the tick's search kept it, the foot stands where the
        IK's clamp put it instead (1 um into reach: the stance the search
        weighed). Arms keep their own targets."""
        if not self.params.foothold_adaptation:
            return
        state = self._cpg.state
        down = landed(theta_before, state.theta)
        for i in self._arms:
            down[i] = False
        if not down.any():
            return
        # targets put on the ground: a foot that lands is a hair above it at
        # the tick it crosses pi, and reachable up there it may not be one
        # tick later, down on the ground (pentapod -> tetrapod at 5.607 s)
        targets = self._stances.task_feet(state) - lift_xy(self._offset)
        targets[:, 2] = np.where(down, self._stances.nominal[:, 2], targets[:, 2])
        ik = self.robot.ik(targets, seed=self._q)
        down &= self._clamped | ik.clamped
        if not down.any():
            return
        kept = min(self.params.search_margin_m, self._margin)
        nominal_xy = self._stances.nominal[:, :2].copy()
        stance = (self._feet, self._q, self._parts, self._clamped, self._grounded)
        constants = self.robot.leg_constants
        if constants is not None:
            track = nominal_xy.copy()
            for leg in np.flatnonzero(down):
                point = landing_point(constants.ik, self._robot_nominal, targets, int(leg))
                track[leg] += point - targets[leg, :2]
            if self._stand_at(state, down, track, stance) >= kept:
                return
        reached = self.robot.foot_positions_in_body(ik.joint_angles)[:, :2]
        self._stand_at(state, down, nominal_xy + landing_shift(reached, targets[:, :2]), stance)

    def _stand_at(
        self,
        state: CpgState,
        legs: BoolArray,
        nominal_xy: FloatArray,
        stance: tuple[FloatArray, FloatArray, FloatArray, BoolArray, BoolArray],
    ) -> float:
        """Put the nominal feet of ``legs`` (N,) at ``nominal_xy`` (N, 2) [m]
        (their foothold shifts), evaluate their rows of the tick's
        ``stance`` (feet, joint angles, COM parts, clamped legs, support)
        again (the other legs stay as the tick left them: the search may
        have kept some where they were) and return the new margin [m]."""
        nominal, base = self._stances.nominal, self._robot_nominal
        for leg in np.flatnonzero(legs):
            nominal[leg, :2] = nominal_xy[leg]
            self._foothold_shift[leg] = nominal_xy[leg] - base[leg, :2]
        self._footholds_shifted = True
        feet0, q0, parts0, clamped0, support0 = stance
        grounded = on_ground(state.theta) & self._measured_contacts
        again = self._stance(state, self._offset, grounded)
        rows = legs[:, None]
        feet = read_only(np.where(rows, again.feet, feet0))
        parts = read_only(np.where(rows, again.parts, parts0))
        support = read_only(np.where(legs, again.support, support0), bool)
        self._q = read_only(np.where(rows, again.joint_angles, q0))
        self._clamped = read_only(np.where(legs, again.clamped, clamped0), bool)
        self._feet, self._parts, self._grounded = feet, parts, support
        self._com_now = read_only(self._stances.com(parts))
        self._margin = margin_of(feet, support, self._com_now)
        return self._margin

    def _fade_footholds(self) -> None:
        """Write the adapted footholds' shifts, faded by their legs' phases
        (:func:`~gaitstudio.control.foothold.shift_weight`), into the nominal
        feet; a shift faded to nothing is dropped."""
        shift = self._foothold_shift
        weight = shift_weight(self._cpg.state.theta)
        nominal, base = self._stances.nominal, self._robot_nominal
        for i in np.flatnonzero(shift.any(axis=1)):
            if int(i) not in self._arms:
                nominal[i, :2] = base[i, :2] + weight[i] * shift[i]
            if weight[i] == 0.0 or int(i) in self._arms:
                shift[i] = 0.0
        self._footholds_shifted = bool(shift.any())

    def _fading(self) -> bool:
        """A leg with a foothold shift is in the air (its shift fades with
        its phase, tick by tick)."""
        shifted = self._foothold_shift.any(axis=1)
        return bool(np.any(shifted & ~on_ground(self._cpg.state.theta)))

    def _stance(self, state: CpgState, offset: FloatArray, grounded: BoolArray) -> Stance:
        """The stance of a CPG state with the body at ``offset`` (see
        :class:`~gaitstudio.control.stance_evaluator.StanceEvaluator`)."""
        return self._stances(state, offset, grounded, self._q)

    def _support(self, feet: FloatArray, clamped: BoolArray, grounded: BoolArray) -> BoolArray:
        """``grounded`` without the clamped feet that do not reach the ground
        (they carry nothing); as :attr:`Stance.support` for ``feet``."""
        if clamped.any():
            return self._stances.support(feet, clamped, grounded)
        return grounded

    def _search(
        self,
        feet_now: FloatArray,
        feet_next: FloatArray,
        support_now: BoolArray,
        support_next: BoolArray,
        parts_now: FloatArray,
        parts_next: FloatArray,
        frozen: BoolArray,
    ) -> SearchResult:
        """The 2^N search over these stances (``support_*``: the feet that
        carry the robot in each, :attr:`Stance.support`). The fallback
        moves only the legs in the air by phase: a foot on the ground by
        phase that carries nothing (not touching in physics, or clamped off
        the ground) is never moved further along its stance by it (issue 21
        item 1; counting such a foot as swinging let the fallback lift a
        stance leg: physics hind -> tetrapod at 4.2 s went from 43 to 187
        ticks with the COM outside once the body planner kept the liftoff
        points in reach)."""
        return search_arrangement(
            feet_now[:, :2],
            feet_next[:, :2],
            support_now,
            support_next,
            self._stances.com(parts_now)[:2],
            (parts_next - parts_now)[:, :2] / self._stances.mass_kg,
            ~on_ground(self._cpg.state.theta),
            margin_m=self.params.search_margin_m,
            frozen=frozen,
        )

    def _reach_wait(
        self, theta_before: FloatArray, theta_next: FloatArray, clamped_next: BoolArray
    ) -> BoolArray:
        """(N,) legs the search keeps where they are this tick: their update
        would put a foot on the ground by phase at a clamped IK target that
        was not one before (a leg landing out of reach, a stance foot
        dragged past it), and they have waited less than
        ``reach_wait_s`` for the body to come (issue 21 item 2: a support
        foot about to be clamped stops that leg; the wait is bounded, as a
        foot the body cannot come for would else wait for good: hind ->
        tetrapod at 4.248 s never coupled). No leg waits while the margin is
        pinned at the search's (the body cannot move then; waiting there
        deadlocked hind -> quadruped at phase 0.41)."""
        p = self.params
        frozen = np.empty(len(clamped_next), bool)
        waits = reach_wait(
            theta_before, theta_next, self._clamped, clamped_next, self._margin, p.reach_wait_s,
            _PINNED_M, p.search_margin_m, self._time, self._tick, self._wait_since,
            self._wait_tick, frozen,
        )  # fmt: skip
        return frozen if waits else self._no_legs

    def _snapshot(
        self, mask: BoolArray, checked: int, fallback: bool, step_time_s: float
    ) -> ControllerSnapshot:
        cpg = self._cpg
        status = self.transition
        dest = None
        running = cpg.transition_destination
        if running is not None:
            dest = running
        elif status is not None and not status.coupled:
            dest = status.destination
        return build_frozen(  # ControllerSnapshot(...) without its frozen __init__ (hot path)
            ControllerSnapshot,
            dict(
                time_s=self._time,
                tick=self._tick,
                gait_name=cpg.gait.name if running is None else self._source_name(),
                destination_name=dest,
                transition=status,
                phases=cpg.state.theta,
                amplitudes=cpg.state.r,
                target_phases=cpg.target_phases,
                clock_s=cpg.clock_s,
                target_keyframe=-1 if cpg.target_keyframe is None else int(cpg.target_keyframe),
                grounded=self._grounded,
                enabled=mask,
                arrangements_checked=checked,
                fallback=fallback,
                held=self._planner.holding,
                foot_targets_in_body=self._feet,
                joint_targets=self._q,
                ik_clamped=self._clamped,
                body_offset_m=self._offset,  # read-only (pd_step, _ZERO2)
                body_target_m=self._planner.target,  # read-only
                com_in_body=self._com_now,
                margin_m=self._margin,
                step_time_s=step_time_s,
                _target=self._planner.geometry,
            ),
        )

    def _source_name(self) -> str:
        if self._recorder is not None:
            return self._recorder.source
        return self._cpg.gait.name


__all__ = ["START_PHASE", "ControllerParams", "ControllerSnapshot", "GaitController"]
