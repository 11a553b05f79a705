"""Leg kinematics: closed-form yaw-pitch-pitch legs (the numerical
fallback for other chains is :mod:`gaitstudio.robot.leg_numerical`).

Pure functions on numpy arrays (no state), used by :class:`gaitstudio.robot.model.Robot`.

A *planar* leg is a 3-joint revolute chain J1 (yaw), J2, J3 (pitch) where
the J2 and J3 axes are parallel, the J2 axis is perpendicular to and
intersects the J1 axis, and the foot lies in the plane through J2
perpendicular to the pitch axis. Its geometry is read from a Pinocchio model
at the zero configuration and expressed in a per-leg *leg basis* attached to
the J1 joint frame:

- ``e``: the radial direction of the foot at q = 0 (perpendicular to J1),
- ``n``: the J2 axis,
- ``w = e x n``: along the J1 axis (up for Daisy).

A rotation by q about ``n`` acts on (xi, zeta) = (e, w) coordinates as
(xi, zeta) -> (xi cos q + zeta sin q, -xi sin q + zeta cos q), i.e. it
subtracts q from the angle atan2(zeta, xi). The yaw joint turns (e, n) by
``sigma1 * q1`` about ``w`` (sigma1 = +-1 is the J1 axis' sign along w).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gaitstudio.errors import NonFiniteError
from gaitstudio.robot import leg_kernels

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

GEOMETRY_TOL = 1e-7
"""Tolerance [m] / [-] of the planar-leg tests on the model geometry."""
_TAU = 2.0 * math.pi


@dataclass(frozen=True)
class PlanarLegs:
    """Constants of N planar legs (see the module docstring), stacked.

    Attributes:
        origin: (N, 3) J1 joint origin in the body frame [m].
        basis: (N, 3, 3) columns e, n, w of the leg basis in the body frame.
        sigma1, sigma3: (N,) +-1, J1 axis along w; J3 axis along n.
        h2: (N,) J2 height along w above the J1 origin [m].
        thigh: (N, 2) J2 -> J3 vector (xi, zeta) at q = 0 [m].
        shin: (N, 2) J3 -> foot vector (xi, zeta) at q = 0 [m].
        foot_nu: (N,) foot offset along n (0 for a planar leg) [m].
        lower, upper: (N, 3) joint limits [rad].
        masses: (N, 3) masses of the J1, J2, J3 bodies [kg].
        com1: (N, 3) J1 body COM in (e, n, w) about the J1 origin [m].
        com2, com3: (N, 3) J2 and J3 body COMs in (xi, nu, zeta) about J2 [m].
        branch: (N,) -1 or +1, the sign of the angle psi from the thigh to
            the shin allowed by the J3 limits (Daisy knee-up: -1).
        psi_abs_min, psi_abs_max: (N,) range of |psi| within the J3 limits.
        reach_min, reach_max: (N,) J2-foot distance range [m].
    """

    origin: FloatArray
    basis: FloatArray
    sigma1: FloatArray
    sigma3: FloatArray
    h2: FloatArray
    thigh: FloatArray
    shin: FloatArray
    foot_nu: FloatArray
    lower: FloatArray
    upper: FloatArray
    masses: FloatArray
    com1: FloatArray
    com2: FloatArray
    com3: FloatArray
    branch: FloatArray
    psi_abs_min: FloatArray
    psi_abs_max: FloatArray
    reach_min: FloatArray
    reach_max: FloatArray


def _revolute_axis(model: pin.Model, data: pin.Data, joint_id: int) -> FloatArray | None:
    """Unit axis of a 1-dof revolute joint in the world frame at the current q, else None."""
    joint = model.joints[joint_id]
    if joint.nv != 1 or joint.nq != 1:
        return None
    jac = pin.getJointJacobian(model, data, joint_id, pin.LOCAL_WORLD_ALIGNED)[:, joint.idx_v]
    angular = np.asarray(jac[3:], dtype=float)
    if abs(np.linalg.norm(angular) - 1.0) > GEOMETRY_TOL:
        return None
    return angular


def _planar_leg(
    model: pin.Model, data: pin.Data, joint_ids: tuple[int, int, int], foot_frame: int
) -> dict[str, object] | None:
    """Constants of one planar leg (data holds the zero configuration), else None."""
    axes = [_revolute_axis(model, data, j) for j in joint_ids]
    if any(a is None for a in axes):
        return None
    a1, a2, a3 = (np.asarray(a) for a in axes)
    o1, o2, o3 = (np.asarray(data.oMi[j].translation) for j in joint_ids)
    foot = np.asarray(data.oMf[foot_frame].translation)
    j2_off_axis = (o2 - o1) - np.dot(o2 - o1, a1) * a1
    if (
        abs(np.dot(a1, a2)) > GEOMETRY_TOL
        or np.linalg.norm(np.cross(a2, a3)) > GEOMETRY_TOL
        or np.linalg.norm(j2_off_axis) > GEOMETRY_TOL
        or abs(np.dot(foot - o2, a2)) > GEOMETRY_TOL
    ):
        return None
    e = np.cross(a2, a1)
    radial = (foot - o2) - np.dot(foot - o2, a1) * a1
    if np.dot(radial, e) < -GEOMETRY_TOL:
        e = -e
    n = a2
    w = np.cross(e, n)
    to_leg = np.stack([e, n, w])  # rows: world -> (e, n, w)
    # snap rounding noise so that axis-aligned legs take the cheaper fast paths
    to_leg[np.abs(to_leg) < 1e-12] = 0.0
    unit = np.abs(np.abs(to_leg) - 1.0) < 1e-12
    to_leg[unit] = np.sign(to_leg[unit])

    def rel2(point: FloatArray) -> FloatArray:
        return to_leg @ (point - o2)

    coms = []
    masses = []
    for j in joint_ids:
        inertia = model.inertias[j]
        masses.append(float(inertia.mass))
        coms.append(np.asarray(data.oMi[j].act(inertia.lever)))
    thigh = rel2(o3)[[0, 2]]
    shin = rel2(foot)[[0, 2]] - thigh
    return {
        "origin": o1,
        "basis": to_leg.T,
        "sigma1": float(np.sign(np.dot(a1, w))),
        "sigma3": float(np.sign(np.dot(a3, n))),
        "h2": float(np.dot(o2 - o1, w)),
        "thigh": thigh,
        "shin": shin,
        "foot_nu": float(rel2(foot)[1]),
        "masses": np.array(masses),
        "com1": to_leg @ (coms[0] - o1),
        "com2": rel2(coms[1]),
        "com3": rel2(coms[2]),
    }


def _branch_ranges(
    thigh: FloatArray, shin: FloatArray, sigma3: float, lo3: float, hi3: float
) -> tuple[float, float, float]:
    """(branch sign, min |psi|, max |psi|) allowed by the J3 limits [rad]."""
    offset = np.arctan2(shin[1], shin[0]) - np.arctan2(thigh[1], thigh[0])
    psi = np.sort([offset - sigma3 * lo3, offset - sigma3 * hi3])
    mid = np.arctan2(np.sin(psi.mean()), np.cos(psi.mean()))
    sign = 1.0 if mid > 0 else -1.0
    # psi as a continuous angle around the branch: shift the interval next to mid
    shift = mid - psi.mean()
    a, b = sign * (psi + shift)
    lo, hi = min(a, b), max(a, b)
    return sign, float(np.clip(lo, 0.0, np.pi)), float(np.clip(hi, 0.0, np.pi))


def planar_legs_from_model(
    model: pin.Model,
    joint_ids: list[tuple[int, int, int]],
    foot_frames: list[int],
    lower: FloatArray,
    upper: FloatArray,
) -> PlanarLegs | None:
    """Planar-leg constants of every leg (base at the identity, q = 0), or None.

    None when any leg is not a planar yaw-pitch-pitch chain; the caller then
    uses :func:`gaitstudio.robot.leg_numerical.numerical_leg_ik` and Pinocchio for every leg.
    """
    data = model.createData()
    q0 = pin.neutral(model)
    pin.forwardKinematics(model, data, q0)
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, q0)
    legs = [_planar_leg(model, data, ids, f) for ids, f in zip(joint_ids, foot_frames, strict=True)]
    if any(leg is None for leg in legs):
        return None
    stack = {key: np.array([leg[key] for leg in legs if leg is not None]) for key in legs[0] or {}}
    branch, psi_min, psi_max = np.array(
        [
            _branch_ranges(
                stack["thigh"][i], stack["shin"][i], stack["sigma3"][i], lower[i, 2], upper[i, 2]
            )
            for i in range(len(legs))
        ]
    ).T
    t = np.linalg.norm(stack["thigh"], axis=1)
    s = np.linalg.norm(stack["shin"], axis=1)

    def reach(psi: FloatArray) -> FloatArray:
        return np.sqrt(np.maximum(t * t + s * s + 2 * t * s * np.cos(psi), 0.0))

    arrays = {k: np.ascontiguousarray(v, dtype=float) for k, v in stack.items()}
    return PlanarLegs(
        lower=np.array(lower, dtype=float),
        upper=np.array(upper, dtype=float),
        branch=branch,
        psi_abs_min=psi_min,
        psi_abs_max=psi_max,
        reach_min=reach(psi_max),
        reach_max=reach(psi_min),
        **arrays,  # type: ignore[arg-type]
    )


@dataclass(frozen=True)
class LegConstants:
    """Per-leg constant tables of the compiled fast paths (one row per leg).

    Build with :func:`leg_constants`; the column layouts are documented in
    the kernels of :mod:`gaitstudio.robot.leg_kernels` that read them.

    Attributes:
        ik: (N, 36) table of :func:`gaitstudio.robot.leg_kernels.ik`.
        feet: (N, 20) table of :func:`gaitstudio.robot.leg_kernels.feet`.
        com: (N, 22) table of :func:`gaitstudio.robot.leg_kernels.com_parts`.
    """

    ik: FloatArray
    feet: FloatArray
    com: FloatArray


def _q3_offset(legs: PlanarLegs, i: int) -> float:
    """Offset [rad] with q3 = sigma3 * (offset - psi) inside the J3 limits for the branch's psi."""
    off = math.atan2(legs.shin[i, 1], legs.shin[i, 0]) - math.atan2(
        legs.thigh[i, 1], legs.thigh[i, 0]
    )
    psi_mid = legs.branch[i] * 0.5 * (legs.psi_abs_min[i] + legs.psi_abs_max[i])
    q3_mid = legs.sigma3[i] * (off - psi_mid)
    limits_mid = 0.5 * (legs.lower[i, 2] + legs.upper[i, 2])
    turns = round((limits_mid - q3_mid) / _TAU)
    return float(off + legs.sigma3[i] * turns * _TAU)


