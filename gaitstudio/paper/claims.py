"""The paper's qualitative claims, judged from the rows ``gaitstudio tables``
measured (``claims.csv``: ``claim,holds,measured,paper``).

Every verdict is computed from the rows handed in (a test edits a row and
sees the verdict change); where a claim does not hold, ``measured`` gives the
numbers that say why, including the other feedforward rule's numbers when
they were measured. Row layouts are those of the CSV files
(:data:`BY_PHASE_HEADERS` for the per-phase ones).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from gaitstudio.errors import GaitstudioError

BY_PHASE_HEADERS: dict[str, list[str]] = {
    "t1_by_phase": ["from", "to", "feedforward", "phase", "liftoffs", "paper"],
    "t2_by_phase": [
        "transition", "lambda", "feedforward", "phase", "stoppage_pct",
        "stoppage_fixed_window_pct", "requested_s", "coupled_after_s", "paper",
    ],
    "t3_by_phase": [
        "from", "to", "feedforward", "phase", "coupled_after_s", "coupled_every_tick_s", "paper",
    ],
}  # fmt: skip
"""Columns of the per-trigger-phase CSVs (a row with phase ``mean`` follows
each cell's phases: the mean over the coupled ones)."""
BY_PHASE_FILES = {
    "t1_by_phase": "table1_liftoffs_by_phase.csv",
    "t2_by_phase": "table2_stoppage_by_phase.csv",
    "t3_by_phase": "table3_durations_by_phase.csv",
}

FIRST_ARRANGEMENT_SLACK_PCT = 2.0
""""About 96.6 %": at least 96.6 - this [percentage points]."""
COUPLED_RATIO = 1.5
""""Coupled in about the requested time": median coupling / requested <= this."""
STRONG_FALL = 0.5
""""Strongly" (TT->Q): stoppage at the largest lambda <= this x the smallest's."""
ONE_LIFTOFF = (0.5, 1.5)
NOT_MEASURED = "not measured: these runs have no rows for it (a reduced run?)"
_ALL_FALL = "falls or stays in all 8 transitions"
TWO_LIFTOFFS = (1.5, 2.5)


@dataclass(frozen=True)
class MeasuredTables:
    """One feedforward rule's rows: the four contract tables (``t1``-``t3``
    as in their CSVs, ``search`` metric -> value) and the per-phase rows."""

    feedforward: str
    t1: list[list[str]]
    t2: list[list[str]]
    t3: list[list[str]]
    t1_by_phase: list[list[str]]
    t2_by_phase: list[list[str]]
    t3_by_phase: list[list[str]]
    search: dict[str, float]


class Claim(NamedTuple):
    """One claim of the paper and its verdict here."""

    claim: str
    holds: bool
    measured: str
    paper: str

    def row(self) -> tuple[str, str, str, str]:
        return self.claim, "yes" if self.holds else "no", self.measured, self.paper


def _f(cell: str) -> float | None:
    return None if cell in ("", None) else float(cell)


def _liftoffs(m: MeasuredTables) -> dict[tuple[str, str], float]:
    return {(r[0], r[1]): v for r in m.t1 if (v := _f(r[2])) is not None}


def _by_source(lifts: dict[tuple[str, str], float], source: str) -> float | None:
    v = [x for (s, _), x in lifts.items() if s == source]
    return float(np.mean(v)) if v else None


def _stoppage(m: MeasuredTables) -> dict[str, list[tuple[float, float]]]:
    """transition -> [(lambda, stoppage %)] in row order."""
    out: dict[str, list[tuple[float, float]]] = {}
    for r in m.t2:
        v = _f(r[2])
        if v is not None:
            out.setdefault(r[0], []).append((float(r[1]), v))
    return out


def _others(
    tables: dict[str, MeasuredTables], main: MeasuredTables, say: Callable[[MeasuredTables], str]
) -> str:
    """The same numbers under the other feedforward rules, as text."""
    parts = [f"{ff} feedforward: {say(m)}" for ff, m in tables.items() if m is not main]
    return ("; " + "; ".join(parts)) if parts else ""


def _fmt_sources(m: MeasuredTables) -> str:
    lifts = _liftoffs(m)
    cells = [(s, _by_source(lifts, s)) for s in ("T", "W", "TT")]
    return ", ".join(f"{s} {v:.2f}" for s, v in cells if v is not None)


def _most_from_t(main: MeasuredTables, tables: dict[str, MeasuredTables]) -> Claim:
    lifts = _liftoffs(main)
    t, others = _by_source(lifts, "T"), [_by_source(lifts, s) for s in ("W", "TT")]
    known = [o for o in others if o is not None]
    if t is None or not known:
        return Claim(_MOST_T, False, NOT_MEASURED, _MOST_T_PAPER)
    holds = all(t > o for o in known)
    text = f"mean liftoffs by source: {_fmt_sources(main)}"
    if not holds:
        text += (
            " (legs move forward in phase only under the forward rule, so a leg just "
            "ahead of its target goes round through a swing)"
            if main.feedforward == "forward"
            else ""
        )
    text += _others(tables, main, _fmt_sources)
    return Claim(_MOST_T, holds, text, _MOST_T_PAPER)


_MOST_T = "Transitions from T have the most liftoffs"
_MOST_T_PAPER = "T 3, W 1.25, TT 1.25"


def _count_claim(
    name: str,
    main: MeasuredTables,
    tables: dict[str, MeasuredTables],
    pairs: Iterable[tuple[str, str]],
    band: tuple[float, float],
    paper: str,
) -> Claim:
    wanted = list(pairs)

    def say(m: MeasuredTables) -> str:
        lifts = _liftoffs(m)
        return ", ".join(f"{s}->{d} {lifts[s, d]:.2f}" for s, d in wanted if (s, d) in lifts)

    lifts = _liftoffs(main)
    got = [lifts[p] for p in wanted if p in lifts]
    holds = bool(got) and len(got) == len(wanted) and all(band[0] <= v <= band[1] for v in got)
    if not got:
        return Claim(name, False, NOT_MEASURED, paper)
    return Claim(name, holds, say(main) + _others(tables, main, say), paper)


def _no_stoppage(main: MeasuredTables, tables: dict[str, MeasuredTables]) -> Claim:
    names = ("T->TT", "TT->W")

    def say(m: MeasuredTables) -> str:
        st = _stoppage(m)
        return ", ".join(f"{t} up to {max(v for _, v in st[t]):.3f} %" for t in names if st.get(t))

    st = _stoppage(main)
    holds = all(st.get(t) for t in names) and all(max(v for _, v in st[t]) < 0.005 for t in names)
    return Claim(
        "T->TT and TT->W have no leg stoppage", holds, say(main) + _others(tables, main, say),
        "0 % at every lambda",
    )  # fmt: skip


def _falls_with_lambda(main: MeasuredTables, tables: dict[str, MeasuredTables]) -> Claim:
    def rising(m: MeasuredTables) -> list[str]:
        return [
            f"{t} {v[0][1]:.2f} -> {v[-1][1]:.2f}"
            for t, v in _stoppage(m).items()
            if len(v) >= 2 and v[-1][1] > v[0][1]
        ]

    st = _stoppage(main)
    sweeps = [t for t, v in st.items() if len(v) >= 2]
    if not sweeps:
        return Claim("Leg stoppage falls with lambda", False, NOT_MEASURED, _ALL_FALL)
    up = rising(main)
    text = f"lower or equal at the largest lambda in {len(sweeps) - len(up)} of {len(sweeps)}"
    if up:
        text += "; higher in " + ", ".join(up)
    text += _others(tables, main, lambda m: f"higher in {len(rising(m))}")
    return Claim("Leg stoppage falls with lambda", not up, text, _ALL_FALL)


def _strong_tt_q(main: MeasuredTables, tables: dict[str, MeasuredTables]) -> Claim:
    def say(m: MeasuredTables) -> str:
        v = _stoppage(m).get("TT->Q", [])
        return f"TT->Q {v[0][1]:.2f} -> {v[-1][1]:.2f} %" if len(v) >= 2 else "TT->Q not swept"

    v = _stoppage(main).get("TT->Q", [])
    name, paper = "Leg stoppage falls strongly with lambda for TT->Q", "6.86 -> 1.43 %"
    if len(v) < 2:
        return Claim(name, False, NOT_MEASURED, paper)
    holds = v[0][1] > 0 and v[-1][1] <= STRONG_FALL * v[0][1]
    return Claim(name, holds, say(main) + _others(tables, main, say), paper)


def _first_arrangement(main: MeasuredTables, tables: dict[str, MeasuredTables]) -> Claim:
    def say(m: MeasuredTables) -> str:
        s = m.search
        return (
            f"{s['first_arrangement_pct']:.1f} % over the transition and five destination "
            f"cycles ({s['first_arrangement_pct_without_h']:.1f} % without H; "
            f"{s['first_arrangement_pct_first_1500_updates']:.1f} % in the first 1500 updates)"
        )

    value = main.search["first_arrangement_pct"]
    holds = value >= 96.6 - FIRST_ARRANGEMENT_SLACK_PCT
    text = say(main)
    if not holds and main.search["first_arrangement_pct_without_h"] >= value + 5.0:
        text += ": the transitions with H pull it down (steady hind walking needs the search)"
    return Claim(
        "About 96.6 % of searches pass on the first arrangement", holds,
        text + _others(tables, main, say), "96.6 %",
    )  # fmt: skip


def _phase_rows(rows: list[list[str]], lam: str = "2") -> list[list[str]]:
    return [r for r in rows if r[3] != "mean" and r[1] == lam]


def _in_requested_time(main: MeasuredTables, tables: dict[str, MeasuredTables]) -> Claim:
    def ratios(m: MeasuredTables) -> tuple[list[float], int]:
        got, never = [], 0
        for r in _phase_rows(m.t2_by_phase):
            req, coupled = _f(r[6]), _f(r[7])
            if coupled is None:
                never += 1
            elif req:
                got.append(coupled / req)
        return got, never

    def say(m: MeasuredTables) -> str:
        got, never = ratios(m)
        if not got:
            return f"no run coupled ({never} runs)"
        return (
            f"median coupling time {np.median(got):.2f} x the requested time "
            f"(max {max(got):.2f}) over {len(got) + never} Table II runs at lambda 2, "
            f"{never} never coupled"
        )

    got, never = ratios(main)
    name, paper = "Transitions couple in about the requested time", "period / keyframes is fair"
    if not got and not never:
        return Claim(name, False, NOT_MEASURED, paper)
    holds = bool(got) and never == 0 and float(np.median(got)) <= COUPLED_RATIO
    return Claim(name, holds, say(main) + _others(tables, main, say), paper)


def _self_timed(main: MeasuredTables, tables: dict[str, MeasuredTables]) -> Claim:
    def never(m: MeasuredTables) -> list[str]:
        return [f"{r[0]}->{r[1]} at {r[3]}" for r in m.t3_by_phase if r[3] != "mean" and r[4] == ""]

    def say(m: MeasuredTables) -> str:
        n = never(m)
        runs = sum(r[3] != "mean" for r in m.t3_by_phase)
        return f"{runs - len(n)} of {runs} runs coupled" + (
            " (not: " + ", ".join(n) + ")" if n else ""
        )

    runs = sum(r[3] != "mean" for r in main.t3_by_phase)
    name, paper = "A 1 ms transition request still couples (self-timed)", "every cell couples"
    if not runs:
        return Claim(name, False, NOT_MEASURED, paper)
    return Claim(name, not never(main), say(main) + _others(tables, main, say), paper)


def claims_of(main: MeasuredTables, tables: dict[str, MeasuredTables]) -> list[Claim]:
    """The paper's claims judged on ``main`` (the default feedforward's rows);
    ``tables`` (feedforward -> rows, ``main`` among them) adds the other
    rules' numbers to ``measured``."""
    if main not in tables.values():
        raise GaitstudioError("claims_of: the main tables must be among the tables")
    return [
        _most_from_t(main, tables),
        _count_claim(
            "Transitions from W and TT into H take two liftoffs", main, tables,
            [("W", "H"), ("TT", "H")], TWO_LIFTOFFS, "2 and 2",
        ),
        _count_claim(
            "Other transitions from W and TT take one liftoff", main, tables,
            [(s, d) for s in ("W", "TT") for d in ("T", "W", "TT", "Q") if s != d],
            ONE_LIFTOFF, "1 each",
        ),
        _no_stoppage(main, tables),
        _falls_with_lambda(main, tables),
        _strong_tt_q(main, tables),
        _first_arrangement(main, tables),
        _in_requested_time(main, tables),
        _self_timed(main, tables),
    ]  # fmt: skip


__all__ = [
    "BY_PHASE_FILES",
    "BY_PHASE_HEADERS",
    "Claim",
    "MeasuredTables",
    "claims_of",
]
