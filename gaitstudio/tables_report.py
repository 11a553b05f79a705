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

from gaitstudio.gait import builtin_gaits_dir, load_library
from gaitstudio.paper import LONG, SEARCH_WINDOW, SHORT
from gaitstudio.robot import Robot

if TYPE_CHECKING:
    from gaitstudio.tables import TablesConfig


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
        from gaitstudio.controller import ControllerParams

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


def write_markdown(
    path: Path, cfg: TablesConfig, facts: Facts, r1: list, r2: list, r3: list, r4: list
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


__all__ = ["Facts", "write_csv", "write_markdown"]
