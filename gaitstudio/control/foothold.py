"""Foothold adaptation: a foot that lands out of reach stands where it reached.

The task-space map puts a landing foot at the front of its stride, at the
nominal foot plus half a stride. When the body stands back (out of hind,
the body is ~0.28 m behind its centre; the front legs land first), that
point is out of IK reach: the IK clamps it, the foot touches the ground at
the nearest point it reaches, and, left at that, it is dragged along at full
reach for as long as the target stays out of reach (a foot that slides, and
in MuJoCo one that does not carry). With the adaptation
(``ControllerParams.foothold_adaptation``) the leg's nominal foot moves, at
the tick it lands, so that its target is a point it reaches: the farthest
one on its track, the segment from its nominal foot toward the target
(:func:`landing_point`: it lands short, where it would stand under a body
that had come), or, when that point would leave the COM less far inside
than the tick's search kept it, the point the IK's clamp put it at, pulled
a hair further into reach (:func:`landing_shift`, :data:`INWARD_M`). The
foot then stays on that spot on the ground for the whole stance, as the
stride carries it backward under the body. The shift fades while the leg
next lifts and swings (:func:`shift_weight`), so it lands at its own
nominal foot again if the body is there by then.

Pure functions on (N,) and (N, 2) arrays; the controller
(``GaitController._adapt_footholds``) owns the shifts and writes them into
its stance evaluator's nominal feet. Lengths in metres, phases in radians,
the body frame throughout.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gaitstudio.gait.phase import on_ground
from gaitstudio.robot import leg_kernels

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: How far past the point IK reached the adapted target lies, toward the
#: leg [m]: the reached point is on the edge of the reach, and a target on
#: the edge may clamp again by rounding (the IK's tolerance is 1e-9 m); so
#: little that the stance, and the margin the search kept, stay as they were.
INWARD_M = 1e-6
#: How far inside the edge of its reach [m], back along its track, a foot
#: that lands out of reach stands (:func:`landing_point`): at the touchdown
#: the stride barely moves a foot (x ~ -cos theta is flat at pi), and a
#: body still on its way away from it would take a foot on the very edge
#: out of reach again within a tick (pentapod -> tetrapod at 5.607 s,
#: lambda 25: 10 clamped ticks).
REACH_MARGIN_M = 0.005
#: The swing phase [rad] by which a shift has faded to nothing: under a
#: quarter cycle, so a leg held raised (at pi/2) keeps none and one that
#: swings lands at its own nominal foot.
FADE_RAD = 0.45 * math.pi
_BISECTIONS = 20
_NO_GAP_M = 1e-12


def shift_weight(theta: FloatArray) -> FloatArray:
    """(N,) how much of each leg's foothold shift applies at phases
    ``theta`` (N,) [rad]: 1 on the ground (stance, theta in [pi, 2 pi)); in
    the air it falls linearly from 1 at liftoff (0) to 0 at
    :data:`FADE_RAD`, and stays 0 for the rest of the swing."""
    theta = np.mod(np.asarray(theta, float), 2.0 * math.pi)
    air = np.clip(1.0 - theta / FADE_RAD, 0.0, 1.0)
    return np.where(on_ground(theta), 1.0, air)


def landing_shift(
    reached_xy: FloatArray, target_xy: FloatArray, inward_m: float = INWARD_M
) -> FloatArray:
    """(N, 2) the shift [m] that moves each target ``target_xy`` (N, 2) onto
    the point ``reached_xy`` (N, 2) its IK reached, and ``inward_m`` beyond
    it along the same line (into reach); zero where they are less than
    1e-12 m apart (no direction to go on in)."""
    gap = np.asarray(reached_xy, float) - np.asarray(target_xy, float)
    length = np.hypot(gap[:, 0], gap[:, 1])
    some = length > _NO_GAP_M
    scale = np.where(some, (length + inward_m) / np.where(some, length, 1.0), 0.0)
    return gap * scale[:, None]


def landing_point(
    ik_table: FloatArray,
    anchor: FloatArray,
    target: FloatArray,
    leg: int,
    margin_m: float = REACH_MARGIN_M,
) -> FloatArray:
    """(2,) where leg ``leg``'s foot lands [m] when its target ``target``
    (N, 3) row is out of reach: the farthest point toward it, on the
    segment from its ``anchor`` (N, 3) row (its nominal foot with the body
    centred: in reach, as the robot stands there) on the ground, that
    closed-form IK (``ik_table``: ``LegConstants.ik``) reaches, by
    bisection to 2^-20 of the segment, less ``margin_m`` [m] back toward
    the anchor (not before it). The foot keeps its track: it lands
    short of its stride's front, where it would stand relative to a body
    that had come (not where the IK's clamp puts it, pulled in toward the
    leg's yaw axis)."""
    mask = np.zeros(anchor.shape[0], bool)
    mask[leg] = True
    way = np.asarray(target, float)[leg, :2] - np.asarray(anchor, float)[leg, :2]
    fraction = leg_kernels.reachable_fraction(
        ik_table, anchor, mask, anchor, np.zeros_like(mask), -way[0], -way[1], _BISECTIONS
    )
    length = float(np.hypot(way[0], way[1]))
    if length > 0.0:  # back from the edge of the reach, toward the anchor
        fraction = max(0.0, fraction - margin_m / length)
    return np.asarray(anchor[leg, :2] + fraction * way)


def landed(theta_before: FloatArray, theta_after: FloatArray) -> BoolArray:
    """(N,) legs on the ground at ``theta_after`` that were in the air at
    ``theta_before`` [rad]: the legs that touched down this tick."""
    return np.asarray(on_ground(theta_after) & ~on_ground(theta_before))


__all__ = [
    "FADE_RAD",
    "INWARD_M",
    "REACH_MARGIN_M",
    "landed",
    "landing_point",
    "landing_shift",
    "shift_weight",
]
