"""The keyframe CPG of the paper (Section IV, eq. 5-8), ERRATA conventions.

One Hopf oscillator per leg, state (x, y) in the plane of the stride. Phase
theta = atan2(y, x) increases with time; swing is theta in [0, pi] (y >= 0),
stance [pi, 2pi]; 0 = liftoff (rear), pi = touchdown (front).

Angular velocity of leg i (eq. 5, signs fixed by ERRATA):

    omega_i = feedforward_i + kuramoto_i,  clipped to [0, omega_max]
    kuramoto_i = +lam * sum_j sin(theta_j - theta_i - dphi_ij)   (swing legs)
    dphi_ij = kappa_j - kappa_i  (kappa: the target keyframe's phases)

and the phase moves at psi (eq. 8): psi = omega in swing, psi = gamma *
omega / (r * max(|sin theta|, sin_clamp)) in stance, so a stance foot moves
on the ground at the constant speed (L/2) * gamma * omega / sqrt(mu).

Integration: for alpha == beta the Hopf system is exactly dr/dt = alpha (mu
- r^2) r, dtheta/dt = psi, so the state is advanced in polar form:
theta += psi * dt (psi held over the step) and r by the *exact* solution of
the amplitude ODE. :func:`hopf_derivative` is the Cartesian reference. The
state is stored in Cartesian (x, y) as in the paper. alpha != beta is
refused (the polar form would no longer be exact).

Feedforward (the project's reading of "forward distance / time left"): with
psi the angular speed is not uniform in stance, so d/P in theta would not
arrive on time. The distance is measured in a *warped phase* W(theta) whose
rate is exactly omega: dW/dtheta = 1 in swing, r * max(|sin theta|, c) /
gamma in stance (closed form, monotone; a full cycle is ~pi + 2 r/gamma,
i.e. ~2pi for gamma = 0.65 ~ 2/pi). omega_ff = (W-distance from theta to
kappa) / P, P = max(time left, dt). Each leg then arrives at its keyframe on
time, and a leg never steps past its target (the step is capped at the
remaining forward distance). The warp uses the leg's current r (on the limit
cycle, sqrt(mu)), so that it matches psi exactly.

Held legs (same phase in the previous and the target keyframe, e.g. raised
legs at pi/2) neither receive nor exert Kuramoto coupling.

Between keyframes the CPG does *not* follow ``Gait.phases_at`` (linear in
theta): the warp and the Kuramoto term bend the path (up to ~0.3 rad for
the tripod with lam = 0, ~0.8 rad for the wave with lam = 2); the
keyframes themselves are hit on time. Measure coupling at keyframe instants.

Scheduling: the gait clock picks the target (:func:`target_of`); a
transition targets ``dest.phases_at(tau*)`` with time left = duration -
elapsed, then the destination's clock continues from tau* * period.

Modules: this one holds the stateful :class:`Cpg` (gait clock,
scheduling, transitions); :mod:`gaitstudio.cpg.state` the parameters and
oscillator state; :mod:`gaitstudio.cpg.maths` the pure, vectorised maths;
:mod:`gaitstudio.cpg.scalar` the hot path; :mod:`gaitstudio.cpg.reference`
the update composed from the vectorised maths (the hot path's reference);
:mod:`gaitstudio.cpg.transition` a transition's target and book-keeping.
All public names are re-exported here.

Speed: :meth:`Cpg.propose` runs :func:`gaitstudio.cpg.scalar._advance_kernel`,
the same maths as one compiled loop over the legs (N ~ 6 is too small for
numpy to pay off); :meth:`Cpg._propose_reference` composes the public
vectorised functions and the tests check that both agree to 1e-12.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

from gaitstudio.cpg.maths import (
    TWO_PI,
    amplitude_step,
    closest_point,
    feedforward_term,
    forward_distance,
    hopf_derivative,
    kuramoto_term,
    phases_at_many,
    psi,
    target_in_times,
    target_of,
    warped_cycle,
    warped_distance,
    warped_phase,
    wrap_phase,
    wrap_to_pi,
)
from gaitstudio.cpg.reference import reference_rates, reference_update
from gaitstudio.cpg.scalar import (
    _advance_kernel,
    _advance_steps,
    _Consts,
    _GaitTable,
    _Plan,
    _Target,
    clock_plans,
    run_gait,
)
from gaitstudio.cpg.state import CpgParams, CpgState, foot_positions, mask_state
from gaitstudio.cpg.transition import CLOSEST_POINT, CpgTransition, _Transition, transition_tau
from gaitstudio.defaults import DEFAULT_DT_S
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import BoolArray, FloatArray, Gait

START_PHASE = 1.5 * math.pi
"""[rad] phase of every oscillator at the start of a run (mid-stance)."""


# ---------------------------------------------------------------- stateful CPG


def _check_dt(dt: float) -> float:
    """A time step [s]: finite and > 0."""
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
        raise ControllerError(f"time step must be finite and > 0 [s], got {dt!r}")
    return float(dt)


class Cpg:
    """The keyframe CPG: the only mutable CPG state (state, gait clock, transition).

    ``step(dt, enabled)`` = ``propose(dt)`` + mask + ``commit``; the
    controller runs its stability search between propose and commit. The
    gait clock ``clock_s`` in [0, period) picks the target keyframe (see
    :func:`target_of`); ``hold_clock`` pauses it (and a running
    transition's timer), so time left does not shrink while held.
    """

    def __init__(
        self,
        gait: Gait,
        params: CpgParams | None = None,
        state: CpgState | None = None,
        clock_s: float = 0.0,
    ):
        """``state`` defaults to every leg at 3pi/2 (mid-stance) on the limit
        cycle; ``clock_s`` [s] is the initial gait clock (taken mod period)."""
        self._params = CpgParams() if params is None else params
        if not isinstance(self._params, CpgParams):
            raise ControllerError("Cpg: params must be a CpgParams")
        self._consts = _Consts.of(self._params)
        self._gait = gait
        self._table = _GaitTable.of(gait)
        if state is None:
            state = CpgState.at_phases(
                np.full(gait.num_legs, START_PHASE), math.sqrt(self._params.mu)
            )
        self._check_legs(state.num_legs, "state")
        self._state = state
        if not math.isfinite(clock_s):
            raise ControllerError(f"Cpg: clock_s must be finite, got {clock_s}")
        self._clock_s = float(clock_s) % gait.period_s
        self._time_s = 0.0
        self._transition: _Transition | None = None
        self._plan_cache: _Plan | None = None
        self.hold_clock = False

    # ------------------------------------------------------------ accessors

    @property
    def params(self) -> CpgParams:
        """The parameters; assign a new CpgParams (e.g. dataclasses.replace)."""
        return self._params

    @params.setter
    def params(self, params: CpgParams) -> None:
        if not isinstance(params, CpgParams):
            raise ControllerError("Cpg.params must be a CpgParams")
        self._params = params
        self._consts = _Consts.of(params)

    @property
    def state(self) -> CpgState:
        """The committed oscillator state."""
        return self._state

    @property
    def gait(self) -> Gait:
        """The current gait (the destination becomes current when a transition ends)."""
        return self._gait

    @property
    def target_gait(self) -> Gait:
        """The gait the legs are heading for: a running transition's
        destination, else :attr:`gait`."""
        tr = self._transition
        return self._gait if tr is None else tr.gait

    @property
    def clock_s(self) -> float:
        """Gait clock [s] in [0, period)."""
        return self._clock_s

    @property
    def time_s(self) -> float:
        """Committed CPG time since construction [s]."""
        return self._time_s

    @property
    def transition_destination(self) -> str | None:
        """Name of the running transition's destination gait, or None (cheap:
        :attr:`transition` builds a status)."""
        tr = self._transition
        return None if tr is None else tr.status.destination

    @property
    def transition(self) -> CpgTransition | None:
        """Status of the running transition, or None."""
        tr = self._transition
        if tr is None:
            return None
        duration = tr.status.duration_s
        progress = 1.0 if duration <= 0.0 else min(tr.elapsed_s / duration, 1.0)
        return dataclasses.replace(tr.status, progress=progress)

    @property
    def target_phases(self) -> FloatArray:
        """(N,) phases [rad] the CPG is heading for now."""
        return self._plan().target.kappa

    @property
    def target_keyframe(self) -> int | None:
        """Index of the target keyframe of the current gait (None in a transition)."""
        return self._plan().keyframe

    @property
    def following_phases(self) -> FloatArray:
        """(N,) phases [rad] of the keyframe after the target, the one the CPG
        heads for next (in a transition: the destination's keyframe after
        the transition's end; that one builds the destination's table, so
        ask once per target)."""
        plan = self._plan()
        if plan.keyframe is not None:
            targets = self._table.targets
            return targets[(plan.keyframe + 1) % len(targets)].kappa
        tr = self._transition
        assert tr is not None
        table = _GaitTable.of(tr.gait)
        k, _ = target_in_times(table.times, table.period_s, tr.status.tau)
        return table.targets[k].kappa

    @property
    def time_left_s(self) -> float:
        """Time left [s] until the target (keyframe or transition end)."""
        return self._plan().time_left_s

    def _check_legs(self, count: int, what: str) -> None:
        """Refuse a state or gait with another number of legs."""
        if count != self._gait.num_legs:
            raise ControllerError(f"{what} has {count} legs, the CPG has {self._gait.num_legs}")

    # ------------------------------------------------------------ the update

    def _plan(self) -> _Plan:
        """Target phases, held legs and time left for the next update (cached).

        The cache is dropped whenever the clock, the gait or the transition
        changes (:meth:`_invalidate`).
        """
        plan = self._plan_cache
        if plan is not None:
            return plan
        tr = self._transition
        if tr is not None:
            plan = _Plan(tr.plan.target, tr.status.duration_s - tr.elapsed_s)
        else:
            table = self._table
            k, left = target_in_times(table.times, table.period_s, self._clock_s / table.period_s)
            plan = _Plan(table.targets[k], left, k)
        self._plan_cache = plan
        return plan

    def _invalidate(self) -> None:
        """Forget the cached plan (clock, gait or transition changed)."""
        self._plan_cache = None

    def derivative(self, dt_s: float = DEFAULT_DT_S) -> FloatArray:
        """(N,) dtheta/dt [rad/s] now (time left clamped to >= ``dt_s``)."""
        plan = self._plan()
        return reference_rates(
            self._state.theta, self._state.r, plan.target, plan.time_left_s, _check_dt(dt_s),
            self._params, self._table.nominal_omega,
        )[0]  # fmt: skip

    def propose(self, dt: float) -> CpgState:
        """The state after a full update of every leg by ``dt`` [s], not committed.

        theta += psi dt (capped at the remaining forward distance when the
        feedforward is on, so no leg steps past its target), r by the exact
        amplitude solution.
        """
        return CpgState.from_block(_advance_kernel(*self.update_args(dt)))

    def update_args(self, dt: float) -> tuple[object, ...]:
        """The arguments of the compiled full update by ``dt`` [s]
        (``cpg.scalar._advance_kernel``, what :meth:`propose` runs), for a
        caller that fuses it with more work (:mod:`gaitstudio.control.tick_kernel`)."""
        dt = _check_dt(dt)
        state, plan, k = self._state, self._plan(), self._consts
        target = plan.target
        return (
            state.theta, state.r, target.kappa, target.active, target.stance_integrals(k),
            plan.time_left_s, dt, k.vector, self._table.nominal_omega,
        )  # fmt: skip

    def _propose_reference(self, dt: float) -> CpgState:
        """:meth:`propose` written with the vectorised pure functions
        (:func:`gaitstudio.cpg.reference.reference_update`, the reference)."""
        plan = self._plan()
        return reference_update(
            self._state.theta, self._state.r, plan.target, plan.time_left_s, _check_dt(dt),
            self._params, self._table.nominal_omega,
        )  # fmt: skip

    def commit(self, state: CpgState, dt: float, advance_clock: bool = True) -> None:
        """Accept ``state`` (e.g. a proposal with some legs masked) after ``dt`` [s].

        The gait clock (or the transition timer) advances by ``dt`` unless
        ``advance_clock`` is False or ``hold_clock`` is set.
        """
        dt = _check_dt(dt)
        self._check_legs(state.num_legs, "state")
        self._state = state
        self._time_s += dt
        if advance_clock and not self.hold_clock:
            self._advance_clock(dt)

    def clock_plans(self, dt: float, steps: int) -> tuple[FloatArray, np.ndarray, FloatArray]:
        """The gait clock over ``steps`` updates of ``dt`` [s] from now, as
        :meth:`commit` would advance it (no transition): the (steps + 1,)
        clocks before each update and after the last [s], the (steps,)
        target keyframes and times left [s]
        (:func:`gaitstudio.cpg.scalar.clock_plans`)."""
        return clock_plans(self._table, self._clock_s, _check_dt(dt), int(steps))

    def commit_ticks(self, block: FloatArray | None, ticks: int, dt: float, clock_s: float) -> None:
        """Accept ``ticks`` commits of ``dt`` [s] run elsewhere (the compiled
        physics loop): the state ``block`` (4, N) theta, r, x, y (None: the
        state is unchanged, every tick held) and the gait clock ``clock_s``
        [s] they reached (from :meth:`clock_plans`). The time is summed as
        ``ticks`` commits sum it, to the last bit."""
        if self._transition is not None:
            raise ControllerError("commit_ticks: a transition is running")
        if block is not None:
            state = CpgState.from_block(block)
            self._check_legs(state.num_legs, "state")
            self._state = state
        for _ in range(ticks):
            self._time_s += dt
        self._clock_s = float(clock_s)
        self._plan_cache = None

    def step(self, dt: float, enabled: BoolArray | None = None) -> CpgState:
        """propose + mask + commit; disabled legs keep their (x, y)."""
        proposed = self.propose(dt)
        if enabled is not None:
            proposed = mask_state(proposed, self._state, enabled)
        self.commit(proposed, dt)
        return proposed

    def run(self, dt: float, steps: int) -> FloatArray:
        """``steps`` calls of :meth:`step` ``(dt)`` (every leg enabled): the
        (steps, N) phases [rad] after each. Without their bookkeeping
        (:func:`~gaitstudio.cpg.scalar.run_gait`: the plans of all steps at
        once, then the compiled update per step) while no transition runs and
        the clock is not held, with the same numbers as the calls (tested)."""
        dt = _check_dt(dt)
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
            raise ControllerError(f"run: steps must be an int >= 0, got {steps!r}")
        if self._transition is not None or self.hold_clock or steps == 0:
            out = np.empty((steps, self._gait.num_legs))
            for j in range(steps):
                out[j] = self.step(dt).theta
            return out
        state = self._state
        blocks, self._clock_s = run_gait(
            state.theta, state.r, self._clock_s, dt, int(steps), self._table, self._consts
        )
        for _ in range(steps):  # the time of ``steps`` commits, to the last bit
            self._time_s += dt
        self._state = CpgState.from_block(blocks[-1].copy())
        self._plan_cache = None
        return blocks[:, 0, :]

    def _advance_clock(self, dt: float) -> None:
        """Advance the gait clock or the transition timer; finish transitions."""
        self._plan_cache = None
        tr = self._transition
        if tr is None:
            period = self._gait.period_s
            self._clock_s = (self._clock_s + dt) % period
            return
        tr.elapsed_s += dt
        overshoot = tr.elapsed_s - tr.status.duration_s
        if overshoot >= -1e-12:
            self._gait = tr.gait
            self._table = _GaitTable.of(tr.gait)
            period = tr.gait.period_s
            self._clock_s = (tr.status.tau * period + max(overshoot, 0.0)) % period
            self._transition = None

    def _run_transition(self, dt_s: float, remaining: float) -> float:
        """:meth:`predict`'s steps of ``dt_s`` [s] (a shorter last one) while
        the transition runs and the step does not end it: the compiled full
        updates of :meth:`step` in one call (:func:`~gaitstudio.cpg.scalar._advance_steps`),
        the commit's bookkeeping reduced to the sums it makes (the same
        numbers: tested against the calls). Returns the horizon [s] left
        (the step that ends the transition, and all after it, go through
        :meth:`commit`). On a copy only: the transition is mutated."""
        tr = self._transition
        assert tr is not None
        duration, elapsed, time_s = tr.status.duration_s, tr.elapsed_s, self._time_s
        steps: list[float] = []
        left: list[float] = []
        while remaining > 1e-12:
            h = min(dt_s, remaining)
            if elapsed + h - duration >= -1e-12:
                break
            steps.append(h)
            left.append(duration - elapsed)
            time_s += h
            elapsed += h
            remaining -= h
        if steps:
            target, state = tr.plan.target, self._state
            integrals = target.stance_integrals(self._consts)
            blocks = _advance_steps(
                state.theta, state.r, target.kappa[None], target.active[None], integrals[None],
                np.zeros(len(steps), np.int64), np.array(left), np.array(steps),
                self._consts.vector, self._table.nominal_omega,
            )  # fmt: skip
            self._state = CpgState.from_block(blocks[-1].copy())
            tr.elapsed_s, self._time_s = elapsed, time_s
            self._plan_cache = None
        return remaining

    def predict(self, until_s: float, dt_s: float = 0.01) -> CpgState:
        """State ``until_s`` [s] ahead (horizon from now), played on a copy.

        No stability search, all legs enabled, the clock runs (hold_clock
        ignored); steps of ``dt_s`` [s] with a shorter last step.
        """
        dt_s = _check_dt(dt_s)
        if not (math.isfinite(until_s) and until_s >= 0.0):
            raise ControllerError(f"predict: horizon must be finite and >= 0 [s], got {until_s}")
        twin = copy.copy(self)
        if self._transition is not None:
            twin._transition = dataclasses.replace(self._transition)
        twin.hold_clock = False
        remaining = float(until_s)
        if twin._transition is not None:  # its steps before the end, without the bookkeeping
            remaining = twin._run_transition(dt_s, remaining)
        if twin._transition is None:  # the full steps in one compiled run (the same numbers)
            full = 0
            while remaining > 1e-12 and dt_s <= remaining:  # (the loop's own subtractions)
                remaining -= dt_s
                full += 1
            if full:
                twin.run(dt_s, full)
        while remaining > 1e-12:
            h = min(dt_s, remaining)
            twin.commit(twin.propose(h), h)
            remaining -= h
        return twin._state

    # ------------------------------------------------------------ gait changes

    def set_gait(self, gait: Gait) -> None:
        """Switch immediately, keeping the clock at the same cycle fraction.

        Cancels a running transition.
        """
        self._check_legs(gait.num_legs, f"gait {gait.name}")
        fraction = self._clock_s / self._gait.period_s
        self._gait = gait
        self._table = _GaitTable.of(gait)
        self._clock_s = (fraction * gait.period_s) % gait.period_s
        self._transition = None
        self._invalidate()

    def request_transition(
        self, gait: Gait, duration_s: float, target: str | int = CLOSEST_POINT
    ) -> CpgTransition:
        """Start a transition to ``gait`` lasting ``duration_s`` [s] (>= 0).

        ``target``: "closest-point" picks tau* by :func:`closest_point` from
        the current phases; an int k picks the destination's keyframe k
        (tau* = its time). The CPG then heads for ``gait.phases_at(tau*)``
        with time left = duration - elapsed; at the end the gait becomes
        ``gait`` with its clock at tau* * period. A new request replaces a
        running one, starting from the current state.
        """
        self._check_legs(gait.num_legs, f"gait {gait.name}")
        if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s)):
            raise ControllerError(
                f"transition duration must be a finite number [s], got {duration_s!r}"
            )
        if duration_s < 0.0:
            raise ControllerError(f"transition duration must be >= 0 [s], got {duration_s}")
        tau, kind, keyframe = transition_tau(gait, self._state.theta, target, self._params)
        previous = self._plan().target.kappa
        target_phases = _Target.of(np.array(gait.phases_at(tau), dtype=float), previous)
        status = CpgTransition(
            start_s=self._time_s,
            duration_s=float(duration_s),
            target=kind,
            tau=tau,
            destination=gait.name,
            progress=0.0,
            keyframe=keyframe,
            source=self._gait.name,
        )
        self._transition = _Transition(gait, status, _Plan(target_phases, float(duration_s)))
        self._invalidate()
        return status


__all__ = [
    "CLOSEST_POINT",
    "START_PHASE",
    "TWO_PI",
    "Cpg",
    "CpgParams",
    "CpgState",
    "CpgTransition",
    "amplitude_step",
    "closest_point",
    "feedforward_term",
    "foot_positions",
    "forward_distance",
    "hopf_derivative",
    "kuramoto_term",
    "mask_state",
    "phases_at_many",
    "psi",
    "target_of",
    "warped_cycle",
    "warped_distance",
    "warped_phase",
    "wrap_phase",
    "wrap_to_pi",
]
