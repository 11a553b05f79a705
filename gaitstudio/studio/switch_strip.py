"""When to switch: a transition's predicted outcome at each moment of the next cycle.

:func:`predict_strip` walks a copy of the controller through the next cycle
of the gait it follows (kinematically) and, at each of ``moments`` evenly
spaced moments, predicts the transition requested then
(:func:`gaitstudio.studio.transition_preview.predict_transition` on a copy of the
copy). The result, a :class:`SwitchStrip`, is the Transitions panel's
safe-switch strip and the choice of ``Transition when best``.

The strip ticks at :data:`STRIP_DT_S` (4 ms), not the controller's 1 ms.
Over the 30 ordered pairs of the library a strip took a median 0.44 s here
at 4 ms on 2026-12-24 (max 3.5 s; under 1 s for 24 of 30, the slow ones out
of or into hind's 2.4 s cycle), 0.56 s with the check below (max 3.9 s),
and 2.6 s at 1 ms on 2026-12-22 (1.6-21 s; ``benchmarks/bench_strip.py``).
At 172 of 180 random moments (6 per pair) the 4 ms prediction matched the
1 ms one within 0.3 cm of least margin, 0.5 % of stoppage, 0.05 s of
coupling and the same liftoffs; where it did not, the outcome turns on the
moment itself (e.g. hind -> quadruped at 4.293 s: 44.5 % stoppage and
coupling after 3.76 s at 1 ms, 28.1 % and 1.76 s at 4 ms), so a strip is
a guide to when to switch, not a promise.
The ``Predicted:`` line for a request now stays the exact 1 ms prediction.

So the moment ``Transition when best`` picks is checked at the
controller's own tick (``check_dt_s``, 1 ms): a copy walked at 1 ms to the
best moment predicts the request there; if that is not safe, the next best
moment is checked, up to :data:`CHECKS` of them. :meth:`SwitchStrip.best`
is the first that passed (kinematically, at 1 ms, the transition then
requested at that tick goes exactly as predicted); the strip's bars stay
the 4 ms ones.

Times in seconds, margins in metres.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass

from gaitstudio.control.controller import GaitController
from gaitstudio.defaults import DEFAULT_DT_S
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import Gait
from gaitstudio.studio.transition_preview import (
    TransitionPrediction,
    advance_kinematically,
    kinematic_backend,
    predict_transition,
)

STRIP_DT_S = 0.004
"""The strip's tick [s] (see the module's docstring for why not 1 ms)."""
MOMENTS = 24
"""Moments per cycle in the strip."""
CHECKS = 3
"""Best moments checked at ``check_dt_s`` at most, in the strip's order."""


@dataclass(frozen=True)
class SwitchStrip:
    """Predicted transitions requested at moments over one source cycle.

    Attributes:
        source: the gait the copy followed (its cycle is the strip's span).
        destination: the destination gait's name.
        start_s: controller time of the copy the strip started from [s].
        period_s: the source gait's period [s] (the strip's span).
        moments_s: (M,) request times after ``start_s`` [s], from 0, on the
            strip's tick grid.
        predictions: (M,) the prediction of a request at each moment.
        dt_s: the tick the predictions ran at [s].
        safe_margin_m: a moment is safe when its prediction keeps at least
            this margin [m] (the controller's search margin) and couples.
        steady: no transition was under way at ``start_s`` (the source
            then repeats each cycle, which :meth:`next_time_s` relies on).
        checked: (moment index, its prediction at ``check_dt_s``) of each
            moment checked, best first in the strip's order; empty when no
            check ran.
        check_dt_s: the tick of those checks [s] (None: no check).
    """

    source: str
    destination: str
    start_s: float
    period_s: float
    moments_s: tuple[float, ...]
    predictions: tuple[TransitionPrediction, ...]
    dt_s: float
    safe_margin_m: float
    steady: bool
    checked: tuple[tuple[int, TransitionPrediction], ...] = ()
    check_dt_s: float | None = None

    def safe(self, index: int) -> bool:
        """Whether a request at moment ``index`` is predicted safe (at the
        strip's tick)."""
        return _safe(self.predictions[index], self.safe_margin_m)

    def ranked(self) -> list[int]:
        """The moments, best prediction first: safe first, then the largest
        least margin, then the least stoppage, then the earliest."""
        return sorted(
            range(len(self.predictions)),
            key=lambda i: (
                not self.safe(i),
                -self.predictions[i].min_margin_m,
                self.predictions[i].stoppage_pct,
                i,
            ),
        )

    def best(self) -> int:
        """The moment to switch at: the first checked moment whose check is
        safe; else the first of :meth:`ranked` (no check passed, or none
        ran)."""
        for index, prediction in self.checked:
            if _safe(prediction, self.safe_margin_m):
                return index
        return self.ranked()[0]

    def best_prediction(self) -> TransitionPrediction:
        """The prediction behind :meth:`best`: its check when it had one."""
        return self.prediction_at(self.best())

    def prediction_at(self, index: int) -> TransitionPrediction:
        """The prediction of a request at moment ``index``: its check (at
        ``check_dt_s``) when it had one, else the strip's own."""
        for checked, prediction in self.checked:
            if checked == index:
                return prediction
        return self.predictions[index]

    def moment_at(self, time_s: float) -> int:
        """Index of the first moment at or after controller time ``time_s``
        [s], in the cycle it falls in (the source repeating each cycle):
        what a request made then is predicted to do."""
        present = (time_s - self.start_s) % self.period_s
        for index, moment in enumerate(self.moments_s):
            if moment >= present - 1e-9:
                return index
        return 0  # past the last moment: the first of the next cycle

    def next_time_s(self, index: int, now_s: float, lead_s: float = 0.0) -> float:
        """Controller time of the next occurrence of moment ``index`` at or
        after ``now_s + lead_s`` [s] (one cycle later per cycle passed: the
        strip assumes the source gait repeats)."""
        t = self.start_s + self.moments_s[index]
        earliest = now_s + lead_s
        if t < earliest:
            t += math.ceil((earliest - t) / self.period_s - 1e-9) * self.period_s
        return t


