"""The claims table is computed from the rows (claims.py): rows built from
the paper's own numbers satisfy every claim, and changing one row flips the
verdict it feeds."""

from __future__ import annotations

import copy
from collections.abc import Callable

import pytest

from gaitstudio.paper.claims import MeasuredTables, claims_of
from gaitstudio.paper.numbers import LAMBDAS, PAPER_T1, PAPER_T2, PAPER_T3


def _paper_tables(feedforward: str = "forward") -> MeasuredTables:
    """Tables whose means are the paper's numbers, two trigger phases each."""
    t1 = [[s, d, f"{v:.2f}", str(v)] for (s, d), v in PAPER_T1.items()]
    t2 = [
        [t, f"{lam:g}", f"{v:.3f}", str(v)]
        for t, vals in PAPER_T2.items()
        for lam, v in zip(LAMBDAS, vals, strict=True)
    ]
    t3 = [[*t.split("->"), f"{v:.3f}", str(v)] for t, v in PAPER_T3.items()]
    t2p = [
        [t, "2", feedforward, ph, "0.000", "0.000", "0.200", coupled, ""]
        for t in PAPER_T2
        for ph, coupled in (("0.0000", "0.220"), ("0.5000", "0.240"))
    ]
    t3p = [
        [*t.split("->"), feedforward, ph, f"{v:.3f}", f"{v - 0.005:.3f}", str(v)]
        for t, v in PAPER_T3.items()
        for ph in ("0.0000", "0.5000")
    ]
    search = {
        "first_arrangement_pct": 96.6,
        "first_arrangement_pct_without_h": 97.0,
        "first_arrangement_pct_first_1500_updates": 96.0,
    }
    return MeasuredTables(feedforward, t1, t2, t3, [], t2p, t3p, search)


def _verdicts(main: MeasuredTables) -> dict[str, bool]:
    return {c.claim: c.holds for c in claims_of(main, {main.feedforward: main})}


def test_the_papers_numbers_satisfy_every_claim() -> None:
    verdicts = _verdicts(_paper_tables())
    assert len(verdicts) == 9
    assert all(verdicts.values()), verdicts


def _set(rows: list[list[str]], match: Callable[[list[str]], bool], col: int, value: str) -> None:
    hits = [r for r in rows if match(r)]
    assert hits, "no row matched"
    for r in hits:
        r[col] = value


EDITS: dict[str, Callable[[MeasuredTables], None]] = {
    "Transitions from T have the most liftoffs": lambda m: _set(
        m.t1, lambda r: r[0] == "T", 2, "1.00"
    ),
    "Transitions from W and TT into H take two liftoffs": lambda m: _set(
        m.t1, lambda r: r[:2] == ["TT", "H"], 2, "3.75"
    ),
    "Other transitions from W and TT take one liftoff": lambda m: _set(
        m.t1, lambda r: r[:2] == ["W", "Q"], 2, "2.00"
    ),
    "T->TT and TT->W have no leg stoppage": lambda m: _set(
        m.t2, lambda r: r[:2] == ["TT->W", "5"], 2, "0.210"
    ),
    "Leg stoppage falls with lambda": lambda m: _set(
        m.t2, lambda r: r[:2] == ["T->H", "25"], 2, "2.368"
    ),
    "Leg stoppage falls strongly with lambda for TT->Q": lambda m: _set(
        m.t2, lambda r: r[:2] == ["TT->Q", "25"], 2, "4.000"
    ),
    "About 96.6 % of searches pass on the first arrangement": lambda m: m.search.update(
        first_arrangement_pct=84.6
    ),
    "Transitions couple in about the requested time": lambda m: _set(
        m.t2_by_phase, lambda r: r[0] == "T->Q" and r[3] == "0.5000", 7, ""
    ),
    "A 1 ms transition request still couples (self-timed)": lambda m: _set(
        m.t3_by_phase, lambda r: r[:2] == ["T", "H"] and r[3] == "0.0000", 4, ""
    ),
}


@pytest.mark.parametrize("claim", list(EDITS))
def test_changing_one_row_changes_that_verdict_only(claim: str) -> None:
    tables = copy.deepcopy(_paper_tables())
    EDITS[claim](tables)
    verdicts = _verdicts(tables)
    assert verdicts.pop(claim) is False
    assert all(verdicts.values()), verdicts


def test_the_other_feedforward_is_quoted_and_does_not_decide() -> None:
    main, signed = _paper_tables(), copy.deepcopy(_paper_tables("signed"))
    _set(signed.t1, lambda r: r[:2] == ["W", "T"], 2, "9.00")
    claims = claims_of(main, {"forward": main, "signed": signed})
    most_t = next(c for c in claims if c.claim == "Transitions from T have the most liftoffs")
    assert most_t.holds and "signed feedforward: T 3.00, W 3.25" in most_t.measured
    assert [c.row()[1] for c in claims] == ["yes"] * 9


def test_rows_without_data_say_not_measured() -> None:
    empty = MeasuredTables("forward", [], [], [], [], [], [], _paper_tables().search)
    claims = claims_of(empty, {"forward": empty})
    assert sum("not measured" in c.measured for c in claims) >= 7
    assert not any(c.holds for c in claims if "not measured" in c.measured)
