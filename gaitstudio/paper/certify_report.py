"""The outputs of ``gaitstudio certify``: ``certify.csv``, ``certify.md`` and
``certify_heatmap.png`` (rules and definitions in :mod:`gaitstudio.paper.certify`).

CSV cells are written as ``run --json`` writes the values: numbers in
Python's shortest repr, ``true``/``false``, an empty cell for null.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gaitstudio.defaults import DEFAULT_FEEDFORWARD
from gaitstudio.paper.certify import (
    COLUMNS,
    COUPLE_PERIODS,
    PHYSICS_MAX_UNSTABLE,
    PHYSICS_MAX_UNSTABLE_RUNS_PCT,
    PHYSICS_MIN_MARGIN_M,
    SEARCH_MARGIN_M,
    STALL_LIMIT_S,
    CertifyRow,
    TaskResult,
    failures,
    sweep_failures,
)


def cell(value: object) -> str:
    """One CSV cell of a ``run --json`` value."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def write_csv(path: Path, rows: Sequence[CertifyRow]) -> Path:
    """``certify.csv``: :data:`~gaitstudio.paper.certify.COLUMNS`, one row per run."""
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([cell(v) for v in r.values()])
    return path


def pass_rule(physics: bool) -> list[str]:
    """The pass rule as Markdown bullets."""
    couple = f"coupled within {COUPLE_PERIODS:g} destination periods of the request"
    if not physics:
        return [
            "- `unstable_steps` = 0 and `min_margin_m` >= "
            f"{SEARCH_MARGIN_M:g} m (the search margin; empty: fewer than 3 feet)",
            "- `clamped_support_ticks` = 0",
            f"- {couple}",
            f"- `longest_stall_s` < {STALL_LIMIT_S:g}",
        ]
    return [
        "- not `fell`",
        f"- {couple}",
        f"- `unstable_steps` (measured COM outside the measured contacts) <= "
        f"{PHYSICS_MAX_UNSTABLE}, `min_margin_m` >= {PHYSICS_MIN_MARGIN_M:g} m",
        f"- over the sweep: at most {PHYSICS_MAX_UNSTABLE_RUNS_PCT:g} % of the runs "
        "with `unstable_steps` > 0",
    ]


def write_markdown(
    path: Path, results: Sequence[TaskResult], rows: Sequence[CertifyRow], seconds: float
) -> Path:
    """``certify.md``: verdict, pass rule, counts per pair, failures, worst runs."""
    physics = any(r.mode == "physics" for r in rows)
    bad = [(r, failures(r)) for r in rows]
    failed = [(r, why) for r, why in bad if why]
    sweep = sweep_failures(rows)
    ok = not failed and not sweep
    rules = sorted({res.task.feedforward for res in results}) or [DEFAULT_FEEDFORWARD]
    lines = [
        "# gaitstudio certify",
        "",
        f"**{'PASS' if ok else 'FAIL'}**: {len(rows) - len(failed)} of {len(rows)} runs pass"
        f" ({'physics' if physics else 'kinematic'}; feedforward {', '.join(rules)};"
        f" {seconds:.0f} s wall time).",
        *(f"**Sweep rule failed**: {s}." for s in sweep),
        "",
        "## Pass rule (per run)",
        "",
        *pass_rule(physics),
        "",
        "Trigger time of phase p: `at = t_settle + p * period` (rounded to the tick),",
        "`t_settle` the second wrap of the source gait's clock to cycle fraction 0 after",
        "its start-up (`gaitstudio.paper.certify`). Each run is the `gaitstudio run` command",
        "listed for failed runs below.",
        "",
        "| source | lambda | t_settle [s] | period [s] |",
        "|---|---|---|---|",
    ]
    seen = set()
    for res in results:
        key = (res.task.src.name, res.task.lam)
        if key not in seen:
            seen.add(key)
            lines.append(f"| {key[0]} | {key[1]:g} | {res.settle_s:.3f} | "
                         f"{res.task.src.gait.period_s:g} |")  # fmt: skip
    lines += ["", "## Per pair", "", "| from | to | lambda | pass | fail | worst margin [m] |"]
    lines.append("|---|---|---|---|---|---|")
    groups: dict[tuple[str, str, float], list[tuple[CertifyRow, tuple[str, ...]]]] = {}
    for r, why in bad:
        groups.setdefault((r.from_gait, r.to_gait, r.lam), []).append((r, why))
    for (a, b, lam), items in groups.items():
        n_bad = sum(bool(w) for _, w in items)
        worst = min(_margin(r) for r, _ in items)
        shown = "none" if not np.isfinite(worst) else f"{worst:.4f}"
        lines.append(f"| {a} | {b} | {lam:g} | {len(items) - n_bad} | {n_bad} | {shown} |")
    lines += ["", f"## Failures ({len(failed)})", ""]
    if not failed:
        lines.append("None.")
    for r, why in failed:
        lines.append(f"- {r.from_gait} -> {r.to_gait}, phase {r.phase:g}, lambda {r.lam:g}: "
                     f"{'; '.join(why)}. `{r.command}`")  # fmt: skip
    lines += ["", "## Worst runs by minimum margin", ""]
    for r in sorted(rows, key=_margin)[:10]:
        lines.append(f"- {r.from_gait} -> {r.to_gait}, phase {r.phase:g}, lambda {r.lam:g}: "
                     f"margin {cell(r.min_margin_m) or 'none (fewer than 3 feet)'}, "
                     f"unstable {r.unstable_steps}")  # fmt: skip
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _margin(r: CertifyRow) -> float:
    return -np.inf if r.min_margin_m is None else r.min_margin_m


