"""The control tick, compiled as one call.

:func:`control_tick` is the controller's tick for robots whose legs have
the closed form: the common tick (below), the tick that searches for a
stable arrangement (the reach wait included), and the held tick (the CPG
waits while the body moves), with their epilogue (the running totals).
``GaitController.advance`` runs it on every tick (the body planner's
retargets and a transition's bookkeeping stay in Python, before and after
it); the physics batch (:mod:`gaitstudio.sim.batch_kernel`) loops the same
kernel around MuJoCo's steps. The Python tick in ``GaitController.advance``
is the path of other robots and the reference the tests hold this kernel
to.

Most ticks of a walk update every leg: the body offset takes its PD step,
every oscillator its full update, and the stance of the result (IK, leg
COMs, margin) is stable enough that the stable-arrangement search is
skipped (99 % of the ticks of the library's walks at 1 kHz). Each of those
steps is a compiled kernel already (:func:`gaitstudio.control.body.pd_kernel`,
``cpg.scalar._advance_kernel``, ``stance._stance_kernel``), but called one
by one from Python their glue (argument unpacking, small numpy calls,
objects per call) cost more than their maths: ~25 us of the ~85 us
controller tick at 1 kHz (``benchmarks/bench_physics.py``). :func:`full_update`
is the same three kernels and the ground test in one call, for the Python
tick; its reference, ``tests/control/test_tick_kernel.py``, runs the steps
one by one (``pd_step``, ``Cpg.propose``, ``on_ground``, the stance).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gaitstudio.control.arrangement import search_kernel
from gaitstudio.control.body import pd_kernel
from gaitstudio.control.stance import _stance_kernel, support_of
from gaitstudio.cpg.scalar import _advance_kernel
from gaitstudio.gait.phase import GROUND_SIN_TOL
from gaitstudio.jit import B1R, B1W, B2R, F1R, F1W, F2R, F2W, I1R, I1W, b1, f8, kernel

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

FLOATS_PER_LEG = 13
"""Floats per leg in :func:`full_update`'s ``floats`` (4 CPG rows, 3 x 3 stance)."""


@kernel(F1R, B1R, B1W)
def ground_and_measured(theta, measured, out):  # type: ignore[no-untyped-def]
    """``out`` (N,) = ``phase.on_ground(theta) & measured``: the compiled
    form of the contact rule (numba cannot call numpy's), one place for the
    compiled ticks."""
    for i in range(theta.shape[0]):
        out[i] = math.sin(theta[i]) <= GROUND_SIN_TOL and measured[i]


@kernel(F1R, B1R, F1R, B1R, B1W)
def newly_clamped(theta_now, clamped_now, theta_next, clamped_next, out):  # type: ignore[no-untyped-def]
    """``out`` (N,) = the legs whose update puts a foot on the ground by
    phase at a clamped IK target that was not one before (``clamped_*``:
    the IK clamp of the stance now and of the update); returns whether any
    does. The first half of :func:`reach_wait`'s rule."""
    found = False
    for i in range(theta_now.shape[0]):
        lands = clamped_next[i] and math.sin(theta_next[i]) <= GROUND_SIN_TOL
        was = clamped_now[i] and math.sin(theta_now[i]) <= GROUND_SIN_TOL
        out[i] = lands and not was
        found = found or out[i]
    return found


@kernel(
    F1R, F1R, F1R, B1R, F1R, f8, f8, F1R, f8,  # Cpg.update_args
    B1R, f8, f8,  # measured contacts, body offset [m]
    F2R, f8, f8, F2R, F2R, F2R, F1R, f8, f8, f8,  # StanceModel.kernel_constants
)  # fmt: skip
def advance_and_stance(  # type: ignore[no-untyped-def]
    theta, r, kappa, active, kappa_g, time_left, dt, k, nominal_omega, measured, ox, oy,
    nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
):  # fmt: skip
    """Every oscillator's update by ``dt`` [s], its ground test and its stance
    with the body at ``ox``, ``oy`` [m]: (the proposal's (4, N) theta, r, x,
    y block, its (N,) feet on the ground and measured in contact, then
    ``_stance_kernel``'s results). Shared by :func:`full_update` and the
    compiled physics loop (:mod:`gaitstudio.sim.batch_kernel`)."""
    block = _advance_kernel(theta, r, kappa, active, kappa_g, time_left, dt, k, nominal_omega)
    n = theta.shape[0]
    grounded = np.empty(n, np.bool_)
    ground_and_measured(block[0], measured, grounded)
    feet, q, parts, clamped, com, margin, support, ok = _stance_kernel(
        block[2], block[3], ox, oy, grounded,
        nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
    )  # fmt: skip
    return block, grounded, feet, q, parts, clamped, com, margin, support, ok


