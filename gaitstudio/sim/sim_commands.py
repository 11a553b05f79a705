"""What goes into and comes out of the simulation thread, as immutable values.

GUI callbacks post the commands (:data:`Command`) to
:meth:`gaitstudio.sim.sim_loop.SimLoop.post`; the loop publishes
:class:`SimSnapshot`. Every class here is a frozen dataclass, so a value
handed from one thread to another cannot change under the reader. The
names are re-exported by :mod:`gaitstudio.sim.sim_loop`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from gaitstudio.defaults import DEFAULT_DT_S
from gaitstudio.errors import SimLoopError as SimLoopError  # re-exported (sim_loop)
from gaitstudio.sim.backend import BackendState

MODES = ("kinematic", "physics")


@dataclass(frozen=True)
class SetPaused:
    """Pause (True) or resume (False) ticking; publishing goes on."""

    paused: bool


@dataclass(frozen=True)
class StepOnce:
    """While paused, advance exactly ``ticks`` control ticks (ignored when running)."""

    ticks: int = 1


@dataclass(frozen=True)
class Reset:
    """Rebuild the controller from its factory and stand the robot up again."""


@dataclass(frozen=True)
class SetSpeed:
    """Sim time per wall time (> 0; ``math.inf`` = as fast as possible)."""

    factor: float


@dataclass(frozen=True)
class SetMode:
    """Swap the backend (``make_backend(mode)``) and reset."""

    mode: Literal["kinematic", "physics"]


@dataclass(frozen=True)
class RequestTransition:
    """``controller.request_transition(gait, duration_s=..., target=...)``,
    now or, with ``at_time_s``, at the first tick whose controller time is
    that [s] (to the half tick; one scheduled request at a time: a newer
    request, scheduled or not, or a reset, replaces it)."""

    gait: Any
    duration_s: float | None = None
    target: str | int = "closest-point"
    at_time_s: float | None = None


@dataclass(frozen=True)
class SetGait:
    """``controller.set_gait(gait)`` (immediate switch)."""

    gait: Any


@dataclass(frozen=True)
class SetParams:
    """``controller.set_params(**changes)``."""

    changes: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Call:
    """Run ``fn(controller)`` on the loop thread (escape hatch for panels)."""

    fn: Callable[[Any], None]


Command = (
    SetPaused
    | StepOnce
    | Reset
    | SetSpeed
    | SetMode
    | RequestTransition
    | SetGait
    | SetParams
    | Call
)


@dataclass(frozen=True)
class SimSnapshot:
    """What the loop published, all at one tick.

    Attributes:
        tick: control ticks since the last reset.
        sim_time_s: ``tick * control_dt_s`` [s].
        paused: whether ticking is paused.
        speed: requested sim time per wall time.
        mode: "kinematic" or "physics".
        real_time_factor: sim time / wall time measured over the last ~1 s.
        controller: the controller's last snapshot (from ``step``) or None.
        backend: the backend's last state or None.
        error: text of the last exception (a failing tick pauses the loop;
            a failing command does not), None if none since the last
            reset / resume.
        published_wall_time: ``time.monotonic()`` at publication [s].
        lag_s: wall time [s] the loop gave up catching up since the reset.
        control_dt_s: the control tick [s].
        scheduled: the transition request waiting for its time, if any.
    """

    tick: int
    sim_time_s: float
    paused: bool
    speed: float
    mode: str
    real_time_factor: float
    controller: Any
    backend: BackendState | None
    error: str | None
    published_wall_time: float
    lag_s: float = 0.0
    control_dt_s: float = DEFAULT_DT_S
    scheduled: RequestTransition | None = None
