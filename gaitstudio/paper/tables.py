"""``gaitstudio tables``: the paper's Tables I-III and search statistics.

Every number here comes from headless runs of :func:`gaitstudio.sim.runner.run`
on the project's Daisy model; the paper's numbers are printed beside them.
Definitions of each quantity are in :mod:`gaitstudio.control.metrics` and repeated
in the generated Markdown.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import NamedTuple

import numpy as np

from gaitstudio.control.metrics import TransitionStatus
from gaitstudio.defaults import (
    DEFAULT_LAMBDA,
)
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait.files import builtin_gaits_dir, load_library
from gaitstudio.gait.model import Gait
from gaitstudio.paper.claims import (
    BY_PHASE_FILES,
    BY_PHASE_HEADERS,
    Claim,
    MeasuredTables,
    claims_of,
)
from gaitstudio.paper.measures import (
    LockedCycle,
    coupled_every_tick_s,
    searched_counts,
    window_stoppage_pct,
)
from gaitstudio.paper.numbers import (
    LAMBDAS,
    LONG,
    PAPER_SEARCH,
    PAPER_T1,
    PAPER_T2,
    PAPER_T3,
    SEARCH_CYCLES,
    SEARCH_WINDOW,
    SHORT,
    T2_T3_TRANSITIONS,
    paper_metric,
)
from gaitstudio.paper.tables_plan import Plan, TablesConfig
from gaitstudio.paper.tables_report import Facts, write_csv, write_markdown
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.sim.runner import RunConfig, RunResult, run

T3_REQUEST_S = 0.001
"""Transition time [s] requested in Table III's runs (the paper's 1 ms)."""


class RunKey(NamedTuple):
    """One run: ``src`` -> ``dst`` (short names; ``dst`` None: a steady run
    of ``src``, for its locked cycle) triggered at ``phase`` of the source
    period after one cycle, with Kuramoto gain ``lam``, requested transition
    time ``ttime`` [s] (None: destination period / keyframes), CPG
    ``feedforward`` rule and, with ``tail``, run on for
    :data:`SEARCH_CYCLES` destination cycles after coupling."""

    src: str
    dst: str | None
    phase: float
    lam: float
    ttime: float | None
    feedforward: str
    tail: bool = False


def _config(key: RunKey, src: Gait, dst: Gait | None, physics: bool) -> RunConfig:
    if dst is None:  # a steady walk, long enough for a locked cycle
        return RunConfig(
            gait=src.name, duration_s=3.0 * src.period_s + 1.0, lam=key.lam,
            feedforward=key.feedforward,
        )  # fmt: skip
    at = src.period_s * (1.0 + key.phase)
    tail = SEARCH_CYCLES * dst.period_s if key.tail else 0.0
    return RunConfig(
        gait=src.name,
        to=dst.name,
        at_s=at,
        transition_time_s=key.ttime,
        duration_s=at
        + (key.ttime or dst.period_s / dst.num_keyframes)
        + UNCOUPLED_PERIODS * dst.period_s
        + 1.0
        + tail,
        lam=key.lam,
        physics=physics,
        stop_after_coupled_s=tail + AFTER_COUPLED_S,
        feedforward=key.feedforward,
    )


UNCOUPLED_PERIODS = 3.0
"""A run that has not coupled ends this many destination periods (plus 1 s)
after its requested transition time (issue 21's bound for coupling); its
liftoffs and stoppage are counted until then."""
AFTER_COUPLED_S = 0.05
"""How long a run goes on after coupling [s] (the tables count nothing
after it; the search statistics' runs add their destination cycles)."""
_WORKER: dict[str, object] = {}


def _cost(key: RunKey) -> float:
    """A rough order of a run's length, to start the longest first."""
    return float(key.tail) * 10.0 + ("H" in (key.src, key.dst)) * 2.0 + (key.dst is None)


def _run_key(args: tuple[RunKey, str, bool]) -> tuple[RunKey, RunResult]:
    """One run in a worker process (the robot is loaded once per process).
    Steady runs (for locked cycles) are kinematic: the cycle is the CPG's."""
    key, robot_name, physics = args
    if _WORKER.get("name") != robot_name:
        _WORKER["name"] = robot_name
        _WORKER["robot"] = Robot(load_robot_spec(robot_name))
        _WORKER["gaits"] = load_library(builtin_gaits_dir())
    robot: Robot = _WORKER["robot"]  # type: ignore[assignment]
    gaits: dict[str, Gait] = _WORKER["gaits"]  # type: ignore[assignment]
    a = gaits[LONG[key.src]]
    b = None if key.dst is None else gaits[LONG[key.dst]]
    config = _config(key, a, b, physics and b is not None)
    return key, run(config, robot=robot, gaits=(a, b))


class _Runner:
    """Runs every needed run once (in ``jobs`` processes) and keeps the
    results: the same run feeds several tables."""

    def __init__(self, robot_name: str, physics: bool, tick: Callable[[], None]) -> None:
        self.robot_name, self.physics, self.tick = robot_name, physics, tick
        self._cache: dict[RunKey, RunResult] = {}

    def prefetch(self, keys: Iterable[RunKey], jobs: int) -> None:
        ordered = sorted(sorted(set(keys), key=str), key=_cost, reverse=True)
        todo = [(k, self.robot_name, self.physics) for k in ordered]
        if jobs <= 1:
            for key, result in map(_run_key, todo):
                self._cache[key] = result
                self.tick()
            return
        # spawn, not fork: the parent runs rich's progress thread
        with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
            for key, result in pool.map(_run_key, todo, chunksize=1):
                self._cache[key] = result
                self.tick()

    def get(self, key: RunKey) -> RunResult:
        if key not in self._cache:
            self._cache[key] = _run_key((key, self.robot_name, self.physics))[1]
            self.tick()
        return self._cache[key]


def _status(result: RunResult) -> TransitionStatus:
    """The transition of a run that requested one."""
    if result.transition is None:
        raise GaitstudioError("a transition run reported no transition")
    return result.transition


def _mean(values: Iterable[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


def _fmt(x: float | None, digits: int = 3) -> str:
    return "" if x is None else f"{x:.{digits}f}"


LEAST_PHASES = 3
"""A source with fewer keyframes than this is also triggered halfway between them."""


def trigger_phases(gait: Gait, extra: Iterable[float] = ()) -> tuple[float, ...]:
    """Sorted trigger phases (cycle fractions, rounded to 1e-9 so 1/3 is one
    phase): the keyframe times of ``gait`` and ``extra``; with fewer than
    :data:`LEAST_PHASES` keyframes, the midpoints between them too (tripod:
    0, 0.25, 0.5, 0.75)."""
    times = [float(t) for t in gait.times]
    if len(times) < LEAST_PHASES:
        ends = [*times[1:], 1.0 + times[0]]
        times += [((a + b) / 2.0) % 1.0 for a, b in zip(times, ends, strict=True)]
    return tuple(sorted({round(x, 9) for x in (*times, *extra)}))


def plan(cfg: TablesConfig) -> Plan:
    """The runs each table needs (so the progress bar knows the total)."""
    lib = load_library(builtin_gaits_dir())
    periods = {s: lib[long].period_s for long, s in SHORT.items()}
    if cfg.reduced:
        t1: tuple[tuple[str, str], ...] = (("T", "W"), ("TT", "Q"))
        return Plan(
            t1=t1, t23=("T->W", "TT->Q"), lambdas=(DEFAULT_LAMBDA,), search=t1,
            phases={s: (cfg.phases or (0.0,))[:1] for s in SHORT.values()},
            feedforwards=cfg.feedforwards, periods=periods,
        )  # fmt: skip
    return Plan(
        t1=tuple(PAPER_T1),
        t23=T2_T3_TRANSITIONS,
        lambdas=LAMBDAS,
        search=tuple(itertools.permutations(["T", "W", "TT", "Q", "H"], 2)),
        phases={s: trigger_phases(lib[long], cfg.phases) for long, s in SHORT.items()},
        feedforwards=cfg.feedforwards,
        periods=periods,
    )


def _pair(t: str) -> tuple[str, str]:
    s, d = t.split("->")
    return s, d


def needed_runs(p: Plan) -> set[RunKey]:
    """Every run the tables need."""
    lam = DEFAULT_LAMBDA
    runs: set[RunKey] = set()
    for ff in p.feedforwards:
        for s, d in p.t1:
            runs |= {RunKey(s, d, ph, lam, None, ff) for ph in p.phases[s]}
        for s, d in map(_pair, p.t23):
            runs |= {RunKey(s, d, ph, la, None, ff) for ph in p.phases[s] for la in p.lambdas}
            runs |= {RunKey(s, d, ph, lam, T3_REQUEST_S, ff) for ph in p.phases[s]}
            runs.add(RunKey(d, None, 0.0, lam, None, ff))  # the destination's locked cycle
        runs |= {RunKey(s, d, 0.0, lam, None, ff, tail=True) for s, d in p.search}
    return runs


def count_runs(p: Plan) -> int:
    return len(needed_runs(p))


def make_tables(cfg: TablesConfig, tick: Callable[[], None] = lambda: None) -> dict[str, Path]:
    """Run everything and write the CSV files, the figure and the Markdown."""
    p = plan(cfg)
    runner = _Runner(cfg.robot, cfg.physics, tick)
    runner.prefetch(needed_runs(p), cfg.jobs)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    tables = {ff: _tables_of(runner, p, ff) for ff in p.feedforwards}
    main = tables[p.feedforwards[0]]
    written: dict[str, Path] = {}
    written["table1"] = write_csv(
        out / "table1_liftoffs.csv", ["from", "to", "liftoffs", "paper"], main.t1
    )
    written["table2"] = write_csv(
        out / "table2_stoppage.csv", ["transition", "lambda", "stoppage_pct", "paper"], main.t2
    )
    written["table3"] = write_csv(
        out / "table3_durations.csv", ["from", "to", "coupled_after_s", "paper"], main.t3
    )
    search_rows = [
        [f"{k}{_suffix(ff, p)}", _fmt(v, 3), PAPER_SEARCH[paper_metric(k)]]
        for ff in p.feedforwards
        for k, v in tables[ff].search.items()
    ]
    written["search"] = write_csv(
        out / "search_stats.csv", ["metric", "value", "paper"], search_rows
    )
    for name, header in BY_PHASE_HEADERS.items():
        rows = [row for ff in p.feedforwards for row in getattr(tables[ff], name)]
        written[name] = write_csv(out / f"{BY_PHASE_FILES[name]}", header, rows)
    verdicts = claims_of(main, tables)
    written["claims"] = write_csv(
        out / "claims.csv", list(Claim._fields), [list(c.row()) for c in verdicts]
    )
    robot = Robot(load_robot_spec(cfg.robot))
    if not cfg.reduced:
        written["fig6"] = figure6(robot, out / "fig6_quadruped_to_pentapod.png", cfg.physics)
    facts = Facts.of(cfg, robot)
    written["markdown"] = write_markdown(out / "README.md", cfg, facts, p, tables, verdicts)
    return written


def _suffix(ff: str, p: Plan) -> str:
    """Metric-name suffix of a feedforward's search rows ("" for the default)."""
    return "" if ff == p.feedforwards[0] else f"_{ff}"


def _tables_of(runner: _Runner, p: Plan, ff: str) -> MeasuredTables:
    """Every table's rows under feedforward ``ff`` (the runs are cached)."""
    lam = DEFAULT_LAMBDA
    t1: list[list[str]] = []
    t1p: list[list[str]] = []
    for s, d in p.t1:
        lifts = [
            _status(runner.get(RunKey(s, d, ph, lam, None, ff))).liftoffs for ph in p.phases[s]
        ]
        paper = str(PAPER_T1.get((s, d), ""))
        t1p += [
            [s, d, ff, _fmt(ph, 4), str(n), paper] for ph, n in zip(p.phases[s], lifts, strict=True)
        ]
        t1p.append([s, d, ff, "mean", _fmt(_mean(lifts), 2), paper])
        t1.append([s, d, _fmt(_mean(lifts), 2), paper])
    t2: list[list[str]] = []
    t2p: list[list[str]] = []
    t3: list[list[str]] = []
    t3p: list[list[str]] = []
    for t in p.t23:
        s, d = _pair(t)
        paper2 = PAPER_T2.get(t)
        for la in p.lambdas:
            cells = []
            for ph in p.phases[s]:
                r = runner.get(RunKey(s, d, ph, la, None, ff))
                st = _status(r)
                fixed = window_stoppage_pct(r.trace, st.start_s, st.requested_s)
                cells.append((st.stoppage_pct, fixed, st.requested_s, st.coupled_after_s))
            paper = "" if paper2 is None else str(paper2[LAMBDAS.index(la)])
            for ph, c in zip(p.phases[s], cells, strict=True):
                t2p.append([t, _fmt(la, 0), ff, _fmt(ph, 4), *map(_fmt, c), paper])
            means = [_mean(c[i] for c in cells) for i in range(4)]
            t2p.append([t, _fmt(la, 0), ff, "mean", *map(_fmt, means), paper])
            t2.append([t, _fmt(la, 0), _fmt(means[0], 3), paper])
        dst = runner.get(RunKey(d, None, 0.0, lam, None, ff))
        cycle = LockedCycle.of_trace(dst.trace, p.periods[d])
        cells3: list[tuple[float | None, float | None]] = []
        for ph in p.phases[s]:
            r = runner.get(RunKey(s, d, ph, lam, T3_REQUEST_S, ff))
            st = _status(r)
            cells3.append((st.coupled_after_s, coupled_every_tick_s(r.trace, cycle, st.start_s)))
        for ph, c3 in zip(p.phases[s], cells3, strict=True):
            t3p.append([s, d, ff, _fmt(ph, 4), *map(_fmt, c3), str(PAPER_T3.get(t, ""))])
        means3 = [_mean(c[i] for c in cells3) for i in range(2)]
        t3p.append([s, d, ff, "mean", *map(_fmt, means3), str(PAPER_T3.get(t, ""))])
        t3.append([s, d, _fmt(means3[0], 3), str(PAPER_T3.get(t, ""))])
    return MeasuredTables(ff, t1, t2, t3, t1p, t2p, t3p, _search(runner, p, ff))


def _search(runner: _Runner, p: Plan, ff: str) -> dict[str, float]:
    """The search statistics: arrangements checked per searched tick over the
    transition and :data:`SEARCH_CYCLES` destination cycles (all pairs, and
    without H), and over the paper's literal first 1500 updates."""
    every, no_h, first = [], [], []
    worst = 0.0
    for s, d in p.search:
        r = runner.get(RunKey(s, d, 0.0, DEFAULT_LAMBDA, None, ff, tail=True))
        st = _status(r)
        coupled = st.coupled_after_s
        end = math.inf if coupled is None else st.start_s + coupled + SEARCH_CYCLES * p.periods[d]
        c = searched_counts(r.trace, st.start_s, end)
        every.append(c)
        if "H" not in (s, d):
            no_h.append(c)
        first.append(
            searched_counts(r.trace, st.start_s, st.start_s + SEARCH_WINDOW * r.config.dt_s)
        )
        window = (r.trace.time_s > st.start_s) & (r.trace.time_s <= end)
        if window.any():  # (a physics run's batched ticks are NaN: not timed alone)
            worst = max(worst, float(np.nanmax(r.trace.step_time_s[window])) * 1e3)
    out: dict[str, float] = {}
    for suffix, counts in (("", every), ("_without_h", no_h), ("_first_1500_updates", first)):
        allc = np.concatenate(counts) if counts else np.zeros(0, np.int64)
        out.update(_percentages(allc, suffix))
    out["worst_update_ms"] = worst
    return out


def _percentages(counts: np.ndarray, suffix: str) -> dict[str, float]:
    """Searches solved by the first, five and ten arrangements [%]."""
    if counts.size == 0:
        return {
            f"{k}{suffix}": 0.0 for k in ("first_arrangement_pct", "within_5_pct", "within_10_pct")
        }
    return {
        f"first_arrangement_pct{suffix}": 100.0 * float(np.mean(counts == 1)),
        f"within_5_pct{suffix}": 100.0 * float(np.mean(counts <= 5)),
        f"within_10_pct{suffix}": 100.0 * float(np.mean(counts <= 10)),
    }


def figure6(robot: Robot, path: Path, physics: bool = False) -> Path:
    """Footfall plot of a quadruped -> pentapod transition (paper Fig. 6
    analogue, on the project's own gaits: the prior work's are not public)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paper = load_library(builtin_gaits_dir())  # not a user's gaits of these names
    src, dst = paper["quadruped"], paper["pentapod"]
    at = 2.0 * src.period_s + 0.3 * src.period_s
    cfg = RunConfig(
        gait=src.name,
        to=dst.name,
        at_s=at,
        duration_s=at + 2.0 * dst.period_s + 1.0,
        physics=physics,
    )
    r = run(cfg, robot=robot, gaits=(src, dst))
    t, g = r.trace.time_s, r.trace.grounded
    fig, ax = plt.subplots(figsize=(9, 3.2), dpi=120)
    for leg in range(g.shape[1]):
        on = g[:, leg]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
        spans = [
            (t[a], t[min(b, len(t)) - 1] - t[a])
            for a, b in zip(edges[::2], edges[1::2], strict=True)
        ]
        ax.broken_barh(spans, (leg + 0.6, 0.8), color="0.2")
    tr = r.transition
    if tr is not None:
        ax.axvline(tr.start_s, color="tab:blue", lw=2)
        end = tr.start_s + (
            tr.coupled_after_s if tr.coupled_after_s is not None else tr.requested_s
        )
        ax.axvline(end, color="tab:blue", lw=2)
    ax.set_yticks(range(1, g.shape[1] + 1), [f"leg {n}" for n in robot.leg_names])
    ax.invert_yaxis()
    ax.set_xlabel("time [s] (dark: foot on the ground)")
    ax.set_title("Quadruped (K_Q) -> pentapod transition; blue: request and coupling")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