@kernel(
    F1R, F1R, F1R, B1R, F1R, f8, f8, F1R, f8,  # Cpg.update_args
    B1R,  # measured contacts
    f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8,  # body: state, target, gains, on
    F2R, f8, f8, F2R, F2R, F2R, F1R, f8, f8, f8,  # StanceModel.kernel_constants
)  # fmt: skip
def full_update(  # type: ignore[no-untyped-def]
    theta, r, kappa, active, kappa_g, time_left, dt, k, nominal_omega,
    measured,
    ox, oy, vx, vy, tx, ty, kp, kd, max_offset, max_speed, body_on,
    nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
):  # fmt: skip
    """Every leg's full update by ``dt`` [s] and its stance under the moved body.

    Args:
        theta .. nominal_omega: ``Cpg.update_args(dt)``.
        measured: (N,) feet the backend measures in contact.
        ox, oy, vx, vy: body offset [m] and its rate [m/s] now.
        tx, ty, kp .. max_speed: :func:`gaitstudio.control.body.pd_kernel`'s target
            and gains; ``body_on`` 0: the body stays where it is.
        nominal .. eps: ``StanceModel.kernel_constants()``.

    Returns:
        (floats, flags), packed (one array each: boxing an array for Python
        costs ~0.7 us, and a tick had ten of them); :func:`unpack` gives the
        parts. ``floats`` (FLOATS_PER_LEG * N + 9,): the proposal's (4, N)
        theta, r, x, y block; (4,) new body offset x, y [m] and rate [m/s];
        then ``_stance_kernel``'s feet, joint angles, COM parts (each
        (N, 3)), COM (3,), margin [m] and ok (1 or 0). ``flags`` (3 N,): the
        proposal's feet on the ground and measured in contact, the clamped
        legs, the support.
    """
    if body_on != 0.0:
        ox, oy, vx, vy = pd_kernel(ox, oy, vx, vy, tx, ty, dt, kp, kd, max_offset, max_speed)
    block, grounded, feet, q, parts, clamped, com, margin, support, ok = advance_and_stance(
        theta, r, kappa, active, kappa_g, time_left, dt, k, nominal_omega, measured, ox, oy,
        nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
    )  # fmt: skip
    n = theta.shape[0]
    flags = np.empty(3 * n, np.bool_)
    flags[:n] = grounded
    floats = np.empty(FLOATS_PER_LEG * n + 9)
    floats[: 4 * n] = block.ravel()
    floats[4 * n : 4 * n + 4] = (ox, oy, vx, vy)
    at = 4 * n + 4
    for part in (feet, q, parts):
        floats[at : at + 3 * n] = part.ravel()
        at += 3 * n
    floats[at : at + 3] = com
    floats[at + 3] = margin
    floats[at + 4] = 1.0 if ok else 0.0
    flags[n : 2 * n] = clamped
    flags[2 * n :] = support
    return floats, flags


# totals: the controller's running numbers, read and written in place
T_TIME, T_CLAMPED, T_MIN_MARGIN, T_UNSTABLE, T_COM, T_MARGIN = 0, 1, 2, 3, 4, 7
T_HELD_S, T_HOLDING, T_ADVANCES, T_TICK = 8, 9, 10, 11
T_STEPS, T_FIRST, T_WITHIN_5, T_WITHIN_10, T_MAX_CHECKED, T_FALLBACKS = range(12, 18)
T_CHECKED, T_FALLBACK, T_MASK = 18, 19, 20
TOTALS = 21
"""Length of :func:`control_tick`'s ``totals``: controller time [s], clamped
legs summed over ticks, least margin [m], ticks with a negative margin, the
COM (3,) [m] and margin [m] of the current stance, held time [s], holding
(0/1), clock advances (ticks not held), the tick count; the searches'
counts as ``SearchStats`` keeps them (searches, solved by the first
arrangement, within 5, within 10, the most checked, fallbacks); the last
tick's arrangements checked, fallback (0/1) and mask (:data:`MASK_NONE`,
:data:`MASK_ALL` or :data:`MASK_SOME` legs updated)."""
MASK_NONE, MASK_ALL, MASK_SOME = 0.0, 1.0, 2.0

