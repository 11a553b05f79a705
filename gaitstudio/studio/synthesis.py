"""A keyframe gait for the legs that still work (``gaitstudio synthesize``).

When legs fail (or are needed as arms), the failed legs are held raised at
:data:`RAISED_PHASE` in every keyframe and the working legs walk a *wave*
family gait: one leg swings between consecutive keyframes while the others
advance through stance, so three or more feet are always down. The search
takes keyframe spacings from the shortest (the fastest gait: stride per
second) up; at each one

1. every swing order of the working legs (``(n - 1)!`` up to rotation) is
   scored by the fast stability preview
   (:func:`gaitstudio.studio.stability_preview.stability_preview`, the controller's
   body translation modelled quasi-statically); those whose least margin is
   ``min_margin_m`` or more go on, the widest ``checks_per_spacing`` first;
2. the controller itself runs them (:func:`gaitstudio.sim.runner.run`,
   kinematic, a coarse 5 ms tick): after the start-up cycle the margin must
   stay ``min_margin_m`` and no supporting foot may leave IK reach; the
   distance over the last whole gait cycle gives the speed;
3. once no longer spacing can be faster (its stride per period is no more
   than the best speed found), the fastest candidate is accepted if a run at
   the controller's own 1 ms tick agrees and a short MuJoCo run (start-up
   included) does not fall; else the next fastest.

It is exhaustive over orders (24 for five legs, 6 for four) and a short
list of spacings, so no optimiser is needed at these sizes. With fewer than
four working legs no leg can swing with three feet down: refused with the
reason, as is a case where no order keeps the COM inside the support.

Times in seconds, margins in metres, speed in m/s.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from gaitstudio.errors import SynthesisError
from gaitstudio.gait.model import FloatArray, Gait
from gaitstudio.robot.model import Robot

RAISED_PHASE = math.pi / 2
"""Phase [rad] of a failed leg in every keyframe: mid-swing, foot at its
highest (the paper's K_Q and K_H raise their freed legs there)."""
MIN_WORKING_LEGS = 4
"""One leg swinging while three stand needs four working legs."""


@dataclass(frozen=True)
class SynthesisParams:
    """What the synthesis searches.

    Attributes:
        min_margin_m: least predicted stability margin [m] a gait must keep
            through its whole cycle (body translation on).
        spacings_s: keyframe spacings [s] tried (period = spacing x working
            legs), shortest first is fastest.
        checks_per_spacing: how many candidates of each spacing (the widest
            preview margins) the controller's check run judges.
        preview_samples: samples per cycle of the fast preview.
        check_cycles: gait cycles of the controller's check run (the first
            is the start-up and is not judged; the speed is the last whole
            cycle's); it runs one period longer for the holds.
        check_dt_s: tick of the check runs that rank the candidates [s].
        verify_dt_s: tick of the run that accepts one (the controller's) [s].
        verify_physics_cycles: gait cycles of the MuJoCo run the accepted
            gait must finish without a fall (start-up included; 0: none).
        entry_from: the library gait a transition into the accepted gait
            must pass ``gaitstudio certify``'s rule from (kinematic, at
            ``entry_dt_s``: no unstable tick, the 5 mm margin, no clamped
            support, no stall of 0.5 s, coupled within 3 periods; "": no
            such check; skipped for a robot the gait does not fit).
        entry_phases: trigger phases of that check (evenly spaced over the
            source's cycle, as ``certify --phases``).
        entry_lambdas: the lambdas of that check.
        entry_dt_s: its tick [s] (coarser than certify's 1 ms, to keep the
            synthesis within seconds: a filter, not the certificate).
    """

    min_margin_m: float = 0.03
    spacings_s: tuple[float, ...] = (0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.8)
    checks_per_spacing: int = 6
    preview_samples: int = 48
    check_cycles: int = 3
    check_dt_s: float = 0.005
    verify_dt_s: float = 0.001
    verify_physics_cycles: float = 2.0
    entry_from: str = "tripod"
    entry_phases: int = 8
    entry_lambdas: tuple[float, ...] = (25.0, 2.0, 0.0)  # (strong coupling fails most)
    entry_dt_s: float = 0.005

    def __post_init__(self) -> None:
        if not self.spacings_s or any(not (s > 0 and math.isfinite(s)) for s in self.spacings_s):
            raise SynthesisError("SynthesisParams.spacings_s: positive, finite seconds")
        if self.checks_per_spacing < 1 or self.check_cycles < 3 or self.preview_samples < 8:
            raise SynthesisError(
                "SynthesisParams: checks_per_spacing >= 1, check_cycles >= 3, preview_samples >= 8"
            )


@dataclass(frozen=True)
class Synthesis:
    """A synthesised gait and how it was found.

    Attributes:
        gait: the gait (failed legs at :data:`RAISED_PHASE`).
        failed: the failed legs' names.
        order: the working legs' swing order.
        min_margin_m: the least of the two predictions below [m].
        preview_margin_m: the fast preview's least margin over the cycle [m].
        check_margin_m: the controller run's least margin after start-up [m].
        speed_mps: forward speed of the controller run after start-up [m/s].
        period_s: the gait's period [s].
        candidates: gaits evaluated (previews and runs).
        seconds: wall time of the synthesis [s].
        rejected: why each better candidate was passed over.
        entry_failure: "" when the transition into the gait from
            ``SynthesisParams.entry_from`` passed certify's rule; else why
            not (no candidate's did: the gait is the fastest that walks).
    """

    gait: Gait
    failed: tuple[str, ...]
    order: tuple[str, ...]
    min_margin_m: float
    preview_margin_m: float
    check_margin_m: float
    speed_mps: float
    period_s: float
    candidates: int
    seconds: float
    rejected: tuple[str, ...] = field(default=())
    entry_failure: str = ""


def wave_keyframes(num_legs: int, order: tuple[int, ...], raised: tuple[int, ...]) -> FloatArray:
    """(M, N) keyframes of the wave family: leg ``order[k]`` lifts at
    keyframe k (phase 0) and lands at k + 1 (pi); the other working legs
    advance pi / (M - 1) per keyframe through stance; ``raised`` legs stay at
    :data:`RAISED_PHASE`. M = len(order) working legs (>= 2)."""
    m = len(order)
    if m < 2 or len(set(order)) != m or set(order) & set(raised):
        raise SynthesisError(f"wave_keyframes: order {order} and raised {raised} must be disjoint")
    if any(not 0 <= i < num_legs for i in (*order, *raised)):
        raise SynthesisError(f"wave_keyframes: leg indices must be in [0, {num_legs})")
    k = np.zeros((m, num_legs))
    k[:, list(raised)] = RAISED_PHASE
    for row in range(m):
        for j, leg in enumerate(order):
            d = (row - j) % m  # keyframes since the leg lifted
            k[row, leg] = 0.0 if d == 0 else math.pi + (d - 1) * math.pi / (m - 1)
    return k


def _orders(working: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Every swing order up to rotation (the first working leg swings first)."""
    first, rest = working[0], working[1:]
    return [(first, *p) for p in itertools.permutations(rest)]


def _name(robot: Robot, failed: tuple[str, ...]) -> str:
    return "without-" + "-".join(failed) if failed else "wave-synth"


def synthesize(
    robot: Robot,
    failed: tuple[str, ...] | list[str],
    period_s: float | None = None,
    params: SynthesisParams | None = None,
) -> Synthesis:
    """The fastest statically stable wave-family gait for ``robot`` with the
    ``failed`` legs raised (names as in the robot's spec); ``period_s`` fixes
    the period instead of searching spacings.

    Raises:
        SynthesisError: unknown or repeated legs, fewer than
            :data:`MIN_WORKING_LEGS` working legs, or no order and spacing
            that keeps the margin (the message says which and by how much).
    """
    from gaitstudio.sim.runner import RunConfig, run
    from gaitstudio.studio.stability_preview import FAST, stability_preview

    p = SynthesisParams() if params is None else params
    start = time.perf_counter()
    names = tuple(robot.leg_names)
    failed_t = tuple(str(x) for x in failed)
    unknown = [x for x in failed_t if x not in names]
    if unknown or len(set(failed_t)) != len(failed_t):
        raise SynthesisError(
            f"--failed {' '.join(failed_t)}: legs must be distinct names of robot "
            f"{robot.spec.name!r} ({', '.join(names)})"
        )
    raised = tuple(names.index(x) for x in failed_t)
    working = tuple(i for i in range(len(names)) if i not in raised)
    if len(working) < MIN_WORKING_LEGS:
        raise SynthesisError(
            f"robot {robot.spec.name!r} with legs {', '.join(failed_t)} failed has "
            f"{len(working)} working legs: a statically stable gait keeps three feet down "
            f"while one swings, so it needs at least {MIN_WORKING_LEGS}"
        )
    if period_s is not None and not (period_s > 0 and math.isfinite(period_s)):
        raise SynthesisError(f"--period {period_s}: expected seconds > 0")
    n, m = len(names), len(working)
    spacings = (period_s / m,) if period_s is not None else tuple(sorted(p.spacings_s))
    count = 0

    def gait_of(order: tuple[int, ...], spacing: float) -> Gait:
        legs = " -> ".join(names[i] for i in order)
        return Gait(
            name=_name(robot, failed_t),
            keyframes=wave_keyframes(n, order, raised),
            period_s=round(spacing * m, 6),
            legs=names,
            description=(
                f"Synthesised by gaitstudio synthesize for robot {robot.spec.name}: legs "
                f"{', '.join(failed_t) or '(none)'} failed and held raised at pi/2; the "
                f"other legs swing one at a time, {legs}, one keyframe each "
                f"({spacing:g} s apart)."
            ),
        )

    def margin(g: Gait) -> float:
        nonlocal count
        count += 1
        pre = stability_preview(robot, g, samples=p.preview_samples, method=FAST)
        return float(pre.min_margin_m)

    orders = _orders(working)
    best: tuple[float, tuple[int, ...], float] | None = None  # the best preview seen
    any_passed = False
    stride = float(robot.spec.stride_length_m)
    rejected: list[str] = []
    ranked: list[tuple[float, float, float, tuple[int, ...], Gait]] = []  # speed, ...

    def say(order: tuple[int, ...], g: Gait, dt: float, check: float, clamped: bool) -> str:
        return (
            f"{' -> '.join(names[i] for i in order)} at {g.period_s:g} s ({dt * 1e3:g} ms "
            f"ticks): run margin {check * 100:.1f} cm{', a foot out of reach' if clamped else ''}"
        )

    entry_failed: list[tuple[tuple[float, float, float, tuple[int, ...], Gait], str]] = []

    def accept(
        c: tuple[float, float, float, tuple[int, ...], Gait], entry_failure: str | None = None
    ) -> Synthesis | None:
        """``c`` if the transition into it from ``entry_from``, a 1 ms run
        and a MuJoCo run agree, else None (said why). ``entry_failure``:
        accept it without the transition, which failed so."""
        nonlocal count
        _speed, _check, mg, order, g = c
        if entry_failure is None:
            failure, runs = _entry_failure(robot, g, p)  # (first: it rejects more, sooner)
            count += runs
            if failure:
                why = f"the transition from {p.entry_from} fails certify's rule ({failure})"
                rejected.append(
                    f"{' -> '.join(names[i] for i in order)} at {g.period_s:g} s: {why}"
                )
                entry_failed.append((c, why))
                return None
        count += 1
        check, clamped, fine_speed = _check_run(robot, g, p, p.verify_dt_s)
        if check < p.min_margin_m or clamped:
            rejected.append(say(order, g, p.verify_dt_s, check, clamped))
            return None
        if p.verify_physics_cycles > 0:
            count += 1
            physics = run(
                RunConfig(
                    gait=g.name, duration_s=p.verify_physics_cycles * g.period_s, physics=True
                ),
                robot=robot,
                gaits=(g, None),
            )
            if physics.fell:
                rejected.append(
                    f"{' -> '.join(names[i] for i in order)} at {g.period_s:g} s: fell in "
                    f"a {p.verify_physics_cycles:g}-cycle MuJoCo run"
                )
                return None
        return Synthesis(
            gait=g,
            failed=failed_t,
            order=tuple(names[i] for i in order),
            min_margin_m=min(mg, check),
            preview_margin_m=mg,
            check_margin_m=check,
            speed_mps=fine_speed,
            period_s=g.period_s,
            candidates=count,
            seconds=time.perf_counter() - start,
            rejected=tuple(rejected),
            entry_failure=entry_failure or "",
        )

    # spacings from the shortest (fastest) up; each one's orders are
    # previewed only when the loop gets there
    for i, sp in enumerate(spacings):
        # 1. the fast preview prunes
        scored = sorted(((margin(gait_of(o, sp)), o, sp) for o in orders), reverse=True)
        if best is None or scored[0] > best:
            best = scored[0]
        passing = [c for c in scored if c[0] >= p.min_margin_m]
        any_passed = any_passed or bool(passing)
        # 2. the controller decides, the widest preview margins first
        for mg, order, spacing in passing[: p.checks_per_spacing]:
            g = gait_of(order, spacing)
            count += 1
            check, clamped, speed = _check_run(robot, g, p, p.check_dt_s)
            if check < p.min_margin_m or clamped:
                rejected.append(say(order, g, p.check_dt_s, check, clamped))
            else:
                ranked.append((speed, check, mg, order, g))
        # 3. accept, fastest first, what no longer spacing can beat (its
        # stride per period is no faster)
        bound = stride / (spacings[i + 1] * m) if i + 1 < len(spacings) else -math.inf
        ranked.sort(key=lambda c: (c[0], c[1]), reverse=True)
        while ranked and ranked[0][0] >= bound:
            found = accept(ranked.pop(0))
            if found is not None:
                return found
    # no gait's transition passed: the fastest that walks, with why not
    for c, why in entry_failed:
        found = accept(c, why)
        if found is not None:
            return found
    if not any_passed:
        assert best is not None
        raise SynthesisError(
            f"no swing order of legs {', '.join(names[i] for i in working)} keeps the COM "
            f"{p.min_margin_m * 100:g} cm inside the support: the best predicted margin is "
            f"{best[0] * 100:.1f} cm (order {' -> '.join(names[i] for i in best[1])}, "
            f"{best[2] * m:g} s period)"
        )
    raise SynthesisError(
        f"no candidate kept {p.min_margin_m * 100:g} cm in the controller's run: "
        + "; ".join(rejected)
    )


def _entry_failure(robot: Robot, gait: Gait, p: SynthesisParams) -> tuple[str, int]:
    """``gaitstudio certify``'s runs from ``p.entry_from`` into ``gait`` at
    ``p.entry_phases`` phases x ``p.entry_lambdas``, until one fails: (its
    failure, "" when none did, and the runs made). No runs when there is no
    ``entry_from``, or it is not in the library or does not fit the robot's
    legs."""
    from gaitstudio.gait.files import load_library
    from gaitstudio.paper.certify import GaitRef, Task, failures, phases_of, run_task

    source = load_library().get(p.entry_from) if p.entry_from else None
    if source is None or source.num_legs != robot.num_legs:
        return "", 0
    src, dst = GaitRef(p.entry_from, source.for_robot(robot.leg_names)), GaitRef(gait.name, gait)
    phases = phases_of(p.entry_phases)
    runs = 0
    for lam in p.entry_lambdas:
        task = Task(src, (dst,), float(lam), phases, False, robot.spec.name, dt_s=p.entry_dt_s)
        for row in run_task(task, robot).rows:
            runs += 1
            why = failures(row)
            if why:
                return f"phase {row.phase:.3g}, lambda {lam:g}: {'; '.join(why)}", runs
    return "", runs


def _check_run(
    robot: Robot, gait: Gait, p: SynthesisParams, dt_s: float
) -> tuple[float, bool, float]:
    """A kinematic controller run of ``gait``: its least margin [m] and
    whether a supporting foot was out of reach after the start-up cycle, and
    its forward speed then [m/s]. A run that falls below ``min_margin_m``
    (or clamps a support foot) after the start-up stops there: it has
    failed (most candidates do, so this halves the search's time)."""
    from gaitstudio.sim.runner import RunConfig, RunLoop

    config = RunConfig(gait=gait.name, duration_s=(p.check_cycles + 1) * gait.period_s, dt_s=dt_s)
    loop = RunLoop(config, robot, (gait, None), None)
    start = math.ceil(gait.period_s / dt_s)  # ticks of the start-up cycle
    chunk = max(1, round(0.05 / dt_s))
    loop.advance(start)
    while loop.k < loop.ticks:
        loop.advance(loop.k + chunk)
        rec = loop.rec
        if np.min(rec.margin[start : loop.k]) < p.min_margin_m or rec.clamped[start : loop.k].any():
            break
    r = loop.result()
    t = r.trace.time_s
    settled = t > gait.period_s
    # from one start of the gait cycle to the next (the clock wraps): the
    # body's sway repeats with the cycle, holds included, and cancels out
    wraps = np.flatnonzero(np.diff(r.trace.clock_s) < 0) + 1
    margin = float(np.min(r.trace.margin_m[settled])) if settled.any() else -math.inf
    clamped = bool(np.any(r.trace.clamped_support[settled]))
    if np.count_nonzero(settled) < 2 or len(wraps) < 2:
        return margin, clamped, 0.0  # (stopped early, or no whole cycle: no speed)
    a, b = wraps[-2], wraps[-1]
    x = r.trace.base_x_m
    speed = float((x[b] - x[a]) / (t[b] - t[a]))
    return margin, clamped, speed


__all__ = [
    "MIN_WORKING_LEGS",
    "RAISED_PHASE",
    "Synthesis",
    "SynthesisError",
    "SynthesisParams",
    "synthesize",
    "wave_keyframes",
]
