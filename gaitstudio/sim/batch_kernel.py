"""The compiled loop of :mod:`gaitstudio.sim.physics_batch`: fast control ticks
and MuJoCo's steps between them, with no Python in between.

A fast tick is the controller's own compiled tick
(:func:`gaitstudio.control.tick_kernel.control_tick`: the common tick, every
leg updated with no search, or the held tick, the CPG waiting while the
body moves), its joint targets written to ``data.ctrl``, ``mj_step`` run
``substeps`` times through MuJoCo's C entry point (:data:`MJ_STEP`), and
the measured state read back (:func:`gaitstudio.sim.physics_kernels.measure`)
for the next tick. The loop stops *before* a tick that needs the Python
controller (the body planner's retarget, a new target keyframe,
a non-finite stance: nothing of it is written) and *after* a tick whose
measured state the Python backend must judge (a fall, the periodic body
check finding a geom that may touch the floor, fewer than three
contacts).

MuJoCo's Python bindings turn MuJoCo's errors into exceptions; called from
here they cannot, so an ``mju_error`` inside ``mj_step`` (none happens on a
sane model: errors are for broken models and exhausted memory, and contact
overflow is a warning) would end the process.
"""

from __future__ import annotations

import ctypes
import math
from pathlib import Path

import mujoco
import numba

from gaitstudio.control.tick_kernel import (
    T_ADVANCES,
    T_CHECKED,
    T_TIME,
    TICK_HELD,
    TICK_PYTHON,
    control_tick,
)
from gaitstudio.geometry.stability import _grounded_margin_kernel
from gaitstudio.jit import B1R, B1W, B2R, B2W, F1R, F1W, F2R, F2W, I1R, I1W, f8, i8, kernel
from gaitstudio.sim.physics_kernels import lowest_points, measure

STOP_DONE = 0
"""The loop ran every tick asked for."""
STOP_PYTHON = 1
"""The next tick needs the Python controller (it did not run)."""
STOP_MEASURE = 2
"""The last tick's measured state needs the Python backend."""


def _load_mj_step() -> ctypes._CFuncPtr:  # type: ignore[name-defined]
    """``mj_step`` of the very MuJoCo library the bindings loaded (the same
    file, so the same process-wide copy), typed for numba: the model and
    data pointers as 64-bit integers."""
    package = Path(mujoco.__file__).parent
    libs = sorted(package.glob("libmujoco.so*"))
    if not libs:
        raise ImportError(f"no libmujoco.so in {package}")
    lib = ctypes.CDLL(str(libs[-1]))
    lib.mj_versionString.restype = ctypes.c_char_p
    if lib.mj_versionString().decode() != mujoco.mj_versionString():
        raise ImportError(f"{libs[-1]} is not the MuJoCo the bindings use")
    step = lib.mj_step
    step.argtypes = [ctypes.c_int64, ctypes.c_int64]
    step.restype = None
    return step


MJ_STEP = _load_mj_step()
"""``mj_step(const mjModel*, mjData*)``, called with ``model._address``, ``data._address``."""


# clock: the backend's numbers, read and written in place
K_TIME, K_BODY_CHECK = 0, 1
CLOCK = 2
"""Length of ``clock``: the backend's time [s] and its next body check [s]
(``MujocoBackend.next_body_check_s``)."""


