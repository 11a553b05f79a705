"""The compiled loop of :mod:`gaitstudio.sim.physics_batch`: fast control ticks
and MuJoCo's steps between them, with no Python in between.

A fast tick is the controller's common tick (as :mod:`gaitstudio.control.tick_kernel`:
the body's PD step, every oscillator's update, the ground test and the
stance, stable enough that the stable-arrangement search is skipped) or
its held tick (the CPG waits while the body moves), committed, its joint
targets written to ``data.ctrl``, ``mj_step`` run
``substeps`` times through MuJoCo's C entry point (:data:`MJ_STEP`), and
the measured state read back (:func:`gaitstudio.sim.physics_kernels.measure`)
for the next tick. The loop stops *before* a tick that needs the Python
controller (the body planner's retarget, a new target keyframe, the search,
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
import numpy as np

from gaitstudio.control.body import pd_kernel
from gaitstudio.control.stance import _stance_kernel
from gaitstudio.control.tick_kernel import advance_and_stance, ground_and_measured, newly_clamped
from gaitstudio.geometry.stability import _grounded_margin_kernel
from gaitstudio.jit import B1R, B1W, B2W, F1R, F1W, F2R, F2W, I1R, f8, i8, kernel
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


@kernel(F2R, F2R, F2R, B1R, F2W, F2W, F2W, B1W)
def _copy_stance(feet, q, parts, clamped, feet_io, q_io, parts_io, clamped_io):  # type: ignore[no-untyped-def]
    """Copy a stance's arrays into the current ones."""
    for i in range(feet.shape[0]):
        clamped_io[i] = clamped[i]
        for c in range(3):
            feet_io[i, c], q_io[i, c], parts_io[i, c] = feet[i, c], q[i, c], parts[i, c]


# totals: the controller's running numbers, read and written in place
T_TIME, T_BTIME, T_CLAMPED, T_MIN_MARGIN, T_UNSTABLE = 0, 1, 2, 3, 4
T_COM, T_MARGIN, T_BODY_CHECK, T_HELD_S, T_HOLDING, T_ADVANCES = 5, 8, 9, 10, 11, 12
TOTALS = 13
"""Length of ``totals``: controller time [s], backend time [s], clamped legs
summed, least margin [m], ticks with a negative margin, COM (3,) [m] and
margin [m] of the current stance, the next body check [s]
(``MujocoBackend._next_body_check_s``), held time [s], holding (0/1),
clock advances (ticks not held)."""
# hold: the planner's hold constants
H_START, H_MAX, H_SETTLE_TOL, H_SETTLED_SPEED, H_SAFE, H_SEARCH_MARGIN, H_ON_TIME = range(7)


