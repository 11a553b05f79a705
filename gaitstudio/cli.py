"""The ``gaitstudio`` command line.

Subcommands (contracts in DESIGN.md, "Command line"):

- ``validate FILE... [--robot NAME]``: exit 0 if every file is a valid gait
  (for that robot), else one message per bad file on stderr and exit 1.
- ``run``: a headless run; ``--json`` prints DESIGN.md's JSON object.
- ``serve``: the web app.
- ``tables``: the paper's Tables I-III side by side with its numbers.
- ``certify``: every transition of some gaits swept and judged
  (:mod:`gaitstudio.paper.certify`).
- ``synthesize``: a stable gait for the legs that still work
  (:mod:`gaitstudio.studio.synthesis`).

Adding a subcommand: write ``_add_<name>(subparsers)`` that builds its
parser and sets ``func=_cmd_<name>``, write ``_cmd_<name>(args) -> int``,
and append ``_add_<name>`` to :data:`_SUBCOMMANDS`. Heavy imports (viser,
mujoco, the robot model) go inside ``_cmd_<name>`` so that ``validate`` and
``--help`` stay fast.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from gaitstudio.cli_certify import _add_certify
from gaitstudio.cli_common import (
    EXIT_INVALID,
    EXIT_OK,
    EXIT_USAGE,
    error_line,
    robot_leg_names,
)
from gaitstudio.cli_synthesize import _add_synthesize
from gaitstudio.defaults import (
    DEFAULT_AT_S,
    DEFAULT_DT_S,
    DEFAULT_DURATION_S,
    DEFAULT_FEEDFORWARD,
    DEFAULT_GAIT,
    DEFAULT_HOST,
    DEFAULT_JOBS,
    DEFAULT_LAMBDA,
    DEFAULT_PORT,
    DEFAULT_ROBOT,
    FEEDFORWARD_CHOICES,
)
from gaitstudio.errors import GaitstudioError


def _validate_one(path: str, legs: Sequence[str] | None) -> str | tuple[str, ...]:
    """The warnings of a valid gait (``editor_check.gait_warnings``: e.g. a
    part of the cycle with fewer than 3 feet down), or the one-line message
    when ``path`` is not a valid gait (for ``legs``)."""
    from gaitstudio.gait.files import load_gait
    from gaitstudio.studio.editor_check import gait_warnings

    try:
        return gait_warnings(load_gait(path, legs=legs))
    except GaitstudioError as exc:
        return str(exc)
    except Exception as exc:  # never a traceback on the command line
        return f"{path}: unexpected error ({type(exc).__name__}: {exc})"


def _cmd_validate(args: argparse.Namespace) -> int:
    """``gaitstudio validate``: check gait files; exit 0 or 1."""
    legs: tuple[str, ...] | None = None
    if args.robot is not None:
        try:
            legs = robot_leg_names(args.robot)
        except GaitstudioError as exc:
            error_line(f"robot {args.robot}: {exc}")
            return EXIT_INVALID
        except Exception as exc:
            error_line(f"robot {args.robot}: cannot load ({type(exc).__name__}: {exc})")
            return EXIT_INVALID
    bad = 0
    for path in args.files:
        outcome = _validate_one(path, legs)
        if isinstance(outcome, tuple):
            if not args.quiet:
                print(f"{path}: ok")
                for warning in outcome:  # valid all the same (exit 0)
                    print(f"{path}: warning: {warning}")
        else:
            bad += 1
            error_line(outcome)
    return EXIT_INVALID if bad else EXIT_OK


def _add_validate(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Parser of ``validate``."""
    parser = subparsers.add_parser(
        "validate",
        help="check gait files",
        description="Check gait YAML files. Exit 0 if all are valid, else print one "
        "message per bad file on stderr and exit 1. A valid gait that cannot stand "
        "statically somewhere (fewer than 3 feet down) or barely moves gets warning "
        "lines; it is still valid.",
    )
    parser.add_argument("files", nargs="+", metavar="FILE", help="gait YAML files")
    parser.add_argument(
        "--robot",
        default=None,
        metavar="NAME",
        help="also check the legs against this robot (name in robots/, folder or robot.yaml)",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing for good files")
    parser.set_defaults(func=_cmd_validate)


def _check_inputs(robot: str, *gaits: str | None) -> None:
    """Read the robot description and the gaits before the heavy imports
    (MuJoCo, Pinocchio, viser, numba: seconds and ~300 MB), so that a
    refused file costs a fraction of a second.

    Raises:
        GaitstudioError: the first refused input (one line, as ``main`` prints it).
    """
    from gaitstudio.gait.files import resolve_gait
    from gaitstudio.robot.spec import load_robot_spec

    legs = load_robot_spec(robot).leg_names
    for gait in gaits:
        if gait is not None:
            resolve_gait(gait, legs=legs)


def _cmd_run(args: argparse.Namespace) -> int:
    """``gaitstudio run``: one headless run; ``--json`` prints the contract."""
    import json

    from gaitstudio.sim.run_result import RunConfig  # (light: refuses bad flags at once)

    config = RunConfig(
        robot=args.robot,
        gait=args.gait,
        to=args.to,
        at_s=args.at,
        transition_time_s=args.transition_time,
        duration_s=args.duration,
        dt_s=args.dt,
        lam=args.lam,
        physics=args.physics,
        seed=args.seed,
        stop_after_coupled_s=args.stop_after_coupled,
        feedforward=args.feedforward,
    )
    _check_inputs(args.robot, args.gait, args.to)

    from gaitstudio.sim.runner import run

    result = run(config)
    data = result.as_json_dict()
    if args.json:
        print(json.dumps(data))
        return EXIT_OK
    print(f"{data['robot']}: {data['gait']}" + (f" -> {data['to']}" if data["to"] else ""))
    pushed = "" if data["seed"] is None else f", start pushed (seed {data['seed']})"
    print(f"  mode {data['mode']}{pushed}, {data['duration_s']} s at dt {data['dt_s']} s")
    print(f"  lambda {data['lambda']}, distance {data['distance_m']} m, fell {data['fell']}")
    print(f"  unstable ticks {data['unstable_steps']}")
    print(f"  min stability margin {data['min_stability_margin_m']} m")
    if data["transition"] is not None:
        print(f"  transition {data['transition']}")
    print(f"  search {data['search']}")
    times = {k: v for k, v in data["step_time_us"].items() if k != "ticks_timed"}  # type: ignore[attr-defined]
    st = result.step_times
    note = "" if st.timed >= st.ticks else (
        f" (the {st.timed} of {st.ticks} ticks run one by one;"
        " the rest ran compiled with the physics)"
    )  # fmt: skip
    print(f"  controller tick [us] {times}{note}")
    return EXIT_OK


def _add_run(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Parser of ``run``."""
    p = subparsers.add_parser(
        "run",
        help="a headless run (kinematic or physics) -> metrics",
        description="Run the controller headless and report distance, stability, "
        "transition and search metrics.",
    )
    p.add_argument(
        "--robot", default=DEFAULT_ROBOT, help="robot name in robots/, folder or robot.yaml"
    )
    p.add_argument("--gait", default=DEFAULT_GAIT, help="library gait name or YAML path")
    p.add_argument("--to", default=None, help="destination gait of a transition")
    p.add_argument("--at", type=float, default=DEFAULT_AT_S, help="transition request time [s]")
    p.add_argument(
        "--transition-time",
        type=float,
        default=None,
        help="requested transition duration [s] (default: period / keyframes of --to, "
        "or longer when the body has farther to go at its top speed)",
    )
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, help="run length [s]")
    p.add_argument(
        "--lambda", dest="lam", type=float, default=DEFAULT_LAMBDA, help="Kuramoto gain [rad/s]"
    )
    p.add_argument("--dt", type=float, default=DEFAULT_DT_S, help="control tick [s]")
    p.add_argument("--physics", action="store_true", help="run in MuJoCo")
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help="with --physics: push the settled robot at the start with a random velocity "
        "drawn from this seed (PhysicsParams.push_*; default: no push)",
    )
    p.add_argument(
        "--stop-after-coupled",
        type=float,
        default=None,
        metavar="S",
        help="end the run S seconds after the legs couple to --to (as certify runs do)",
    )
    p.add_argument(
        "--feedforward",
        choices=FEEDFORWARD_CHOICES,
        default=DEFAULT_FEEDFORWARD,
        help="the CPG's feedforward distance: forward (default; a leg only moves forward) "
        "or signed (the paper's (kappa - theta) / P: a leg just ahead of its target waits)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_run)


def _cmd_tables(args: argparse.Namespace) -> int:
    """``gaitstudio tables``: reproduce Tables I-III with a progress bar."""
    from pathlib import Path

    from rich.progress import Progress

    from gaitstudio.paper.tables import TablesConfig, count_runs, make_tables, plan

    cfg = TablesConfig(
        out=Path(args.out), physics=args.physics, reduced=args.reduced, jobs=args.jobs
    )
    total = count_runs(plan(cfg)) + (0 if cfg.reduced else 1)
    with Progress(transient=False) as progress:
        task = progress.add_task("runs", total=total)
        written = make_tables(cfg, tick=lambda: progress.advance(task))
        progress.update(task, completed=total)
    for name, path in written.items():
        print(f"{name}: {path}")
    return EXIT_OK


def _add_tables(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Parser of ``tables``."""
    p = subparsers.add_parser(
        "tables",
        help="reproduce the paper's Tables I-III and search statistics",
        description="Run the paper's transitions headless and write CSV, Markdown and "
        "the Fig. 6 analogue, side by side with the paper's numbers.",
    )
    p.add_argument("--out", default="docs/results", help="output folder")
    p.add_argument("--physics", action="store_true", help="use MuJoCo runs")
    p.add_argument(
        "--reduced", action="store_true", help="two transitions, one lambda (quick check)"
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=DEFAULT_JOBS,
        help=f"worker processes (default {DEFAULT_JOBS})",
    )
    p.set_defaults(func=_cmd_tables)


def _cmd_serve(args: argparse.Namespace) -> int:
    """``gaitstudio serve``: the web app."""
    _check_inputs(args.robot, args.gait)
    from gaitstudio.serve import serve

    return int(
        serve(
            robot=args.robot,
            gait=args.gait,
            host=args.host,
            port=args.port,
            mode=args.mode,
            control_dt_s=args.dt,
            allow_origins=tuple(args.allow_origin),
        )
    )


def _origin(text: str) -> str:
    """An ``--allow-origin`` value, checked (argparse: exit 2 when bad)."""
    from gaitstudio.web_guard import parse_origin

    try:
        parse_origin(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def _add_serve(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Parser of ``serve``."""
    p = subparsers.add_parser(
        "serve",
        help="start the web app",
        description="Start the Viser web app with the robot walking in a background "
        "simulation. Binds to 127.0.0.1 unless --host says otherwise. Only the app's own "
        "pages (its host and port) may open its websocket; a page of another site is "
        "refused at the handshake (403). Programs that send no Origin header (scripts "
        "on this machine; browsers always send one) are let in.",
    )
    p.add_argument(
        "--robot", default=DEFAULT_ROBOT, help="robot name in robots/, folder or robot.yaml"
    )
    p.add_argument("--gait", default=DEFAULT_GAIT, help="library gait name or YAML path")
    p.add_argument("--host", default=DEFAULT_HOST, help="address to bind")
    p.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help="port (the next free one if taken)"
    )
    p.add_argument(
        "--mode",
        choices=("physics", "kinematic"),
        default="physics",
        help="start in MuJoCo physics (default) or kinematic mode (the Simulation panel "
        "switches between them)",
    )
    p.add_argument(
        "--dt",
        type=float,
        default=DEFAULT_DT_S,
        help="control tick [s], a whole multiple of the 1 ms physics step "
        f"(default {DEFAULT_DT_S:g}; "
        "0.005 is Daisy's 200 Hz feedback rate)",
    )
    p.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        type=_origin,
        metavar="ORIGIN",
        help="also let pages of this origin connect, e.g. https://studio.example.org when "
        "a proxy serves the app there (repeatable)",
    )
    p.set_defaults(func=_cmd_serve)


_SUBCOMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [  # type: ignore[type-arg]
    _add_validate,
    _add_run,
    _add_serve,
    _add_tables,
    _add_certify,
    _add_synthesize,
]
"""Functions adding one subparser each, in ``--help`` order."""


def _build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="gaitstudio",
        description="Design keyframe-CPG gaits for legged robots and switch between them live.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in _SUBCOMMANDS:
        add(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = _build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        return 130
    except GaitstudioError as exc:
        error_line(str(exc))
        return EXIT_INVALID
