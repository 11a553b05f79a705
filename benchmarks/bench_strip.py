"""The safe-switch strip (issue 25): how long 24 moments take, and how far
its 4 ms predictions are from the controller's 1 ms.

Usage: ``.venv/bin/python benchmarks/bench_strip.py [--pairs all|walking]
[--check 6] [--seed 1] [--one-ms]``

For each ordered pair of library gaits: a kinematic walk of the source to
1.3 cycles, then :func:`gaitstudio.studio.switch_strip.predict_strip` of the
destination on a copy, timed as the app makes it (its best moments checked
at 1 ms) and without the check (``check_dt_s=None``), in the same process;
with ``--one-ms`` also the whole strip at 1 ms. Then
``--check`` random moments per pair (1 to 2 source cycles in): the
prediction at 4 ms beside the one at 1 ms from the same state. Prints one
JSON object: per pair the strip's seconds, best moment and safe count; the
median and max seconds; how many checks agreed (within 0.3 cm of least
margin, 0.5 % of stoppage, 0.05 s of coupling, the same liftoffs) and the
ones that did not.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import random
import statistics
import time
from typing import Any

from gaitstudio.gait.files import load_library
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.sim.runner import RunConfig, RunLoop
from gaitstudio.studio.switch_strip import predict_strip
from gaitstudio.studio.transition_preview import TransitionPrediction, predict_transition

WALKING = ("tripod", "wave", "tetrapod", "quadruped", "hind")


def _copy(controller: Any) -> Any:
    """A copy of ``controller`` sharing its robot (a fresh memo each time:
    one reused hands back the objects of an earlier copy)."""
    return copy.deepcopy(controller, memo={id(controller.robot): controller.robot})


def _walked(robot: Robot, src: Any, at_s: float) -> Any:
    loop = RunLoop(RunConfig(gait=src.name, duration_s=at_s + 1.0), robot, (src, None), None)
    loop.advance(round(at_s / loop.config.dt_s))
    return loop.controller


def _agree(a: TransitionPrediction, b: TransitionPrediction) -> bool:
    ca, cb = a.coupled_after_s, b.coupled_after_s
    same_coupling = (ca is None) == (cb is None) and (ca is None or abs(ca - cb) <= 0.05)  # type: ignore[operator]
    return (
        abs(a.min_margin_m - b.min_margin_m) <= 0.003
        and abs(a.stoppage_pct - b.stoppage_pct) <= 0.5
        and a.liftoffs == b.liftoffs
        and same_coupling
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--pairs", choices=("all", "walking"), default="all")
    ap.add_argument("--check", type=int, default=6, help="random moments per pair")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--one-ms", action="store_true", help="also time each strip at 1 ms")
    args = ap.parse_args()
    robot = Robot(load_robot_spec("daisy"))
    lib = load_library()
    names = sorted(lib) if args.pairs == "all" else list(WALKING)
    rng = random.Random(args.seed)
    rows: dict[str, Any] = {}
    seconds, unchecked, seconds_1ms, checks, disagree = [], [], [], 0, []
    best_moved, checks_run = 0, []
    for a, b in itertools.permutations(names, 2):
        src, dst = lib[a], lib[b]
        ttime = dst.period_s / dst.num_keyframes
        live = _walked(robot, src, 1.3 * src.period_s)
        t0 = time.perf_counter()
        strip = predict_strip(_copy(live), dst, ttime, None)
        seconds.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        plain = predict_strip(_copy(live), dst, ttime, None, check_dt_s=None)
        unchecked.append(time.perf_counter() - t0)
        best_moved += strip.best() != plain.best()
        checks_run.append(len(strip.checked))
        row: dict[str, Any] = {
            "seconds": round(seconds[-1], 3),
            "seconds_unchecked": round(unchecked[-1], 3),
            "best": strip.best(),
            "best_unchecked": plain.best(),
            "checks_run": len(strip.checked),
            "safe": sum(strip.safe(i) for i in range(len(strip.moments_s))),
        }
        if args.one_ms:
            t0 = time.perf_counter()
            predict_strip(_copy(live), dst, ttime, None, dt_s=0.001)
            seconds_1ms.append(time.perf_counter() - t0)
            row["seconds_1ms"] = round(seconds_1ms[-1], 3)
        rows[f"{a}->{b}"] = row
        for _ in range(args.check):
            at = rng.uniform(1.0, 2.0) * src.period_s
            state = _walked(robot, src, at)
            one = predict_transition(_copy(state), dst, ttime, None)
            four = predict_transition(_copy(state), dst, ttime, None, dt_s=0.004)
            checks += 1
            if not _agree(one, four):
                disagree.append({
                    "pair": f"{a}->{b}", "at_s": round(at, 3),
                    "1ms": [round(100 * one.min_margin_m, 2), round(one.stoppage_pct, 2),
                            one.liftoffs, one.coupled_after_s],
                    "4ms": [round(100 * four.min_margin_m, 2), round(four.stoppage_pct, 2),
                            four.liftoffs, four.coupled_after_s],
                })  # fmt: skip
    out: dict[str, Any] = {
        "pairs": rows,
        "strip_s_median": round(statistics.median(seconds), 3),
        "strip_s_max": round(max(seconds), 3),
        "strips_under_1s": sum(s < 1.0 for s in seconds),
        "strips": len(seconds),
        "unchecked_s_median": round(statistics.median(unchecked), 3),
        "unchecked_s_max": round(max(unchecked), 3),
        "unchecked_under_1s": sum(s < 1.0 for s in unchecked),
        "checks_run": sum(checks_run),
        "best_moved_by_the_check": best_moved,
        "checks": checks,
        "checks_agreeing": checks - len(disagree),
        "disagreeing": disagree,
    }
    if seconds_1ms:
        out["strip_1ms_s_median"] = round(statistics.median(seconds_1ms), 3)
        out["strip_1ms_s_max"] = round(max(seconds_1ms), 3)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