# consts: a tick's constants (the body's target and gains, the hold's rule)
C_TX, C_TY, C_KP, C_KD, C_MAX_OFFSET, C_MAX_SPEED, C_BODY_ON = range(7)
C_HOLD_START, C_MAX_HOLD, C_SETTLE_TOL, C_SETTLED_SPEED, C_SAFE, C_ON_TIME = range(7, 13)
C_HOLD_MARGIN, C_SEARCH_MARGIN, C_REACH_WAIT, C_PINNED, C_FOOTHOLD, C_HOLD_SPEED = range(13, 19)
CONSTS = 19
"""Length of :func:`control_tick`'s ``consts``: body target x, y [m], PD
gains kp [1/s^2], kd [1/s], offset and speed bounds [m], [m/s], body on
(0/1); the hold's start [s], longest hold [s], settle tolerance [m] and
speed [m/s], safe (0/1: the planner's next margin is safe), on-time speed
[m/s] (``body_planner.on_time_fraction`` (the steady or the
transition's) * ``max_speed_mps``); the search margin [m] a held
body move must keep, the one the search keeps (-inf: no search), the reach
wait's longest wait [s] and the margin above the search margin [m] below
which no leg waits; the footholds' mode (0: no adaptation; 1: a tick that
lands a foot is handed to Python, which moves that foothold if the foot
is out of reach, ``GaitController._adapt_footholds``; 2: that, and a tick
that lifts any foot, as a moved foothold fades from its liftoff, in
Python); the speed bound while the CPG is held [m/s]."""

TICK_FULL, TICK_HELD, TICK_PYTHON = 0, 1, 2
""":func:`control_tick`'s results: the legs updated (all, or the search's
arrangement), the CPG held, or nothing done (the tick needs the Python
controller: a non-finite stance or joint target)."""


@kernel(f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, b1, f8)
def hold_ends(  # type: ignore[no-untyped-def]
    tx, ty, ox, oy, vx, vy, time_left, time_s,
    start_s, max_hold, settle_tol, settled_speed, safe, on_time,
):  # fmt: skip
    """Whether a hold ends this tick (``BodyPlanner.update``'s rule, one place
    for it and :func:`control_tick`): the body at offset ``ox``, ``oy`` [m]
    moving at ``vx``, ``vy`` [m/s] has settled at its target ``tx``, ``ty``
    [m] (closer than ``settle_tol`` [m], slower than ``settled_speed``
    [m/s]), or the COM is ``safe``, or the body can still get there on time
    (at ``on_time`` [m/s] over ``time_left`` [s] to the keyframe), or the
    hold began at ``start_s`` [s] and has lasted ``max_hold`` [s] at
    ``time_s`` [s]."""
    gap = math.hypot(tx - ox, ty - oy)
    settled = gap < settle_tol and math.hypot(vx, vy) < settled_speed
    on_time_ok = gap <= on_time * max(time_left, 0.0)
    return settled or safe or on_time_ok or time_s - start_s >= max_hold


@kernel(F2R, F2R, F2R, B1R, F2W, F2W, F2W, B1W)
def _copy_stance(feet, q, parts, clamped, feet_io, q_io, parts_io, clamped_io):  # type: ignore[no-untyped-def]
    """Copy a stance's arrays into the current ones."""
    for i in range(feet.shape[0]):
        clamped_io[i] = clamped[i]
        for c in range(3):
            feet_io[i, c], q_io[i, c], parts_io[i, c] = feet[i, c], q[i, c], parts[i, c]


@kernel(F2R, F1R, f8, F1W)
def _com(parts, base, mass, out):  # type: ignore[no-untyped-def]
    """``out`` (3,) = the COM [m] of these (N, 3) leg parts [kg m]: (base +
    the parts summed in numpy's order) / mass (``StanceEvaluator.com``)."""
    for j in range(3):
        total = parts[0, j]
        for i in range(1, parts.shape[0]):
            total += parts[i, j]
        out[j] = (base[j] + total) / mass


