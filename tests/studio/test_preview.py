"""Editor previews: CPG convergence from seeded random phases."""

from __future__ import annotations

import numpy as np
import pytest

from gaitstudio.cpg.generator import CpgParams
from gaitstudio.studio.preview import (
    ConvergencePreview,
    PreviewError,
    convergence_preview,
    coupling_time,
)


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
