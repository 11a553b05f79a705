"""Transition predictions (issue 25): how long one takes, and how far a
kinematic prediction is from what MuJoCo then does.

Usage: ``.venv/bin/python benchmarks/bench_prediction.py [--at-cycles 1.3]``

For each of the 20 ordered pairs among tripod, wave, tetrapod, quadruped
and hind: a physics run of the source gait to ``--at-cycles`` source cycles,
a copy of its controller predicted kinematically
(:func:`gaitstudio.studio.transition_preview.predict_transition`, timed), then the
same transition requested in the physics run and run until it couples (or
the prediction's horizon). Prints one JSON object: per pair the predicted
and measured least margin (the controller's stance margin, as the panel
shows) and coupling time, and the medians of the differences and of the
prediction time.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import statistics
import time

from gaitstudio.gait.files import load_library
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.sim.runner import RunConfig, RunLoop
from gaitstudio.studio.transition_preview import HORIZON_PERIODS, predict_transition


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--at-cycles", type=float, default=1.3)
    args = ap.parse_args()
    robot = Robot(load_robot_spec("daisy"))
    lib = load_library()
    names = ["tripod", "wave", "tetrapod", "quadruped", "hind"]
    rows: dict[str, object] = {}
    d_margin, d_coupled, seconds = [], [], []
    for a, b in itertools.permutations(names, 2):
        src, dst = lib[a], lib[b]
        at = args.at_cycles * src.period_s
        ttime = dst.period_s / dst.num_keyframes
        duration = at + ttime + HORIZON_PERIODS * dst.period_s + 1.0
        config = RunConfig(gait=a, to=b, at_s=at, duration_s=duration, physics=True,
                           stop_after_coupled_s=0.01)  # fmt: skip
        loop = RunLoop(config, robot, (src, dst), None)
        loop.advance(round(at / config.dt_s))  # the request is the next tick's
        twin = copy.deepcopy(loop.controller, memo={id(robot): robot})
        t0 = time.perf_counter()
        # the very request the run makes (its default time: the controller's)
        predicted = predict_transition(twin, dst, config.transition_time_s, None)
        seconds.append(time.perf_counter() - t0)
        loop.advance()
        measured = loop.result().transition
        assert measured is not None
        row = {
            "predicted_margin_cm": round(100 * predicted.min_margin_m, 2),
            "measured_margin_cm": round(100 * measured.min_margin_m, 2),
            "predicted_coupled_s": predicted.coupled_after_s,
            "measured_coupled_s": measured.coupled_after_s,
            "fell": loop.fell,
        }
        rows[f"{a}->{b}"] = row
        d_margin.append(abs(predicted.min_margin_m - measured.min_margin_m) * 100)
        if predicted.coupled_after_s is not None and measured.coupled_after_s is not None:
            d_coupled.append(abs(predicted.coupled_after_s - measured.coupled_after_s))
    print(json.dumps({
        "pairs": rows,
        "margin_abs_diff_cm_median": round(statistics.median(d_margin), 2),
        "margin_abs_diff_cm_max": round(max(d_margin), 2),
        "coupled_abs_diff_s_median": round(statistics.median(d_coupled), 3) if d_coupled else None,
        "coupled_abs_diff_s_max": round(max(d_coupled), 3) if d_coupled else None,
        "both_coupled": len(d_coupled),
        "prediction_s_median": round(statistics.median(seconds), 3),
        "prediction_s_max": round(max(seconds), 3),
    }, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
