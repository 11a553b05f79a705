"""Headless runs: a controller driving a backend for a fixed time -> metrics.

``gaitstudio run`` prints :meth:`RunResult.as_json_dict` (DESIGN.md's JSON
contract; the types are in :mod:`gaitstudio.sim.run_result`, re-exported here);
``gaitstudio tables`` and the tests use :func:`run` directly, and
``gaitstudio certify`` the resumable :class:`RunLoop` behind it.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from gaitstudio.control.controller import ControllerParams, GaitController
from gaitstudio.control.metrics import StepTimes, longest_true_run
from gaitstudio.control.search_stats import SearchStats
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait.files import resolve_gait
from gaitstudio.gait.model import Gait
from gaitstudio.gait.phase import on_ground
from gaitstudio.geometry.stability import grounded_margin
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.sim.backend import Backend, BackendState, KinematicBackend
from gaitstudio.sim.run_result import SEED_NEEDS_PHYSICS, RunConfig, RunResult, RunTrace

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def make_backend(robot: Robot, physics: bool, seed: int | None = None) -> Backend:
    """The kinematic backend, or MuJoCo when ``physics`` (its start pushed
    by ``seed``: :meth:`gaitstudio.sim.physics.MujocoBackend.reset`).

    Raises:
        GaitstudioError: a seed without physics (nothing to perturb).
    """
    if not physics:
        if seed is not None:
            raise GaitstudioError(SEED_NEEDS_PHYSICS)
        return KinematicBackend(robot)
    from gaitstudio.sim.physics import MujocoBackend  # MuJoCo only when asked for

    return MujocoBackend(robot, seed=seed)


def measured_margin(state: BackendState) -> float:
    """Margin of the measured COM in the polygon of the measured contacts [m].

    With fewer than three (or collinear) contacts there is no polygon: the
    margin is then minus the distance from the COM to the segment or point
    the contacts span (minus the distance to the nearest foot when nothing
    touches), so it stays a finite, negative number.
    """
    margin = grounded_margin(state.feet_in_world, state.foot_contacts, state.com_in_world)
    if np.isfinite(margin):
        return margin
    feet = state.feet_in_world[state.foot_contacts, :2]
    com = state.com_in_world[:2]
    pts = feet if len(feet) else state.feet_in_world[:, :2]
    hull = shapely.MultiPoint([tuple(p) for p in pts]).convex_hull
    return -float(hull.distance(shapely.Point(com)))


def run(
    config: RunConfig,
    robot: Robot | None = None,
    gaits: tuple[Gait, Gait | None] | None = None,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Run the controller headless and measure it.

    Args:
        config: what to run.
        robot: an already loaded robot (saves the Pinocchio load in sweeps).
        gaits: already resolved (gait, to) (else resolved from the config).
        progress: called with the fraction done, about 100 times.
    """
    loop = RunLoop(config, robot, gaits, progress)
    loop.advance()
    return loop.result()


