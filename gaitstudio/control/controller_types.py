"""What goes into and comes out of the controller: its parameters and its
per-tick snapshot (both frozen; re-exported by :mod:`gaitstudio.control.controller`).

Frames: ``*_in_body`` is the body frame; ``body_offset_m`` /
``body_target_m`` are in the grasp frame (the task-space CPG's frame, the
body at ``body_offset_m`` from its origin). Lengths in metres, phases in
radians, times in seconds.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from gaitstudio.control.body import BodyParams, BodyTarget
from gaitstudio.control.metrics import TransitionStatus
from gaitstudio.control.transition_target import CHOICES as TARGET_CHOICES
from gaitstudio.cpg.generator import CpgParams
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import BoolArray, FloatArray
from gaitstudio.geometry.stability import support_polygon


@dataclass(frozen=True)
class ControllerParams:
    """Controller parameters (defaults are the project's documented choices).

    Attributes:
        cpg: CPG parameters (lambda, alpha, beta, mu, gamma, omega bound...).
        body: body translation parameters.
        leg_search: run the stable-arrangement search (off: every leg always
            updates; used for the ablation).
        search_margin_m: a candidate is stable when the COM is at least this
            far inside the predicted support polygon [m].
        coupling_tol_rad: phase tolerance for "coupled to the gait" [rad].
        replan_after_s: after a transition's CPG part has ended and before
            its legs couple, a leg the search keeps at liftoff this long [s]
            re-plans the way into the gait from the present phases
            (``GaitController._supervise``; 0: never). 1.5 s: pentapod ->
            hind at 5.829 s never coupled, legs 3 and 4 both waiting at
            liftoff while 5 and 6 kept hind's schedule; re-planned it
            couples after 4.6 s. At 1 s a re-plan cut short physics hind ->
            quadruped at 1/6 as it recovered (it then never coupled); at 2 s
            pentapod -> hind's waits, each under 2 s, never re-planned
            (2026-12-25).
        reach_wait_s: a leg whose update would put its foot on the ground
            at a clamped IK target (landing out of reach, or a stance foot
            dragged past it) is kept where it is for up to this long [s]
            while the body comes; then it goes on clamped (0: never waits;
            no leg waits while the margin is within 1 mm of
            ``search_margin_m``, as the body cannot move then).
        transition_target: "auto" (the paper: closest point when the
            destination is stable there, else the closest stable keyframe),
            "closest-point", or "keyframe" (closest keyframe), for live
            transitions; the start-up from standing always takes the
            closest point (the least travel).
        foothold_adaptation: a foot that lands at a clamped IK target (out
            of reach: the body has not come yet) stands where it can reach,
            for the whole stance, fixed on the ground, instead of being
            dragged at full reach until the body catches up: at the
            farthest reachable point on its track toward the target, or,
            where that would leave the COM less far inside than the
            search kept it, where the IK's clamp put it. The shift fades
            over the first part of the next swing (issue 21: out of hind,
            the front legs land while the body still stands back).
        physics_search_margin_m: the search margin [m] on a physics
            backend (:meth:`for_physics`: ``gaitstudio run --physics``,
            certify and tables in physics, the web app in physics mode). The
            static model leaves out the body's rocking and lightly loaded
            feet; with 5 mm, 4 of certify's 180 physics runs had the
            measured COM outside the measured contacts (552 ticks, to
            -4.3 cm); with 2 cm none (2026-12-25).
    """

    cpg: CpgParams = field(default_factory=CpgParams)
    body: BodyParams = field(default_factory=BodyParams)
    leg_search: bool = True
    search_margin_m: float = 0.005
    coupling_tol_rad: float = 0.02
    transition_target: str = "auto"
    reach_wait_s: float = 2.0
    replan_after_s: float = 1.5
    foothold_adaptation: bool = True
    physics_search_margin_m: float = 0.02

    def __post_init__(self) -> None:
        if self.search_margin_m < 0:
            raise ControllerError("ControllerParams.search_margin_m must be >= 0")
        if not self.physics_search_margin_m >= 0:
            raise ControllerError("ControllerParams.physics_search_margin_m must be >= 0")
        if not self.reach_wait_s >= 0:
            raise ControllerError("ControllerParams.reach_wait_s must be >= 0")
        if not self.replan_after_s >= 0:
            raise ControllerError("ControllerParams.replan_after_s must be >= 0")
        if self.coupling_tol_rad <= 0:
            raise ControllerError("ControllerParams.coupling_tol_rad must be > 0")
        if self.transition_target not in TARGET_CHOICES:
            raise ControllerError(
                "ControllerParams.transition_target must be auto, closest-point or keyframe"
            )

    def for_physics(self) -> ControllerParams:
        """These parameters with ``physics_search_margin_m`` as the search
        margin (for a controller that drives the MuJoCo backend)."""
        return dataclasses.replace(self, search_margin_m=self.physics_search_margin_m)

    def with_changes(self, **changes: object) -> ControllerParams:
        """These parameters with ``changes`` (validated again). Keys:
        ControllerParams fields, CpgParams fields (e.g. ``lam``), or
        BodyParams fields prefixed ``body_`` (``body_enabled=False``).

        Raises:
            ControllerError: an unknown key (or the new values' own errors).
        """
        cpg_fields = {f.name for f in dataclasses.fields(CpgParams)}
        body_fields = {f.name for f in dataclasses.fields(BodyParams)}
        own = {f.name for f in dataclasses.fields(ControllerParams)} - {"cpg", "body"}
        cpg_changes, body_changes, own_changes = {}, {}, {}
        for key, value in changes.items():
            if key in own:
                own_changes[key] = value
            elif key in cpg_fields:
                cpg_changes[key] = value
            elif key.startswith("body_") and key[5:] in body_fields:
                body_changes[key[5:]] = value
            else:
                raise ControllerError(f"unknown controller parameter {key!r}")
        return dataclasses.replace(
            self,
            cpg=dataclasses.replace(self.cpg, **cpg_changes),  # type: ignore[arg-type]
            body=dataclasses.replace(self.body, **body_changes),  # type: ignore[arg-type]
            **own_changes,  # type: ignore[arg-type]
        )


@dataclass(frozen=True)
class ControllerSnapshot:
    """The controller's state after one tick. Frames: ``*_in_body`` is the
    body frame; ``body_offset_m`` / ``body_target_m`` are in the grasp frame.
    Polygons are computed on first access (most ticks nobody looks)."""

    time_s: float
    tick: int
    gait_name: str
    destination_name: str | None
    transition: TransitionStatus | None
    phases: FloatArray
    amplitudes: FloatArray
    target_phases: FloatArray
    clock_s: float
    target_keyframe: int
    grounded: BoolArray
    enabled: BoolArray
    arrangements_checked: int
    fallback: bool
    held: bool
    foot_targets_in_body: FloatArray
    joint_targets: FloatArray
    ik_clamped: BoolArray
    body_offset_m: FloatArray
    body_target_m: FloatArray
    com_in_body: FloatArray
    margin_m: float
    step_time_s: float
    _target: BodyTarget | None

    @cached_property
    def support_polygon_in_body(self) -> FloatArray:
        """(H, 2) ccw hull of the grounded feet in the body frame [m]."""
        return support_polygon(self.foot_targets_in_body[self.grounded, :2])

    @cached_property
    def next_polygon_in_body(self) -> FloatArray:
        """(H, 2) predicted polygon at the next keyframe, body frame [m]."""
        if self._target is None:
            return np.zeros((0, 2))
        return self._target.polygon_next - self.body_offset_m

    @cached_property
    def target_region_in_body(self) -> FloatArray:
        """(H, 2) intersection the body moves toward, body frame [m]."""
        if self._target is None:
            return np.zeros((0, 2))
        return self._target.region - self.body_offset_m


__all__ = ["ControllerParams", "ControllerSnapshot"]
