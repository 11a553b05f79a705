"""``gaitstudio tables``: the paper's Tables I-III and search statistics.

Every number here comes from headless runs of :func:`gaitstudio.runner.run`
on the project's Daisy model; the paper's numbers are printed beside them.
Definitions of each quantity are in :mod:`gaitstudio.metrics` and repeated
in the generated Markdown.
"""

from __future__ import annotations

import csv
import itertools
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from gaitstudio.errors import GaitstudioError
from gaitstudio.gait import Gait, load_library, resolve_gait
from gaitstudio.metrics import TransitionStatus
from gaitstudio.robot import Robot, load_robot_spec
from gaitstudio.runner import RunConfig, RunResult, run

SHORT = {"tripod": "T", "wave": "W", "tetrapod": "TT", "hind": "H", "quadruped": "Q"}
LONG = {v: k for k, v in SHORT.items()}

PAPER_T1 = {
    ("T", "W"): 3, ("T", "TT"): 3, ("T", "H"): 3, ("T", "Q"): 3,
    ("W", "T"): 1, ("W", "TT"): 1, ("W", "H"): 2, ("W", "Q"): 1,
    ("TT", "T"): 1, ("TT", "W"): 1, ("TT", "H"): 2, ("TT", "Q"): 1,
}  # fmt: skip
PAPER_T2 = {
    "T->W": (0.29, 0.29, 0.29, 0.29, 0.29),
    "T->TT": (0, 0, 0, 0, 0),
    "T->H": (0.76, 0.76, 0.76, 0.67, 0.57),
    "T->Q": (1.24, 1.24, 1.24, 1.14, 1.05),
    "TT->T": (0.57, 0.57, 0.57, 0.57, 0.57),
    "TT->W": (0, 0, 0, 0, 0),
    "TT->H": (2.14, 2.14, 1.86, 1.86, 1.43),
    "TT->Q": (6.86, 5.71, 4.57, 3.14, 1.43),
}
LAMBDAS = (0.0, 1.0, 2.0, 5.0, 25.0)
# The OCR copy prints five numbers in the T row ("0.458 0.523 0.354 1.154
# 0.667"); 0.523 also appears in the TT row's W cell, so it is read as a
# duplicate: T row = W 0.458, TT 0.354, H 1.154, Q 0.667.
PAPER_T3 = {
    "T->W": 0.458, "T->TT": 0.354, "T->H": 1.154, "T->Q": 0.667,
    "TT->T": 0.529, "TT->W": 0.523, "TT->H": 0.579, "TT->Q": 0.579,
}  # fmt: skip
PAPER_SEARCH = {
    "first_arrangement_pct": 96.6,
    "within_5_pct": 98.87,
    "within_10_pct": 99.87,
    "worst_update_ms": 40.0,
}
T2_T3_TRANSITIONS = ("T->W", "T->TT", "T->H", "T->Q", "TT->T", "TT->W", "TT->H", "TT->Q")
SEARCH_WINDOW = 1500  #: updates after each transition start (paper Sec. V.D)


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
    robot: str = "daisy"
    jobs: int = 2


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


RunKey = tuple[str, str, float, float, float | None]  #: (from, to, phase, lambda, ttime)
_WORKER: dict[str, object] = {}