class RunLoop:
    """The tick loop of :func:`run`, resumable and copyable.

    :meth:`advance` runs ticks up to a given tick (or to the end); a loop
    without ``to`` stopped at tick k can be :meth:`branch`-ed into a copy
    that requests a transition at tick k: the copy then runs exactly as an
    independent :func:`run` of the branch's config (``gaitstudio certify``
    shares a source gait's run this way; ``tests/paper/test_certify.py``).
    """

    def __init__(
        self,
        config: RunConfig,
        robot: Robot | None = None,
        gaits: tuple[Gait, Gait | None] | None = None,
        progress: Callable[[float], None] | None = None,
    ) -> None:
        robot = robot if robot is not None else Robot(load_robot_spec(config.robot))
        if gaits is None:
            gait = resolve_gait(config.gait)
            to = resolve_gait(config.to) if config.to is not None else None
        else:
            gait, to = gaits
        self.config, self.robot, self.gait, self.to = config, robot, gait, to
        self.progress = progress
        base = ControllerParams()
        self.params = ControllerParams(
            cpg=dataclasses.replace(base.cpg, lam=config.lam, feedforward=config.feedforward),
            body=dataclasses.replace(base.body, enabled=config.body_translation),
            leg_search=config.leg_search,
            transition_target=config.target,
        )
        if config.physics:
            self.params = self.params.for_physics()
        self.controller = GaitController(robot, gait, self.params)
        self.backend = make_backend(robot, config.physics, config.seed)
        whole_steps = getattr(self.backend, "substeps", None)
        if whole_steps is not None:  # physics: refuse a tick that is not whole timesteps now
            whole_steps(config.dt_s)
        self.state = self.backend.reset(self.controller.standing_joint_angles)
        self.x0 = float(self.state.base_position_in_world[0])
        self.ticks = round(config.duration_s / config.dt_s)
        self.at_tick = round(config.at_s / config.dt_s) if to is not None else -1
        self.k = 0  # ticks run
        self.unstable = 0
        self.fell = False
        self.ended = False  # stopped early (stop_after_coupled_s)
        self.rec = _Records.empty(self.ticks, robot.num_legs)
        self.batch = None
        if config.physics:  # (MuJoCo only when asked for)
            from gaitstudio.sim.physics_batch import MAX_TICKS, FastRecord

            self.batch = FastRecord.empty(MAX_TICKS, robot.num_legs)

    @property
    def finished(self) -> bool:
        return self.ended or self.k >= self.ticks

    def branch(self, config: RunConfig, to: Gait) -> RunLoop:
        """A copy of this loop (without a transition, stopped at tick k) that
        requests ``config``'s transition to ``to`` at tick k: ``config``
        must differ from this loop's only in ``to``, ``at_s`` (tick k),
        ``transition_time_s``, ``duration_s`` and ``stop_after_coupled_s``.

        Raises:
            GaitstudioError: the loop or the config does not allow it.
        """

        def free(c: RunConfig) -> RunConfig:
            return dataclasses.replace(
                c, to=None, at_s=0.0, transition_time_s=None, duration_s=1.0,
                stop_after_coupled_s=None,
            )  # fmt: skip

        same = free(config) == free(self.config)
        at_tick = round(config.at_s / config.dt_s)
        ticks = round(config.duration_s / config.dt_s)
        if self.to is not None or not same or at_tick != self.k or ticks <= self.k:
            raise GaitstudioError(
                f"cannot branch a run at tick {self.k} into {config} (a run without a "
                "transition, stopped at the new config's --at, the same other settings)"
            )
        shared = {id(x): x for x in (self.robot, self.gait, to, self.rec, self.progress)}
        twin: RunLoop = copy.deepcopy(self, memo=shared)
        twin.config, twin.to, twin.progress = config, to, None
        twin.at_tick, twin.ticks = at_tick, ticks
        twin.rec = self.rec.resized(ticks)
        return twin

    def advance(self, until: int | None = None) -> None:
        """Run ticks until tick ``until`` (exclusive; default: the end)."""
        config, controller, backend = self.config, self.controller, self.backend
        to, at_tick, rec = self.to, self.at_tick, self.rec
        stop = self.ticks if until is None else min(until, self.ticks)
        every = max(1, self.ticks // 100)
        progress = self.progress
        while self.k < stop and not self.ended:
            k = self.k
            if k == at_tick and to is not None:
                controller.request_transition(to, config.transition_time_s)
            if self.batch is not None and self._fast(stop, every):
                continue
            t0 = time.perf_counter()
            snap = controller.step(config.dt_s)
            rec.step[k] = time.perf_counter() - t0
            state = backend.step(snap.joint_targets, config.dt_s)
            controller.observe(state)
            self.state = state
            if config.physics:
                margin = measured_margin(state)
                grounded = state.foot_contacts
                if margin < 0:
                    self.unstable += 1
                self.fell = self.fell or state.fell
            else:
                margin = snap.margin_m
                grounded = snap.grounded
                clamped = snap.ik_clamped
                rec.clamped[k] = clamped.any() and (clamped & on_ground(snap.phases)).any()
            rec.time[k] = snap.time_s
            rec.grounded[k] = grounded
            rec.enabled[k] = snap.enabled
            rec.checked[k] = snap.arrangements_checked
            rec.theta[k] = snap.phases
            rec.clock[k] = snap.clock_s
            rec.following[k] = to is not None and k >= at_tick and snap.gait_name == to.name
            rec.margin[k] = margin
            rec.x[k] = state.base_position_in_world[0]
            if progress is not None and k % every == 0:
                progress(k / self.ticks)
            self.k = k + 1
            if self.k > at_tick + 1 > 0:
                done_s = _done_s(controller, config)
                if done_s is not None and snap.time_s >= done_s:
                    self.ended = True

    def _fast(self, stop: int, every: int) -> bool:
        """A stretch of fast physics ticks in one compiled call (False: none ran)."""
        from gaitstudio.sim.physics_batch import fast_ticks

        config, controller, batch, rec = self.config, self.controller, self.batch, self.rec
        assert batch is not None
        k, at_tick, ticks = self.k, self.at_tick, self.ticks
        limit = min(at_tick if at_tick > k else ticks, ticks, stop) - k
        done_s = _done_s(controller, config) if 0 <= at_tick < k else None
        if done_s is not None:
            limit = _ticks_until(controller.time_s, config.dt_s, done_s, limit)
        run_ = fast_ticks(controller, self.backend, config.dt_s, limit, batch)  # type: ignore[arg-type]
        if not run_.ticks:
            return False
        m = run_.ticks
        assert run_.state is not None
        self.state = run_.state
        margins = batch.margin_m[:m].copy()
        if not np.isfinite(margins[-1]):  # fewer than three contacts
            margins[-1] = measured_margin(self.state)
        self.unstable += int(np.count_nonzero(margins < 0))
        self.fell = self.fell or self.state.fell
        rows = slice(k, k + m)
        rec.time[rows], rec.grounded[rows] = batch.time_s[:m], batch.contacts[:m]
        rec.enabled[rows] = batch.enabled[:m]
        rec.checked[rows] = batch.checked[:m]
        rec.margin[rows], rec.x[rows] = margins, batch.base_x_m[:m]
        rec.step[rows] = np.nan  # timed together with the physics
        rec.theta[rows], rec.clock[rows] = np.nan, np.nan  # (not kept by the compiled loop)
        rec.following[rows] = self.to is not None and k >= at_tick  # (none runs a transition)
        if self.progress is not None:  # the calls the ticks one by one make
            for i in range(-(-k // every) * every, k + m, every):
                self.progress(i / ticks)
        self.k = k + m
        if done_s is not None and batch.time_s[m - 1] >= done_s:
            self.ended = True
        return True

    def result(self) -> RunResult:
        """The measurements of the ticks run so far."""
        config, controller, to = self.config, self.controller, self.to
        ticks = self.k
        unstable = self.unstable if config.physics else controller.unstable_steps
        stats: SearchStats = controller.search_stats
        r = self.rec
        trace = RunTrace(
            r.time[:ticks], r.grounded[:ticks], r.enabled[:ticks], r.checked[:ticks],
            r.margin[:ticks], r.step[:ticks], r.x[:ticks], r.clamped[:ticks],
            r.theta[:ticks], r.clock[:ticks], r.following[:ticks],
        )  # fmt: skip
        stalled = np.asarray(~trace.enabled[max(self.at_tick, 0) :].any(axis=1), bool)
        return RunResult(
            config=config,
            robot_name=self.robot.spec.name,
            gait_name=self.gait.name,
            to_name=to.name if to is not None else None,
            distance_m=float(self.state.base_position_in_world[0]) - self.x0,
            fell=bool(self.fell),
            unstable_steps=int(unstable),
            min_margin_m=float(trace.margin_m.min()) if ticks else float("nan"),
            transition=controller.transition if to is not None else None,
            search=_search_dict(stats),
            step_times=StepTimes.of(trace.step_time_s),
            trace=trace,
            clamped_support_ticks=None
            if config.physics
            else int(np.count_nonzero(trace.clamped_support)),
            longest_stall_s=longest_true_run(stalled) * config.dt_s,
        )


@dataclass
class _Records:
    """The per-tick rows of a run (:class:`RunTrace` once cut to the ticks run)."""

    time: FloatArray
    grounded: BoolArray
    enabled: BoolArray
    checked: NDArray[np.int64]
    margin: FloatArray
    step: FloatArray
    x: FloatArray
    clamped: BoolArray
    theta: FloatArray
    clock: FloatArray
    following: BoolArray

    @classmethod
    def empty(cls, ticks: int, legs: int) -> _Records:
        z = np.zeros(ticks)
        b = np.zeros((ticks, legs), bool)
        return cls(z, b, b.copy(), np.zeros(ticks, np.int64), z.copy(), z.copy(), z.copy(),
                   np.zeros(ticks, bool), np.zeros((ticks, legs)), z.copy(),
                   np.zeros(ticks, bool))  # fmt: skip

    def resized(self, ticks: int) -> _Records:
        """New arrays of ``ticks`` rows holding these rows' beginning."""
        out = []
        for f in dataclasses.fields(self):
            a = getattr(self, f.name)
            b = np.zeros((ticks, *a.shape[1:]), a.dtype)
            n = min(ticks, len(a))
            b[:n] = a[:n]
            out.append(b)
        return _Records(*out)


def _done_s(controller: GaitController, config: RunConfig) -> float | None:
    """When a run with ``stop_after_coupled_s`` ends [s] (None: not known yet)."""
    status = controller.transition
    if config.stop_after_coupled_s is None or status is None or status.coupled_after_s is None:
        return None
    return status.start_s + status.coupled_after_s + config.stop_after_coupled_s


def _ticks_until(time_s: float, dt: float, done_s: float, most: int) -> int:
    """Ticks of ``dt`` [s] from ``time_s`` until the clock (summed tick by
    tick, as the controller's) reaches ``done_s`` [s]; 1 to ``most``."""
    ticks = 1
    time_s += dt
    while time_s < done_s and ticks < most:
        time_s += dt
        ticks += 1
    return ticks


def _search_dict(stats: SearchStats) -> dict[str, float]:
    d = stats.as_dict()
    return {
        "steps": int(d["steps"]),
        "first_arrangement_pct": round(float(d["first_arrangement_pct"]), 3),
        "within_5_pct": round(float(d["within_5_pct"]), 3),
        "within_10_pct": round(float(d["within_10_pct"]), 3),
        "max_checked": int(d["max_checked"]),
    }


__all__ = [
    "RunConfig",
    "RunLoop",
    "RunResult",
    "RunTrace",
    "make_backend",
    "measured_margin",
    "run",
]