@kernel(
    numba.typeof(MJ_STEP), i8, i8, i8, f8,  # mj_step, model, data, substeps, timestep
    F2R, I1R, I1R, F2R, F1R, f8,  # the body check: geom_xmat, geoms, kinds, sizes, bounds, period
    i8, f8, f8,  # max ticks, dt [s], next planner update [s]
    F2W, F1R, B1R, F1R, F1R, I1R, i8, F1R, f8,  # CPG: block, plan per clock advance
    F1W, f8, f8, f8, f8, f8, f8, f8, F1R,  # body state (4,), target, gains, on, hold
    F2R, f8, f8, F2R, F2R, F2R, F1R, f8, f8, f8, f8,  # stance constants, search margin
    F1W, F1R, F1R, F2R, F2R, F2R, i8, I1R, I1R, I1R, i8, f8, f8, f8, f8,  # MjData views
    F1W, B1W, F2W, F2W, F2W, B1W, B1W,  # totals, contacts, the stance now (read, written)
    F1W, B2W, F1W, F1W, B1W,  # per tick: time, contacts, measured margin, base x, held
)  # fmt: skip
def fast_ticks(  # type: ignore[no-untyped-def]
    mj_step, model, data, substeps, timestep,
    geom_xmat, check_ids, check_kinds, check_sizes, check_rbound, check_period,
    max_ticks, dt, next_update_s,
    block, kappa, active, kappa_g, time_left, keyframes, k0, k, omega,
    body, tx, ty, kp, kd, max_offset, max_speed, body_on, hold,
    nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps, search_margin,
    ctrl, qpos, sensordata, geom_xpos, xmat, subtree_com, base_q, qadr, touch_adr,
    foot_geoms, base_body, foot_radius, threshold, fall_height, cos_fall,
    totals, measured, feet_io, q_io, parts_io, clamped_io, support_io,
    rec_time, rec_contacts, rec_margin, rec_x, rec_held,
):  # fmt: skip
    """Up to ``max_ticks`` ticks of ``dt`` [s]; returns (ticks, stop code).

    A tick is GaitController.step's fast path, or its held tick while the
    body planner holds the CPG (the body's PD step alone, kept when the
    stance stays safe enough; the hold ends as BodyPlanner.update ends it).

    Read and written in place: ``block`` (4, N) the CPG state theta, r, x,
    y; ``body`` (4,) offset [m] and rate [m/s]; ``totals`` (:data:`TOTALS`);
    ``measured`` (N,) the contacts the next tick uses; ``feet_io`` ..
    ``support_io`` the current stance (GaitController's ``_feet``, ``_q``,
    ``_parts``, ``_clamped``, ``_grounded``). ``time_left`` / ``keyframes``
    (>= max_ticks,) are the plan after each number of clock advances
    (:func:`gaitstudio.cpg.scalar.run_gait`'s), ``k0`` the keyframe the run
    may stay in; ``hold`` the planner's hold constants (``H_*``); the
    ``search_margin`` -inf without the search. The records (>= max_ticks
    rows) get one row per tick.
    """
    n = block.shape[1]
    ox, oy, vx, vy = body[0], body[1], body[2], body[3]
    time_s, btime_s = totals[T_TIME], totals[T_BTIME]
    margin = totals[T_MARGIN]
    holding = totals[T_HOLDING] != 0.0
    adv = int(totals[T_ADVANCES])
    grounded = np.empty(n, np.bool_)
    newly = np.empty(n, np.bool_)
    for j in range(max_ticks):
        if time_s >= next_update_s or keyframes[adv] != k0:
            return j, STOP_PYTHON
        if holding:  # BodyPlanner.update: the hold ends when settled, safe, on time or too long
            gap = math.hypot(tx - ox, ty - oy)
            speed = math.hypot(vx, vy)
            settled = gap < hold[H_SETTLE_TOL] and speed < hold[H_SETTLED_SPEED]
            on_time = gap <= hold[H_ON_TIME] * max(time_left[adv], 0.0)
            if settled or hold[H_SAFE] != 0.0 or on_time or time_s - hold[H_START] >= hold[H_MAX]:
                holding = False
        px, py, pvx, pvy = ox, oy, vx, vy
        if body_on != 0.0:
            px, py, pvx, pvy = pd_kernel(ox, oy, vx, vy, tx, ty, dt, kp, kd, max_offset, max_speed)
        if holding:  # the CPG waits: only the body moves
            ground_and_measured(block[0], measured, grounded)
            if body_on != 0.0:
                feet, q, parts, clamped, com, m, _, ok = _stance_kernel(
                    block[2], block[3], px, py, grounded,
                    nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
                )  # fmt: skip
                if not ok:
                    return j, STOP_PYTHON
                if m >= min(hold[H_SEARCH_MARGIN], margin) or m >= margin:
                    _copy_stance(feet, q, parts, clamped, feet_io, q_io, parts_io, clamped_io)
                    margin = m
                    for c in range(3):
                        totals[T_COM + c] = com[c]
                else:
                    px, py, pvx, pvy = ox, oy, 0.0, 0.0
            for i in range(n):  # GaitController._support
                lifted = clamped_io[i] and feet_io[i, 2] > nominal[i, 2] + tol
                support_io[i] = grounded[i] and not lifted
            totals[T_HELD_S] += dt
        else:  # every leg's full update, stable enough without the search
            nxt, grounded, feet, q, parts, clamped, com, m, support, ok = advance_and_stance(
                block[0], block[1], kappa, active, kappa_g, time_left[adv], dt, k, omega,
                measured, px, py,
                nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
            )  # fmt: skip
            if not ok or not m >= search_margin:
                return j, STOP_PYTHON
            searching = search_margin > -math.inf  # a leg that would wait for reach: Python decides
            if searching and newly_clamped(block[0], clamped_io, nxt[0], clamped, newly):
                return j, STOP_PYTHON
            for i in range(n):  # (MujocoBackend.step refuses non-finite targets)
                for c in range(3):
                    if not math.isfinite(q[i, c]):
                        return j, STOP_PYTHON
            block[:, :] = nxt
            _copy_stance(feet, q, parts, clamped, feet_io, q_io, parts_io, clamped_io)
            support_io[:] = support
            margin = m
            for c in range(3):
                totals[T_COM + c] = com[c]
            adv += 1
        # the rest of GaitController.step, then MujocoBackend.step and observe
        ox, oy, vx, vy = px, py, pvx, pvy
        for i in range(n):
            for c in range(3):
                ctrl[3 * i + c] = q_io[i, c]
            if clamped_io[i]:
                totals[T_CLAMPED] += 1.0
        totals[T_MIN_MARGIN] = min(totals[T_MIN_MARGIN], margin)
        if margin < 0.0:
            totals[T_UNSTABLE] += 1.0
        time_s += dt
        for _ in range(substeps):
            mj_step(model, data)
            btime_s += timestep
        pos, _, _, fpos, _, contacts, mcom, cos_tilt = measure(
            qpos, sensordata, geom_xpos, xmat, subtree_com, base_q, qadr, touch_adr,
            foot_geoms, base_body, foot_radius, threshold,
        )  # fmt: skip
        for i in range(n):
            measured[i] = contacts[i]
            rec_contacts[j, i] = contacts[i]
        m_margin = _grounded_margin_kernel(fpos, contacts, mcom[0], mcom[1], eps)
        rec_time[j], rec_margin[j], rec_x[j], rec_held[j] = time_s, m_margin, pos[0], holding
        body[0], body[1], body[2], body[3] = ox, oy, vx, vy
        totals[T_TIME], totals[T_BTIME], totals[T_MARGIN] = time_s, btime_s, margin
        totals[T_HOLDING], totals[T_ADVANCES] = 1.0 if holding else 0.0, adv
        if pos[2] < fall_height or cos_tilt < cos_fall or not math.isfinite(m_margin):
            return j + 1, STOP_MEASURE  # (the backend latches the fall)
        if btime_s >= totals[T_BODY_CHECK]:  # the body check of MujocoBackend.state
            if check_ids.shape[0] > 0:
                _, _, lowest = lowest_points(
                    geom_xpos, geom_xmat, check_ids, check_kinds, check_sizes, check_rbound
                )
                if not lowest >= 0.0:  # (perhaps) touching: the backend decides
                    return j + 1, STOP_MEASURE
            totals[T_BODY_CHECK] = btime_s + check_period
    return max_ticks, STOP_DONE


__all__ = ["MJ_STEP", "STOP_DONE", "STOP_MEASURE", "STOP_PYTHON", "TOTALS", "fast_ticks"]
