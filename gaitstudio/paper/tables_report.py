"""The files ``gaitstudio tables`` writes: CSV tables and the Markdown report.

The report puts every number beside the paper's and has a "where and why"
section whose numbers are computed from the rows and from the models (the
robot's mass and stance, the gaits' periods); causes that were not tested
are worded as such.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gaitstudio.gait.files import builtin_gaits_dir, load_library
from gaitstudio.paper.claims import Claim, MeasuredTables
from gaitstudio.paper.measures import EVERY_TICK_TOL_RAD
from gaitstudio.paper.numbers import (
    LONG,
    PAPER_SEARCH,
    SEARCH_CYCLES,
    SEARCH_WINDOW,
    SHORT,
    paper_metric,
)
from gaitstudio.robot.model import Robot

if TYPE_CHECKING:
    from gaitstudio.paper.tables_plan import Plan, TablesConfig


def write_csv(path: Path, header: list[str], rows: list[list]) -> Path:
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
class Facts:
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
    def of(cls, cfg: TablesConfig, robot: Robot) -> Facts:
        from gaitstudio.control.controller import ControllerParams

        nominal = np.abs(np.asarray(robot.nominal_feet_in_body, float))
        corner = nominal[np.argmax(nominal[:, 0] + nominal[:, 1])]
        lib = load_library(builtin_gaits_dir())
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


def _differences(cfg: TablesConfig, f: Facts, r1: list, r2: list, r3: list, r4: list) -> str:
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
            "average (over the coupled runs). The keyframe rule judges coupling at the "
            f"destination's keyframes only (every leg within {f.tol_rad:g} rad there; keyframe "
            f"spacing {spacing}); the every-tick rule beside it shows how much that costs. "
            "The paper's OCR copy prints five numbers in the T row; gaitstudio reads 0.523 "
            "as a duplicate of TT->W."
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


def _side_by_side(
    tables: dict[str, MeasuredTables], name: str, keys: int, values: list[int]
) -> list[list[str]]:
    """Rows of table ``name`` (``t1``, ``t2``, ``t3``, or a ``*_by_phase``
    with its feedforward column dropped: ``values`` index the row without
    it) with each feedforward's ``values`` columns side by side, then the
    paper's (the last column); ``keys`` leading columns identify a row."""
    merged: dict[tuple[str, ...], list[str]] = {}
    paper: dict[tuple[str, ...], str] = {}
    for m in tables.values():
        for row in getattr(m, name):
            cells = row if not name.endswith("_by_phase") else row[:2] + row[3:]
            key = tuple(cells[:keys])
            merged.setdefault(key, []).extend(cells[i] for i in values)
            paper[key] = str(cells[-1])
    return [[*k, *v, paper[k]] for k, v in merged.items()]


def _feedforward_text(tables: dict[str, MeasuredTables]) -> str:
    """The evidence for the default feedforward rule, from the rows."""
    if len(tables) < 2:
        return ""
    parts = []
    for ff, m in tables.items():
        runs = [r for r in m.t2_by_phase if r[3] != "mean" and r[1] == "2"]
        never = sum(r[7] == "" for r in runs)
        lifts = [float(r[2]) for r in m.t1 if r[2] != ""]
        stops = [float(r[2]) for r in m.t2 if r[2] != ""]
        t3 = [float(r[2]) for r in m.t3 if r[2] != ""]
        t3_never = sum(r[3] != "mean" and r[4] == "" for r in m.t3_by_phase)
        parts.append(
            f"{ff}: {never} of {len(runs)} Table II runs at lambda 2 never couple, "
            f"{t3_never} Table III runs never couple, mean liftoffs "
            f"{np.mean(lifts) if lifts else float('nan'):.2f}, mean stoppage "
            f"{np.mean(stops) if stops else float('nan'):.2f} %, mean Table III duration "
            f"{np.mean(t3) if t3 else float('nan'):.3f} s (coupled runs)"
        )
    default = next(iter(tables))
    return (
        f"- **Feedforward rule.** {'; '.join(parts)}. The default is `{default}` "
        "(`CpgParams.feedforward`); a rule's stoppage and liftoffs in runs that never "
        "couple are counted to the end of the run (3 destination periods and 1 s after "
        "the requested transition time). `gaitstudio certify` is the other "
        "evidence (see the README)."
    )


def _every_tick_text(m: MeasuredTables) -> str:
    """How much sooner coupling judged every tick comes than at keyframes."""
    gaps = [
        (float(r[4]) - float(r[5]), f"{r[0]}->{r[1]} at {r[3]}")
        for r in m.t3_by_phase
        if r[3] != "mean" and r[4] != "" and r[5] != ""
    ]
    if not gaps:
        return "No run coupled under both rules."
    dt = np.array([g for g, _ in gaps])
    late = max(gaps)
    return (
        f"Under the {m.feedforward} rule, coupling judged every tick comes a median "
        f"{1e3 * np.median(dt):.0f} ms before the keyframe rule's over the {len(gaps)} runs "
        f"that couple under both (at most {1e3 * late[0]:.0f} ms, {late[1]}): the feedforward "
        "brings the legs onto the destination's own cycle as they reach its keyframe, so "
        "judging coupling only at keyframes explains little of Table III."
    )


def _columns(ffs: list[str], *names: str) -> list[str]:
    """Column names: each feedforward rule x each name."""
    return [f"{f} {n}" for f in ffs for n in names]


