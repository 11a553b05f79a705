"""Editor previews: CPG convergence, stability over a cycle, footfall."""

from __future__ import annotations

import time

import numpy as np
import pytest

from gaitstudio.cpg import CpgParams
from gaitstudio.gait import load_library
from gaitstudio.preview import (
    ConvergencePreview,
    Footfall,
    PreviewError,
    StabilityPreview,
    convergence_preview,
    coupling_time,
    footfall_data,
    footfall_from_trace,
    stability_preview,
)
from gaitstudio.robot import Robot, load_robot_spec


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot(load_robot_spec("daisy"))


@pytest.fixture(scope="module")
def library() -> dict:
    return load_library()


def test_tripod_converges_from_three_seeds(library: dict) -> None:
    gait = library["tripod"]
    preview = convergence_preview(gait)
    assert isinstance(preview, ConvergencePreview)
    s, t, n = preview.phases.shape
    assert (s, n) == (3, 6) and t == preview.time_s.size
    assert preview.max_error_rad.shape == (3, t)
    assert preview.time_s[-1] == pytest.approx(3 * gait.period_s)
    for ct in preview.coupling_time_s:
        assert ct is not None and ct < 2 * gait.period_s
    # keyframe targets: 2 per cycle over 3 cycles, plus the end of the run
    assert preview.target_times_s.tolist() == pytest.approx([0, 0.6, 1.2, 1.8, 2.4, 3.0, 3.6])
    assert np.array_equal(preview.target_phases[1], gait.keyframes[1])
    # the coupled CPG meets the gait's nominal phases at the keyframes
    j = int(np.argmin(np.abs(preview.time_s - 2.4)))
    assert np.allclose(preview.phases[0, j], gait.keyframes[0], atol=0.02) or np.allclose(
        np.cos(preview.phases[0, j] - gait.keyframes[0]), 1.0, atol=1e-3
    )
    assert not preview.phases.flags.writeable


def test_coupling_time_agrees_with_1ms_run(library: dict) -> None:
    gait = library["tripod"]
    coarse = convergence_preview(gait, dt_s=0.005, max_steps_per_cycle=240)
    fine = convergence_preview(gait, dt_s=0.001, max_steps_per_cycle=10**6)
    assert coarse.dt_s == pytest.approx(0.005)
    for a, b in zip(coarse.coupling_time_s, fine.coupling_time_s, strict=True):
        assert a is not None and b is not None
        assert abs(a - b) <= coarse.dt_s + 1e-9
    # the default (capped, 8 ms) step: within a few coarse steps
    default = convergence_preview(gait)
    for a, b in zip(default.coupling_time_s, fine.coupling_time_s, strict=True):
        assert a is not None and b is not None
        assert abs(a - b) <= 5 * default.dt_s


def test_feedforward_off_couples_later_or_never(library: dict) -> None:
    gait = library["tetrapod"]
    good = convergence_preview(gait)
    bad = convergence_preview(gait, CpgParams(feedforward=False))
    for g, b in zip(good.coupling_time_s, bad.coupling_time_s, strict=True):
        assert g is not None
        assert b is None or b > g


def test_coupling_time_helper() -> None:
    t = np.arange(5.0)
    assert coupling_time(t, np.array([1, 1, 0, 0, 0.0]), 0.5) == 2.0
    assert coupling_time(t, np.zeros(5), 0.5) == 0.0
    assert coupling_time(t, np.array([0, 0, 0, 0, 1.0]), 0.5) is None
    assert coupling_time(t, np.array([0, 1, 0, 1, 0.0]), 0.5) == 4.0


def test_convergence_bad_arguments(library: dict) -> None:
    gait = library["tripod"]
    with pytest.raises(PreviewError):
        convergence_preview(gait, cycles=0)
    with pytest.raises(PreviewError):
        convergence_preview(gait, dt_s=float("nan"))
    with pytest.raises(PreviewError):
        convergence_preview(gait, seeds=())


