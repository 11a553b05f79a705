"""What a headless run is asked to do and what it reports (frozen).

:class:`RunConfig` holds the flags of ``gaitstudio run``; :class:`RunResult`
its measurements, and :meth:`RunResult.as_json_dict` the ``run --json``
object (DESIGN.md's contract, keys only ever added). Beyond DESIGN.md's
example: ``seed``, the run's ``--seed`` (null without: the nominal start;
a physics run with one starts with a seeded push), and two keys for
``gaitstudio certify``:

- ``clamped_support_ticks``: ticks (of the whole run, start-up included, as
  ``unstable_steps``) in which some foot the controller counts as support by
  its phase (:func:`gaitstudio.gait.phase.on_ground`) had its IK target out of
  reach (the stance's clamp flag, ``ControllerSnapshot.ik_clamped``). Null in
  physics: most physics ticks run in compiled stretches
  (:mod:`gaitstudio.sim.physics_batch`) that record no clamp flags per tick.
- ``longest_stall_s``: the longest stretch [s] of consecutive ticks in which
  no oscillator advanced (the CPG held for the body, or the search froze
  every leg), counted from the transition request to the end of the run
  (the whole run without ``--to``: then the start-up's first hold, which
  places the body before the first liftoff, counts too).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from gaitstudio.control.metrics import StepTimes, TransitionStatus
from gaitstudio.defaults import (
    DEFAULT_AT_S,
    DEFAULT_DT_S,
    DEFAULT_DURATION_S,
    DEFAULT_FEEDFORWARD,
    DEFAULT_GAIT,
    DEFAULT_LAMBDA,
    DEFAULT_ROBOT,
    FEEDFORWARD_CHOICES,
)
from gaitstudio.errors import GaitstudioError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

SEED_NEEDS_PHYSICS = (
    "--seed perturbs the MuJoCo start (a push of the settled robot): give --physics too "
    "(a kinematic run has nothing to perturb)"
)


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
            only: push the settled robot at the start with a velocity drawn
            from ``numpy.random.default_rng(seed)``
            (:meth:`gaitstudio.sim.physics.MujocoBackend.reset`); None: the
            nominal, unpushed start. A kinematic run has nothing to
            perturb: a seed without ``physics`` is refused.
        leg_search / body_translation: the two stabilisers (for ablations).
        target: transition target choice ("auto", "closest-point", "keyframe")
            of the transition to ``to`` (the start-up from standing always
            takes the closest point).
        stop_after_coupled_s: end the run this long [s] after the legs have
            coupled to the destination (sweeps and tests; None: run the whole
            duration).
    """

    robot: str = DEFAULT_ROBOT
    gait: str = DEFAULT_GAIT
    to: str | None = None
    at_s: float = DEFAULT_AT_S
    transition_time_s: float | None = None
    duration_s: float = DEFAULT_DURATION_S
    dt_s: float = DEFAULT_DT_S
    lam: float = DEFAULT_LAMBDA
    physics: bool = False
    seed: int | None = None
    leg_search: bool = True
    body_translation: bool = True
    target: str = "auto"
    stop_after_coupled_s: float | None = None
    feedforward: str = DEFAULT_FEEDFORWARD

    def __post_init__(self) -> None:
        if not self.dt_s > 0 or not self.duration_s > 0:
            raise GaitstudioError("--dt and --duration must be > 0")
        if self.at_s < 0:
            raise GaitstudioError("--at must be >= 0")
        if self.transition_time_s is not None and not self.transition_time_s > 0:
            raise GaitstudioError("--transition-time must be > 0")
        if self.stop_after_coupled_s is not None and self.stop_after_coupled_s < 0:
            raise GaitstudioError("--stop-after-coupled must be >= 0")
        if self.seed is not None and not self.physics:
            raise GaitstudioError(SEED_NEEDS_PHYSICS)
        if self.feedforward not in FEEDFORWARD_CHOICES:
            raise GaitstudioError(
                f"--feedforward {self.feedforward!r}: expected " + " or ".join(FEEDFORWARD_CHOICES)
            )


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
    clamped_support: BoolArray  # (T,) a foot on the ground by phase had its IK target clamped
    theta: FloatArray  # (T, N) CPG phases [rad] (NaN: a tick run in a compiled physics batch)
    clock_s: FloatArray  # (T,) the followed gait's clock [s] (the source's, paused, while a
    # transition runs; NaN: a tick run in a compiled physics batch)
    following: BoolArray  # (T,) the CPG follows the destination gait (the transition is over)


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
    clamped_support_ticks: int | None = None
    longest_stall_s: float = 0.0

    def as_json_dict(self) -> dict[str, object]:
        """DESIGN.md's ``run --json`` object, plus ``seed``,
        ``step_time_us.ticks_timed``:
        the ticks behind the step times (in physics the others ran in compiled
        batches with their physics, :mod:`gaitstudio.sim.physics_batch`), and the
        keys ``clamped_support_ticks`` (null in physics) and
        ``longest_stall_s`` (module docstring)."""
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
            "feedforward": c.feedforward,
            "seed": c.seed,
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
            "clamped_support_ticks": self.clamped_support_ticks,
            "longest_stall_s": round(self.longest_stall_s, 4),
        }


def _finite(x: float) -> float | None:
    """JSON has no infinities: a kinematic margin of -inf (fewer than three
    feet down) is reported as null."""
    return round(x, 4) if np.isfinite(x) else None


__all__ = ["RunConfig", "RunResult", "RunTrace"]