@kernel(
    numba.typeof(MJ_STEP), i8, i8, i8, f8,  # mj_step, model, data, substeps, timestep
    F2R, I1R, I1R, F2R, F1R, f8,  # the body check: geom_xmat, geoms, kinds, sizes, bounds, period
    i8, f8, f8,  # max ticks, dt [s], next planner update [s]
    F2W, F1R, B1R, F1R, F1R, I1R, i8, F1R, f8,  # CPG: block, plan per clock advance
    F1W, F1R, F1W, F1W, B1W, F2W, F2W, F2W, B1W, B1W,  # control_tick's body .. the stance now
    B2R, F1W, I1W, B1W,  # control_tick's masks, reach wait (since, tick), mask used
    F2R, f8, f8, F2R, F2R, F2R, F1R, f8, f8, f8,  # stance constants
    F1W, F1R, F1R, F2R, F2R, F2R, i8, I1R, I1R, I1R, i8, f8, F1R, f8, f8,  # MjData views
    F1W, B2W, F1W, F1W, B1W, B2W, F1W,  # per tick: time, contacts, margin, x, held, mask, checked
)  # fmt: skip
def fast_ticks(  # type: ignore[no-untyped-def]
    mj_step, model, data, substeps, timestep,
    geom_xmat, check_ids, check_kinds, check_sizes, check_rbound, check_period,
    max_ticks, dt, next_update_s,
    block, kappa, active, kappa_g, time_left, keyframes, k0, k, omega,
    body, consts, totals, clock, measured, feet_io, q_io, parts_io, clamped_io, support_io,
    masks, wait_since, wait_tick, mask_out,
    nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
    ctrl, qpos, sensordata, geom_xpos, xmat, subtree_com, base_q, qadr, touch_adr,
    foot_geoms, base_body, foot_radius, contact_rule, fall_height, cos_fall,
    rec_time, rec_contacts, rec_margin, rec_x, rec_held, rec_enabled, rec_checked,
):  # fmt: skip
    """Up to ``max_ticks`` ticks of ``dt`` [s]; returns (ticks, stop code).

    A tick is the controller's compiled tick
    (:func:`gaitstudio.control.tick_kernel.control_tick`, the very kernel
    ``GaitController.advance`` runs), its joint targets written to
    ``ctrl``, MuJoCo's steps and the measured state read back. ``body`` ..
    ``support_io`` are ``control_tick``'s state (``GaitController.compiled_tick``
    packs them), read and written in place, with ``clock``
    (:data:`CLOCK`) the backend's. ``time_left`` / ``keyframes``
    (>= max_ticks,) are the plan after each number of clock advances
    (``Cpg.clock_plans``), ``k0`` the keyframe the run may stay in. The
    records (>= max_ticks rows) get one row per tick.
    """
    n = block.shape[1]
    for j in range(max_ticks):
        adv = int(totals[T_ADVANCES])
        if totals[T_TIME] >= next_update_s or keyframes[adv] != k0:
            return j, STOP_PYTHON
        code = control_tick(
            block, kappa, active, kappa_g, time_left[adv], dt, k, omega,
            body, consts, totals, measured, feet_io, q_io, parts_io, clamped_io, support_io,
            masks, wait_since, wait_tick, mask_out,
            nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
        )  # fmt: skip
        if code == TICK_PYTHON:
            return j, STOP_PYTHON
        # MujocoBackend.step and observe
        for i in range(n):
            for c in range(3):
                ctrl[3 * i + c] = q_io[i, c]
        for _ in range(substeps):
            mj_step(model, data)
            clock[K_TIME] += timestep
        pos, _, _, fpos, _, contacts, mcom, cos_tilt = measure(
            qpos, sensordata, geom_xpos, xmat, subtree_com, base_q, qadr, touch_adr,
            foot_geoms, base_body, foot_radius, contact_rule,
        )  # fmt: skip
        for i in range(n):
            measured[i] = contacts[i]
            rec_contacts[j, i] = contacts[i]
        m_margin = _grounded_margin_kernel(fpos, contacts, mcom[0], mcom[1], eps)
        rec_time[j], rec_margin[j], rec_x[j] = totals[T_TIME], m_margin, pos[0]
        rec_held[j] = code == TICK_HELD
        for i in range(n):
            rec_enabled[j, i] = mask_out[i]
        rec_checked[j] = totals[T_CHECKED]
        if pos[2] < fall_height or cos_tilt < cos_fall or not math.isfinite(m_margin):
            return j + 1, STOP_MEASURE  # (the backend latches the fall)
        if clock[K_TIME] >= clock[K_BODY_CHECK]:  # the body check of MujocoBackend.state
            if check_ids.shape[0] > 0:
                _, _, lowest = lowest_points(
                    geom_xpos, geom_xmat, check_ids, check_kinds, check_sizes, check_rbound
                )
                if not lowest >= 0.0:  # (perhaps) touching: the backend decides
                    return j + 1, STOP_MEASURE
            clock[K_BODY_CHECK] = clock[K_TIME] + check_period
    return max_ticks, STOP_DONE


__all__ = ["CLOCK", "MJ_STEP", "STOP_DONE", "STOP_MEASURE", "STOP_PYTHON", "fast_ticks"]
