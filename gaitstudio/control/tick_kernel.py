"""The common control tick, compiled as one call.

Most ticks of a walk update every leg: the body offset takes its PD step,
every oscillator its full update, and the stance of the result (IK, leg
COMs, margin) is stable enough that the stable-arrangement search is
skipped (99 % of the ticks of the library's walks at 1 kHz). Each of those
steps is a compiled kernel already (:func:`gaitstudio.control.body.pd_kernel`,
``cpg.scalar._advance_kernel``, ``stance._stance_kernel``), but called one
by one from Python their glue (argument unpacking, small numpy calls,
objects per call) cost more than their maths: ~25 us of the ~85 us
controller tick at 1 kHz (``benchmarks/bench_physics.py``). :func:`full_update`
is the same three kernels and the ground test in one call.

:class:`gaitstudio.control.controller.GaitController` uses it when the robot's legs
all have the closed form (the compiled stance); otherwise, and as the
reference ``tests/control/test_tick_kernel.py`` compares against, it runs the steps
one by one (``pd_step``, ``Cpg.propose``, ``on_ground``, the stance).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gaitstudio.control.body import pd_kernel
from gaitstudio.control.stance import _stance_kernel
from gaitstudio.cpg.scalar import _advance_kernel
from gaitstudio.gait.phase import GROUND_SIN_TOL
from gaitstudio.jit import B1R, B1W, F1R, F2R, f8, kernel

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
    does. The reach wait's rule (``GaitController._reach_wait``), one place
    for the controller and the compiled physics tick."""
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
    "FLOATS_PER_LEG", "Unpacked", "advance_and_stance", "full_update", "ground_and_measured",
    "newly_clamped", "unpack",
]  # fmt: skip