def _run_key(args: tuple[RunKey, str, bool]) -> tuple[RunKey, RunResult]:
    """One run in a worker process (the robot is loaded once per process)."""
    key, robot_name, physics = args
    if _WORKER.get("name") != robot_name:
        _WORKER["name"] = robot_name
        _WORKER["robot"] = Robot(load_robot_spec(robot_name))
        _WORKER["gaits"] = load_library()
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
        self, src: str, dst: str, phase: float, lam: float = 2.0, ttime: float | None = None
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
        lambdas: tuple[float, ...] = (2.0,)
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
    runs: set[RunKey] = {(s, d, ph, 2.0, None) for s, d in p["t1"] for ph in p["phases"]}
    for t in p["t23"]:
        s, d = t.split("->")
        runs |= {(s, d, ph, lam, None) for ph in p["phases"] for lam in p["lambdas"]}
        runs |= {(s, d, ph, 2.0, 0.001) for ph in p["phases"]}
    runs |= {(s, d, p["phases"][0], 2.0, None) for s, d in p["search"]}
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
    written["table1"] = _write_csv(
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
    written["table2"] = _write_csv(
        out / "table2_stoppage.csv", ["transition", "lambda", "stoppage_pct", "paper"], rows2
    )

    rows3 = []
    for t in p["t23"]:
        s, d = t.split("->")
        coupled = _mean(_status(runner.get(s, d, ph, 2.0, 0.001)).coupled_after_s for ph in phases)
        rows3.append([s, d, _fmt(coupled, 3), PAPER_T3.get(t, "")])
    written["table3"] = _write_csv(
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
        worst = max(worst, float(r.trace.step_time_s[window].max()) * 1e3)
    allc = np.concatenate(checked) if checked else np.zeros(0)
    stats = {
        "first_arrangement_pct": 100.0 * float(np.mean(allc == 1)) if allc.size else 0.0,
        "within_5_pct": 100.0 * float(np.mean(allc <= 5)) if allc.size else 0.0,
        "within_10_pct": 100.0 * float(np.mean(allc <= 10)) if allc.size else 0.0,
        "worst_update_ms": worst,
    }
    rows4 = [[k, _fmt(v, 3), PAPER_SEARCH[k]] for k, v in stats.items()]
    written["search"] = _write_csv(out / "search_stats.csv", ["metric", "value", "paper"], rows4)

    robot = Robot(load_robot_spec(cfg.robot))
    if not cfg.reduced:
        written["fig6"] = figure6(robot, out / "fig6_quadruped_to_pentapod.png", cfg.physics)
    facts = _Facts.of(cfg, robot)
    written["markdown"] = _write_markdown(out / "README.md", cfg, facts, rows1, rows2, rows3, rows4)
    return written


def figure6(robot: Robot, path: Path, physics: bool = False) -> Path:
    """Footfall plot of a quadruped -> pentapod transition (paper Fig. 6
    analogue, on the project's own gaits: the prior work's are not public)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    src, dst = resolve_gait("quadruped"), resolve_gait("pentapod")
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


def _write_csv(path: Path, header: list[str], rows: list[list]) -> Path:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return path


def _md_table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(x) for x in row) + " |" for row in rows]
    return "\n".join(lines)


def _num(cell: object) -> float | None:
    return None if cell in ("", None) else float(cell)  # type: ignore[arg-type]


def _pairs(rows: list[list], value: int, paper: int) -> list[tuple[float, float]]:
    out = []
    for row in rows:
        ours, theirs = _num(row[value]), _num(row[paper])
        if ours is not None and theirs is not None:
            out.append((ours, theirs))
    return out


@dataclass(frozen=True)
class _Facts:
    """What the comparison text says about the setup, read from the models."""

    robot: str
    mass_kg: float
    corner_xy_m: tuple[float, float]
    stride_m: float
    periods_s: dict[str, float]  #: short gait name -> period
    spacing_s: dict[str, float]  #: short gait name -> period / keyframes
    tol_rad: float
    jobs: int

    @classmethod
    def of(cls, cfg: TablesConfig, robot: Robot) -> _Facts:
        from gaitstudio.controller import ControllerParams

        nominal = np.abs(np.asarray(robot.nominal_feet_in_body, float))
        corner = nominal[np.argmax(nominal[:, 0] + nominal[:, 1])]
        lib = load_library()
        gaits = {short: lib[long] for long, short in SHORT.items() if long in lib}
        return cls(
            robot=robot.spec.name,
            mass_kg=float(robot.mass_kg),
            corner_xy_m=(float(corner[0]), float(corner[1])),
            stride_m=float(robot.spec.stride_length_m),
            periods_s={k: g.period_s for k, g in gaits.items()},
            spacing_s={k: g.period_s / g.num_keyframes for k, g in gaits.items()},
            tol_rad=float(ControllerParams().coupling_tol_rad),
            jobs=int(cfg.jobs),
        )


def _differences(cfg: TablesConfig, f: _Facts, r1: list, r2: list, r3: list, r4: list) -> str:
    """The "where and why" section. Numbers come from the rows and the models;
    causes that were not tested are worded as such."""
    periods = ", ".join(f"{LONG[k]} {v:g} s" for k, v in f.periods_s.items())
    spacing = ", ".join(f"{v:g} s {LONG[k]}" for k, v in f.spacing_s.items())
    lines = ["## Where and why gaitstudio differs from the paper", ""]
    lines.append(
        "- **Robot and simulator.** The paper ran HEBI's Daisy in ROS/Gazebo (and on "
        f"the real robot); gaitstudio uses its own `{f.robot}` model of primitive shapes "
        f"({f.mass_kg:.1f} kg, corner feet at (+-{f.corner_xy_m[0]:.2f}, "
        f"+-{f.corner_xy_m[1]:.2f}) m, stride {f.stride_m:g} m) and "
        + ("MuJoCo physics" if cfg.physics else "kinematic runs (`--physics` uses MuJoCo)")
        + f". Gait periods are gaitstudio's choices ({periods}); the paper does not give "
        "its own. Body translation aims at the nearest safe point of the next support "
        "region rather than its centroid (on Daisy the centroid swings the body ~0.18 m "
        "per tripod step and takes corner feet out of reach), with holds at keyframe "
        "changes."
    )
    for source in ("T", "W", "TT"):
        pairs = _pairs([r for r in r1 if r[0] == source], 2, 3)
        if pairs:
            ours = np.mean([a for a, _ in pairs])
            theirs = np.mean([b for _, b in pairs])
            lines.append(
                f"- **Table I, from {source}:** {ours:.2f} liftoffs on average here, "
                f"{theirs:.2f} in the paper."
            )
    lines.append(
        "  Here a liftoff is any foot leaving the ground between the request and "
        "coupling, and coupling is judged at the destination's keyframes, so the "
        "window lasts at least until the next destination keyframe; legs that swing "
        "in that time count. The paper's one number per cell hides the trigger phase; "
        "the averages here do not."
    )
    pairs2 = _pairs(r2, 2, 3)
    if pairs2:
        worst = max(r2, key=lambda r: _num(r[2]) or 0.0)
        lines.append(
            f"- **Table II:** mean stoppage {np.mean([a for a, _ in pairs2]):.2f} % here, "
            f"{np.mean([b for _, b in pairs2]):.2f} % in the paper; the largest here is "
            f"{worst[0]} at lambda {worst[1]} ({worst[2]} %)."
        )
        trends = []
        rising = 0
        for t in dict.fromkeys(r[0] for r in r2):
            vals = [_num(r[2]) for r in r2 if r[0] == t]
            if len(vals) >= 2 and vals[0] is not None and vals[-1] is not None:
                trends.append(f"{t} {vals[0]:.2f} -> {vals[-1]:.2f}")
                rising += vals[-1] > vals[0]
        if trends:
            text = (
                "  From the smallest to the largest lambda: " + ", ".join(trends) + ". "
                f"Stoppage is higher at the largest lambda than at the smallest in "
                f"{rising} of {len(trends)} transitions here"
            )
            if 2 * rising > len(trends):
                text += (
                    "; a likely cause (not isolated here) is that strong Kuramoto "
                    "coupling speeds swing legs up, so more full updates would cross "
                    "the 5 mm margin and the search trims them"
                )
            ttq = [_num(r[2]) for r in r2 if r[0] == "TT->Q"]
            if len(ttq) >= 2 and ttq[0] is not None and ttq[-1] is not None:
                text += (
                    f". For TT->Q the paper's stoppage falls from 6.86 to 1.43 % with "
                    f"lambda; here it goes from {ttq[0]:.2f} to {ttq[-1]:.2f} %"
                )
            lines.append(text + ".")
    pairs3 = _pairs(r3, 2, 3)
    if pairs3:
        ratio = np.mean([a / b for a, b in pairs3 if b > 0])
        lines.append(
            f"- **Table III:** the durations here are {ratio:.2f} times the paper's on "
            "average. A single run couples only at a destination keyframe (every leg "
            f"within {f.tol_rad:g} rad there), so each is quantised to the destination's "
            f"keyframe spacing ({spacing}) plus any hold for the body; the averages "
            "over trigger phases are not. The paper's OCR copy prints five numbers in "
            "the T row; gaitstudio reads 0.523 as a duplicate of TT->W."
        )
    stats = {r[0]: r for r in r4}
    if "first_arrangement_pct" in stats and "worst_update_ms" in stats:
        where = (
            f"in {f.jobs} parallel worker processes on a 2-core machine"
            if f.jobs > 1
            else "in one process"
        )
        lines.append(
            f"- **Search statistics:** all legs are stable in "
            f"{stats['first_arrangement_pct'][1]} % of the searched updates here "
            f"({stats['first_arrangement_pct'][2]} % in the paper). `worst_update_ms` "
            f"({stats['worst_update_ms'][1]} ms) is the wall time of the slowest "
            f"Python tick ({where}), including the keyframe-change work (prediction, "
            "reach checks) and any OS preemption."
        )
    return "\n".join(lines)


def _write_markdown(
    path: Path, cfg: TablesConfig, facts: _Facts, r1: list, r2: list, r3: list, r4: list
) -> Path:
    mode = "MuJoCo physics" if cfg.physics else "kinematic"
    phases = ", ".join(f"{p:g}" for p in cfg.phases[: 1 if cfg.reduced else None])
    text = f"""# Reproducing the paper's Tables I-III on gaitstudio's Daisy

Generated by `gaitstudio tables{" --physics" if cfg.physics else ""}` ({mode} runs,
1 ms ticks, lambda = 2 unless stated). Each transition is triggered after one
cycle of the source gait, at {phases} of its period (results are averaged
over these trigger phases; the paper reports one number per cell and does not
say when it triggered). The requested transition time is the destination's
period / number of keyframes (the paper's advice), except in Table III.

Definitions (see `gaitstudio/metrics.py`):
- transition window: from the request until the legs are coupled;
- coupled: every leg within 0.02 rad of the destination gait's phase at the
  destination clock, at or after the end of the requested transition time;
- liftoff: a foot that leaves the ground inside the window;
- leg stoppage: disabled leg updates / all leg updates in the window, in %
  (ticks where the whole CPG is held for the body are not counted);
- search statistics: the first {SEARCH_WINDOW} updates after each of the 20
  transitions among T, W, TT, Q, H (ticks held for the body run no search).

## Table I: foot liftoffs during transitions
{_md_table(["from", "to", "liftoffs", "paper"], r1)}

## Table II: leg stoppage [%] versus lambda
{_md_table(["transition", "lambda", "stoppage_pct", "paper"], r2)}

## Table III: true transition duration for a 0.001 s request [s]
{_md_table(["from", "to", "coupled_after_s", "paper"], r3)}

## Search statistics
{_md_table(["metric", "value", "paper"], r4)}

`worst_update_ms` is the slowest whole controller tick (CPG, search, body,
IK) in those windows, in Python on one core of a 2-core machine; the paper's
40 ms was its worst case in its own implementation.

{_differences(cfg, facts, r1, r2, r3, r4)}

## Fig. 6 analogue
![footfalls](fig6_quadruped_to_pentapod.png)

The prior work's quadruped and pentapod gaits are not public; this figure
uses gaitstudio's `quadruped` (K_Q) and its own `pentapod` gait (leg 1
raised, the other five one at a time).
"""
    path.write_text(text)
    return path
