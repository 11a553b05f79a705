"""``gaitstudio certify``: every transition of a set of gaits, swept and judged.

The runs: every ordered pair (a user's gait into and out of each gait of
``--against``, the library by default; all ordered library pairs when no
gait is given) x trigger phase x lambda. Each run is exactly the
``gaitstudio run`` of :func:`run_config` (so a row equals ``run --json``
of the same request, ``tests/paper/test_certify.py``).

Trigger time of phase p (a fraction of the source cycle, in [0, 1)): the
source gait runs from standing; the start-up transition into it ends, one
settled cycle follows, and its gait clock wraps to cycle fraction 0 a second
time at tick ``k_settle`` (:func:`settle_tick`; the clock stands still
while the CPG is held, so this is measured, per source gait, lambda and
mode). The transition is requested at tick ``k_settle + round(p * period
/ dt)``, i.e. ``at_s = that tick * dt`` (:func:`trigger_tick`); p is a
fraction of the period in time after the settle instant. ``certify.md``
lists ``t_settle_s`` of each source gait and lambda, and the full ``run``
command of every failed run.

Run length: the transition's requested time plus 3 destination periods
plus 0.5 s after the request; the run stops 0.5 s after the legs couple
(``RunConfig.stop_after_coupled_s``, ``run --stop-after-coupled``).

Pass rule of one run (:func:`failures`; the reasons are named in the
summary):

- kinematic: ``unstable_steps`` == 0, ``min_margin_m`` >= the search
  margin (5 mm; null, fewer than three feet, fails), ``clamped_support_ticks``
  == 0, coupled within 3 destination periods of the request,
  ``longest_stall_s`` < 0.5;
- physics: not ``fell``, coupled within 3 destination periods, at most 20
  ticks of the measured COM outside the measured contacts, ``min_margin_m``
  >= -0.02 m; and over the sweep (:func:`sweep_failures`) at most 5 % of the
  runs with any such tick.

Sharing: the runs of one source gait and lambda share their part before
the trigger: the source runs once (:class:`~gaitstudio.sim.runner.RunLoop`),
and at each trigger tick a deep copy of it (controller, backend, records;
in physics its own ``MjData``, ``MujocoBackend.__deepcopy__``) requests
each transition (:meth:`RunLoop.branch`); the copy's numbers equal an
independent run's to the last bit, kinematic and physics (tested).
Execution: :mod:`gaitstudio.paper.certify_exec` (local
processes or a Dask cluster); outputs: :mod:`gaitstudio.paper.certify_report`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from gaitstudio.control.controller import ControllerParams
from gaitstudio.defaults import DEFAULT_DT_S, DEFAULT_FEEDFORWARD, DEFAULT_ROBOT
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait.model import Gait
from gaitstudio.robot.model import Robot
from gaitstudio.sim.runner import RunConfig, RunLoop

COLUMNS = (
    "from", "to", "phase", "lambda", "mode", "unstable_steps", "min_margin_m", "fell",
    "coupled_after_s", "liftoffs", "stoppage_pct", "clamped_support_ticks", "longest_stall_s",
)  # fmt: skip
"""The columns of ``certify.csv``, in order."""

COUPLE_PERIODS = 3.0  #: a run must couple within this many destination periods
STALL_LIMIT_S = 0.5  #: kinematic: a stall this long [s] fails
TAIL_S = 0.5  #: the run goes on this long [s] after coupling (and after the deadline)
PHYSICS_MAX_UNSTABLE = 20  #: physics: most ticks with the measured COM outside
PHYSICS_MIN_MARGIN_M = -0.02  #: physics: the deepest measured margin allowed [m]
PHYSICS_MAX_UNSTABLE_RUNS_PCT = 5.0  #: physics: most runs [%] with any such tick
SEARCH_MARGIN_M = ControllerParams().search_margin_m  #: kinematic margin floor [m]


@dataclass(frozen=True)
class GaitRef:
    """A gait and how ``gaitstudio run`` names it (library name or YAML path)."""

    spec: str
    gait: Gait

    @property
    def name(self) -> str:
        return self.gait.name


@dataclass(frozen=True)
class CertifyRow:
    """One run of the sweep: the CSV columns (values as ``run --json`` gives
    them) plus its trigger time and the destination period (for the rule)."""

    from_gait: str
    to_gait: str
    phase: float
    lam: float
    mode: str
    unstable_steps: int
    min_margin_m: float | None
    fell: bool
    coupled_after_s: float | None
    liftoffs: int
    stoppage_pct: float
    clamped_support_ticks: int | None
    longest_stall_s: float
    at_s: float
    to_period_s: float
    command: str = ""

    @staticmethod
    def of(
        data: dict[str, object], phase: float, to_period_s: float, command: str = ""
    ) -> CertifyRow:
        """The row of a ``run --json`` object ``data`` at trigger ``phase``."""
        tr = data["transition"]
        if not isinstance(tr, dict):
            raise GaitstudioError("a certify run reported no transition")
        return CertifyRow(
            from_gait=str(data["gait"]),
            to_gait=str(data["to"]),
            phase=phase,
            lam=float(data["lambda"]),  # type: ignore[arg-type]
            mode=str(data["mode"]),
            unstable_steps=int(data["unstable_steps"]),  # type: ignore[call-overload]
            min_margin_m=data["min_stability_margin_m"],  # type: ignore[arg-type]
            fell=bool(data["fell"]),
            coupled_after_s=tr["coupled_after_s"],
            liftoffs=int(tr["liftoffs"]),
            stoppage_pct=float(tr["leg_stoppage_pct"]),
            clamped_support_ticks=data["clamped_support_ticks"],  # type: ignore[arg-type]
            longest_stall_s=float(data["longest_stall_s"]),  # type: ignore[arg-type]
            at_s=float(tr["start_s"]),
            to_period_s=to_period_s,
            command=command,
        )

    def values(self) -> tuple[object, ...]:
        """The CSV cells, in :data:`COLUMNS` order (None: empty)."""
        return (
            self.from_gait, self.to_gait, self.phase, self.lam, self.mode, self.unstable_steps,
            self.min_margin_m, self.fell, self.coupled_after_s, self.liftoffs, self.stoppage_pct,
            self.clamped_support_ticks, self.longest_stall_s,
        )  # fmt: skip


def failures(row: CertifyRow) -> tuple[str, ...]:
    """Why ``row`` fails the pass rule of its mode (module docstring); () when it passes."""
    out: list[str] = []
    deadline = COUPLE_PERIODS * row.to_period_s
    if row.coupled_after_s is None or row.coupled_after_s > deadline + 1e-9:
        out.append(f"not coupled within {COUPLE_PERIODS:g} periods ({deadline:.2f} s)")
    margin = -math.inf if row.min_margin_m is None else row.min_margin_m
    if row.mode == "kinematic":
        if row.unstable_steps:
            out.append(f"{row.unstable_steps} unstable ticks")
        if margin < SEARCH_MARGIN_M:
            shown = "fewer than 3 feet" if row.min_margin_m is None else f"{margin:.4f} m"
            out.append(f"margin below {SEARCH_MARGIN_M:g} m ({shown})")
        if row.clamped_support_ticks is None or row.clamped_support_ticks > 0:
            out.append(f"{row.clamped_support_ticks} clamped support ticks")
        if row.longest_stall_s >= STALL_LIMIT_S:
            out.append(f"stall of {row.longest_stall_s:.3f} s")
        return tuple(out)
    if row.fell:
        out.append("fell")
    if row.unstable_steps > PHYSICS_MAX_UNSTABLE:
        out.append(f"{row.unstable_steps} ticks with the COM outside (> {PHYSICS_MAX_UNSTABLE})")
    if margin < PHYSICS_MIN_MARGIN_M:
        out.append(f"measured margin {margin:.4f} m (< {PHYSICS_MIN_MARGIN_M} m)")
    return tuple(out)


def sweep_failures(rows: Sequence[CertifyRow]) -> tuple[str, ...]:
    """The sweep-level rule (physics rows only): at most 5 % of the runs with
    any tick of the measured COM outside the measured contacts."""
    phys = [r for r in rows if r.mode == "physics"]
    if not phys:
        return ()
    pct = 100.0 * sum(r.unstable_steps > 0 for r in phys) / len(phys)
    if pct > PHYSICS_MAX_UNSTABLE_RUNS_PCT:
        return (
            f"{pct:.1f} % of physics runs have ticks with the measured COM outside "
            f"(at most {PHYSICS_MAX_UNSTABLE_RUNS_PCT:g} %)",
        )
    return ()


def phases_of(count: int) -> tuple[float, ...]:
    """``count`` evenly spaced trigger phases in [0, 1)."""
    return tuple(i / count for i in range(count))


def trigger_tick(settle: int, phase: float, period_s: float, dt_s: float) -> int:
    """The tick of the request for ``phase`` (module docstring)."""
    return settle + round(phase * period_s / dt_s)


def source_config(
    src: GaitRef,
    lam: float,
    physics: bool,
    dt_s: float = DEFAULT_DT_S,
    feedforward: str = DEFAULT_FEEDFORWARD,
) -> RunConfig:
    """The config of the source gait's shared run (no transition): long
    enough for the start-up, two cycles and the latest trigger, with room
    for the holds."""
    duration = round(6.0 * src.gait.period_s + 5.0, 3)
    return RunConfig(gait=src.spec, to=None, at_s=0.0, duration_s=duration, dt_s=dt_s,
                     lam=lam, physics=physics, feedforward=feedforward)  # fmt: skip


def run_config(
    src: GaitRef,
    dst: GaitRef,
    at_tick: int,
    lam: float,
    physics: bool,
    dt_s: float = DEFAULT_DT_S,
    feedforward: str = DEFAULT_FEEDFORWARD,
) -> RunConfig:
    """The ``gaitstudio run`` of one sweep run (module docstring)."""
    at_s = at_tick * dt_s
    ttime = dst.gait.period_s / dst.gait.num_keyframes
    duration = round((at_s + ttime + COUPLE_PERIODS * dst.gait.period_s + TAIL_S) / dt_s) * dt_s
    return RunConfig(
        gait=src.spec, to=dst.spec, at_s=at_s, duration_s=round(duration, 6), dt_s=dt_s,
        lam=lam, physics=physics, stop_after_coupled_s=TAIL_S, feedforward=feedforward,
    )  # fmt: skip


def command_of(cfg: RunConfig) -> str:
    """The ``gaitstudio run`` command line of ``cfg`` (as certify runs it)."""
    cmd = (
        f"gaitstudio run --gait {cfg.gait} --to {cfg.to} --at {cfg.at_s:g} "
        f"--duration {cfg.duration_s:g} --lambda {cfg.lam:g} "
        f"--stop-after-coupled {cfg.stop_after_coupled_s:g}"
    )
    if cfg.feedforward != DEFAULT_FEEDFORWARD:
        cmd += f" --feedforward {cfg.feedforward}"
    return cmd + (" --physics" if cfg.physics else "") + " --json"


def settle_tick(loop: RunLoop) -> int:
    """Advance a source ``loop`` (no transition) to its settle tick and return
    it: the tick after which the gait clock has wrapped to cycle fraction 0
    twice since the start-up transition ended (module docstring)."""
    controller = loop.controller
    wraps = 0
    limit = loop.ticks
    while wraps < 2:
        if loop.k >= limit:
            raise GaitstudioError(f"{loop.gait.name}: the gait clock never wrapped")
        before = controller.clock_s
        loop.advance(loop.k + 1)
        if not controller.transition_running and controller.clock_s < before:
            wraps += 1
    return loop.k


@dataclass(frozen=True)
class Task:
    """One unit of work: a source gait at one lambda, some trigger phases,
    every destination (its runs share the source's run up to each trigger)."""

    src: GaitRef
    dsts: tuple[GaitRef, ...]
    lam: float
    phases: tuple[float, ...]
    physics: bool
    robot: str = DEFAULT_ROBOT
    feedforward: str = DEFAULT_FEEDFORWARD
    dt_s: float = DEFAULT_DT_S  # the control tick [s] (certify: the controller's)

    @property
    def runs(self) -> int:
        return len(self.dsts) * len(self.phases)


@dataclass(frozen=True)
class TaskResult:
    """The rows of a :class:`Task` and its source's settle time [s]."""

    task: Task
    settle_s: float
    rows: tuple[CertifyRow, ...]


def run_task(task: Task, robot: Robot) -> TaskResult:
    """Every run of ``task``, sharing the source's run up to each trigger."""
    src, lam, physics, ff = task.src, task.lam, task.physics, task.feedforward
    config = source_config(src, lam, physics, task.dt_s, feedforward=ff)
    loop = RunLoop(config, robot, (src.gait, None))
    settle = settle_tick(loop)
    dt = loop.config.dt_s
    rows: list[CertifyRow] = []
    for phase in sorted(task.phases):
        at = trigger_tick(settle, phase, src.gait.period_s, dt)
        loop.advance(at)
        for dst in task.dsts:
            cfg = run_config(src, dst, at, lam, physics, dt, feedforward=ff)
            twin = loop.branch(cfg, dst.gait)
            twin.advance()
            data = twin.result().as_json_dict()
            rows.append(CertifyRow.of(data, phase, dst.gait.period_s, command_of(cfg)))
    return TaskResult(task, settle * dt, tuple(rows))


def pairs_of(gaits: Sequence[GaitRef], against: Sequence[GaitRef]) -> list[tuple[GaitRef, GaitRef]]:
    """Ordered pairs: each gait into and out of each ``against`` gait (of
    another name); with no ``gaits``, every ordered pair of ``against``."""
    out: list[tuple[GaitRef, GaitRef]] = []
    if not gaits:
        return [(a, b) for a in against for b in against if a.name != b.name]
    for g in gaits:
        for b in against:
            if b.name != g.name:
                out += [(g, b), (b, g)]
    seen: set[tuple[str, str]] = set()
    unique = []
    for a, b in out:
        if (a.name, b.name) not in seen:
            seen.add((a.name, b.name))
            unique.append((a, b))
    return unique


def plan_tasks(
    pairs: Sequence[tuple[GaitRef, GaitRef]],
    phases: Sequence[float],
    lambdas: Sequence[float],
    physics: bool,
    robot: str = DEFAULT_ROBOT,
    chunk: int = 6,
    feedforward: str = DEFAULT_FEEDFORWARD,
) -> list[Task]:
    """The tasks of a sweep: per source gait and lambda, the phases in chunks
    of ``chunk`` (each chunk one source run shared by its runs)."""
    by_src: dict[str, tuple[GaitRef, list[GaitRef]]] = {}
    for a, b in pairs:
        by_src.setdefault(a.name, (a, []))[1].append(b)
    ordered = sorted(phases)
    tasks = []
    for src, dsts in by_src.values():
        for lam in lambdas:
            for i in range(0, len(ordered), chunk):
                part = tuple(ordered[i : i + chunk])
                tasks.append(Task(src, tuple(dsts), float(lam), part, physics, robot, feedforward))
    return tasks


__all__ = [
    "COLUMNS",
    "CertifyRow",
    "GaitRef",
    "Task",
    "TaskResult",
    "command_of",
    "failures",
    "pairs_of",
    "phases_of",
    "plan_tasks",
    "run_config",
    "run_task",
    "settle_tick",
    "source_config",
    "sweep_failures",
    "trigger_tick",
]
