"""Speed of the stable-arrangement search for a six-legged robot.

Usage: ``.venv/bin/python benchmarks/bench_stability.py [--repeats 5000]``

Prints one JSON object with the median, p99 and minimum call time [us] of

- ``fast_path``: ``search_arrangement`` when updating all legs is stable
  (one margin of the predicted state; the common case during walking);
- ``early``: the all-enabled state is unstable and a 5-leg mask is chosen
  (a leg about to lift is held down), which needs the vectorised batch;
- ``full_batch``: the worst case, no arrangement is stable, all 64 masks are
  evaluated and the fallback is returned;
- ``batch_margins_64``: ``batch_margins`` on 64 general configurations;
- ``stability_margin``: one exact margin of six points.

Each call is timed on its own with ``time.perf_counter_ns``; the machine is
shared, so the minimum shows the undisturbed cost and p99 the jitter.
Targets (issue 3): fast path <= 15 us, full batch <= 80 us.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import numpy as np

from gaitstudio.control.arrangement import search_arrangement
from gaitstudio.geometry.stability import batch_margins, stability_margin

# Daisy-like feet in the body frame [m]: front, middle, rear pairs (left, right).
FEET_XY = np.array(
    [[0.33, 0.22], [0.33, -0.22], [0.0, 0.35], [0.0, -0.35], [-0.33, 0.22], [-0.33, -0.22]]
)
TRIPOD_A = np.array([True, False, False, True, True, False])


def _time_us(call: Callable[[], object], repeats: int) -> dict[str, float]:
    """Median, p99 and min [us] of ``repeats`` single calls (after warm-up)."""
    for _ in range(200):
        call()
    samples = np.empty(repeats)
    clock = time.perf_counter_ns
    for i in range(repeats):
        t0 = clock()
        call()
        samples[i] = clock() - t0
    samples /= 1000.0
    return {
        "median_us": round(float(np.median(samples)), 2),
        "p99_us": round(float(np.percentile(samples, 99)), 2),
        "min_us": round(float(samples.min()), 2),
    }


def _cases() -> dict[str, Callable[[], object]]:
    """The timed calls."""
    now = FEET_XY
    nxt = now + np.array([-0.002, 0.0])  # stance feet move back, one 1 ms step
    grounded = np.ones(6, dtype=bool)
    tripod_next = ~TRIPOD_A  # tripod A lifts off
    delta = np.full((6, 2), 1e-4)
    swing = np.zeros(6, dtype=bool)
    com = np.array([0.0, 0.0])

    # leg 5 (rear left) about to lift while the COM sits behind-left:
    # all-enabled leaves the polygon, holding leg 5 down is stable.
    one_lifts = grounded.copy()
    one_lifts[4] = False
    com_rear = np.array([-0.2, 0.15])

    rng = np.random.default_rng(0)
    feet_b = FEET_XY + rng.normal(0.0, 0.02, (64, 6, 2))
    grounded_b = rng.random((64, 6)) < 0.8
    com_b = rng.normal(0.0, 0.05, (64, 2))

    return {
        "fast_path": lambda: search_arrangement(now, nxt, grounded, tripod_next, com, delta, swing),
        "early": lambda: search_arrangement(now, nxt, grounded, one_lifts, com_rear, delta, swing),
        "full_batch": lambda: search_arrangement(
            now, nxt, grounded, tripod_next, com, delta, swing, margin_m=1.0
        ),
        "batch_margins_64": lambda: batch_margins(feet_b, grounded_b, com_b),
        "stability_margin": lambda: stability_margin(now, com),
    }


def main() -> None:
    """Run the benchmarks and print JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5000)
    args = parser.parse_args()
    cases = _cases()
    checks = {
        "fast_path_checked": cases["fast_path"]().checked,  # type: ignore[attr-defined]
        "early_checked": cases["early"]().checked,  # type: ignore[attr-defined]
        "full_batch_checked": cases["full_batch"]().checked,  # type: ignore[attr-defined]
    }
    out: dict[str, object] = {name: _time_us(call, args.repeats) for name, call in cases.items()}
    out.update(checks)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
