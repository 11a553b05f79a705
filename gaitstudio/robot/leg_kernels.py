"""Compiled loops of the planar-leg fast paths (private to :mod:`gaitstudio.robot.leg_kinematics`).

Each kernel takes one of the per-leg constant tables of
:class:`gaitstudio.robot.leg_kinematics.LegConstants` (one row per leg; the column
layouts are written out at the top of each kernel) and (N, 3) float64
arrays, and returns new arrays. The maths is that of the module docstring
of :mod:`gaitstudio.robot.leg_kinematics`; the tests check it against Pinocchio
(``tests/robot/test_robot.py``) and the compiled code against its own Python
(``tests/robot/test_leg_kernels.py``).

A kernel does not raise on a non-finite input: it returns ``ok = False``
and the caller raises :class:`~gaitstudio.robot.leg_kinematics.NonFiniteError`
(numba's exceptions carry no context).
"""

from __future__ import annotations

import math

import numpy as np

from gaitstudio.jit import B1R, F1R, F2R, f8, i8, kernel

CLAMP_TOL = 1e-9
"""A target farther than this [m] / [rad] outside the workspace counts as clamped."""
_TAU = 2.0 * math.pi


@kernel(F1R, f8, f8, f8, f8, f8)
def _knee_for_fixed_thigh(k, q2, rho, zeta, lo3, hi3):  # type: ignore[no-untyped-def]
    """J3 angle [rad] pointing the shin at (rho, zeta) [m] (leg plane, about J2) with J2 at q2.

    Used when J2 hits a limit: the foot then moves on a circle around the
    knee, and the point of that circle nearest the target is taken (J3
    clamped to its nearer limit). ``k``: the leg's IK row.
    """
    tn, ang_s, s3, ang_t = k[31], k[32], k[33], k[27]
    knee_angle = ang_t - q2
    kx, kz = tn * math.cos(knee_angle), tn * math.sin(knee_angle)
    phi = math.atan2(zeta - kz, rho - kx)
    q3 = s3 * (ang_s - q2 - phi)
    q3 = (q3 - lo3) % _TAU + lo3
    if q3 <= hi3:
        return q3
    # outside the range: the nearer limit, measured around the circle
    return hi3 if q3 - hi3 < lo3 + _TAU - q3 else lo3


