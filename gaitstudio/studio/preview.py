"""Previews for the gait editor: CPG convergence from random phases.

The other previews: :mod:`gaitstudio.studio.stability_preview` (static stability
over a cycle) and :mod:`gaitstudio.gait.footfall` (footfall diagrams' data).
Pure functions of a gait (and a robot); no GUI code. The browser calls it on
every edit. Every result is a frozen dataclass whose arrays are read-only.

Conventions (paper ERRATA): phases increase with time; swing [0, pi],
stance [pi, 2pi]; 0 = liftoff, pi = touchdown. User-facing messages number
keyframes from 1.

Measured (2-core machine, Daisy's library gaits, 2026-12-15):
:func:`convergence_preview` with 3 seeds and 3 cycles at the default step
costs 22-25 ms of CPU alone; ``benchmarks/bench_editor.py`` reports it in
the running app, where it shares the CPU with the simulation and the
browser (40-90 ms wall).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitstudio.arrays import read_only
from gaitstudio.cpg.generator import Cpg, CpgParams, CpgState, phases_at_many, wrap_to_pi
from gaitstudio.errors import PreviewError
from gaitstudio.gait.model import FloatArray, Gait

COUPLING_TOL_RAD = 0.05
"""[rad] max wrapped phase error below which a run counts as coupled."""
MIN_STEPS_PER_CYCLE = 60
"""Fewest CPG steps per gait cycle of a convergence preview."""


# ---------------------------------------------------------------- convergence


@dataclass(frozen=True, eq=False)
class ConvergencePreview:
    """The CPG alone, from random initial phases, following a gait.

    Attributes:
        time_s: (T,) sample times [s], from 0 (the initial state) to
            ``cycles * period`` in steps of ``dt_s``.
        phases: (S, T, N) oscillator phases [rad] in [0, 2pi) per seed.
        target_times_s: (Q,) times [s] of the keyframes over the run
            (keyframe k of cycle c at (c + times[k]) * period), including the
            end of the run.
        target_phases: (Q, N) the keyframe phases [rad] at those times.
        target_keyframes: (Q,) keyframe index (0-based) of each target.
        reference_phases: (T, N) the coupled cycle [rad]: what the CPG does
            once locked to the gait (a run from keyframe 0's phases at clock
            0, feedforward on, its second cycle tiled over the run). Errors
            are measured against this.
        nominal_phases: (T, N) ``gait.phases_at(clock)`` [rad] (linear in
            phase between keyframes). Not the error reference: eq. (8)
            makes the stance phase rate non-uniform (constant ground speed)
            and Kuramoto feedback bends swing, so even a perfectly coupled
            CPG is up to ~0.3 rad away from it between keyframes (measured
            on the tripod), while it meets it at every keyframe.
        max_error_rad: (S, T) max over legs of the wrapped phase error
            |theta - reference| [rad] (in [0, pi]).
        coupling_time_s: per seed, the first sample time after which
            ``max_error_rad`` stays below ``tol_rad`` until the end, or None
            when it is not below it at the end.
        seeds: the seeds, one per row of ``phases``.
        dt_s: the integration step [s]; tol_rad: the coupling tolerance.
    """

    time_s: FloatArray
    phases: FloatArray
    target_times_s: FloatArray
    target_phases: FloatArray
    target_keyframes: np.ndarray
    reference_phases: FloatArray
    nominal_phases: FloatArray
    max_error_rad: FloatArray
    coupling_time_s: tuple[float | None, ...]
    seeds: tuple[int, ...]
    dt_s: float
    tol_rad: float

    @property
    def all_coupled(self) -> bool:
        """True when every seed coupled."""
        return all(t is not None for t in self.coupling_time_s)


def initial_phases(seed: int, num_legs: int) -> FloatArray:
    """Random initial phases [rad] of a preview run: ``default_rng(seed)``,
    uniform in [0, 2pi)."""
    return np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, num_legs)


def coupling_time(time_s: FloatArray, error_rad: FloatArray, tol_rad: float) -> float | None:
    """First time after which ``error_rad`` stays < ``tol_rad`` to the end.

    0.0 when it is below from the start; None when the last sample is not.
    """
    err = np.asarray(error_rad, dtype=float)
    above = np.flatnonzero(~(err < tol_rad))
    if above.size == 0:
        return 0.0
    last = int(above[-1])
    if last + 1 >= err.size:
        return None
    return float(time_s[last + 1])


def _run_cpg(
    gait: Gait, params: CpgParams, theta0: FloatArray, r: float, dt: float, steps: int
) -> FloatArray:
    """(steps + 1, N) phases [rad] of :meth:`Cpg.step` runs from ``theta0``, clock 0."""
    cpg = Cpg(gait, params, state=CpgState.at_phases(np.asarray(theta0, float), r))
    out = np.empty((steps + 1, gait.num_legs))
    out[0] = cpg.state.theta
    out[1:] = cpg.run(dt, steps)
    return out


def convergence_preview(
    gait: Gait,
    params: CpgParams | None = None,
    cycles: int = 3,
    seeds: Sequence[int] = (0, 1, 2),
    dt_s: float = 0.005,
    tol_rad: float = COUPLING_TOL_RAD,
    max_steps_per_cycle: int = 150,
) -> ConvergencePreview:
    """Run the CPG alone (no robot: :meth:`Cpg.step`, every leg enabled) from
    seeded random initial phases (``numpy.random.default_rng(seed)``, uniform
    in [0, 2pi); amplitude r = sqrt(mu) = 1) over ``cycles`` periods of
    ``gait``, the gait clock starting at 0, and measure when each run couples
    (max wrapped phase error to the coupled cycle, see
    :class:`ConvergencePreview`, below ``tol_rad`` until the end).

    The step is coarse for speed: ``dt_s`` (5 ms) rounded so that a cycle
    has a whole number of steps, at least 60 and at most
    ``max_steps_per_cycle`` (150: 8 ms for the 1.2 s tripod, 16 ms for a
    2.4 s gait), whereas the controller runs at 1 ms. The feedforward still
    lands each leg on its keyframe on time, and the coupling time agrees with
    a 1 ms run to within about one coarse step (tested). Pass ``dt_s=0.001,
    max_steps_per_cycle=10**6`` for a reference run.

    Raises:
        PreviewError: cycles < 1, dt_s not finite > 0, no seeds.
    """
    params = CpgParams() if params is None else params
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 1:
        raise PreviewError(f"cycles must be an int >= 1, got {cycles!r}")
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
        raise PreviewError(f"dt_s must be finite and > 0 [s], got {dt_s!r}")
    if isinstance(max_steps_per_cycle, bool) or not isinstance(max_steps_per_cycle, int):
        raise PreviewError(f"max_steps_per_cycle must be an int, got {max_steps_per_cycle!r}")
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise PreviewError("give at least one seed")
    period = gait.period_s
    per_cycle = max(MIN_STEPS_PER_CYCLE, round(period / dt_s))
    per_cycle = min(per_cycle, max(MIN_STEPS_PER_CYCLE, max_steps_per_cycle))
    dt = period / per_cycle
    steps = cycles * per_cycle
    time_s: FloatArray = np.arange(steps + 1, dtype=float) * dt
    n = gait.num_legs
    r = math.sqrt(params.mu)
    phases = np.empty((len(seeds), steps + 1, n))
    for s, seed in enumerate(seeds):
        phases[s] = _run_cpg(gait, params, initial_phases(seed, n), r, dt, steps)
    # the coupled cycle: from keyframe 0 at clock 0, feedforward on; the
    # second cycle is kept (the first can carry a small start transient)
    rule = params.feedforward if params.feedforward != "off" else "forward"
    locked = dataclasses.replace(params, feedforward=rule)
    cycle = _run_cpg(gait, locked, gait.keyframes[0], r, dt, 2 * per_cycle)[per_cycle:]
    reference = cycle[np.arange(steps + 1) % per_cycle]
    nominal = phases_at_many(gait, time_s / period)
    error = np.abs(wrap_to_pi(phases - reference[None, :, :])).max(axis=2)
    coupling = tuple(coupling_time(time_s, error[s], tol_rad) for s in range(len(seeds)))
    target_t: list[float] = []
    target_k: list[int] = []
    for c in range(cycles):
        for k, frac in enumerate(gait.times):
            target_t.append((c + float(frac)) * period)
            target_k.append(k)
    target_t.append(cycles * period)
    target_k.append(0)
    return ConvergencePreview(
        time_s=read_only(time_s),
        phases=read_only(phases),
        target_times_s=read_only(target_t),
        target_phases=read_only(gait.keyframes[np.array(target_k)]),
        target_keyframes=read_only(target_k, int),
        reference_phases=read_only(reference),
        nominal_phases=read_only(nominal),
        max_error_rad=read_only(error),
        coupling_time_s=coupling,
        seeds=seeds,
        dt_s=float(dt),
        tol_rad=float(tol_rad),
    )


__all__ = [
    "COUPLING_TOL_RAD",
    "ConvergencePreview",
    "PreviewError",
    "convergence_preview",
    "coupling_time",
    "initial_phases",
]
