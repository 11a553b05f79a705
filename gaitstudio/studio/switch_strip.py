"""When to switch: a transition's predicted outcome at each moment of the next cycle.

:func:`predict_strip` walks a copy of the controller through the next cycle
of the gait it follows (kinematically) and, at each of ``moments`` evenly
spaced moments, predicts the transition requested then
(:func:`gaitstudio.studio.transition_preview.predict_transition` on a copy of the
copy). The result, a :class:`SwitchStrip`, is the Transitions panel's
safe-switch strip and the choice of ``Transition when best``.

The strip ticks at :data:`STRIP_DT_S` (4 ms), not the controller's 1 ms.
Over the 30 ordered pairs of the library a strip took a median 0.85 s here
at 4 ms (0.5-5.8 s; under 1 s for 19 of 30, the slow ones out of or into
hind's 2.4 s cycle) and 2.6 s at 1 ms (1.6-21 s;
``benchmarks/bench_strip.py``). At 172 of 180 random moments (6 per pair)
the 4 ms prediction matched the 1 ms one within 0.3 cm of least margin,
0.5 % of stoppage, 0.05 s of coupling and the same liftoffs; where it did
not, the outcome turns on the moment itself (e.g. hind -> quadruped at
4.293 s: 44.5 % stoppage and coupling after 3.76 s at 1 ms, 28.1 % and
1.76 s at 4 ms), so a strip is a guide to when to switch, not a promise.
The ``Predicted:`` line for a request now stays the exact 1 ms prediction.

Times in seconds, margins in metres.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

from gaitstudio.control.controller import GaitController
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

    def safe(self, index: int) -> bool:
        """Whether a request at moment ``index`` is predicted safe."""
        p = self.predictions[index]
        return p.min_margin_m >= self.safe_margin_m and p.coupled_after_s is not None

    def best(self) -> int:
        """The moment with the best prediction: safe first, then the largest
        least margin, then the least stoppage, then the earliest."""
        return min(
            range(len(self.predictions)),
            key=lambda i: (
                not self.safe(i),
                -self.predictions[i].min_margin_m,
                self.predictions[i].stoppage_pct,
                i,
            ),
        )

    def next_time_s(self, index: int, now_s: float, lead_s: float = 0.0) -> float:
        """Controller time of the next occurrence of moment ``index`` at or
        after ``now_s + lead_s`` [s] (one cycle later per cycle passed: the
        strip assumes the source gait repeats)."""
        t = self.start_s + self.moments_s[index]
        earliest = now_s + lead_s
        if t < earliest:
            t += math.ceil((earliest - t) / self.period_s - 1e-9) * self.period_s
        return t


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
) -> SwitchStrip:
    """The strip of the transition to ``gait`` (``duration_s``, ``target``
    as for ``request_transition``) over the next cycle of the gait
    ``controller`` follows. ``controller`` is walked on (mutated: give a
    copy); each moment's prediction runs on a copy of it."""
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
        # (a fresh memo each time: one reused would hand back the last copy)
        twin = copy.deepcopy(controller, memo={id(controller.robot): controller.robot})
        predictions.append(predict_transition(twin, gait, duration_s, target, dt_s=dt_s))
    return SwitchStrip(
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


__all__ = ["MOMENTS", "STRIP_DT_S", "SwitchStrip", "predict_strip", "strip_moments"]