@kernel(F1R, F1R, B1R, B1R, f8, f8, f8, f8, f8, f8, F1R, I1R, B1W)
def reach_wait(theta_now, theta_next, clamped_now, clamped_next, margin, wait, pinned,
               search_margin, time_s, tick, wait_since, wait_tick, frozen):  # type: ignore[no-untyped-def]  # fmt: skip
    """``frozen`` (N,) = the legs the search keeps where they are this tick
    (the reach wait, ``GaitController._reach_wait``: a leg newly put on the
    ground at a clamped IK target, that has waited less than ``wait`` [s],
    unless the ``margin`` [m] is within ``pinned`` [m] of ``search_margin``
    [m]); returns whether any is. ``time_s`` [s] and ``tick``: the tick's;
    ``wait_since`` / ``wait_tick``: the book :func:`note_waits` keeps. One
    rule for the compiled and the Python tick."""
    n = theta_now.shape[0]
    for i in range(n):
        frozen[i] = False
    any_clamped = False
    for i in range(n):
        any_clamped = any_clamped or clamped_next[i]
    if wait <= 0.0 or not any_clamped or margin < search_margin + pinned:
        return False
    newly = np.empty(n, np.bool_)
    if not newly_clamped(theta_now, clamped_now, theta_next, clamped_next, newly):
        return False
    found = False
    for i in range(n):
        start = wait_since[i] if wait_tick[i] == tick - 1 else time_s
        frozen[i] = newly[i] and time_s - start < wait
        found = found or frozen[i]
    return found


@kernel(B1R, f8, f8, F1W, I1W)
def note_waits(frozen, tick, time_s, wait_since, wait_tick):  # type: ignore[no-untyped-def]
    """Book the ``frozen`` legs' wait in place: since when [s] (now at
    ``time_s``, unless the leg waited the tick before ``tick`` too) and the
    tick it waited."""
    for i in range(frozen.shape[0]):
        if frozen[i]:
            wait_since[i] = wait_since[i] if wait_tick[i] == tick - 1 else time_s
            wait_tick[i] = int(tick)


@kernel(F2R, F2R, F2R, B1R, F2R, f8, B1R)
def _kept_stance(feet, q, parts, clamped, nominal, tol, grounded):  # type: ignore[no-untyped-def]
    """The stance now as it stands (copies of its feet, joint angles, COM
    parts and clamped legs) and its support among ``grounded``
    (:func:`support_of`): the legs' side of the search when the body does
    not move."""
    support = np.empty(grounded.shape[0], np.bool_)
    support_of(feet, clamped, nominal, tol, grounded, support)
    return feet.copy(), q.copy(), parts.copy(), clamped.copy(), support


@kernel(F2R, F2R, B1R, B1R, F2R, F2R, B1R, B1R, B2R, f8, F1R, f8, f8)
def _search(feet_now, feet_next, support_now, support_next, parts_now, parts_next, swing, frozen,
            masks, margin, base, mass, eps):  # type: ignore[no-untyped-def]  # fmt: skip
    """``GaitController._search``: the search over these stances (the COM
    now of ``parts_now``, each leg's COM change of its parts' change):
    ``search_kernel``'s (row, margin [m])."""
    n = feet_now.shape[0]
    com = np.empty(3)
    _com(parts_now, base, mass, com)
    delta = np.empty((n, 2))
    for i in range(n):
        for c in range(2):
            delta[i, c] = (parts_next[i, c] - parts_now[i, c]) / mass
    return search_kernel(
        feet_now,
        feet_next,
        support_now,
        support_next,
        com[0],
        com[1],
        delta,
        swing,
        frozen,
        masks,
        margin,
        eps,
    )