def write_heatmap(path: Path, rows: Sequence[CertifyRow]) -> Path:
    """``certify_heatmap.png``: rows = pair (x lambda), columns = trigger
    phase, colour = minimum margin, failed runs marked x."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = list(dict.fromkeys((r.from_gait, r.to_gait, r.lam) for r in rows))
    phases = sorted({r.phase for r in rows})
    grid = np.full((len(keys), len(phases)), np.nan)
    failed = np.zeros(grid.shape, bool)
    floor = -0.05
    for r in rows:
        i, j = keys.index((r.from_gait, r.to_gait, r.lam)), phases.index(r.phase)
        grid[i, j] = max(_margin(r), floor)  # (null: fewer than 3 feet, the floor)
        failed[i, j] = bool(failures(r))
    lams = {k[2] for k in keys}
    labels = [f"{a}->{b}" + (f" l={lam:g}" if len(lams) > 1 else "") for a, b, lam in keys]
    fig, ax = plt.subplots(
        figsize=(max(5.0, 2.6 + 0.32 * len(phases)), max(2.5, 1.2 + 0.2 * len(keys))), dpi=110
    )
    top = max(0.06, float(np.nanmax(grid)) if np.isfinite(grid).any() else 0.06)
    norm = matplotlib.colors.TwoSlopeNorm(vmin=floor, vcenter=SEARCH_MARGIN_M, vmax=top)
    im = ax.imshow(grid, aspect="auto", cmap="RdYlGn", norm=norm, interpolation="nearest")
    fi, fj = np.nonzero(failed)
    ax.scatter(fj, fi, marker="x", color="black", s=18, linewidths=1.0, label="fails")
    ax.set_xticks(range(len(phases)), [f"{p:.2f}" for p in phases], rotation=90, fontsize=7)
    ax.set_yticks(range(len(keys)), labels, fontsize=7)
    ax.set_xlabel("trigger phase (fraction of the source cycle)")
    ax.set_title(f"certify: minimum margin, x = fails ({int(failed.sum())} of {len(rows)})",
                 fontsize=9)  # fmt: skip
    cb = fig.colorbar(im, ax=ax, fraction=0.04, pad=0.02)
    cb.set_label("min margin [m]", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_all(
    out: Path, results: Sequence[TaskResult], seconds: float
) -> tuple[dict[str, Path], list[CertifyRow]]:
    """Every output in ``out`` (created); returns the paths and the rows."""
    out.mkdir(parents=True, exist_ok=True)
    rows = [r for res in results for r in res.rows]
    rows.sort(key=lambda r: (r.lam, r.from_gait, r.to_gait, r.phase))
    paths = {
        "csv": write_csv(out / "certify.csv", rows),
        "markdown": write_markdown(out / "certify.md", results, rows, seconds),
        "heatmap": write_heatmap(out / "certify_heatmap.png", rows),
    }
    return paths, rows


__all__ = ["cell", "pass_rule", "write_all", "write_csv", "write_heatmap", "write_markdown"]
