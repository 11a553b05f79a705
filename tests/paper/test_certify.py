"""`gaitstudio certify` (issue 21, items 5 and 6): trigger times, rows equal
to `run --json`, shared source runs equal to independent ones, the pass
rule, the command line's exit codes and outputs, and the Dask path.

The row-equals-run test picks its pair and phase at random, seeded by the
clock (printed on failure), so every run of the suite checks a new case.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import random
import time
from pathlib import Path

import numpy as np
import pytest

from gaitstudio import cli
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait.model import Gait
from gaitstudio.paper.certify import (
    COLUMNS,
    SEARCH_MARGIN_M,
    CertifyRow,
    GaitRef,
    Task,
    TaskResult,
    failures,
    pairs_of,
    phases_of,
    plan_tasks,
    run_config,
    run_task,
    settle_tick,
    source_config,
    sweep_failures,
    trigger_tick,
)
from gaitstudio.paper.certify_report import cell, write_all
from gaitstudio.robot.model import Robot
from gaitstudio.sim.runner import RunLoop, run


def _refs(library: dict[str, Gait], *names: str) -> list[GaitRef]:
    return [GaitRef(n, library[n]) for n in names]


def test_trigger_tick_is_settle_plus_phase_of_the_period() -> None:
    assert trigger_tick(2710, 0.0, 1.2, 0.001) == 2710
    assert trigger_tick(2710, 0.25, 1.2, 0.001) == 3010
    assert trigger_tick(100, 0.5, 2.4, 0.002) == 700
    assert phases_of(4) == (0.0, 0.25, 0.5, 0.75)


def test_settle_tick_is_the_second_clock_wrap_after_the_start_up(
    robot: Robot, library: dict[str, Gait]
) -> None:
    (src,) = _refs(library, "tripod")
    loop = RunLoop(source_config(src, 2.0, False), robot, (src.gait, None))
    cpg = loop.controller._cpg
    wraps, end_of_startup = [], None
    settle = settle_tick(loop)
    assert loop.k == settle
    # replay independently: the wraps of the clock after the start-up ended
    twin = RunLoop(source_config(src, 2.0, False), robot, (src.gait, None))
    c2 = twin.controller._cpg
    while twin.k < settle:
        before = c2.clock_s
        twin.advance(twin.k + 1)
        if c2.transition_destination is None:
            end_of_startup = end_of_startup if end_of_startup is not None else twin.k
            if c2.clock_s < before:
                wraps.append(twin.k)
    assert wraps[-1] == settle and len(wraps) == 2
    assert cpg.clock_s < 2 * 0.001  # at cycle fraction 0
    assert end_of_startup is not None and wraps[0] >= end_of_startup
    assert settle >= wraps[0] + round(src.gait.period_s / 0.001) - 1  # one whole cycle


def _trace_equal(a: object, b: object) -> None:
    for f in dataclasses.fields(a):  # type: ignore[arg-type]
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "step_time_s":
            continue  # wall times
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f.name  # (NaN: batched)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("physics", "phases", "dsts"),
    [(False, (0.2, 0.7), ("wave", "tetrapod")), (True, (0.2, 0.7), ("wave",))],
)
def test_shared_source_run_equals_independent_runs(
    robot: Robot,
    library: dict[str, Gait],
    physics: bool,
    phases: tuple[float, ...],
    dsts: tuple[str, ...],
) -> None:
    (src,) = _refs(library, "tripod")
    loop = RunLoop(source_config(src, 2.0, physics), robot, (src.gait, None))
    settle = settle_tick(loop)
    for phase in phases:
        at = trigger_tick(settle, phase, src.gait.period_s, 0.001)
        loop.advance(at)
        for dst in _refs(library, *dsts):
            cfg = run_config(src, dst, at, 2.0, physics)
            twin = loop.branch(cfg, dst.gait)
            twin.advance()
            shared = twin.result()
            alone = run(cfg, robot=robot, gaits=(src.gait, dst.gait))
            _trace_equal(shared.trace, alone.trace)
            a, b = shared.as_json_dict(), alone.as_json_dict()
            a.pop("step_time_us"), b.pop("step_time_us")
            assert a == b
            assert shared.transition == alone.transition
    d1 = _refs(library, dsts[0])[0]
    with pytest.raises(GaitstudioError, match="cannot branch"):
        loop.branch(run_config(src, d1, loop.k + 5, 2.0, physics), d1.gait)
    with pytest.raises(GaitstudioError, match="cannot branch"):  # another lambda
        loop.branch(run_config(src, d1, loop.k, 0.0, physics), d1.gait)


@pytest.mark.slow
def test_a_random_csv_row_equals_run_json(
    tmp_path: Path, library: dict[str, Gait], capsys: pytest.CaptureFixture[str]
) -> None:
    seed = time.time_ns()
    rng = random.Random(seed)
    # the faster sources (shorter periods) keep this to seconds
    src = rng.choice(["tripod", "tetrapod"])
    dst = rng.choice([n for n in sorted(library) if n != src])
    phase = round(rng.random(), 3)
    lam = rng.choice([0.0, 2.0, 25.0])
    ff = rng.choice(["forward", "signed"])
    out = tmp_path / "c"
    code = cli.main(
        ["certify", src, "--against", dst, "--at", str(phase), "--lambda", str(lam),
         "--feedforward", ff, "--jobs", "1", "--out", str(out)]
    )  # fmt: skip
    with (out / "certify.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2, seed  # src -> dst and dst -> src
    row = rows[0] if rows[0]["from"] == src else rows[1]
    md = (out / "certify.md").read_text()
    # the run certify ran, as `gaitstudio run` (its command is in certify.md
    # for failed runs; here rebuilt from the settle time certify.md lists)
    settle_s = float(md.split(f"| {src} | {lam:g} | ")[1].split(" |")[0])
    at = trigger_tick(round(settle_s / 0.001), phase, library[src].period_s, 0.001)
    cfg = run_config(
        GaitRef(src, library[src]), GaitRef(dst, library[dst]), at, lam, False, feedforward=ff
    )
    capsys.readouterr()
    args = ["run", "--gait", src, "--to", dst, "--at", repr(cfg.at_s),
            "--duration", repr(cfg.duration_s), "--lambda", repr(lam),
            "--stop-after-coupled", "0.5", "--feedforward", ff, "--json"]  # fmt: skip
    assert cli.main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["feedforward"] == ff
    assert cfg.feedforward == ff
    expected = CertifyRow.of(data, phase, library[dst].period_s)
    assert row == dict(zip(COLUMNS, (cell(v) for v in expected.values()), strict=True)), seed
    assert code == (0 if "**PASS**" in md else 1), seed
    if failures(expected):
        assert code == 1 and "**FAIL**" in md, seed


def _row(**changes: object) -> CertifyRow:
    good = CertifyRow(
        from_gait="tripod", to_gait="wave", phase=0.25, lam=2.0, mode="kinematic",
        unstable_steps=0, min_margin_m=0.02, fell=False, coupled_after_s=1.0, liftoffs=2,
        stoppage_pct=0.5, clamped_support_ticks=0, longest_stall_s=0.1, at_s=3.0,
        to_period_s=2.4,
    )  # fmt: skip
    return dataclasses.replace(good, **changes)  # type: ignore[arg-type]


def test_pass_rule_kinematic() -> None:
    assert failures(_row()) == ()
    assert failures(_row(min_margin_m=SEARCH_MARGIN_M)) == ()
    assert failures(_row(coupled_after_s=7.2)) == ()
    bad = {
        "unstable": dict(unstable_steps=1),
        "margin": dict(min_margin_m=0.0049),
        "feet": dict(min_margin_m=None),
        "clamped": dict(clamped_support_ticks=1),
        "coupled": dict(coupled_after_s=7.21),
        "never": dict(coupled_after_s=None),
        "stall": dict(longest_stall_s=0.5),
    }
    for name, change in bad.items():
        assert len(failures(_row(**change))) == 1, name


def test_pass_rule_physics_and_the_sweep_rule() -> None:
    phys = _row(mode="physics", clamped_support_ticks=None, min_margin_m=-0.01, unstable_steps=20)
    assert failures(phys) == ()
    for change in (
        dict(fell=True),
        dict(unstable_steps=21),
        dict(min_margin_m=-0.0201),
        dict(coupled_after_s=None),
        dict(coupled_after_s=7.3),
    ):
        assert len(failures(dataclasses.replace(phys, **change))) == 1, change  # type: ignore[arg-type]
    clean = dataclasses.replace(phys, unstable_steps=0)
    assert sweep_failures([phys] + [clean] * 19) == ()  # 5 %
    assert len(sweep_failures([phys, phys] + [clean] * 18)) == 1  # 10 %
    assert sweep_failures([_row(unstable_steps=3)]) == ()  # kinematic rows: per run only


def test_pairs_and_tasks(library: dict[str, Gait]) -> None:
    lib = _refs(library, *sorted(library))
    assert len(pairs_of([], lib)) == 30
    (mine,) = _refs(library, "tripod")
    pairs = pairs_of([mine], lib)
    names = {(a.name, b.name) for a, b in pairs}
    assert len(pairs) == 10 and {("tripod", "wave"), ("wave", "tripod")} <= names
    tasks = plan_tasks(pairs_of([], lib), phases_of(24), (0.0, 2.0, 25.0), False)
    assert sum(t.runs for t in tasks) == 2160
    assert all(len(t.dsts) == 5 and len(t.phases) == 6 for t in tasks)


def test_cli_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "x")
    for bad in (["--phases", "0"], ["--at", "1.5"], ["--lambda", "abc"], ["--jobs", "0"]):
        with pytest.raises(SystemExit) as exc:
            cli.main(["certify", "tripod", *bad, "--out", out])
        assert exc.value.code == 2, bad
    capsys.readouterr()
    assert cli.main(["certify", "no_such_gait", "--out", out]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no_such_gait" in err[0]
    assert cli.main(["certify", str(tmp_path / "missing.yaml"), "--out", out]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.yaml" in err[0]
    assert not (tmp_path / "x").exists()


def test_outputs_have_the_columns_and_mark_failures(
    tmp_path: Path, library: dict[str, Gait]
) -> None:
    src, dst = _refs(library, "tripod", "wave")
    rows = (_row(), _row(phase=0.5, clamped_support_ticks=4), _row(phase=0.75, min_margin_m=None))
    task = Task(src, (dst,), 2.0, (0.25, 0.5, 0.75), False)
    paths, _ = write_all(tmp_path, [TaskResult(task, 2.71, rows)], 1.0)
    with paths["csv"].open() as f:
        table = list(csv.reader(f))
    assert tuple(table[0]) == COLUMNS and len(table) == 4
    assert table[3][COLUMNS.index("min_margin_m")] == ""  # null, as run --json
    assert table[1][COLUMNS.index("fell")] == "false"
    md = paths["markdown"].read_text()
    assert "**FAIL**: 1 of 3 runs pass" in md and "4 clamped support ticks" in md
    assert "(kinematic; feedforward forward;" in md  # the rule the sweep ran
    signed = dataclasses.replace(task, feedforward="signed")
    paths, _ = write_all(tmp_path / "s", [TaskResult(signed, 2.71, rows)], 1.0)
    assert "feedforward signed;" in paths["markdown"].read_text()
    assert "fewer than 3 feet" in md and "| tripod | 2 | 2.710 | 1.2 |" in md
    assert paths["heatmap"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_dask_cluster_rows_equal_local_rows(robot: Robot, library: dict[str, Gait]) -> None:
    distributed = pytest.importorskip("dask.distributed")
    from gaitstudio.paper.certify_exec import run_tasks

    src, d1, d2 = _refs(library, "tripod", "wave", "tetrapod")
    task = Task(src, (d1, d2), 2.0, (0.1, 0.6), False)  # 2 pairs x 2 phases
    local = run_task(task, robot)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        (remote,) = run_tasks([task], cluster=cluster.scheduler_address)
    assert remote.rows == local.rows and remote.settle_s == local.settle_s
    assert len(remote.rows) == 4


@pytest.mark.slow  # (Dask retries for its 10 s connect timeout)
def test_cluster_address_that_does_not_answer_is_one_message(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    pytest.importorskip("dask.distributed")
    code = cli.main(
        ["certify", "tripod", "--against", "wave", "--at", "0.1", "--lambda", "2",
         "--cluster", "tcp://127.0.0.1:9", "--out", str(tmp_path)]
    )  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "tcp://127.0.0.1:9" in err[0], err