@kernel(F2R, F2R)
def ik(table, feet):  # type: ignore[no-untyped-def]
    """Closed-form IK of every leg: (angles (N, 3) [rad], clamped (N,), ok).

    ``table`` columns: origin (0-2) [m], basis b00..b22 (3-11), sigma1 (12),
    h2 (13), limits lo1 hi1 lo2 hi2 lo3 hi3 (14-19), reach min/max (20-21),
    t^2 + s^2 (22), 1/(2ts) (23), q3 = a3 + b3 acos(cos psi) (24-25),
    branch (26), thigh angle (27), |shin| (28), thigh (29-30), |thigh| (31),
    shin angle (32), sigma3 (33), shin rotated by the thigh angle (34-35).
    ``feet``: (N, 3) contact-point targets in the body frame [m].

    A target out of reach is clamped (flagged in ``clamped``): one too far
    away at a height the leg reaches keeps that height, the foot nearer
    the yaw axis on the line to the target, so a foot meant to be on the
    ground stays on it and carries (clamped toward the shoulder instead, it
    rose off the ground and the support was lost: hind -> quadruped at
    phase 0.41 deadlocked with both front feet hanging, issue 21); a target
    too near, beyond the yaw or thigh limits, or at a height out of reach
    goes to about the nearest reachable point, as does a far one whose
    point at its height needs the thigh past a limit.
    """
    n = table.shape[0]
    angles = np.empty((n, 3))
    clamped = np.zeros(n, np.bool_)
    tol = CLAMP_TOL
    for i in range(n):
        px, py, pz = feet[i, 0], feet[i, 1], feet[i, 2]
        if not math.isfinite(px + py + pz):
            return angles, clamped, False
        k = table[i]
        dx, dy, dz = px - k[0], py - k[1], pz - k[2]
        b00, b01, b02 = k[3], k[4], k[5]
        b10, b11, b12 = k[6], k[7], k[8]
        b20, b21, b22 = k[9], k[10], k[11]
        s1, h2 = k[12], k[13]
        lo1, hi1, lo2, hi2, lo3, hi3 = k[14], k[15], k[16], k[17], k[18], k[19]
        rmin, rmax, ts2, inv2ts, a3, b3, br = k[20], k[21], k[22], k[23], k[24], k[25], k[26]
        tx, tz, snct, snst = k[29], k[30], k[34], k[35]
        if b22 == 1.0:  # yaw axis along body z (Daisy): the leg basis is a yaw rotation
            le = b00 * dx + b10 * dy
            ln = b01 * dx + b11 * dy
            zeta = dz - h2
        else:
            le = b00 * dx + b10 * dy + b20 * dz
            ln = b01 * dx + b11 * dy + b21 * dz
            zeta = b02 * dx + b12 * dy + b22 * dz - h2
        q1 = s1 * math.atan2(ln, le)
        if lo1 <= q1 <= hi1:
            q1c, rho, off_plane = q1, math.hypot(le, ln), False
        else:
            q1c = hi1 if q1 > hi1 else lo1
            cb, sb = math.cos(s1 * q1c), math.sin(s1 * q1c)
            rho = le * cb + ln * sb
            # the target is projected into the yaw-clamped leg plane
            off_plane = abs(ln * cb - le * sb) > tol
        dist = math.hypot(rho, zeta)
        dist_c = rmax if dist > rmax else (rmin if dist < rmin else dist)
        cp = (dist_c * dist_c - ts2) * inv2ts  # cos(psi), psi = thigh-to-shin angle
        cp = 1.0 if cp > 1.0 else (-1.0 if cp < -1.0 else cp)
        q3 = a3 + b3 * math.acos(cp)
        # the distance clamp keeps q3 in its limits up to rounding
        q3 = hi3 if q3 > hi3 else (lo3 if q3 < lo3 else q3)
        sp = br * math.sqrt(1.0 - cp * cp)
        # q2 = angle(J2->foot at q2 = 0) - angle(J2->target), wrapped into (-pi, pi]
        vx, vz = tx + snct * cp - snst * sp, tz + snst * cp + snct * sp
        q2 = math.atan2(vz * rho - vx * zeta, vx * rho + vz * zeta)
        if dist > rmax and abs(zeta) < rmax:
            # too far: the foot keeps its height and comes in along rho (a
            # foot on the ground stays on it, nearer the hip), unless that
            # point needs the thigh past a limit (then the direction clamp)
            rho_h = math.copysign(math.sqrt(rmax * rmax - zeta * zeta), rho)
            q2_h = math.atan2(vz * rho_h - vx * zeta, vx * rho_h + vz * zeta)
            if lo2 <= q2_h <= hi2:
                q2 = q2_h
        if lo2 <= q2 <= hi2:
            clamped[i] = off_plane or abs(dist_c - dist) > tol
        else:
            q2 = hi2 if q2 > hi2 else lo2
            q3 = _knee_for_fixed_thigh(k, q2, rho, zeta, lo3, hi3)
            clamped[i] = True
        angles[i, 0], angles[i, 1], angles[i, 2] = q1c, q2, q3
    return angles, clamped, True


@kernel(F1R, f8, f8, f8)
def _leg_to_body(k, e, n, w):  # type: ignore[no-untyped-def]
    """Body-frame (x, y, z) of leg-basis coordinates (e, n, w): columns 0-2 of
    ``k`` plus the basis (columns 3-11) applied to them. The feet and COM
    tables share this layout (columns 0-2: the J1 origin [m], or the leg's
    mass times it [kg m] with (e, n, w) mass-weighted too)."""
    b00, b01, b02 = k[3], k[4], k[5]
    b10, b11, b12 = k[6], k[7], k[8]
    b20, b21, b22 = k[9], k[10], k[11]
    if b22 == 1.0:  # yaw axis along body z: the leg basis is a yaw rotation
        return k[0] + b00 * e + b01 * n, k[1] + b10 * e + b11 * n, k[2] + w
    return (
        k[0] + b00 * e + b01 * n + b02 * w,
        k[1] + b10 * e + b11 * n + b12 * w,
        k[2] + b20 * e + b21 * n + b22 * w,
    )