@kernel(
    F2W, F1R, B1R, F1R, f8, f8, F1R, f8,  # CPG: block, its plan (Cpg.update_args), dt
    F1W, F1R, F1W, B1R,  # body (4,), consts, totals, measured contacts
    F2W, F2W, F2W, B1W, B1W,  # the stance now, read and written
    B2R, F1W, I1W, B1W,  # the search's masks, the reach wait (since, tick), the mask used
    F2R, f8, f8, F2R, F2R, F2R, F1R, f8, f8, f8,  # StanceModel.kernel_constants
)  # fmt: skip
def control_tick(  # type: ignore[no-untyped-def]
    block, kappa, active, kappa_g, time_left, dt, k, nominal_omega,
    body, consts, totals, measured,
    feet_io, q_io, parts_io, clamped_io, support_io,
    masks, wait_since, wait_tick, mask_out,
    nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
):  # fmt: skip
    """One control tick of ``dt`` [s]; returns :data:`TICK_FULL`,
    :data:`TICK_HELD` or :data:`TICK_PYTHON` (then nothing was written).

    The tick (DESIGN.md "Data flow"): the hold ends as
    ``BodyPlanner.update`` ends it (:func:`hold_ends`); the body offset
    takes its PD step; then either the CPG is held (only the body moves,
    and the move is undone if it makes the stance worse than
    ``consts[C_HOLD_MARGIN]`` allows) or every oscillator takes its full
    update, and, unless that keeps ``consts[C_SEARCH_MARGIN]`` with no leg
    waiting for reach, the stable-arrangement search
    (:func:`gaitstudio.control.arrangement.search_kernel`) picks the legs
    that update (with the body move undone when it alone hurts); then the
    epilogue adds to the totals.

    Read and written in place: ``block`` (4, N) the CPG state theta, r, x,
    y; ``body`` (4,) offset [m] and rate [m/s]; ``totals`` (:data:`TOTALS`);
    ``feet_io`` .. ``support_io`` the stance now (feet, joint angles, COM
    parts, clamped legs, support); ``wait_since`` [s] / ``wait_tick`` the
    reach wait's book; ``mask_out`` (N,) the legs updated. ``kappa`` ..
    ``nominal_omega`` are the plan of the tick (``Cpg.update_args``);
    ``consts`` (:data:`CONSTS`); ``masks`` the search order
    (``arrangement_masks``).
    """
    n = block.shape[1]
    ox, oy, vx, vy = body[0], body[1], body[2], body[3]
    tx, ty = consts[C_TX], consts[C_TY]
    body_on = consts[C_BODY_ON] != 0.0
    time_s, margin = totals[T_TIME], totals[T_MARGIN]
    holding = totals[T_HOLDING] != 0.0
    if holding and hold_ends(
        tx, ty, ox, oy, vx, vy, time_left, time_s,
        consts[C_HOLD_START], consts[C_MAX_HOLD], consts[C_SETTLE_TOL], consts[C_SETTLED_SPEED],
        consts[C_SAFE] != 0.0, consts[C_ON_TIME],
    ):  # fmt: skip
        holding = False
    px, py, pvx, pvy = ox, oy, vx, vy
    if body_on:
        px, py, pvx, pvy = pd_kernel(
            ox, oy, vx, vy, tx, ty, dt, consts[C_KP], consts[C_KD], consts[C_MAX_OFFSET],
            consts[C_HOLD_SPEED] if holding else consts[C_MAX_SPEED],
        )  # fmt: skip
    checked, fallback = 0.0, False
    grounded = np.empty(n, np.bool_)
    com = np.empty(3)
    mask = np.zeros(n, np.bool_)
    if holding:  # the CPG waits: only the body moves
        ground_and_measured(block[0], measured, grounded)
        if body_on:
            feet, q, parts, clamped, com3, m, _, ok = _stance_kernel(
                block[2], block[3], px, py, grounded,
                nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
            )  # fmt: skip
            if not ok:
                return TICK_PYTHON
            if m >= min(consts[C_HOLD_MARGIN], margin) or m >= margin:
                _copy_stance(feet, q, parts, clamped, feet_io, q_io, parts_io, clamped_io)
                margin = m
                for c in range(3):
                    totals[T_COM + c] = com3[c]
            else:
                px, py, pvx, pvy = ox, oy, 0.0, 0.0
        support_of(feet_io, clamped_io, nominal, tol, grounded, support_io)
        totals[T_HELD_S] += dt
        code = TICK_HELD
    else:  # every leg's full update, and the search when that is not stable enough
        nxt, g_next, feet_n, q_n, parts_n, clamped_n, com_n, m_all, support_n, ok = (
            advance_and_stance(
                block[0], block[1], kappa, active, kappa_g, time_left, dt, k, nominal_omega,
                measured, px, py,
                nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
            )
        )  # fmt: skip
        if not ok:
            return TICK_PYTHON
        search_margin = consts[C_SEARCH_MARGIN]
        searching = search_margin > -math.inf
        wait, pinned, tick = consts[C_REACH_WAIT], consts[C_PINNED], totals[T_TICK]
        frozen = np.zeros(n, np.bool_)
        waits = searching and reach_wait(
            block[0], nxt[0], clamped_io, clamped_n, margin, wait, pinned, search_margin, time_s,
            tick, wait_since, wait_tick, frozen,
        )  # fmt: skip
        if not searching or (m_all >= search_margin and not waits):
            row = 0  # every leg (most ticks)
            margin = m_all
            for c in range(3):
                com[c] = com_n[c]
            feet, q, parts, clamped = feet_n, q_n, parts_n, clamped_n
            for i in range(n):
                grounded[i] = support_n[i]
                mask[i] = True
        else:
            grounded_now = np.empty(n, np.bool_)
            ground_and_measured(block[0], measured, grounded_now)
            swing = np.empty(n, np.bool_)
            for i in range(n):
                swing[i] = not math.sin(block[0, i]) <= GROUND_SIN_TOL
            # the current stance under the moved body (the search weighs the
            # feet that carry the robot)
            if body_on:
                feet_c, q_c, parts_c, clamped_c, _, _, support_c, ok = _stance_kernel(
                    block[2], block[3], px, py, grounded_now,
                    nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
                )  # fmt: skip
                if not ok:
                    return TICK_PYTHON
            else:
                feet_c, q_c, parts_c, clamped_c, support_c = _kept_stance(
                    feet_io, q_io, parts_io, clamped_io, nominal, tol, grounded_now
                )
            row, res = _search(
                feet_c, feet_n, support_c, support_n, parts_c, parts_n, swing, frozen, masks,
                search_margin, base, mass, eps,
            )  # fmt: skip
            if body_on and res < min(search_margin, margin):
                # the body move itself hurts: search again without it
                px, py, pvx, pvy = ox, oy, 0.0, 0.0
                feet_c, q_c, parts_c, clamped_c, support_c = _kept_stance(
                    feet_io, q_io, parts_io, clamped_io, nominal, tol, grounded_now
                )
                feet_n, q_n, parts_n, clamped_n, _, _, support_n, ok = _stance_kernel(
                    nxt[2], nxt[3], px, py, g_next,
                    nominal, half_stride, clearance, ik_t, com_t, feet_t, base, mass, tol, eps,
                )  # fmt: skip
                if not ok:
                    return TICK_PYTHON
                waits = reach_wait(
                    block[0], nxt[0], clamped_io, clamped_n, margin, wait, pinned, search_margin,
                    time_s, tick, wait_since, wait_tick, frozen,
                )  # fmt: skip
                row, res = _search(
                    feet_c, feet_n, support_c, support_n, parts_c, parts_n, swing, frozen, masks,
                    search_margin, base, mass, eps,
                )  # fmt: skip
            margin = res
            for i in range(n):
                if row == 0:
                    mask[i] = True
                elif row > 0:
                    mask[i] = masks[row, i]
                else:
                    mask[i] = swing[i] and not frozen[i]
            feet, q, parts = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
            clamped = np.empty(n, np.bool_)
            for i in range(n):
                for c in range(3):
                    if mask[i]:
                        feet[i, c], q[i, c], parts[i, c] = feet_n[i, c], q_n[i, c], parts_n[i, c]
                    else:
                        feet[i, c], q[i, c], parts[i, c] = feet_c[i, c], q_c[i, c], parts_c[i, c]
                clamped[i] = clamped_n[i] if mask[i] else clamped_c[i]
                grounded[i] = g_next[i] if mask[i] else grounded_now[i]
            _com(parts, base, mass, com)
            support_of(feet, clamped, nominal, tol, grounded.copy(), grounded)
            for i in range(n):  # the legs kept keep their state (theta, r, x and y)
                if not mask[i]:
                    for row_ in range(4):
                        nxt[row_, i] = block[row_, i]
            checked = 1.0 if row == 0 else (row + 1.0 if row > 0 else 2.0**n)
            fallback = row < 0
        for i in range(n):  # (a backend refuses non-finite targets: Python raises)
            for c in range(3):
                if not math.isfinite(q[i, c]):
                    return TICK_PYTHON
        footholds = consts[C_FOOTHOLD]
        if footholds != 0.0:  # a foot lands (or lifts): Python's footholds
            for i in range(n):
                down_now = math.sin(block[0, i]) <= GROUND_SIN_TOL
                down_next = math.sin(nxt[0, i]) <= GROUND_SIN_TOL
                if not down_now and down_next:  # (Python checks its reach on the ground)
                    return TICK_PYTHON
                if footholds == 2.0 and down_now and not down_next:
                    return TICK_PYTHON
        # the tick is taken: write it
        if waits:
            note_waits(frozen, tick, time_s, wait_since, wait_tick)
        block[:, :] = nxt
        _copy_stance(feet, q, parts, clamped, feet_io, q_io, parts_io, clamped_io)
        for i in range(n):
            support_io[i] = grounded[i]
        for c in range(3):
            totals[T_COM + c] = com[c]
        totals[T_ADVANCES] += 1.0
        if searching:
            if row == 0:
                checked = 1.0
            totals[T_STEPS] += 1.0
            totals[T_FIRST] += 1.0 if checked == 1.0 else 0.0
            totals[T_WITHIN_5] += 1.0 if checked <= 5.0 else 0.0
            totals[T_WITHIN_10] += 1.0 if checked <= 10.0 else 0.0
            totals[T_MAX_CHECKED] = max(totals[T_MAX_CHECKED], checked)
            totals[T_FALLBACKS] += 1.0 if fallback else 0.0
        code = TICK_FULL
    # the epilogue: the body's new state and the running totals
    body[0], body[1], body[2], body[3] = px, py, pvx, pvy
    for i in range(n):
        if clamped_io[i]:
            totals[T_CLAMPED] += 1.0
    totals[T_MIN_MARGIN] = min(totals[T_MIN_MARGIN], margin)
    if margin < 0.0:
        totals[T_UNSTABLE] += 1.0
    totals[T_TIME] = time_s + dt
    totals[T_MARGIN] = margin
    totals[T_HOLDING] = 1.0 if holding else 0.0
    totals[T_TICK] += 1.0
    totals[T_CHECKED], totals[T_FALLBACK] = checked, 1.0 if fallback else 0.0
    some, every = False, True
    for i in range(n):
        mask_out[i] = mask[i]
        some = some or mask[i]
        every = every and mask[i]
    totals[T_MASK] = MASK_ALL if every else (MASK_SOME if some else MASK_NONE)
    return code