def test_tripod_stability_preview(robot: Robot, library: dict) -> None:
    preview = stability_preview(robot, library["tripod"])
    assert isinstance(preview, StabilityPreview)
    assert preview.fraction.shape == preview.margin_m.shape == preview.held.shape == (120,)
    assert preview.body_free_margin_m.shape == (120,)
    assert preview.unstable_intervals == ()
    assert preview.warnings == ()
    assert preview.min_margin_m > 0.0
    assert preview.min_body_free_margin_m > 0.0


def test_quadruped_needs_the_body(robot: Robot, library: dict) -> None:
    preview = stability_preview(robot, library["quadruped"])
    assert preview.min_body_free_margin_m <= 0.005  # the COM sits on an edge
    assert preview.min_margin_m > preview.min_body_free_margin_m
    assert preview.unstable_intervals == ()


def test_hind_body_free_warnings(robot: Robot, library: dict) -> None:
    preview = stability_preview(robot, library["hind"])
    assert preview.body_free_unstable_intervals
    assert preview.min_body_free_margin_m < -0.1
    # the fast model has no leg search: a brief dip just after a liftoff,
    # which the controller removes by delaying the leg, may remain
    assert preview.min_margin_m > -0.01
    assert preview.held.any()


def test_unstable_gait_is_named(robot: Robot, library: dict) -> None:
    from gaitstudio.body import BodyParams
    from gaitstudio.controller import ControllerParams

    params = ControllerParams(body=BodyParams(enabled=False))
    preview = stability_preview(robot, library["hind"], params)
    assert preview.unstable_intervals
    msg = preview.warnings[0]
    assert msg.startswith("unstable from ") and "% of the cycle (keyframe" in msg
    assert "min margin -" in msg


@pytest.mark.parametrize("name", ["tripod", "quadruped"])
def test_fast_method_agrees_with_the_controller(robot: Robot, library: dict, name: str) -> None:
    gait = library[name]
    fast = stability_preview(robot, gait, samples=60)
    slow = stability_preview(robot, gait, samples=60, method="controller", tick_s=0.005)
    assert slow.unstable_intervals == () and fast.unstable_intervals == ()
    assert slow.min_margin_m > 0.0 and fast.min_margin_m > 0.0


def test_stability_bad_arguments(robot: Robot, library: dict) -> None:
    with pytest.raises(PreviewError):
        stability_preview(robot, library["tripod"], samples=2)
    with pytest.raises(PreviewError):
        stability_preview(robot, library["tripod"], method="magic")


def test_footfall_of_tripod(library: dict) -> None:
    gait = library["tripod"]
    ff = footfall_data(gait)
    assert isinstance(ff, Footfall)
    assert ff.duration_s == gait.period_s and ff.legs == gait.legs
    assert ff.duty_factors == pytest.approx((0.5,) * 6, abs=1e-9)
    for leg in ff.intervals_s:
        assert sum(b - a for a, b in leg) == pytest.approx(0.6)


def test_footfall_from_trace() -> None:
    t = np.arange(6) * 0.1
    grounded = np.array(
        [[1, 0], [1, 0], [0, 0], [0, 1], [1, 1], [1, 1]],
        dtype=bool,
    )
    ff = footfall_from_trace(t, grounded, window=(0.1, 0.3), legs=("a", "b"))
    assert ff.legs == ("a", "b")
    assert np.allclose(ff.intervals_s[0], ((0.0, 0.2), (0.4, 0.5)))
    assert np.allclose(ff.intervals_s[1], ((0.3, 0.5),))
    assert ff.window == (0.1, 0.3)
    assert ff.duration_s == pytest.approx(0.5)
    with pytest.raises(PreviewError):
        footfall_from_trace(t, grounded[:3])
    with pytest.raises(PreviewError):
        footfall_from_trace(t[::-1], grounded)
    with pytest.raises(PreviewError):
        footfall_from_trace(t, grounded, window=(0.3, 0.1))


def test_previews_are_fast(robot: Robot, library: dict) -> None:
    """CPU time per call (process time: other jobs share the machine)."""
    gait = library["wave"]
    for call in (
        lambda: convergence_preview(gait),
        lambda: stability_preview(robot, gait),
        lambda: footfall_data(gait),
    ):
        call()
        start = time.process_time()
        call()
        assert time.process_time() - start < 0.3
