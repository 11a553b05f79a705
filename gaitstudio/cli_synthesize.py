"""``gaitstudio synthesize`` on the command line (the search itself:
:mod:`gaitstudio.studio.synthesis`; registered by :mod:`gaitstudio.cli`).

``--robot R --failed LEG [--failed LEG ...] [--period S] [--out FILE]
[--force] [--json]``: writes the gait YAML (format v1) to ``--out`` (default:
the user's gait folder, where ``run --gait NAME`` and the app's library find
it) and prints where, or with ``--json`` one object: ``gait, file,
min_margin_m, speed_mps, period_s, candidates, seconds`` (and ``failed``,
``order``, ``preview_margin_m``, ``check_margin_m``; ``min_margin_m`` is
the least of those two). When no statically stable gait exists it
says why on stderr, exits 1 and writes nothing (``--json`` also prints
``{"gait": null, "file": null, "error": ...}``).
"""

from __future__ import annotations

import argparse
import json
import sys

from gaitstudio.defaults import DEFAULT_ROBOT


def _period(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"must be > 0 seconds, got {text!r}")
    return value


def _cmd_synthesize(args: argparse.Namespace) -> int:
    from pathlib import Path

    from gaitstudio.gait.files import save_gait, user_gaits_dir
    from gaitstudio.robot.model import Robot, load_robot_spec
    from gaitstudio.studio.synthesis import SynthesisError, synthesize

    robot = Robot(load_robot_spec(args.robot))
    try:
        result = synthesize(robot, tuple(args.failed), period_s=args.period)
    except SynthesisError as exc:
        if args.json:
            print(json.dumps({"gait": None, "file": None, "error": str(exc)}))
        print(f"gaitstudio synthesize: {exc}", file=sys.stderr)
        return 1
    out = Path(args.out) if args.out else user_gaits_dir() / f"{result.gait.name}.yaml"
    if out.exists() and not args.force:
        print(f"gaitstudio synthesize: {out} exists; --force replaces it", file=sys.stderr)
        return 1
    out.parent.mkdir(parents=True, exist_ok=True)
    path = save_gait(result.gait, out, overwrite=True)
    if args.json:
        print(
            json.dumps(
                {
                    "gait": result.gait.name,
                    "file": str(path),
                    "min_margin_m": result.min_margin_m,
                    "speed_mps": result.speed_mps,
                    "period_s": result.period_s,
                    "candidates": result.candidates,
                    "seconds": result.seconds,
                    "failed": list(result.failed),
                    "order": list(result.order),
                    "preview_margin_m": result.preview_margin_m,
                    "check_margin_m": result.check_margin_m,
                    "entry_failure": result.entry_failure or None,
                }
            )
        )
    else:
        print(
            f"{result.gait.name}: legs {' -> '.join(result.order)} one at a time, period "
            f"{result.period_s:g} s, {result.speed_mps:.3f} m/s, least margin "
            f"{100 * result.check_margin_m:.1f} cm in the controller's run "
            f"({result.candidates} candidates, {result.seconds:.1f} s) -> {path}"
        )
    if result.entry_failure:
        print(
            f"gaitstudio synthesize: warning: no candidate's transition passed: "
            f"{result.entry_failure}",
            file=sys.stderr,
        )
    return 0


def _add_synthesize(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Parser of ``synthesize``."""
    p = subparsers.add_parser(
        "synthesize",
        help="a statically stable gait for the legs that still work",
        description="Hold the failed legs raised (pi/2) and search the working legs' "
        "one-at-a-time gaits (every swing order, keyframe spacings) for the fastest that "
        "keeps the COM 3 cm inside the support, judged by the stability preview and a "
        "kinematic run of the controller. Exit 1, writing nothing, when none exists.",
    )
    p.add_argument("--robot", default=DEFAULT_ROBOT, help="robot name, folder or robot.yaml")
    p.add_argument(
        "--failed", action="append", required=True, metavar="LEG",
        help="a failed leg's name (repeatable)",
    )  # fmt: skip
    p.add_argument("--period", type=_period, default=None, help="fix the period [s]")
    p.add_argument(
        "--out", default=None, help="gait file to write (default: the user's gait folder)"
    )
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_synthesize)


__all__ = ["_add_synthesize"]