def _search_rows(tables: dict[str, MeasuredTables]) -> list[list[str]]:
    main = next(iter(tables.values()))
    rows = []
    for metric in main.search:
        paper = PAPER_SEARCH[paper_metric(metric)]
        rows.append([metric, *(f"{m.search[metric]:.3f}" for m in tables.values()), str(paper)])
    return rows


def write_markdown(
    path: Path,
    cfg: TablesConfig,
    facts: Facts,
    plan: Plan,
    tables: dict[str, MeasuredTables],
    claims: list[Claim],
) -> Path:
    mode = "MuJoCo physics" if cfg.physics else "kinematic"
    ffs = list(tables)
    main = tables[ffs[0]]
    phases = "; ".join(
        f"{LONG[s]} " + ", ".join(f"{p:.3g}" for p in plan.phases[s])
        for s in dict.fromkeys([s for s, _ in plan.t1] + [t.split("->")[0] for t in plan.t23])
    )
    r4 = _search_rows({ffs[0]: main})
    t1 = _side_by_side(tables, "t1", 2, [2])
    t2 = _side_by_side(tables, "t2_by_phase", 3, [3, 4])
    t2 = [r[:2] + r[3:] for r in t2 if r[2] == "mean"]
    t3 = _side_by_side(tables, "t3_by_phase", 3, [3, 4])
    t3 = [r[:2] + r[3:] for r in t3 if r[2] == "mean"]
    per_phase = _side_by_side(tables, "t1_by_phase", 3, [3])
    claim_rows = [list(c.row()) for c in claims]
    both = " / ".join(ffs)
    head2 = ["transition", "lambda", *_columns(ffs, "until coupled", "fixed window")]
    head3 = ["from", "to", *_columns(ffs, "keyframe rule", "every tick")]
    head2.append("paper")
    head3.append("paper")
    text = f"""# Reproducing the paper's Tables I-III on gaitstudio's Daisy

Generated by `gaitstudio tables{" --physics" if cfg.physics else ""}` ({mode} runs,
1 ms ticks, lambda = 2 unless stated), under each feedforward rule of the CPG
({both}; the first is the default, `CpgParams.feedforward`). Each transition
is triggered after one cycle of the source gait, at these fractions of its
period (every source keyframe, and halfway between them for a source with fewer
than three): {phases}. The tables give the
mean over these trigger phases (over the coupled runs for durations); every
phase's value is in the `*_by_phase.csv` files beside this one (the paper
reports one number per cell and does not say when it triggered). The
requested transition time is the destination's period / number of keyframes
(the paper's advice), except in Table III. The four contract CSVs
(`table1_liftoffs.csv`, `table2_stoppage.csv`, `table3_durations.csv`,
`search_stats.csv`) hold the default rule's numbers; `search_stats.csv` has
the other rule's as `<metric>_<rule>` rows.

Definitions (see `gaitstudio/control/metrics.py` and `gaitstudio/paper/measures.py`):
- transition window: from the request until the legs are coupled;
- coupled (keyframe rule, the tables' default): every leg within
  {facts.tol_rad:g} rad of the destination gait's phase at a destination
  keyframe, at or after the end of the requested transition time;
- coupled every tick: every leg within {EVERY_TICK_TOL_RAD:g} rad of the
  destination's own locked cycle (the phases a steady walk of that gait has at
  the same clock fraction) at any tick after the transition;
- liftoff: a foot that leaves the ground inside the window;
- leg stoppage: disabled leg updates / all leg updates in the window, in %
  (ticks where the whole CPG is held for the body are not counted); the
  fixed-window variant counts over the requested transition time only (held
  ticks in its denominator), as the paper's denominators suggest: its
  percentages are integers over 1050 updates (tripod row) and 700 (tetrapod
  row);
- search statistics: arrangements checked at each searched tick from the
  request until {SEARCH_CYCLES} destination cycles after coupling, over the 20
  transitions among T, W, TT, Q, H (and the 12 without H); also over the first
  {SEARCH_WINDOW} updates. The paper says both "1500 CPG updates following the
  start of the transition" and "five full gait cycles following the transition
  period"; at its 1 ms step 1500 updates are 1.5 s, not five cycles of any of
  these gaits ({", ".join(f"{LONG[k]} {v:g} s" for k, v in facts.periods_s.items())}).

## Claims of the paper, judged from these rows
{_md_table(["claim", "holds", "measured", "paper"], claim_rows)}

## Table I: foot liftoffs during transitions (mean over trigger phases)
{_md_table(["from", "to", *ffs, "paper"], t1)}

Per trigger phase:
{_md_table(["from", "to", "phase", *ffs, "paper"], per_phase)}

## Table II: leg stoppage [%] versus lambda
Until coupling / over the requested window, per feedforward rule.
{_md_table(head2, t2)}

## Table III: true transition duration for a 0.001 s request [s]
{_md_table(head3, t3)}

{_every_tick_text(main)}

## Search statistics
{_md_table(["metric", *ffs, "paper"], _search_rows(tables))}

`worst_update_ms` is the slowest whole controller tick (CPG, search, body,
IK) in those windows, in Python on one core of a 2-core machine; the paper's
40 ms was its worst case in its own implementation.

{_differences(cfg, facts, main.t1, main.t2, main.t3, r4)}
{_feedforward_text(tables)}

## Fig. 6 analogue
![footfalls](fig6_quadruped_to_pentapod.png)

The prior work's quadruped and pentapod gaits are not public; this figure
uses gaitstudio's `quadruped` (K_Q) and its own `pentapod` gait (leg 1
raised, the other five one at a time).
"""
    path.write_text(text)
    return path


__all__ = ["Facts", "write_csv", "write_markdown"]
