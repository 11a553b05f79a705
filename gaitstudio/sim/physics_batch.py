"""Runs of fast ticks: the controller and MuJoCo in one compiled loop.

A physics tick driven from Python costs ~4 times MuJoCo's own step of Daisy
(``benchmarks/bench_physics.py``): the controller's maths is a few
microseconds, its Python glue (calls, small arrays, the snapshot, the
backend's read-out) the rest. Most ticks of a walk are of two kinds: every
leg updated with no search, or the CPG held while the body moves (the body
planner's hold at a keyframe change). :func:`fast_ticks` runs a stretch of
them in one compiled call (:func:`gaitstudio.sim.batch_kernel.fast_ticks`) and
then writes the result back into the controller, its planner, its CPG and
the backend, so that they are where the same ticks one by one would have
left them (the same numbers to the last bit, ``tests/sim/test_physics_batch.py``).
It stops before the first tick that needs the Python controller (the
search, a retarget of the body target, a new target keyframe, a
transition) and returns how many ticks it ran; the caller then runs that
tick as usual. In the library's walks at 1 kHz that is ~5 % of the ticks
after the start-up.

Headless physics runs use it (:func:`gaitstudio.sim.runner.run`); the web
app's sim loop ticks one by one (it runs at real time and shows every
snapshot's details). No snapshot is built for the ticks of a run; per-tick
measurements come back in a :class:`FastRecord`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from gaitstudio.control.body_planner import _SETTLED_SPEED_MPS
from gaitstudio.cpg.generator import CpgState
from gaitstudio.cpg.scalar import clock_plans
from gaitstudio.sim import batch_kernel
from gaitstudio.sim.backend import BackendState
from gaitstudio.sim.batch_kernel import (
    T_ADVANCES,
    T_BODY_CHECK,
    T_BTIME,
    T_CLAMPED,
    T_COM,
    T_HELD_S,
    T_HOLDING,
    T_MARGIN,
    T_MIN_MARGIN,
    T_TIME,
    T_UNSTABLE,
)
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
    """

    time_s: FloatArray
    contacts: np.ndarray
    margin_m: FloatArray
    base_x_m: FloatArray
    held: np.ndarray

    @classmethod
    def empty(cls, ticks: int, legs: int) -> FastRecord:
        """Room for ``ticks`` rows."""
        z = np.zeros(ticks)
        return cls(z.copy(), np.zeros((ticks, legs), bool), z.copy(), z.copy(), z.astype(bool))


class FastRun(NamedTuple):
    """What :func:`fast_ticks` did: ``ticks`` run, why it stopped
    (``batch_kernel.STOP_*``) and the backend's state after the last
    (``MujocoBackend.state``: it judges a fall; None when no tick ran)."""

    ticks: int
    stop: int
    state: BackendState | None