def leg_constants(legs: PlanarLegs, foot_radius: float = 0.0) -> LegConstants:
    """Constants of the fast paths; ``foot_radius`` [m] turns foot origins into contact points."""
    ik, feet, com = [], [], []
    for i in range(len(legs.h2)):
        thigh, shin = legs.thigh[i], legs.shin[i]
        t2, s2 = float(thigh @ thigh), float(shin @ shin)
        ang_t = math.atan2(thigh[1], thigh[0])
        ox, oy, oz = legs.origin[i]
        basis = tuple(legs.basis[i].ravel())
        s1, s3, br = legs.sigma1[i], legs.sigma3[i], legs.branch[i]
        lo, hi = legs.lower[i], legs.upper[i]
        ik.append(
            (
                *(ox, oy, oz - foot_radius, *basis, s1, legs.h2[i]),
                *(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]),
                *(legs.reach_min[i], legs.reach_max[i], t2 + s2, 1.0 / (2.0 * math.sqrt(t2 * s2))),
                *(s3 * _q3_offset(legs, i), -s3 * br, br, ang_t, math.sqrt(s2), *thigh),
                *(math.sqrt(t2), math.atan2(shin[1], shin[0]), s3),
                *(math.sqrt(s2) * math.cos(ang_t), math.sqrt(s2) * math.sin(ang_t)),
            )
        )
        feet.append(
            (ox, oy, oz - foot_radius, *basis, s1, legs.h2[i], *thigh, *shin, legs.foot_nu[i], s3)
        )
        m1, m2, m3 = legs.masses[i]
        c1, c2, c3 = legs.com1[i], legs.com2[i], legs.com3[i]
        mass = m1 + m2 + m3
        com.append(
            (
                *(mass * ox, mass * oy, mass * oz, *basis, s1, s3),
                *(m3, c3[0] - thigh[0], c3[2] - thigh[1], m3 * thigh[0] + m2 * c2[0]),
                *(m3 * thigh[1] + m2 * c2[2], m1 * c1[0], m2 * c2[1] + m3 * c3[1] + m1 * c1[1]),
                (m2 + m3) * legs.h2[i] + m1 * c1[2],
            )
        )

    def table(rows: list[tuple[float, ...]]) -> FloatArray:
        arr = np.ascontiguousarray(np.array(rows, dtype=np.float64))
        arr.flags.writeable = False
        return arr

    return LegConstants(table(ik), table(feet), table(com))


