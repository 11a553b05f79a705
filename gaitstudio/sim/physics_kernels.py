"""Compiled loops of the MuJoCo backend's per-step work (private to
:mod:`gaitstudio.sim.physics`).

Every control tick the backend writes the joint targets into ``data.ctrl``
and reads the measured state out of ``data``: about fifteen small numpy
calls (fancy indexing, copies, comparisons) that cost more than MuJoCo's own
1 ms step of Daisy on a slow machine. The kernels take numpy views of the
``MjData`` arrays (``data.qpos`` and the like share MuJoCo's memory) and do
each in one call; ``tests/sim/test_physics.py`` checks them against MuJoCo's
arrays read directly. The fall check's lowest points of the body's geoms
(:func:`lowest_points`, every few steps) are closed forms, checked against
an independent reference and points sampled on the shapes.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from gaitstudio.jit import F1R, F1W, F2R, I1R, f8, i8, kernel

# MuJoCo's geom type codes of the shapes with a closed-form lowest point
SPHERE = int(mujoco.mjtGeom.mjGEOM_SPHERE)
CAPSULE = int(mujoco.mjtGeom.mjGEOM_CAPSULE)
ELLIPSOID = int(mujoco.mjtGeom.mjGEOM_ELLIPSOID)
CYLINDER = int(mujoco.mjtGeom.mjGEOM_CYLINDER)
BOX = int(mujoco.mjtGeom.mjGEOM_BOX)


@kernel(F1W, F2R)
def write_targets(ctrl, targets):  # type: ignore[no-untyped-def]
    """Copy joint targets (N, 3) [rad] row by row into ``ctrl`` (3N,);
    False (and nothing written) if one is not finite."""
    n = targets.shape[0]
    for i in range(n):
        for j in range(3):
            if not math.isfinite(targets[i, j]):
                return False
    for i in range(n):
        for j in range(3):
            ctrl[3 * i + j] = targets[i, j]
    return True


@kernel(F1R, F1R, F2R, F2R, F2R, i8, I1R, I1R, I1R, i8, f8, F1R)
def measure(  # type: ignore[no-untyped-def]
    qpos, sensordata, geom_xpos, xmat, subtree_com, base_q, qadr, touch_adr, foot_geoms,
    base_body, foot_radius, contact_rule,
):  # fmt: skip
    """The measured state of one step, as new arrays.

    Returns (base position (3,) [m], base quaternion wxyz (4,), joint angles
    (N, 3) [rad], foot contact points (N, 3) [m] (foot centre minus
    ``foot_radius`` in z), normal forces (N,) [N], contacts (N,), COM (3,)
    [m], cos(tilt) of the base (R[2, 2])). ``contact_rule`` (2,): a foot is
    in contact when its normal force is above ``contact_rule[0]`` [N] or
    its contact point is below ``contact_rule[1]`` [m] above the floor
    (z = 0): ``PhysicsParams.contact_force_threshold_n`` and
    ``contact_height_m``.
    """
    threshold, height = contact_rule[0], contact_rule[1]
    n = foot_geoms.shape[0]
    pos = np.empty(3)
    for j in range(3):
        pos[j] = qpos[base_q + j]
    quat = np.empty(4)
    for j in range(4):
        quat[j] = qpos[base_q + 3 + j]
    joints = np.empty((n, 3))
    for i in range(n):
        for j in range(3):
            joints[i, j] = qpos[qadr[3 * i + j]]
    feet = np.empty((n, 3))
    forces = np.empty(n)
    contacts = np.empty(n, np.bool_)
    for i in range(n):
        g = foot_geoms[i]
        feet[i, 0], feet[i, 1] = geom_xpos[g, 0], geom_xpos[g, 1]
        feet[i, 2] = geom_xpos[g, 2] - foot_radius
        forces[i] = sensordata[touch_adr[i]]
        contacts[i] = forces[i] > threshold or feet[i, 2] < height
    com = np.empty(3)
    for j in range(3):
        com[j] = subtree_com[base_body, j]
    return pos, quat, joints, feet, forces, contacts, com, xmat[base_body, 8]


@kernel(F2R, F2R, I1R, I1R, F2R, F1R)
def lowest_points(geom_xpos, geom_xmat, ids, kinds, sizes, rbound):  # type: ignore[no-untyped-def]
    """Lowest world z [m] of the geoms ``ids`` (K,), which are exact (K,),
    and the least of them (inf for no geoms).

    ``kinds`` (K,) are their MuJoCo geom types, ``sizes`` (K, 3) their
    sizes, ``rbound`` (K,) their bounding-sphere radii [m]. Closed form on
    the geom's pose for spheres, capsules, cylinders, boxes and ellipsoids
    (the support point of the shape in -z; row 2 of the rotation holds the
    world-z components of the geom's axes); any other shape gets the
    bounding-sphere lower bound and ``exact`` False.
    """
    k = ids.shape[0]
    low = np.empty(k)
    exact = np.ones(k, np.bool_)
    least = math.inf
    for n in range(k):
        g = ids[n]
        z = geom_xpos[g, 2]
        a, b, c = geom_xmat[g, 6], geom_xmat[g, 7], geom_xmat[g, 8]
        s0, s1, s2 = sizes[n, 0], sizes[n, 1], sizes[n, 2]
        kind = kinds[n]
        if kind == SPHERE:
            low[n] = z - s0
        elif kind == CAPSULE:
            low[n] = z - abs(c) * s1 - s0
        elif kind == CYLINDER:
            low[n] = z - abs(c) * s1 - s0 * math.sqrt(max(1.0 - c * c, 0.0))
        elif kind == BOX:
            low[n] = z - (abs(a) * s0 + abs(b) * s1 + abs(c) * s2)
        elif kind == ELLIPSOID:
            low[n] = z - math.sqrt((a * s0) ** 2 + (b * s1) ** 2 + (c * s2) ** 2)
        else:
            low[n] = z - rbound[n]
            exact[n] = False
        least = min(least, low[n])
    return low, exact, least
