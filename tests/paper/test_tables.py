"""`gaitstudio tables` in its reduced mode: the CSV contracts of issue 7."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

from gaitstudio.paper.claims import BY_PHASE_FILES, BY_PHASE_HEADERS

HEADERS = {
    "table1_liftoffs.csv": ["from", "to", "liftoffs", "paper"],
    "table2_stoppage.csv": ["transition", "lambda", "stoppage_pct", "paper"],
    "table3_durations.csv": ["from", "to", "coupled_after_s", "paper"],
    "search_stats.csv": ["metric", "value", "paper"],
    "claims.csv": ["claim", "holds", "measured", "paper"],
    **{BY_PHASE_FILES[k]: v for k, v in BY_PHASE_HEADERS.items()},
}


def test_reduced_tables_write_csv_with_exact_headers(tmp_path: Path) -> None:
    out = tmp_path / "results"
    proc = subprocess.run(
        [sys.executable, "-m", "gaitstudio", "tables", "--reduced", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    for name, header in HEADERS.items():
        with (out / name).open() as f:
            rows = list(csv.reader(f))
        assert rows[0] == header, name
        assert len(rows) >= 2, name
    t1 = list(csv.DictReader((out / "table1_liftoffs.csv").open()))
    assert {(r["from"], r["to"]) for r in t1} == {("T", "W"), ("TT", "Q")}
    for r in t1:
        assert float(r["liftoffs"]) >= 0
        assert r["paper"] in ("1", "3")
    t3 = list(csv.DictReader((out / "table3_durations.csv").open()))
    for r in t3:
        assert r["coupled_after_s"] != "" and float(r["coupled_after_s"]) > 0.0
    stats = {r["metric"]: r for r in csv.DictReader((out / "search_stats.csv").open())}
    rates = ("first_arrangement_pct", "within_5_pct", "within_10_pct")
    ours = {*rates, *(f"{r}_without_h" for r in rates), "worst_update_ms"}
    ours |= {f"{r}_first_1500_updates" for r in rates}
    assert set(stats) == ours | {f"{m}_signed" for m in ours}  # both feedforward rules
    for metric in ours:  # the paper's number beside each, H or not
        assert stats[metric]["paper"] == stats[metric.replace("_without_h", "")]["paper"]
    claims = list(csv.DictReader((out / "claims.csv").open()))
    assert len(claims) == 9 and {r["holds"] for r in claims} <= {"yes", "no"}
    by_phase = list(csv.DictReader((out / "table1_liftoffs_by_phase.csv").open()))
    assert {r["feedforward"] for r in by_phase} == {"forward", "signed"}
    mean_t_w = next(
        r
        for r in by_phase
        if r["phase"] == "mean" and r["from"] == "T" and r["feedforward"] == "forward"
    )
    assert mean_t_w["liftoffs"] == t1[0]["liftoffs"]  # the contract table is the default's mean
    assert 0 <= float(stats["first_arrangement_pct"]["value"]) <= 100
    assert float(stats["first_arrangement_pct"]["value"]) <= float(stats["within_5_pct"]["value"])
    assert stats["first_arrangement_pct"]["paper"] == "96.6"
    md = (out / "README.md").read_text()
    assert "Table I" in md and "leg stoppage" in md
    text = (out / "README.md").read_text()
    assert "## Where and why gaitstudio differs from the paper" in text
    # the comparison quotes the numbers it was generated from
    liftoffs_t = float(next(r["liftoffs"] for r in t1 if r["from"] == "T"))
    assert f"**Table I, from T:** {liftoffs_t:.2f} liftoffs" in text