class Unpacked(NamedTuple):
    """:func:`full_update`'s results as views of its two buffers (read-only)."""

    block: FloatArray
    body: FloatArray
    grounded: BoolArray
    feet: FloatArray
    joint_angles: FloatArray
    parts: FloatArray
    clamped: BoolArray
    com: FloatArray
    margin_m: float
    support: BoolArray
    ok: bool


def unpack(floats: FloatArray, flags: BoolArray) -> Unpacked:
    """The parts of :func:`full_update`'s ``(floats, flags)``, as read-only
    views (snapshots share them; nobody may write)."""
    floats.flags.writeable = False
    flags.flags.writeable = False
    n = flags.shape[0] // 3
    a, b, c, d = 4 * n + 4, 7 * n + 4, 10 * n + 4, 13 * n + 4
    return Unpacked(
        floats[: 4 * n].reshape(4, n), floats[4 * n : a], flags[:n],
        floats[a:b].reshape(n, 3), floats[b:c].reshape(n, 3), floats[c:d].reshape(n, 3),
        flags[n : 2 * n], floats[d : d + 3], float(floats[d + 3]), flags[2 * n :],
        bool(floats[d + 4] != 0.0),
    )  # fmt: skip


__all__ = [
    "CONSTS", "FLOATS_PER_LEG", "TICK_FULL", "TICK_HELD", "TICK_PYTHON", "TOTALS", "Unpacked",
    "advance_and_stance", "control_tick", "full_update", "ground_and_measured", "hold_ends",
    "newly_clamped", "note_waits", "reach_wait", "unpack",
]  # fmt: skip