def planar_feet(constants: LegConstants, q: FloatArray) -> FloatArray:
    """Contact points (N, 3) in the body frame [m] for joint angles q (N, 3) [rad].

    Raises:
        NonFiniteError: an angle is not finite.
    """
    out, ok = leg_kernels.feet(constants.feet, _f64(q, constants))
    if not ok:
        raise NonFiniteError("joint angle is not finite")
    return out  # type: ignore[no-any-return]


def planar_com_contributions(constants: LegConstants, q: FloatArray) -> FloatArray:
    """Mass-weighted leg COMs m_leg * com_leg (N, 3) in the body frame [kg m].

    Raises:
        NonFiniteError: an angle is not finite.
    """
    out, ok = leg_kernels.com_parts(constants.com, _f64(q, constants))
    if not ok:
        raise NonFiniteError("joint angle is not finite")
    return out  # type: ignore[no-any-return]


def planar_ik(constants: LegConstants, feet: FloatArray) -> tuple[FloatArray, BoolArray, int]:
    """Closed-form IK: joint angles (N, 3) [rad] putting the contact points at ``feet``.

    ``feet`` (N, 3) are contact points in the body frame [m]. Unreachable
    targets are clamped, in this order: the yaw to its limits (the target is
    then projected into the leg plane), the J2-foot distance into its range
    (too far: at the target's height, nearer the yaw axis, when the leg
    reaches that height, so a foot on the ground stays on it; else
    radially toward J2), then J2 to its limits. J3 follows from the
    distance and stays within its limits.

    Returns:
        (joint angles (N, 3) [rad], clamped (N,) bool, number clamped).

    Raises:
        NonFiniteError: a target is not finite.
    """
    angles, clamped, ok = leg_kernels.ik(constants.ik, _f64(feet, constants))
    if not ok:
        raise NonFiniteError("foot target is not finite")
    return angles, clamped, int(np.count_nonzero(clamped))


def planar_ik_with_com(
    constants: LegConstants, feet: FloatArray
) -> tuple[FloatArray, BoolArray, int, FloatArray]:
    """:func:`planar_ik` plus :func:`planar_com_contributions` of its angles, in
    one call (the controller needs both for every candidate stance).

    Returns:
        (joint angles (N, 3) [rad], clamped (N,), number clamped, m_leg *
        com_leg (N, 3) [kg m]).

    Raises:
        NonFiniteError: a target is not finite.
    """
    targets = _f64(feet, constants)
    angles, clamped, parts, ok = leg_kernels.ik_with_com(constants.ik, constants.com, targets)
    if not ok:
        raise NonFiniteError("foot target is not finite")
    return angles, clamped, int(np.count_nonzero(clamped)), parts


def _f64(values: FloatArray, constants: LegConstants) -> FloatArray:
    """``values`` as a float64 (N, 3) array for these legs (no copy when it is
    one). The kernels index by the tables' rows without bounds checks, so
    the shape is checked here.

    Raises:
        ValueError: not (N, 3).
    """
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape != (constants.ik.shape[0], 3):
        raise ValueError(f"expected shape ({constants.ik.shape[0]}, 3), got {arr.shape}")
    return arr
