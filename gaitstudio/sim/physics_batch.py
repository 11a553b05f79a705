"""Runs of fast ticks: the controller and MuJoCo in one compiled loop.

A physics tick driven from Python costs ~4 times MuJoCo's own step of Daisy
(``benchmarks/bench_physics.py``): the controller's maths is a few
microseconds, its Python glue (calls, small arrays, the snapshot, the
backend's read-out) the rest. :func:`fast_ticks` runs a stretch of ticks
(the controller's compiled tick, :func:`gaitstudio.control.tick_kernel.control_tick`,
searches and holds included) and MuJoCo's steps in one compiled call
(:func:`gaitstudio.sim.batch_kernel.fast_ticks`) and then writes the result
back through the controller's and the backend's public views, so that they
are where the same ticks one by one would have left them (the same numbers
to the last bit, ``tests/sim/test_physics_batch.py``). It stops before the
first tick that needs the Python controller (a retarget of the body
target, a new target keyframe, a transition, a non-finite stance) and
returns how many ticks it ran; the caller then runs that tick as usual.

Headless physics runs use it (:func:`gaitstudio.sim.runner.run`); the web
app's sim loop ticks one by one (it runs at real time and shows every
snapshot's details). No snapshot is built for the ticks of a run; per-tick
measurements come back in a :class:`FastRecord`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from gaitstudio.control.tick_kernel import T_ADVANCES
from gaitstudio.sim import batch_kernel
from gaitstudio.sim.backend import BackendState
from gaitstudio.sim.physics import MujocoBackend, PhysicsError

if TYPE_CHECKING:  # pragma: no cover
    from gaitstudio.control.controller import GaitController

FloatArray = np.ndarray
MAX_TICKS = 64
"""The most ticks one call runs (the planner retargets every 20 ms anyway)."""


class FastRecord(NamedTuple):
    """Per-tick measurements of a run of ticks (row j: after tick j).

    Attributes:
        time_s: (T,) the controller's clock [s].
        contacts: (T, N) the feet measured in contact.
        margin_m: (T,) the measured COM's margin in the polygon of the
            measured contacts [m] (-inf with fewer than three; the run then
            stops after that tick).
        base_x_m: (T,) the base's world x [m].
        held: (T,) ticks the body planner held the CPG (no leg moved).
        enabled: (T, N) the legs each tick updated.
        checked: (T,) the arrangements each tick's search checked (0: none ran).
    """

    time_s: FloatArray
    contacts: np.ndarray
    margin_m: FloatArray
    base_x_m: FloatArray
    held: np.ndarray
    enabled: np.ndarray
    checked: FloatArray

    @classmethod
    def empty(cls, ticks: int, legs: int) -> FastRecord:
        """Room for ``ticks`` rows."""
        z = np.zeros(ticks)
        flags = np.zeros((ticks, legs), bool)
        return cls(z.copy(), flags, z.copy(), z.copy(), z.astype(bool), flags.copy(), z.copy())


class FastRun(NamedTuple):
    """What :func:`fast_ticks` did: ``ticks`` run, why it stopped
    (``batch_kernel.STOP_*``) and the backend's state after the last
    (``MujocoBackend.state``: it judges a fall; None when no tick ran)."""

    ticks: int
    stop: int
    state: BackendState | None


def eligible(controller: GaitController, backend: object) -> bool:
    """The next tick can run in the compiled loop: MuJoCo (not fallen) and
    a controller whose next tick is a compiled one
    (:meth:`GaitController.compiled_tick`; closed-form legs, no transition,
    no retarget due; the loop checks the rest per tick)."""
    return (
        type(backend) is MujocoBackend  # (a subclass may step differently)
        and not backend.fell
        and controller.compiled_ready()
    )


def fast_ticks(
    controller: GaitController,
    backend: MujocoBackend,
    dt: float,
    max_ticks: int,
    record: FastRecord,
) -> FastRun:
    """Run up to ``max_ticks`` (<= :data:`MAX_TICKS`) fast ticks of ``dt``
    [s] of ``controller`` on ``backend`` (which it has driven so far, as
    ``step`` + ``backend.step`` + ``observe`` would); rows of ``record``
    receive each tick's measurements. Returns the ticks run (0 when the
    next tick needs Python) and the backend's state after them; the
    controller has observed it."""
    rows, legs = len(record.time_s), controller.robot.num_legs
    sizes = (len(record.margin_m), len(record.base_x_m), len(record.held), len(record.checked))
    shapes = (record.contacts.shape, record.enabled.shape)
    if shapes != ((rows, legs),) * 2 or sizes != (rows,) * 4:
        # (the loop writes without bounds checks)
        raise PhysicsError(
            f"FastRecord must have {rows} rows of (time, margin, x, held, checked) and "
            f"({rows}, {legs}) contacts and enabled, got {sizes} and {shapes}"
        )
    max_ticks = min(int(max_ticks), MAX_TICKS, rows)
    ready = max_ticks >= 1 and eligible(controller, backend)
    tick = controller.compiled_tick(dt) if ready else None
    if tick is None:
        return FastRun(0, batch_kernel.STOP_PYTHON, None)
    tick = tick._replace(measured=np.array(tick.measured))  # (the loop measures into it)
    # the clock and plan after each number of clock advances (ticks not held)
    clocks, keyframes, time_left = controller.clock_plans(dt, max_ticks)
    v = backend.compiled_view()
    clock = np.array([v.time_s, v.next_body_check_s], float)
    ticks, stop = batch_kernel.fast_ticks(  # type: ignore[call-arg]
        batch_kernel.MJ_STEP, v.model_address, v.data_address, backend.substeps(dt),
        v.timestep_s, v.geom_xmat, v.check_geoms, v.check_kinds, v.check_sizes,
        v.check_rbound, v.check_period_s,
        max_ticks, float(dt), controller.next_retarget_s,
        tick.block, tick.kappa, tick.active, tick.kappa_g, time_left, keyframes,
        int(keyframes[0]), tick.k, tick.nominal_omega,
        tick.body, tick.consts, tick.totals, clock, tick.measured, tick.feet,
        tick.joint_angles, tick.parts, tick.clamped, tick.support, tick.masks, tick.wait_since,
        tick.wait_tick, tick.mask, *tick.stance_constants,
        v.ctrl, v.qpos, v.sensordata, v.geom_xpos, v.xmat, v.subtree_com, v.base_q, v.qadr,
        v.touch_adr, v.foot_geoms, v.base_body, v.foot_radius_m, v.contact_rule,
        v.fall_height_m, v.cos_fall_tilt,
        record.time_s, record.contacts, record.margin_m, record.base_x_m, record.held,
        record.enabled, record.checked,
    )  # fmt: skip
    if not ticks:
        return FastRun(0, int(stop), None)
    advances = int(tick.totals[T_ADVANCES])
    controller.commit_compiled(tick, int(ticks), float(dt), float(clocks[advances]))
    backend.resume(float(clock[batch_kernel.K_BODY_CHECK]))
    return FastRun(int(ticks), int(stop), backend.state())


__all__ = ["MAX_TICKS", "FastRecord", "FastRun", "eligible", "fast_ticks"]