def eligible(controller: GaitController, backend: object) -> bool:
    """The next tick can run in the compiled loop as far as the controller's
    state goes: MuJoCo (not fallen), closed-form legs, no transition, no
    retarget due (checked again per tick in the loop, with the search)."""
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
    rows, legs = len(record.time_s), controller.robot.num_legs
    sizes = (len(record.margin_m), len(record.base_x_m), len(record.held))
    if record.contacts.shape != (rows, legs) or sizes != (rows,) * 3:
        # (the loop writes without bounds checks)
        raise PhysicsError(
            f"FastRecord must have {rows} rows of (time, margin, x, held) and ({rows}, {legs}) "
            f"contacts, got {sizes} and {record.contacts.shape}"
        )
    max_ticks = min(int(max_ticks), MAX_TICKS, rows)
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
    # the clock and plan after each number of clock advances (ticks not held)
    clocks, keyframes, time_left = clock_plans(table, cpg._clock_s, dt, max_ticks)
    k0 = int(keyframes[0])
    target = table.targets[k0]
    state = cpg.state
    block = np.array([state.theta, state.r, state.x, state.y], float)
    body_p = p.body
    planner = c._planner
    offset, velocity = c._offset, c._velocity
    body = np.array([offset[0], offset[1], velocity[0], velocity[1]], float)
    goal = planner.target
    next_update = planner._next_update_s if body_p.enabled else math.inf
    totals = np.zeros(batch_kernel.TOTALS)
    totals[[T_TIME, T_BTIME, T_MIN_MARGIN, T_MARGIN]] = c._time, b.data.time, math.inf, c._margin
    totals[T_COM : T_COM + 3] = c._com_now
    totals[[T_BODY_CHECK, T_HELD_S, T_HOLDING]] = b._next_body_check_s, c.held_s, planner.holding
    safe = planner._next_margin >= body_p.hold_margin_m + body_p.settle_tol_m
    hold = np.array(
        [planner._hold_start_s, body_p.max_hold_s, body_p.settle_tol_m, _SETTLED_SPEED_MPS,
         float(safe), p.search_margin_m, body_p.on_time_fraction * body_p.max_speed_mps]
    )  # fmt: skip
    measured = np.array(c._measured_contacts, bool)
    stance = [np.array(a) for a in (c._feet, c._q, c._parts, c._clamped, c._grounded)]
    ticks, stop = batch_kernel.fast_ticks(  # type: ignore[call-arg]
        batch_kernel.MJ_STEP, b.model._address, b.data._address, substeps, b.timestep_s,
        b.data.geom_xmat, b._check_geoms, b._check_kinds, b._check_sizes, b._check_rbound,
        b.params.body_check_period_s,
        max_ticks, float(dt), next_update,
        block, target.kappa, target.active, target.stance_integrals(consts), time_left,
        keyframes, k0, consts.vector, table.nominal_omega,
        body, float(goal[0]), float(goal[1]), body_p.kp, body_p.kd, body_p.max_offset_m,
        body_p.max_speed_mps, float(body_p.enabled), hold,
        *c._stances.model.kernel_constants(),  # type: ignore[union-attr]
        p.search_margin_m if p.leg_search else -math.inf,
        b._ctrl, *b._views, b._base_q, b._qadr, b._touch_adr, b.foot_geoms, b._base_body,
        b.foot_radius_m, b.params.contact_force_threshold_n, b.params.fall_height_m,
        b._cos_fall_tilt,
        totals, measured, *stance,
        record.time_s, record.contacts, record.margin_m, record.base_x_m, record.held,
    )  # fmt: skip
    if not ticks:
        return FastRun(0, int(stop), None)
    _commit(c, ticks, dt, float(clocks[int(totals[T_ADVANCES])]), block, body, totals, measured,
            stance)  # fmt: skip
    b._next_body_check_s = float(totals[T_BODY_CHECK])
    return FastRun(int(ticks), int(stop), b.state())


def _commit(
    c: GaitController,
    ticks: int,
    dt: float,
    clock_s: float,
    block: FloatArray,
    body: FloatArray,
    totals: FloatArray,
    measured: np.ndarray,
    stance: list[np.ndarray],
) -> None:
    """Leave the controller, its planner and its CPG where ``ticks`` ticks
    one by one would have (the backend's data the loop advanced in place)."""
    for arr in (block, *stance, body, measured):
        arr.flags.writeable = False
    cpg = c._cpg
    if int(totals[T_ADVANCES]):  # (held ticks keep the CPG state, as commits of it do)
        cpg._state = CpgState.from_block(block)
    for _ in range(ticks):  # the same sums as ticks commits
        cpg._time_s += dt
    cpg._clock_s = clock_s
    cpg._plan_cache = None
    if c.params.body.enabled:
        c._offset, c._velocity = body[:2], body[2:]
    c._feet, c._q, c._parts, c._clamped, c._grounded = stance
    c._margin = float(totals[T_MARGIN])
    com = totals[T_COM : T_COM + 3].copy()
    com.flags.writeable = False
    c._com_now = com
    c._time = float(totals[T_TIME])
    c._tick += ticks
    c.held_s = float(totals[T_HELD_S])
    c.ik_clamped_count += int(totals[T_CLAMPED])
    c.unstable_steps += int(totals[T_UNSTABLE])
    c.min_margin_m = min(c.min_margin_m, float(totals[T_MIN_MARGIN]))
    advances = int(totals[T_ADVANCES])
    if c.params.leg_search and advances:
        c.search_stats.add_first(advances)
    held_last = totals[T_HOLDING] != 0.0  # (the hold ends at the top of a tick)
    c._planner._holding = bool(held_last)
    c._enabled = c._no_legs if held_last else c._all_legs
    c._measured_contacts = measured


__all__ = ["MAX_TICKS", "FastRecord", "FastRun", "eligible", "fast_ticks"]
