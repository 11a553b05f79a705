"""Headless runs: a controller driving a backend for a fixed time -> metrics.

``gaitstudio run`` prints :meth:`RunResult.as_json_dict` (DESIGN.md's JSON
contract); ``gaitstudio tables`` and the tests use :func:`run` directly.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray

from gaitstudio.arrangement import SearchStats
from gaitstudio.backend import Backend, BackendState, KinematicBackend
from gaitstudio.controller import ControllerParams, GaitController
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait import Gait, resolve_gait
from gaitstudio.metrics import StepTimes, TransitionStatus
from gaitstudio.robot import Robot, load_robot_spec
from gaitstudio.stability import grounded_margin

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class RunConfig:
    """One headless run (the flags of ``gaitstudio run``).

    Attributes:
        robot: robot name or path. gait / to: library names or YAML paths.
        at_s: time of the transition request [s].
        transition_time_s: requested transition duration [s]; None: the
            destination's period / number of keyframes (the paper's advice).
        duration_s: run length [s]. dt_s: control tick [s].
        lam: Kuramoto gain lambda. physics: run in MuJoCo. seed: physics
            perturbation seed (kinematic runs are deterministic).
        leg_search / body_translation: the two stabilisers (for ablations).
        target: transition target choice ("auto", "closest-point", "keyframe")
            of the transition to ``to`` (the start-up from standing always
            takes the closest point).
        stop_after_coupled_s: end the run this long [s] after the legs have
            coupled to the destination (sweeps and tests; None: run the whole
            duration).
    """

    robot: str = "daisy"
    gait: str = "tripod"
    to: str | None = None
    at_s: float = 2.0
    transition_time_s: float | None = None
    duration_s: float = 6.0
    dt_s: float = 0.001
    lam: float = 2.0
    physics: bool = False
    seed: int = 0
    leg_search: bool = True
    body_translation: bool = True
    target: str = "auto"
    stop_after_coupled_s: float | None = None

    def __post_init__(self) -> None:
        if not self.dt_s > 0 or not self.duration_s > 0:
            raise GaitstudioError("--dt and --duration must be > 0")
        if self.at_s < 0:
            raise GaitstudioError("--at must be >= 0")
        if self.transition_time_s is not None and not self.transition_time_s > 0:
            raise GaitstudioError("--transition-time must be > 0")


@dataclass(frozen=True)
class RunTrace:
    """Per-tick records of a run (for tables and figures)."""

    time_s: FloatArray
    grounded: BoolArray  # (T, N) feet on the ground (measured in physics)
    enabled: BoolArray  # (T, N) oscillators the search let update
    checked: NDArray[np.int64]  # (T,) arrangements checked; 0 while held
    margin_m: FloatArray  # (T,) stability margin (measured in physics)
    step_time_s: FloatArray  # (T,) controller tick wall time [s] (NaN: run in a compiled batch)
    base_x_m: FloatArray  # (T,) base position along x in the world


@dataclass(frozen=True)
class RunResult:
    config: RunConfig
    robot_name: str
    gait_name: str
    to_name: str | None
    distance_m: float
    fell: bool
    unstable_steps: int
    min_margin_m: float
    transition: TransitionStatus | None
    search: dict[str, float]
    step_times: StepTimes
    trace: RunTrace = field(repr=False)

    def as_json_dict(self) -> dict[str, object]:
        """DESIGN.md's ``run --json`` object, plus ``step_time_us.ticks_timed``:
        the ticks behind the step times (in physics the others ran in compiled
        batches with their physics, :mod:`gaitstudio.physics_batch`)."""
        c = self.config
        t = self.transition
        transition = None
        if t is not None:
            transition = {
                "start_s": round(t.start_s, 6),
                "requested_s": t.requested_s,
                "coupled_after_s": None
                if t.coupled_after_s is None
                else round(t.coupled_after_s, 4),
                "target": t.target_kind,
                "liftoffs": t.liftoffs,
                "leg_stoppage_pct": round(t.stoppage_pct, 3),
            }
        return {
            "robot": self.robot_name,
            "gait": self.gait_name,
            "to": self.to_name,
            "mode": "physics" if c.physics else "kinematic",
            "duration_s": c.duration_s,
            "dt_s": c.dt_s,
            "lambda": c.lam,
            "distance_m": round(self.distance_m, 4),
            "fell": self.fell,
            "unstable_steps": self.unstable_steps,
            "min_stability_margin_m": _finite(self.min_margin_m),
            "transition": transition,
            "search": self.search,
            "step_time_us": {
                "median": round(self.step_times.median, 1),
                "p99": round(self.step_times.p99, 1),
                "max": round(self.step_times.max, 1),
                "ticks_timed": self.step_times.timed,
            },
        }


def make_backend(robot: Robot, physics: bool, seed: int = 0) -> Backend:
    """The kinematic backend, or MuJoCo when ``physics``."""
    if not physics:
        return KinematicBackend(robot)
    from gaitstudio.physics import MujocoBackend  # MuJoCo only when asked for

    return MujocoBackend(robot)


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
    robot = robot if robot is not None else Robot(load_robot_spec(config.robot))
    if gaits is None:
        gait = resolve_gait(config.gait)
        to = resolve_gait(config.to) if config.to is not None else None
    else:
        gait, to = gaits
    base = ControllerParams()
    params = ControllerParams(
        cpg=dataclasses.replace(base.cpg, lam=config.lam),
        body=dataclasses.replace(base.body, enabled=config.body_translation),
        leg_search=config.leg_search,
        transition_target=config.target,
    )
    controller = GaitController(robot, gait, params)
    backend = make_backend(robot, config.physics, config.seed)
    whole_steps = getattr(backend, "substeps", None)
    if whole_steps is not None:  # physics: refuse a tick that is not whole timesteps now
        whole_steps(config.dt_s)
    state = backend.reset(controller.standing_joint_angles)
    x0 = float(state.base_position_in_world[0])
    ticks = round(config.duration_s / config.dt_s)
    at_tick = round(config.at_s / config.dt_s) if to is not None else -1
    n = robot.num_legs
    rec_time = np.zeros(ticks)
    rec_grounded = np.zeros((ticks, n), bool)
    rec_enabled = np.zeros((ticks, n), bool)
    rec_checked = np.zeros(ticks, np.int64)
    rec_margin = np.zeros(ticks)
    rec_step = np.zeros(ticks)
    rec_x = np.zeros(ticks)
    unstable = 0
    fell = False
    every = max(1, ticks // 100)
    batch = None
    if config.physics:  # (MuJoCo only when asked for)
        from gaitstudio.physics_batch import MAX_TICKS, FastRecord, fast_ticks

        batch = FastRecord.empty(MAX_TICKS, n)
    k = 0
    while k < ticks:
        if k == at_tick and to is not None:
            controller.request_transition(to, config.transition_time_s)
        if batch is not None:  # a stretch of fast ticks in one compiled call
            limit = min(at_tick if at_tick > k else ticks, ticks) - k
            done_s = _done_s(controller, config) if 0 <= at_tick < k else None
            if done_s is not None:
                limit = _ticks_until(controller.time_s, config.dt_s, done_s, limit)
            run_ = fast_ticks(controller, backend, config.dt_s, limit, batch)  # type: ignore[arg-type]
            if run_.ticks:
                m = run_.ticks
                assert run_.state is not None
                state = run_.state
                margins = batch.margin_m[:m].copy()
                if not np.isfinite(margins[-1]):  # fewer than three contacts
                    margins[-1] = measured_margin(state)
                unstable += int(np.count_nonzero(margins < 0))
                fell = fell or state.fell
                rows = slice(k, k + m)
                rec_time[rows], rec_grounded[rows] = batch.time_s[:m], batch.contacts[:m]
                held = batch.held[:m]
                rec_enabled[rows] = ~held[:, None]
                rec_checked[rows] = np.where(held, 0, int(params.leg_search))
                rec_margin[rows], rec_x[rows] = margins, batch.base_x_m[:m]
                rec_step[rows] = np.nan  # timed together with the physics
                if progress is not None:  # the calls the ticks one by one make
                    for i in range(-(-k // every) * every, k + m, every):
                        progress(i / ticks)
                k += m
                if done_s is not None and batch.time_s[m - 1] >= done_s:
                    ticks = k
                    break
                continue
        t0 = time.perf_counter()
        snap = controller.step(config.dt_s)
        rec_step[k] = time.perf_counter() - t0
        state = backend.step(snap.joint_targets, config.dt_s)
        controller.observe(state)
        if config.physics:
            margin = measured_margin(state)
            grounded = state.foot_contacts
            if margin < 0:
                unstable += 1
            fell = fell or state.fell
        else:
            margin = snap.margin_m
            grounded = snap.grounded
        rec_time[k] = snap.time_s
        rec_grounded[k] = grounded
        rec_enabled[k] = snap.enabled
        rec_checked[k] = snap.arrangements_checked
        rec_margin[k] = margin
        rec_x[k] = state.base_position_in_world[0]
        if progress is not None and k % every == 0:
            progress(k / ticks)
        k += 1
        if k > at_tick + 1 > 0:
            done_s = _done_s(controller, config)
            if done_s is not None and snap.time_s >= done_s:
                ticks = k
                break
    if not config.physics:
        unstable = controller.unstable_steps
    stats: SearchStats = controller.search_stats
    trace = RunTrace(
        rec_time[:ticks],
        rec_grounded[:ticks],
        rec_enabled[:ticks],
        rec_checked[:ticks],
        rec_margin[:ticks],
        rec_step[:ticks],
        rec_x[:ticks],
    )
    return RunResult(
        config=config,
        robot_name=robot.spec.name,
        gait_name=gait.name,
        to_name=to.name if to is not None else None,
        distance_m=float(state.base_position_in_world[0]) - x0,
        fell=bool(fell),
        unstable_steps=int(unstable),
        min_margin_m=float(rec_margin[:ticks].min()) if ticks else float("nan"),
        transition=controller.transition if to is not None else None,
        search=_search_dict(stats),
        step_times=StepTimes.of(trace.step_time_s),
        trace=trace,
    )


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


def _finite(x: float) -> float | None:
    """JSON has no infinities: a kinematic margin of -inf (fewer than three
    feet down) is reported as null."""
    return round(x, 4) if np.isfinite(x) else None
