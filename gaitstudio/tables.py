"""``gaitstudio tables``: the paper's Tables I-III and search statistics.

Every number here comes from headless runs of :func:`gaitstudio.runner.run`
on the project's Daisy model; the paper's numbers are printed beside them.
Definitions of each quantity are in :mod:`gaitstudio.metrics` and repeated
in the generated Markdown.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from gaitstudio.defaults import DEFAULT_JOBS, DEFAULT_LAMBDA, DEFAULT_ROBOT
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait import Gait, builtin_gaits_dir, load_library
from gaitstudio.metrics import TransitionStatus
from gaitstudio.paper import (
    LAMBDAS,
    LONG,
    PAPER_SEARCH,
    PAPER_T1,
    PAPER_T2,
    PAPER_T3,
    SEARCH_WINDOW,
    T2_T3_TRANSITIONS,
)
from gaitstudio.robot import Robot, load_robot_spec
from gaitstudio.runner import RunConfig, RunResult, run
from gaitstudio.tables_report import Facts, write_csv, write_markdown


@dataclass(frozen=True)
class TablesConfig:
    """What to run. ``phases``: trigger points as fractions of the source
    period (results are averaged over them); ``reduced`` runs two
    transitions and one lambda (for the test suite); ``jobs``: worker
    processes (the machine has 2 cores)."""

    out: Path = Path("docs/results")
    physics: bool = False
    phases: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75)
    reduced: bool = False
    robot: str = DEFAULT_ROBOT
    jobs: int = DEFAULT_JOBS


def _config(
    src: Gait, dst: Gait, phase: float, lam: float, ttime: float | None, physics: bool
) -> RunConfig:
    at = src.period_s * (1.0 + phase)
    return RunConfig(
        gait=src.name,
        to=dst.name,
        at_s=at,
        transition_time_s=ttime,
        duration_s=at + 3.0 * dst.period_s + 4.0,
        lam=lam,
        physics=physics,
        stop_after_coupled_s=max(1.6, dst.period_s),
    )


T3_REQUEST_S = 0.001
"""Transition time [s] requested in Table III's runs (the paper's 1 ms)."""

RunKey = tuple[str, str, float, float, float | None]  #: (from, to, phase, lambda, ttime)
_WORKER: dict[str, object] = {}


def _run_key(args: tuple[RunKey, str, bool]) -> tuple[RunKey, RunResult]:
    """One run in a worker process (the robot is loaded once per process)."""
    key, robot_name, physics = args
    if _WORKER.get("name") != robot_name:
        _WORKER["name"] = robot_name
        _WORKER["robot"] = Robot(load_robot_spec(robot_name))
        _WORKER["gaits"] = load_library(builtin_gaits_dir())
    robot: Robot = _WORKER["robot"]  # type: ignore[assignment]
    gaits: dict[str, Gait] = _WORKER["gaits"]  # type: ignore[assignment]
    src, dst, phase, lam, ttime = key
    a, b = gaits[LONG[src]], gaits[LONG[dst]]
    return key, run(_config(a, b, phase, lam, ttime, physics), robot=robot, gaits=(a, b))


class _Runner:
    """Runs every needed transition once (in ``jobs`` processes) and caches
    the results: the same run feeds several tables."""

    def __init__(self, robot_name: str, physics: bool, tick: Callable[[], None]) -> None:
        self.robot_name, self.physics, self.tick = robot_name, physics, tick
        self._cache: dict[RunKey, RunResult] = {}

    def prefetch(self, keys: Iterable[RunKey], jobs: int) -> None:
        todo = [(k, self.robot_name, self.physics) for k in sorted(set(keys), key=str)]
        if jobs <= 1:
            results = map(_run_key, todo)
            for key, result in results:
                self._cache[key] = result
                self.tick()
            return
        # spawn, not fork: the parent runs rich's progress thread
        with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
            for key, result in pool.map(_run_key, todo, chunksize=1):
                self._cache[key] = result
                self.tick()

    def get(
        self,
        src: str,
        dst: str,
        phase: float,
        lam: float = DEFAULT_LAMBDA,
        ttime: float | None = None,
    ) -> RunResult:
        key = (src, dst, phase, lam, ttime)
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


def plan(cfg: TablesConfig) -> dict[str, list]:
    """The runs each table needs (so the progress bar knows the total)."""
    if cfg.reduced:
        t1 = [("T", "W"), ("TT", "Q")]
        t23 = ["T->W", "TT->Q"]
        lambdas: tuple[float, ...] = (DEFAULT_LAMBDA,)
        search_pairs = [("T", "W"), ("TT", "Q")]
        phases = cfg.phases[:1]
    else:
        t1 = list(PAPER_T1)
        t23 = list(T2_T3_TRANSITIONS)
        lambdas = LAMBDAS
        search_pairs = list(itertools.permutations(["T", "W", "TT", "Q", "H"], 2))
        phases = cfg.phases
    return {
        "t1": t1,
        "t23": t23,
        "lambdas": list(lambdas),
        "search": search_pairs,
        "phases": list(phases),
    }


def needed_runs(p: dict[str, list]) -> set[RunKey]:
    """Every (from, to, phase, lambda, transition time) the tables need."""
    runs: set[RunKey] = {(s, d, ph, DEFAULT_LAMBDA, None) for s, d in p["t1"] for ph in p["phases"]}
    for t in p["t23"]:
        s, d = t.split("->")
        runs |= {(s, d, ph, lam, None) for ph in p["phases"] for lam in p["lambdas"]}
        runs |= {(s, d, ph, DEFAULT_LAMBDA, T3_REQUEST_S) for ph in p["phases"]}
    runs |= {(s, d, p["phases"][0], DEFAULT_LAMBDA, None) for s, d in p["search"]}
    return runs


def count_runs(p: dict[str, list]) -> int:
    return len(needed_runs(p))


def make_tables(cfg: TablesConfig, tick: Callable[[], None] = lambda: None) -> dict[str, Path]:
    """Run everything and write the CSV files, the figure and the Markdown."""
    p = plan(cfg)
    runner = _Runner(cfg.robot, cfg.physics, tick)
    runner.prefetch(needed_runs(p), cfg.jobs)
    phases = p["phases"]
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}

    rows1 = []
    for s, d in p["t1"]:
        lift = _mean(_status(runner.get(s, d, ph)).liftoffs for ph in phases)
        rows1.append([s, d, _fmt(lift, 2), PAPER_T1.get((s, d), "")])
    written["table1"] = write_csv(
        out / "table1_liftoffs.csv", ["from", "to", "liftoffs", "paper"], rows1
    )

    rows2 = []
    for t in p["t23"]:
        s, d = t.split("->")
        for lam in p["lambdas"]:
            stop = _mean(_status(runner.get(s, d, ph, lam)).stoppage_pct for ph in phases)
            paper = PAPER_T2.get(t)
            rows2.append(
                [t, _fmt(lam, 0), _fmt(stop, 3), "" if paper is None else paper[LAMBDAS.index(lam)]]
            )
    written["table2"] = write_csv(
        out / "table2_stoppage.csv", ["transition", "lambda", "stoppage_pct", "paper"], rows2
    )

    rows3 = []
    for t in p["t23"]:
        s, d = t.split("->")
        coupled = _mean(
            _status(runner.get(s, d, ph, DEFAULT_LAMBDA, T3_REQUEST_S)).coupled_after_s
            for ph in phases
        )
        rows3.append([s, d, _fmt(coupled, 3), PAPER_T3.get(t, "")])
    written["table3"] = write_csv(
        out / "table3_durations.csv", ["from", "to", "coupled_after_s", "paper"], rows3
    )

    checked: list[np.ndarray] = []
    worst = 0.0
    for s, d in p["search"]:
        r = runner.get(s, d, phases[0])
        start = round(r.config.at_s / r.config.dt_s)
        window = slice(start, start + SEARCH_WINDOW)
        c = r.trace.checked[window]
        checked.append(c[c > 0])  # ticks held for the body run no search
        # (a physics run's batched ticks are NaN: not timed alone, and cheap)
        worst = max(worst, float(np.nanmax(r.trace.step_time_s[window])) * 1e3)
    allc = np.concatenate(checked) if checked else np.zeros(0)
    stats = {
        "first_arrangement_pct": 100.0 * float(np.mean(allc == 1)) if allc.size else 0.0,
        "within_5_pct": 100.0 * float(np.mean(allc <= 5)) if allc.size else 0.0,
        "within_10_pct": 100.0 * float(np.mean(allc <= 10)) if allc.size else 0.0,
        "worst_update_ms": worst,
    }
    rows4 = [[k, _fmt(v, 3), PAPER_SEARCH[k]] for k, v in stats.items()]
    written["search"] = write_csv(out / "search_stats.csv", ["metric", "value", "paper"], rows4)

    robot = Robot(load_robot_spec(cfg.robot))
    if not cfg.reduced:
        written["fig6"] = figure6(robot, out / "fig6_quadruped_to_pentapod.png", cfg.physics)
    facts = Facts.of(cfg, robot)
    written["markdown"] = write_markdown(out / "README.md", cfg, facts, rows1, rows2, rows3, rows4)
    return written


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
