"""Wall time of ``gaitstudio synthesize`` on Daisy (issue 26: under 5 s per
single failed leg on one core).

Usage: ``.venv/bin/python benchmarks/bench_synthesize.py [--pairs] [--repeat 1]``

For each single failed leg (and, with ``--pairs``, each pair) it runs
:func:`gaitstudio.studio.synthesis.synthesize` ``--repeat`` times in this process
(one core) and prints one JSON object: per case the median seconds, the
gait (or the refusal), its period, speed and margins; the wave gait's speed
measured the same way (the issue's floor); and the single-leg median and
maximum.
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
import time

from gaitstudio.gait.files import load_library
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.studio.synthesis import SynthesisError, SynthesisParams, _check_run, synthesize


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--pairs", action="store_true", help="also every pair of failed legs")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    robot = Robot(load_robot_spec("daisy"))
    synthesize(robot, ["1"])  # compiled kernels and caches warm
    cases = [(leg,) for leg in robot.leg_names]
    if args.pairs:
        cases += list(itertools.combinations(robot.leg_names, 2))
    out: dict[str, object] = {}
    singles: list[float] = []
    for failed in cases:
        times, row = [], {}
        for _ in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            try:
                s = synthesize(robot, list(failed))
                row = {
                    "gait": s.gait.name, "order": list(s.order), "period_s": s.period_s,
                    "speed_mps": round(s.speed_mps, 4), "min_margin_m": round(s.min_margin_m, 4),
                    "candidates": s.candidates, "entry_failure": s.entry_failure or None,
                }  # fmt: skip
            except SynthesisError as exc:
                row = {"refused": str(exc)[:160]}
            times.append(time.perf_counter() - t0)
        row["seconds_median"] = round(statistics.median(times), 3)
        if len(failed) == 1:
            singles.append(row["seconds_median"])  # type: ignore[arg-type]
        out[",".join(failed)] = row
    wave = load_library()["wave"]
    _, _, wave_speed = _check_run(robot, wave, SynthesisParams(), 0.001)
    print(
        json.dumps(
            {
                "cases": out,
                "wave_speed_mps": round(wave_speed, 4),
                "single_leg_seconds_median": round(statistics.median(singles), 3),
                "single_leg_seconds_max": round(max(singles), 3),
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
