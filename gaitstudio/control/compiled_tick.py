"""The controller's state packed for its compiled tick, and back.

:func:`gaitstudio.control.tick_kernel.control_tick` reads and writes the
controller's tick state in a few flat arrays. :func:`pack` builds them from
the controller's parts (fresh, writable copies: the controller's own arrays
are shared, read-only, with its snapshots), :class:`CompiledTick` holds
them with named fields, and :meth:`CompiledTick.kernel_args` lays them out
in the kernel's order. ``GaitController`` packs, runs the kernel and takes
the result back (``GaitController.commit_compiled``); the physics batch
(:mod:`gaitstudio.sim.physics_batch`) gets the same pack from
``GaitController.compiled_tick`` and loops the kernel around MuJoCo's steps.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gaitstudio.control.body import BodyParams
from gaitstudio.control.body_planner import BodyPlanner
from gaitstudio.control.stance import StanceModel
from gaitstudio.control.tick_kernel import T_STEPS, TOTALS
from gaitstudio.cpg.generator import Cpg
from gaitstudio.gait.model import BoolArray, FloatArray


class CompiledTick(NamedTuple):
    """One compiled tick's state (the stance and CPG arrays
    :func:`control_tick` writes are fresh copies, owned by whoever runs it).

    Attributes:
        block: (4, N) the CPG state theta [rad], r, x, y (written).
        kappa, active, kappa_g: the plan's target phases [rad], its active
            legs and stance integrals (``Cpg.update_args``).
        time_left_s: time to the target keyframe [s].
        k: the CPG's constants vector; ``nominal_omega``: its nominal rate [rad/s].
        body: (4,) body offset [m] and rate [m/s], grasp frame (written).
        consts: (CONSTS,) the body's target and gains, the hold's rule, the
            search margins, the reach wait (``tick_kernel.C_*``; read-only,
            shared while they do not change).
        totals: (TOTALS,) the running numbers (``tick_kernel.T_*``: the
            time, held time and tick count run on from the controller's; the
            counters start at 0 and the least margin at +inf, and a commit
            adds them to the controller's).
        measured: (N,) the feet measured in contact (the controller's, read;
            the physics batch, which writes it, takes a copy).
        feet, joint_angles, parts, clamped, support: the stance now: feet
            [m] and joint angles [rad] (N, 3), COM parts [kg m] (N, 3), IK
            clamped legs and supporting feet (N,) (written).
        masks: (2^N, N) the search's order (``arrangement_masks``).
        wait_since, wait_tick: (N,) the reach wait's book: since when [s]
            and the last tick each leg waited (the controller's own, written
            in place: nobody else holds them).
        mask: (N,) the legs the last tick updated (a buffer, written).
        stance_constants: ``StanceModel.kernel_constants()``.
    """

    block: FloatArray
    kappa: FloatArray
    active: BoolArray
    kappa_g: FloatArray
    time_left_s: float
    k: FloatArray
    nominal_omega: float
    body: FloatArray
    consts: FloatArray
    totals: FloatArray
    measured: BoolArray
    feet: FloatArray
    joint_angles: FloatArray
    parts: FloatArray
    clamped: BoolArray
    support: BoolArray
    masks: BoolArray
    wait_since: FloatArray
    wait_tick: np.ndarray
    mask: BoolArray
    stance_constants: tuple[object, ...]

    def kernel_args(self, dt: float) -> tuple[object, ...]:
        """:func:`control_tick`'s arguments for a tick of ``dt`` [s]."""
        return (
            self.block, self.kappa, self.active, self.kappa_g, self.time_left_s, float(dt),
            self.k, self.nominal_omega, self.body, self.consts, self.totals, self.measured,
            self.feet, self.joint_angles, self.parts, self.clamped, self.support,
            self.masks, self.wait_since, self.wait_tick, self.mask, *self.stance_constants,
        )  # fmt: skip


class TickState(NamedTuple):
    """The controller's state between ticks that a compiled tick reads
    (the controller's own arrays, read-only)."""

    time_s: float
    tick: int
    offset_m: FloatArray
    velocity_mps: FloatArray
    margin_m: float
    com: FloatArray
    held_s: float
    holding: bool
    measured: BoolArray
    feet: FloatArray
    joint_angles: FloatArray
    parts: FloatArray
    clamped: BoolArray
    support: BoolArray
    wait_since: FloatArray
    wait_tick: np.ndarray
    masks: BoolArray
    mask_out: BoolArray


def pack(
    state: TickState,
    cpg: Cpg,
    planner: BodyPlanner,
    body: BodyParams,
    model: StanceModel,
    search: tuple[float, bool, float, float, int],
    dt: float,
) -> CompiledTick:
    """The compiled tick of ``state`` by ``dt`` [s]: ``cpg``'s plan, the
    ``planner``'s target and hold rule under ``body``, the stance ``model``;
    ``search``: the search margin [m], whether the search runs, the reach
    wait's longest wait [s] and pinned margin [m], the footholds' mode
    (``tick_kernel.C_FOOTHOLD``)."""
    _, _, kappa, active, kappa_g, time_left, _, k, omega = cpg.update_args(dt)
    consts = _consts(planner.target, body, planner.hold_rule(body), search)
    totals = np.array(
        [state.time_s, 0.0, math.inf, 0.0, *state.com.tolist(), state.margin_m,
         state.held_s, float(state.holding), 0.0, float(state.tick), *_NO_SEARCHES]
    )  # fmt: skip
    return CompiledTick(
        cpg.state.block(), kappa, active, kappa_g, float(time_left), k, float(omega),  # type: ignore[arg-type]
        np.array(state.offset_m.tolist() + state.velocity_mps.tolist()), consts, totals,
        state.measured, np.array(state.feet), np.array(state.joint_angles),
        np.array(state.parts), np.array(state.clamped), np.array(state.support),
        state.masks, state.wait_since, state.wait_tick, state.mask_out, model.kernel_constants(),
    )  # fmt: skip


_NO_SEARCHES = (0.0,) * (TOTALS - T_STEPS)


_last_consts: list[tuple[float, float, BodyParams, tuple[object, ...], FloatArray]] = []


def _consts(
    target: FloatArray,
    body: BodyParams,
    hold: tuple[float, float, float, float, bool, float],
    search: tuple[float, bool, float, float, int],
) -> FloatArray:
    """:data:`CONSTS` of a tick (read-only). The last is kept and given
    again for the same values: they change only at a retarget or with the
    parameters, and building them costs a few microseconds a tick."""
    tx, ty = float(target[0]), float(target[1])
    rest = (*hold, *search)
    if _last_consts:
        ltx, lty, lbody, lrest, consts = _last_consts[0]
        if ltx == tx and lty == ty and lbody is body and lrest == rest:
            return consts
    margin, searching, wait, pinned, foothold = search
    consts = np.array(
        [tx, ty, body.kp, body.kd, body.max_offset_m, body.max_speed_mps, float(body.enabled),
         *hold, margin, margin if searching else -math.inf, wait, pinned,
         float(foothold), body.hold_speed_mps]
    )  # fmt: skip
    consts.flags.writeable = False
    _last_consts[:] = [(tx, ty, body, rest, consts)]
    return consts


__all__ = ["CompiledTick", "TickState", "pack"]
