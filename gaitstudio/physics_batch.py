"""Runs of fast ticks: the controller and MuJoCo in one compiled loop.

A physics tick driven from Python costs ~4 times MuJoCo's own step of Daisy
(``benchmarks/bench_physics.py``): the controller's maths is a few
microseconds, its Python glue (calls, small arrays, the snapshot, the
backend's read-out) the rest. Most ticks of a walk are alike: every leg
updated, no search, no retarget. :func:`fast_ticks` runs a stretch of them in
one compiled call (:func:`gaitstudio.batch_kernel.fast_ticks`) and then
writes the result back into the controller, its CPG and the backend, so
that they are where the same ticks one by one would have left them (the
same numbers to the last bit, ``tests/test_physics_batch.py``). It stops
before the first tick that needs the Python controller and returns how many
ticks it ran; the caller then runs that tick as usual.

Headless physics runs use it (:func:`gaitstudio.runner.run`); the web
app's sim loop ticks one by one (it runs at real time and shows every
snapshot's details). No snapshot is built for the ticks of a run; per-tick
measurements come back in a :class:`FastRecord`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from gaitstudio import batch_kernel
from gaitstudio.backend import BackendState
from gaitstudio.cpg import CpgState
from gaitstudio.cpg_maths import _targets_in_times
from gaitstudio.physics import MujocoBackend

if TYPE_CHECKING:  # pragma: no cover
    from gaitstudio.controller import GaitController

FloatArray = np.ndarray
MAX_TICKS = 64
"""The most ticks one call runs (the planner retargets every 20 ms anyway)."""


class FastRecord(NamedTuple):
    """Per-tick measurements of a run of fast ticks (row j: after tick j).

    Attributes:
        time_s: (T,) the controller's clock [s].
        contacts: (T, N) the feet measured in contact.
        margin_m: (T,) the measured COM's margin in the polygon of the
            measured contacts [m] (-inf with fewer than three; the run then
            stops after that tick).
        base_x_m: (T,) the base's world x [m].
    """

    time_s: FloatArray
    contacts: np.ndarray
    margin_m: FloatArray
    base_x_m: FloatArray

    @classmethod
    def empty(cls, ticks: int, legs: int) -> FastRecord:
        """Room for ``ticks`` rows."""
        return cls(np.zeros(ticks), np.zeros((ticks, legs), bool), np.zeros(ticks), np.zeros(ticks))


class FastRun(NamedTuple):
    """What :func:`fast_ticks` did: ``ticks`` run, why it stopped
    (``batch_kernel.STOP_*``) and the backend's state after the last
    (``MujocoBackend.state``: it judges a fall; None when no tick ran)."""

    ticks: int
    stop: int
    state: BackendState | None


def eligible(controller: GaitController, backend: object) -> bool:
    """The next tick can run in the compiled loop as far as the controller's
    state goes: MuJoCo standing, closed-form legs, no transition, no hold,
    no retarget due (the last two checked again per tick in the loop)."""
    c = controller
    cpg = c._cpg
    planner = c._planner
    body_on = c.params.body.enabled
    return (
        type(backend) is MujocoBackend  # (a subclass may step differently)
        and not backend._fell
        and c._stances.model is not None
        and cpg._transition is None
        and not cpg.hold_clock
        and (c._recorder is None or c._recorder.coupled)
        and not planner.holding
        and (not body_on or cpg.target_phases is planner._kappa)
        and (not body_on or c._time < planner._next_update_s)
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
    max_ticks = min(int(max_ticks), MAX_TICKS, len(record.time_s))
    if max_ticks < 1 or not eligible(controller, backend):
        return FastRun(0, batch_kernel.STOP_PYTHON, None)
    c, b = controller, backend
    cpg, p = c._cpg, c.params
    if not p.body.enabled:  # what the planner does every tick then (idempotent)
        c._planner.update(
            p.body, cpg, time_s=c._time, offset=c._offset, velocity=c._velocity,
            com_xy=c._com_now[:2], margin_m=c._margin, measured_contacts=c._measured_contacts,
        )  # fmt: skip
    substeps = b.substeps(dt)
    table, consts = cpg._table, cpg._consts
    period = table.period_s
    clocks = np.empty(max_ticks + 1)
    clock = cpg._clock_s
    for j in range(max_ticks + 1):  # as Cpg._advance_clock runs it, to the last bit
        clocks[j] = clock
        clock = (clock + dt) % period
    keyframes, time_left = _targets_in_times(
        np.asarray(table.times), period, clocks[:max_ticks] / period
    )
    k0 = int(keyframes[0])
    target = table.targets[k0]
    state = cpg.state
    theta, r = np.array(state.theta), np.array(state.r)
    body_p = p.body
    n = c.robot.num_legs
    offset, velocity = c._offset, c._velocity
    body = np.array([offset[0], offset[1], velocity[0], velocity[1]], float)
    goal = c._planner.target
    next_update = c._planner._next_update_s if body_p.enabled else math.inf
    totals = np.array(
        [c._time, b.data.time, 0.0, math.inf, 0.0, 0.0, 0.0, 0.0, 0.0, b._next_body_check_s]
    )
    measured = np.array(c._measured_contacts, bool)
    block, feet, q, parts = np.empty((4, n)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    clamped, support = np.empty(n, bool), np.empty(n, bool)
    views = b._views
    ticks, stop = batch_kernel.fast_ticks(  # type: ignore[call-arg]
        batch_kernel.MJ_STEP, b.model._address, b.data._address, substeps, b.timestep_s,
        b.data.geom_xmat, b._check_geoms, b._check_kinds, b._check_sizes, b._check_rbound,
        b.params.body_check_period_s,
        max_ticks, float(dt), next_update,
        theta, r, target.kappa, target.active, target.stance_integrals(consts), time_left,
        keyframes.astype(np.int64), k0, consts.vector, table.nominal_omega,
        body, float(goal[0]), float(goal[1]), body_p.kp, body_p.kd, body_p.max_offset_m,
        body_p.max_speed_mps, float(body_p.enabled),
        *c._stances.model.kernel_constants(),  # type: ignore[union-attr]
        p.search_margin_m if p.leg_search else -math.inf,
        b._ctrl, *views, b._base_q, b._qadr, b._touch_adr, b.foot_geoms, b._base_body,
        b.foot_radius_m, b.params.contact_force_threshold_n, b.params.fall_height_m,
        b._cos_fall_tilt,
        totals, measured, block, feet, q, parts, clamped, support,
        record.time_s, record.contacts, record.margin_m, record.base_x_m,
    )  # fmt: skip
    if not ticks:
        return FastRun(0, int(stop), None)
    _commit(c, ticks, dt, float(clocks[ticks]), body, totals, measured,
            (block, feet, q, parts, clamped, support))  # fmt: skip
    b._next_body_check_s = float(totals[9])
    return FastRun(int(ticks), int(stop), b.state())


def _commit(
    c: GaitController,
    ticks: int,
    dt: float,
    clock_s: float,
    body: FloatArray,
    totals: FloatArray,
    measured: np.ndarray,
    last: tuple[np.ndarray, ...],
) -> None:
    """Leave the controller and its CPG where ``ticks`` fast ticks one by one
    would have (the backend's data the loop advanced in place)."""
    for arr in (*last, body, measured):
        arr.flags.writeable = False
    block, feet, q, parts, clamped, support = last
    cpg = c._cpg
    cpg._state = CpgState.from_block(block)
    for _ in range(ticks):  # the same sums as ticks commits
        cpg._time_s += dt
    cpg._clock_s = clock_s
    cpg._plan_cache = None
    if c.params.body.enabled:
        c._offset, c._velocity = body[:2], body[2:]
    c._clamped, c._feet, c._q, c._parts, c._grounded = clamped, feet, q, parts, support
    c._margin = float(totals[8])
    com = totals[5:8].copy()
    com.flags.writeable = False
    c._com_now = com
    c._time = float(totals[0])
    c._tick += ticks
    c.ik_clamped_count += int(totals[2])
    c.unstable_steps += int(totals[4])
    c.min_margin_m = min(c.min_margin_m, float(totals[3]))
    if c.params.leg_search:
        c.search_stats.add_first(ticks)
    c._enabled = c._all_legs
    c._measured_contacts = measured


__all__ = ["MAX_TICKS", "FastRecord", "FastRun", "eligible", "fast_ticks"]