def _safe(prediction: TransitionPrediction, margin_m: float) -> bool:
    """Keeps ``margin_m`` [m] and couples."""
    return prediction.min_margin_m >= margin_m and prediction.coupled_after_s is not None


def strip_moments(
    period_s: float, moments: int = MOMENTS, dt_s: float = STRIP_DT_S
) -> tuple[float, ...]:
    """``moments`` request times over one period [s] from 0, each on the
    ``dt_s`` grid (distinct: a period needs at least ``moments`` ticks)."""
    if moments < 1:
        raise ControllerError(f"a switch strip needs at least one moment, got {moments}")
    if not (dt_s > 0 and math.isfinite(dt_s)) or not period_s >= moments * dt_s:
        raise ControllerError(
            f"a switch strip of {moments} moments needs a period >= {moments} ticks of "
            f"{dt_s} s, got period {period_s} s"
        )
    return tuple(round(j * period_s / moments / dt_s) * dt_s for j in range(moments))


def predict_strip(
    controller: GaitController,
    gait: Gait,
    duration_s: float | None = None,
    target: str | int | None = None,
    *,
    moments: int = MOMENTS,
    dt_s: float = STRIP_DT_S,
    check_dt_s: float | None = DEFAULT_DT_S,
    checks: int = CHECKS,
) -> SwitchStrip:
    """The strip of the transition to ``gait`` (``duration_s``, ``target``
    as for ``request_transition``) over the next cycle of the gait
    ``controller`` follows. ``controller`` is walked on (mutated: give a
    copy); each moment's prediction runs on a copy of it. Then up to
    ``checks`` best moments are checked at ``check_dt_s`` (None or 0
    checks: none; see the module's docstring)."""
    origin = None  # the start, for the checks' walk
    if check_dt_s is not None and checks >= 1:
        if not (check_dt_s > 0 and math.isfinite(check_dt_s)):  # before any work
            raise ControllerError(f"a switch strip's check needs dt_s > 0 [s], got {check_dt_s}")
        origin = _copy(controller)
    source = controller.gait
    period = float(source.period_s)
    times = strip_moments(period, moments, dt_s)
    start = controller.time_s
    steady = controller.transition is None or controller.transition_coupled
    backend = kinematic_backend(controller)
    predictions: list[TransitionPrediction] = []
    ticks = 0
    for moment in times:
        for _ in range(round(moment / dt_s) - ticks):
            advance_kinematically(controller, backend, dt_s)
            ticks += 1
        predictions.append(
            predict_transition(_copy(controller), gait, duration_s, target, dt_s=dt_s)
        )
    strip = SwitchStrip(
        source=source.name,
        destination=gait.name,
        start_s=float(start),
        period_s=period,
        moments_s=times,
        predictions=tuple(predictions),
        dt_s=float(dt_s),
        safe_margin_m=float(controller.params.search_margin_m),
        steady=bool(steady),
    )
    if origin is None or check_dt_s is None:  # no check asked for
        return strip
    checked = _check(origin, strip, gait, duration_s, target, check_dt_s, checks)
    return dataclasses.replace(strip, checked=checked, check_dt_s=float(check_dt_s))


def _copy(controller: GaitController) -> GaitController:
    """A deep copy sharing the (read-only) robot model; a fresh memo each
    time (one reused would hand back the objects of the last copy)."""
    return copy.deepcopy(controller, memo={id(controller.robot): controller.robot})


def _check(
    origin: GaitController,
    strip: SwitchStrip,
    gait: Gait,
    duration_s: float | None,
    target: str | int | None,
    dt_s: float,
    checks: int,
) -> tuple[tuple[int, TransitionPrediction], ...]:
    """The best moments of ``strip``, in its order, predicted again from
    ``origin`` (the controller at the strip's start; not mutated) at
    ``dt_s`` [s], until one is safe or ``checks`` have run."""
    walker, backend, ticks = None, None, 0
    done: list[tuple[int, TransitionPrediction]] = []
    for index in strip.ranked()[:checks]:
        tick = round(strip.moments_s[index] / dt_s)
        if walker is None or backend is None or tick < ticks:  # (re)start the walk
            walker = _copy(origin)
            backend, ticks = kinematic_backend(walker), 0
        for _ in range(tick - ticks):
            advance_kinematically(walker, backend, dt_s)
        ticks = tick
        prediction = predict_transition(_copy(walker), gait, duration_s, target, dt_s=dt_s)
        done.append((index, prediction))
        if _safe(prediction, strip.safe_margin_m):
            break
    return tuple(done)


__all__ = ["CHECKS", "MOMENTS", "STRIP_DT_S", "SwitchStrip", "predict_strip", "strip_moments"]
