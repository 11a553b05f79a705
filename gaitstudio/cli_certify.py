"""``gaitstudio certify`` on the command line (the sweep itself:
:mod:`gaitstudio.paper.certify`; registered by :mod:`gaitstudio.cli`).

Bad numbers (``--phases 0``, ``--at 1.5``, ``--lambda abc``) are argparse
errors (exit 2); bad gaits or robot exit 1 with one message; a sweep with
a failing run exits 1 too (after writing its outputs).
"""

from __future__ import annotations

import argparse

from gaitstudio.cli_common import EXIT_INVALID, EXIT_OK, error_line, robot_leg_names
from gaitstudio.defaults import (
    DEFAULT_FEEDFORWARD,
    DEFAULT_JOBS,
    DEFAULT_LAMBDA,
    DEFAULT_ROBOT,
    FEEDFORWARD_CHOICES,
)


def _fractions(text: str) -> tuple[float, ...]:
    """``--at``: comma-separated trigger phases in [0, 1)."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of numbers: {text!r}") from None
    if not values or not all(0.0 <= v < 1.0 for v in values):
        raise argparse.ArgumentTypeError(f"phases must be in [0, 1), got {text!r}")
    return values


def _lambdas(text: str) -> tuple[float, ...]:
    """``--lambda``: comma-separated Kuramoto gains >= 0."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of numbers: {text!r}") from None
    if not all(v >= 0 and v == v and v != float("inf") for v in values):
        raise argparse.ArgumentTypeError(f"lambdas must be finite and >= 0, got {text!r}")
    return values


def _default_lambdas(physics: bool) -> tuple[float, ...]:
    """The lambdas of a sweep without ``--lambda``: 0, the default and 25
    (the ends of the paper's Table II); only the default with ``--physics``."""
    return (DEFAULT_LAMBDA,) if physics else (0.0, DEFAULT_LAMBDA, 25.0)


def _lambdas_text(physics: bool) -> str:
    return ",".join(f"{v:g}" for v in _default_lambdas(physics))


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _cmd_certify(args: argparse.Namespace) -> int:
    """``gaitstudio certify``: the transition sweep; exit 0 only if every run passes."""
    import time
    from pathlib import Path

    from rich.progress import Progress

    from gaitstudio.gait.files import load_library, resolve_gait
    from gaitstudio.paper.certify import (
        GaitRef,
        failures,
        pairs_of,
        phases_of,
        plan_tasks,
        sweep_failures,
    )
    from gaitstudio.paper.certify_exec import run_tasks
    from gaitstudio.paper.certify_report import write_all

    legs = robot_leg_names(args.robot)

    def ref(spec: str) -> GaitRef:
        gait = resolve_gait(spec)
        gait.for_robot(legs)  # a gait for another robot: refused here, not in a worker
        return GaitRef(spec, gait)

    gaits = [ref(g) for g in args.gaits]
    against_specs = args.against or ["library"]
    against: list[GaitRef] = []
    for spec in against_specs:
        if spec == "library":
            against += [GaitRef(name, g) for name, g in load_library().items()]
        else:
            against.append(ref(spec))
    pairs = pairs_of(gaits, against)
    if not pairs:
        error_line("certify: no pair of gaits of different names to run")
        return EXIT_INVALID
    if args.at is not None:
        phases = args.at
    else:
        phases = phases_of(args.phases if args.phases else (6 if args.physics else 24))
    lambdas = args.lambdas if args.lambdas is not None else _default_lambdas(args.physics)
    tasks = plan_tasks(
        pairs, phases, lambdas, args.physics, args.robot, feedforward=args.feedforward
    )
    total = sum(t.runs for t in tasks)
    t0 = time.perf_counter()
    with Progress(transient=False) as progress:
        bar = progress.add_task(f"{total} runs", total=total)
        results = run_tasks(
            tasks, args.jobs, args.cluster, done=lambda r: progress.advance(bar, r.task.runs)
        )
    paths, rows = write_all(Path(args.out), results, time.perf_counter() - t0)
    for name, path in paths.items():
        print(f"{name}: {path}")
    bad = sum(bool(failures(r)) for r in rows)
    sweep = sweep_failures(rows)
    print(f"{len(rows) - bad} of {len(rows)} runs pass" + "".join(f"; {s}" for s in sweep))
    if bad or sweep:
        error_line(f"certify: {bad} of {len(rows)} runs fail (see {paths['markdown']})")
        return EXIT_INVALID
    return EXIT_OK


def _add_certify(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Parser of ``certify``."""
    p = subparsers.add_parser(
        "certify",
        help="sweep every transition of some gaits and judge each run",
        description="Every ordered pair (each GAIT into and out of each --against gait; "
        "every library pair when no GAIT is given) x trigger phase x lambda, headless. "
        "Writes certify.csv, certify.md and certify_heatmap.png into --out; exit 0 only "
        "if every run passes (pass rule in certify.md), 1 otherwise.",
    )
    p.add_argument("gaits", nargs="*", metavar="GAIT", help="library gait name or YAML path")
    p.add_argument(
        "--against",
        nargs="+",
        metavar="GAIT",
        default=None,
        help="the gaits to pair with: 'library' (default) and/or names or YAML paths",
    )
    when = p.add_mutually_exclusive_group()
    when.add_argument(
        "--phases",
        type=_positive_int,
        default=None,
        help="this many evenly spaced trigger phases (default 24; 6 with --physics)",
    )
    when.add_argument(
        "--at",
        type=_fractions,
        default=None,
        metavar="P,P,...",
        help="trigger phases, fractions of the source cycle in [0, 1)",
    )
    p.add_argument(
        "--lambda",
        dest="lambdas",
        type=_lambdas,
        default=None,
        metavar="L,L,...",
        help=f"Kuramoto gains (default {_lambdas_text(False)}; {_lambdas_text(True)} with "
        "--physics)",
    )
    p.add_argument("--physics", action="store_true", help="MuJoCo runs")
    p.add_argument(
        "--feedforward",
        choices=FEEDFORWARD_CHOICES,
        default=DEFAULT_FEEDFORWARD,
        help="the CPG's feedforward distance rule (as gaitstudio run --feedforward)",
    )
    p.add_argument(
        "--jobs",
        type=_positive_int,
        default=DEFAULT_JOBS,
        help=f"worker processes (default {DEFAULT_JOBS})",
    )
    p.add_argument(
        "--cluster",
        default=None,
        metavar="ADDRESS|local",
        help="run on Dask: 'local' starts a LocalCluster of --jobs workers, an address "
        "(tcp://host:port) connects to a scheduler (pip install 'gaitstudio[cluster]')",
    )
    p.add_argument(
        "--robot", default=DEFAULT_ROBOT, help="robot name in robots/, folder or robot.yaml"
    )
    p.add_argument("--out", default="certify", help="output folder (default ./certify)")
    p.set_defaults(func=_cmd_certify)