@kernel(F2R, F2R)
def com_parts(table, q):  # type: ignore[no-untyped-def]
    """m_leg * com_leg (N, 3) of each leg in the body frame [kg m], and ok.

    ``table`` columns: leg mass times origin (0-2) [kg m], basis (3-11),
    sigma1 (12), sigma3 (13), m3 (14), J3 COM minus thigh (15-16) [m],
    then the constant parts xi0, zeta0, e1, n0, w0 (17-21) [kg m].
    ``q``: (N, 3) joint angles [rad].
    """
    n = table.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        q1, q2, q3 = q[i, 0], q[i, 1], q[i, 2]
        if not math.isfinite(q1 + q2 + q3):
            return out, False
        k = table[i]
        s1, s3, m3, dx, dz = k[12], k[13], k[14], k[15], k[16]
        c, s = math.cos(q3), s3 * math.sin(q3)
        xi = m3 * (dx * c + dz * s) + k[17]
        ze = m3 * (dz * c - dx * s) + k[18]
        c, s = math.cos(q2), math.sin(q2)
        e0 = xi * c + ze * s + k[19]
        w = ze * c - xi * s + k[21]
        n0 = k[20]
        c, s = math.cos(q1), s1 * math.sin(q1)
        e, nn = e0 * c - n0 * s, e0 * s + n0 * c
        out[i, 0], out[i, 1], out[i, 2] = _leg_to_body(k, e, nn, w)
    return out, True


@kernel(F2R, F2R)
def feet(table, q):  # type: ignore[no-untyped-def]
    """Contact points (N, 3) in the body frame [m] of joint angles q (N, 3) [rad], and ok.

    ``table`` columns: origin (0-2) [m], basis (3-11), sigma1 (12), h2 (13),
    thigh (14-15), shin (16-17), foot offset along n (18) [m], sigma3 (19).
    """
    n = table.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        q1, q2, q3 = q[i, 0], q[i, 1], q[i, 2]
        if not math.isfinite(q1 + q2 + q3):
            return out, False
        k = table[i]
        s1, h2, tx, tz, sx, sz, nu, s3 = k[12], k[13], k[14], k[15], k[16], k[17], k[18], k[19]
        c, s = math.cos(q3), s3 * math.sin(q3)
        xi, ze = sx * c + sz * s + tx, sz * c - sx * s + tz
        c, s = math.cos(q2), math.sin(q2)
        xi, ze = xi * c + ze * s, ze * c - xi * s + h2
        c, s = math.cos(q1), s1 * math.sin(q1)
        e, nn = xi * c - nu * s, xi * s + nu * c
        out[i, 0], out[i, 1], out[i, 2] = _leg_to_body(k, e, nn, ze)
    return out, True


@kernel(F2R, F2R, F2R)
def ik_with_com(ik_table, com_table, targets):  # type: ignore[no-untyped-def]
    """:func:`ik` and :func:`com_parts` of its angles in one call:
    (angles, clamped, parts, ok)."""
    angles, clamped, ok = ik(ik_table, targets)
    if not ok:
        return angles, clamped, np.zeros_like(angles), False
    parts, _ = com_parts(com_table, angles)
    return angles, clamped, parts, True


@kernel(F2R, F2R, B1R, f8, f8)
def _unclamped_with_offset(table, feet, mask, ox, oy):  # type: ignore[no-untyped-def]
    """No leg of ``mask`` is clamped by :func:`ik` with its foot at ``feet``
    minus (ox, oy, 0) [m]; False too for a non-finite target."""
    pts = np.empty((feet.shape[0], 3))
    for i in range(feet.shape[0]):
        pts[i, 0], pts[i, 1], pts[i, 2] = feet[i, 0] - ox, feet[i, 1] - oy, feet[i, 2]
    _, clamped, ok = ik(table, pts)
    reached = ok
    for i in range(feet.shape[0]):
        reached = reached and not (mask[i] and clamped[i])
    return reached


@kernel(F2R, F2R, B1R, F2R, B1R, f8, f8, i8)
def reachable_fraction(table, feet_a, mask_a, feet_b, mask_b, ox, oy, steps):  # type: ignore[no-untyped-def]
    """The largest fraction s of the body offset (ox, oy) [m] (1, else
    bisection in ``steps`` halvings from [0, 1]) at which :func:`ik` clamps
    no leg of ``mask_a`` with its foot at ``feet_a`` (N, 3) [m] and none of
    ``mask_b`` at ``feet_b``, both shifted by -s (ox, oy, 0).
    :meth:`gaitstudio.control.body_planner.BodyPlanner._reachable` for planar legs;
    the legs outside a mask do not matter (IK is per leg)."""
    any_a, any_b = mask_a.any(), mask_b.any()
    lo, hi, scale = 0.0, 1.0, 1.0
    for it in range(steps + 1):
        sx, sy = scale * ox, scale * oy
        ok = not any_a or _unclamped_with_offset(table, feet_a, mask_a, sx, sy)
        ok = ok and (not any_b or _unclamped_with_offset(table, feet_b, mask_b, sx, sy))
        if it == 0:
            if ok:
                return 1.0
        elif ok:
            lo = scale
        else:
            hi = scale
        scale = 0.5 * (lo + hi)
    return lo
