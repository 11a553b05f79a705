"""Predictive body translation (paper Section V.C).

The CPG is played forward to the next keyframe; the support polygon there is
intersected with the current one, and a PD controller moves the body toward
the centroid of the intersection (toward the next polygon's centroid when
they do not overlap). Everything here is planar (x, y) in the *grasp frame*:
the frame in which the task-space CPG places the feet, with the body at
``body_offset`` from its origin.

Feet that stay on the ground do not move in the world, but they move backward
in the grasp frame while the robot walks. To intersect "now" with "at the next
keyframe" in one frame, the predicted polygon is shifted by the displacement
of the feet that are grounded at both times (``ground_shift``), which puts it
into the ground-fixed frame that coincides with the grasp frame now.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gaitstudio.errors import ControllerError
from gaitstudio.geometry import convex, convex_kernels
from gaitstudio.jit import f8, kernel

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class BodyParams:
    """Parameters of the body translation.

    Attributes:
        enabled: translate the body at all.
        kp: PD stiffness [1/s^2] (offset acceleration per metre of error).
        kd: PD damping [1/s]; the default makes the loop critically damped.
        max_offset_m: bound on the body offset from the grasp origin [m].
        max_speed_mps: bound on the body speed relative to the grasp [m/s].
        hold_speed_mps: the bound while the CPG is held [m/s] (every foot
            stays where it is and only the body moves, so the hold lasts its
            way over this speed). 0.35 (0.25 until 2026-12-25, as
            ``max_speed_mps``): into hind the body still goes ~0.13 m back
            after the last front foot rises, and 182 of certify's 2,160
            kinematic runs held 0.5 s or more (43 with this alone, none
            with ``transition_on_time_fraction`` too). Raising
            ``max_speed_mps`` alike left 65 and rocked hind off its feet
            in physics.
        update_period_s: how often the predicted target is recomputed [s]
            (the PD runs every tick; the polygon maths runs at this rate).
        hold_threshold_m: at a keyframe change, hold the CPG when the body is
            farther than this from its new target [m] ...
        hold_margin_m: ... and the COM is less than this inside the next
            keyframe's support polygon [m] (a body already in a safe place
            never waits); the hold ends once it is this far inside (plus
            ``settle_tol_m``). Below it the body target is first made safe
            for the feet down now. 3 cm (4.5 cm until 2026-12-25): the
            search still keeps every liftoff ``search_margin_m`` inside,
            and a hold that waits for 4.5 cm sat out the tail of the PD
            approach (quadruped held 0.64 s at each diagonal handover,
            0.44 s now; certify's kinematic sweep: 1,503 -> 1,662 of 2,160
            runs pass).
        settle_tol_m: release the hold once the body is this close [m].
        max_hold_s: never hold longer than this at one keyframe change [s].
        on_time_fraction: a hold lasts only until the body can cover the
            rest of its way at this fraction of ``max_speed_mps`` in the time
            left to the next keyframe (the CPG then moves again while the
            body arrives; 0: hold until settled or safe). Holding the whole
            way made every keyframe change of hind wait ~1 s (issue 21).
            In a steady gait: 0.3 and 0.5 rocked hind off its feet in
            physics (6 and 75 of 180 certify runs with the COM outside).
            Not used in a transition (``transition_on_time_fraction``).
        transition_on_time_fraction: ``on_time_fraction`` while a
            transition runs, until its legs couple (after the CPG's part
            ends, too: tetrapod -> hind at phase 0 held 0.54 s at hind's
            first keyframe, 0.37 s now), and while the start-up's CPG part
            runs (the start-up records no coupling). 0.3: a hold at a transition's first
            keyframe waited for the whole of a 0.15 m body move into hind
            (0.55-0.69 s, certify's stall bound is 0.5 s); now it ends once
            the body can arrive on time and the search guards each liftoff.
            Kinematic certify 2,114 -> 2,157 of 2,160 runs pass; physics
            certify keeps 0 ticks with the COM outside (2026-12-25).
        target_rule: "centroid" is the paper's rule (the COM goes to the
            centroid of the intersection); "nearest" (default) sends it to
            the point of the intersection, shrunk by ``target_margin_m``,
            nearest to where the COM is with the body centred. On Daisy the
            centroid rule sways the body ~0.18 m sideways in every tripod
            step, which takes the far corner feet out of reach; "nearest"
            moves the body only as far as stability needs and brings it back
            to the centre when it can.
        target_margin_m: how far inside the intersection the "nearest"
            target must be [m].
        lookahead: in a transition, with the "nearest" rule, look one
            keyframe further than the paper: the target is the point,
            nearest the COM, of the intersection also cut by the support of
            the destination's keyframe after the transition's end (the feet
            down all through it), when that leaves room; so the body starts
            for the destination's first support while the legs still move.
            A transition into hind held 0.8 s after its end while the body
            went ~0.2 m back. Not in a steady gait: there hind's body then
            stood ~0.29 m back for most of its cycle, and a transition out
            of it landed the front feet out of reach (issue 21, 2026-12-25).
        home_shift: draw the body over the centre of the feet the gait
            walks on (its raised legs left out) rather than over the centre
            of all feet, when those feet do not surround that centre by
            ``target_margin_m``
            (:meth:`gaitstudio.control.body_planner.BodyPlanner.home_shift`;
            zero for gaits that walk on every leg, and pentapod). Hind then stands ~0.28 m
            back, where its supports' diagonals cross, and each diagonal
            handover is a short move: its holds went from 0.84 s at every
            other keyframe to 0.36 s at each, and it walks 0.42 m per 10 s
            in physics once started, against 0.18 m (issue 21, 2026-12-25).
            A transition's default duration also grows to the time the body
            needs to reach the destination's home at ``max_speed_mps``.
    """

    enabled: bool = True
    kp: float = 80.0
    kd: float = 2.0 * float(np.sqrt(80.0))
    max_offset_m: float = 0.45
    max_speed_mps: float = 0.25
    hold_speed_mps: float = 0.35
    update_period_s: float = 0.02
    hold_threshold_m: float = 0.01
    hold_margin_m: float = 0.03
    target_rule: str = "nearest"
    target_margin_m: float = 0.06
    settle_tol_m: float = 0.004
    max_hold_s: float = 2.0
    on_time_fraction: float = 0.0
    transition_on_time_fraction: float = 0.3
    lookahead: bool = True
    home_shift: bool = True

    def __post_init__(self) -> None:
        positive = ("kp", "kd", "max_offset_m", "max_speed_mps", "hold_speed_mps")
        for name in (*positive, "update_period_s"):
            if not float(getattr(self, name)) > 0.0:
                raise ControllerError(f"BodyParams.{name} must be > 0")
        if self.settle_tol_m <= 0 or self.hold_threshold_m < self.settle_tol_m:
            raise ControllerError("BodyParams: need 0 < settle_tol_m <= hold_threshold_m")
        for name in ("on_time_fraction", "transition_on_time_fraction"):
            if not 0.0 <= float(getattr(self, name)) <= 1.0:
                raise ControllerError(f"BodyParams.{name} must be in [0, 1]")
        if self.max_hold_s < 0:
            raise ControllerError("BodyParams.max_hold_s must be >= 0")
        if self.target_rule not in ("nearest", "centroid"):
            raise ControllerError("BodyParams.target_rule must be 'nearest' or 'centroid'")
        if self.target_margin_m < 0:
            raise ControllerError("BodyParams.target_margin_m must be >= 0")


@dataclass(frozen=True)
class BodyTarget:
    """Where the centre of mass should go, in the grasp frame [m].

    Attributes:
        point: (2,) the target for the COM's ground projection.
        polygon_now: (H, 2) current support polygon (ccw; may be degenerate).
        polygon_next: (H, 2) predicted polygon at the next keyframe, shifted
            into the current ground-fixed frame.
        region: (H, 2) their intersection (empty when they do not overlap).
    """

    point: FloatArray
    polygon_now: FloatArray
    polygon_next: FloatArray
    region: FloatArray


def ground_shift(
    feet_now_xy: FloatArray,
    grounded_now: BoolArray,
    feet_next_xy: FloatArray,
    grounded_next: BoolArray,
) -> FloatArray:
    """Mean displacement (2,) [m] of the feet grounded now and at the prediction.

    Those feet do not move in the world, so their displacement in the grasp
    frame is minus the grasp frame's own motion. Zero when no foot is
    grounded at both times.
    """
    both = np.asarray(grounded_now, bool) & np.asarray(grounded_next, bool)
    if not both.any():
        return np.zeros(2)
    return np.mean(feet_next_xy[both] - feet_now_xy[both], axis=0)


def predictive_target(
    feet_now_xy: FloatArray,
    grounded_now: BoolArray,
    feet_next_xy: FloatArray,
    grounded_next: BoolArray,
    preferred_xy: FloatArray | None = None,
    margin_m: float = 0.0,
) -> BodyTarget:
    """The paper's body target: centroid of (current polygon ∩ next polygon).

    Args:
        feet_now_xy: (N, 2) feet now in the grasp frame [m].
        grounded_now: (N,) feet on the ground now.
        feet_next_xy: (N, 2) predicted feet at the next keyframe, grasp frame.
        grounded_next: (N,) predicted grounded feet at the next keyframe.
        preferred_xy: None for the paper's centroid rule; else the point the
            target is drawn to: the target is the point of the intersection,
            shrunk by ``margin_m``, nearest to it (the preferred point itself
            when it is inside; the centroid when the shrunk region is empty).
        margin_m: shrink distance for the ``preferred_xy`` rule [m].

    Returns:
        The target; where the polygons do not overlap (or one is degenerate),
        the centroid of the next polygon, or of the current one when the
        next has no area either.

    Raises:
        ControllerError: the feet and flags do not match in shape.

    One compiled call (:mod:`gaitstudio.geometry.convex_kernels`, the maths of
    :mod:`gaitstudio.geometry.convex`, against which the tests check it): this runs
    on the controller's tick and 120 times per stability preview.
    """
    now = np.asarray(feet_now_xy, np.float64)
    nxt = np.asarray(feet_next_xy, np.float64)
    g_now = np.asarray(grounded_now, np.bool_)
    g_next = np.asarray(grounded_next, np.bool_)
    n = now.shape[0] if now.ndim == 2 else -1
    if (
        n < 0
        or now.shape[1] < 2
        or nxt.shape != now.shape
        or g_now.shape != (n,)
        or g_next.shape != (n,)
    ):
        raise ControllerError(
            f"predictive_target: feet {now.shape} / {nxt.shape} and grounded "
            f"{g_now.shape} / {g_next.shape} do not match"
        )
    if preferred_xy is None:
        px = py = 0.0
    else:
        px, py = (float(v) for v in np.asarray(preferred_xy, np.float64)[:2])
    point, poly_now, poly_next, region = convex_kernels.predictive_target(
        now, g_now, nxt, g_next, preferred_xy is not None, px, py, float(margin_m)
    )
    return BodyTarget(point=point, polygon_now=poly_now, polygon_next=poly_next, region=region)


def _predictive_target_reference(
    feet_now_xy: FloatArray,
    grounded_now: BoolArray,
    feet_next_xy: FloatArray,
    grounded_next: BoolArray,
    preferred_xy: FloatArray | None = None,
    margin_m: float = 0.0,
) -> BodyTarget:
    """:func:`predictive_target` composed from :mod:`gaitstudio.geometry.convex` (the
    readable pure-Python geometry, ~10 times slower): the reference the
    tests hold the compiled target to, and the baseline of
    ``benchmarks/bench_body.py``."""
    shift = ground_shift(feet_now_xy, grounded_now, feet_next_xy, grounded_next)
    now = convex.convex_hull(convex.points(feet_now_xy[np.asarray(grounded_now, bool)]))
    nxt = convex.convex_hull(convex.points(feet_next_xy[np.asarray(grounded_next, bool)] - shift))
    region = convex.intersection(now, nxt)
    point: convex.Point = (0.0, 0.0)
    if len(region) >= 3 and convex.area(region) > 1e-8:
        point = convex.centroid(region)
        if preferred_xy is not None:
            x, y = np.asarray(preferred_xy, float).tolist()
            near = convex.nearest_inside(region, (x, y), margin_m)
            point = point if near is None else near
    elif len(nxt) >= 3 and convex.area(nxt) > 0:
        point = convex.centroid(nxt)
    elif len(now) >= 3 and convex.area(now) > 0:
        point = convex.centroid(now)

    def ring(poly: convex.Polygon) -> FloatArray:
        return np.array(poly, float).reshape(-1, 2) if poly else np.zeros((0, 2))

    return BodyTarget(
        point=np.array(point),
        polygon_now=ring(now),
        polygon_next=ring(nxt),
        region=ring(region if len(region) >= 3 else []),
    )


def lookahead_target(
    region: FloatArray,
    feet_after_xy: FloatArray,
    grounded_after: BoolArray,
    shift_xy: FloatArray,
    preferred_xy: FloatArray,
    margin_m: float,
) -> FloatArray | None:
    """The body target one keyframe further (``BodyParams.lookahead``).

    Args:
        region: (H, 2) the intersection of :func:`predictive_target` (ccw).
        feet_after_xy: (N, 2) the feet at the next keyframe, grasp frame [m].
        grounded_after: (N,) the feet that stay down from the next keyframe
            all the way to the one after it.
        shift_xy: (2,) the :func:`ground_shift` of the next keyframe [m].
        preferred_xy: (2,) the point the target is drawn to (the COM) [m].
        margin_m: how far inside the cut region the target must be [m].

    Returns:
        (2,) the point of ``region`` cut by the polygon of the feet
        ``grounded_after`` (shifted into the current frame) and shrunk by
        ``margin_m`` nearest ``preferred_xy``; None when nothing with an
        area is left (a diagonal handover: the polygons only share an edge).
        One compiled call (:func:`gaitstudio.geometry.convex_kernels.lookahead_point`).
    """
    after = np.asarray(feet_after_xy, np.float64)
    mask = np.asarray(grounded_after, np.bool_)
    ring = np.asarray(region, np.float64).reshape(-1, 2)
    if after.ndim != 2 or after.shape[1] < 2 or mask.shape != (after.shape[0],):
        raise ControllerError(f"lookahead_target: feet {after.shape} and flags {mask.shape}")
    sx, sy = (float(v) for v in np.asarray(shift_xy, np.float64)[:2])
    px, py = (float(v) for v in np.asarray(preferred_xy, np.float64)[:2])
    found, x, y = convex_kernels.lookahead_point(
        np.ascontiguousarray(ring), after, mask, sx, sy, px, py, float(margin_m)
    )
    return _vec2(x, y) if found else None


def _lookahead_target_reference(
    region: FloatArray,
    feet_after_xy: FloatArray,
    grounded_after: BoolArray,
    shift_xy: FloatArray,
    preferred_xy: FloatArray,
    margin_m: float,
) -> FloatArray | None:
    """:func:`lookahead_target` composed from :mod:`gaitstudio.geometry.convex`."""
    ring = [(float(x), float(y)) for x, y in np.asarray(region, float).reshape(-1, 2)]
    if len(ring) < 3 or convex.area(ring) <= 1e-8:
        return None
    pts = np.asarray(feet_after_xy, float)[np.asarray(grounded_after, bool), :2]
    after = convex.convex_hull(convex.points(pts - np.asarray(shift_xy, float)[:2]))
    if len(after) < 3 or convex.area(after) <= 0:
        return None
    cut = convex.intersection(ring, after)
    if len(cut) < 3 or convex.area(cut) <= 1e-8:
        return None
    x, y = np.asarray(preferred_xy, float)[:2].tolist()
    near = convex.nearest_inside(cut, (x, y), margin_m)
    return None if near is None else np.array(near)


def pd_step(
    offset_m: FloatArray,
    velocity_mps: FloatArray,
    target_m: FloatArray,
    dt: float,
    params: BodyParams,
    holding: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """One PD step of the body offset toward a target (semi-implicit Euler).

    Args:
        offset_m: (2,) body offset in the grasp frame [m].
        velocity_mps: (2,) its rate [m/s].
        target_m: (2,) desired offset [m]; clipped to ``max_offset_m``.
        dt: time step [s].
        holding: the CPG is held (the speed bound is ``hold_speed_mps``).

    Returns:
        (new offset, new velocity); speed bounded by ``max_speed_mps`` (or
        ``hold_speed_mps``) and
        offset by ``max_offset_m`` (norms).
    """
    ox, oy, vx, vy = pd_kernel(
        float(offset_m[0]), float(offset_m[1]), float(velocity_mps[0]), float(velocity_mps[1]),
        float(target_m[0]), float(target_m[1]), dt,
        params.kp, params.kd, params.max_offset_m,
        params.hold_speed_mps if holding else params.max_speed_mps,
    )  # fmt: skip
    return _vec2(ox, oy), _vec2(vx, vy)


@kernel(f8, f8, f8)
def _clip_norm(x, y, bound):  # type: ignore[no-untyped-def]
    """(x, y) scaled down to the norm ``bound`` if longer."""
    n = math.hypot(x, y)
    if n > bound:
        scale = bound / n
        return x * scale, y * scale
    return x, y


@kernel(f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8)
def pd_kernel(ox, oy, vx, vy, tx, ty, dt, kp, kd, max_offset, max_speed):  # type: ignore[no-untyped-def]
    """:func:`pd_step` on plain floats: (offset x, y [m], velocity x, y [m/s])
    after one step; also called by the compiled tick
    (:mod:`gaitstudio.control.tick_kernel`). On (2,) vectors numpy's per-call cost
    would be most of the work."""
    tx, ty = _clip_norm(tx, ty, max_offset)
    ax, ay = kp * (tx - ox) - kd * vx, kp * (ty - oy) - kd * vy
    vx, vy = _clip_norm(vx + ax * dt, vy + ay * dt, max_speed)
    ox, oy = _clip_norm(ox + vx * dt, oy + vy * dt, max_offset)
    return ox, oy, vx, vy


def lift_xy(offset_xy: FloatArray) -> FloatArray:
    """A planar offset (2,) [m] as a 3D one (3,) with z = 0."""
    return np.array([offset_xy[0], offset_xy[1], 0.0])


def _vec2(x: float, y: float) -> FloatArray:
    """A read-only (2,) array (shared by snapshots without copies)."""
    v = np.array((x, y))
    v.flags.writeable = False
    return v
