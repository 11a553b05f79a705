"""The ``gaitstudio`` command line.

Subcommands (contracts in DESIGN.md, "Command line"):

- ``validate FILE... [--robot NAME]``: exit 0 if every file is a valid gait
  (for that robot), else one message per bad file on stderr and exit 1.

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

from gaitstudio.errors import GaitstudioError

EXIT_OK = 0
"""Every input was fine."""
EXIT_INVALID = 1
"""At least one input was refused (one message per input on stderr)."""
EXIT_USAGE = 2
"""Bad command line (argparse's own code)."""


def _error(message: str) -> None:
    """Print one error line on stderr."""
    print(message, file=sys.stderr)


def _robot_leg_names(robot: str) -> tuple[str, ...] | None:
    """Leg names of a robot (name in ``robots/``, folder or robot.yaml).

    Returns None (after a note on stderr) when this installation has no
    robot support (``gaitstudio.robot.load_robot_spec`` missing).

    Raises:
        GaitstudioError: the robot cannot be loaded.
    """
    try:
        from gaitstudio.robot import load_robot_spec  # lazy: robot.py is heavy
    except ImportError as exc:
        if exc.name != "gaitstudio.robot":
            raise
        _error(f"note: robot descriptions unavailable; --robot {robot} not checked")
        return None
    spec = load_robot_spec(robot)
    return tuple(str(leg.name) for leg in spec.legs)


def _validate_one(path: str, legs: Sequence[str] | None) -> str | None:
    """None if ``path`` is a valid gait (for ``legs``), else the one-line message."""
    from gaitstudio.gait import load_gait

    try:
        load_gait(path, legs=legs)
    except GaitstudioError as exc:
        return str(exc)
    except Exception as exc:  # never a traceback on the command line
        return f"{path}: unexpected error ({type(exc).__name__}: {exc})"
    return None


def _cmd_validate(args: argparse.Namespace) -> int:
    """``gaitstudio validate``: check gait files; exit 0 or 1."""
    legs: tuple[str, ...] | None = None
    if args.robot is not None:
        try:
            legs = _robot_leg_names(args.robot)
        except GaitstudioError as exc:
            _error(f"robot {args.robot}: {exc}")
            return EXIT_INVALID
        except Exception as exc:
            _error(f"robot {args.robot}: cannot load ({type(exc).__name__}: {exc})")
            return EXIT_INVALID
    bad = 0
    for path in args.files:
        message = _validate_one(path, legs)
        if message is None:
            if not args.quiet:
                print(f"{path}: ok")
        else:
            bad += 1
            _error(message)
    return EXIT_INVALID if bad else EXIT_OK


def _add_validate(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Parser of ``validate``."""
    parser = subparsers.add_parser(
        "validate",
        help="check gait files",
        description="Check gait YAML files. Exit 0 if all are valid, else print one "
        "message per bad file on stderr and exit 1.",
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


_SUBCOMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [  # type: ignore[type-arg]
    _add_validate,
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
        _error(str(exc))
        return EXIT_INVALID
