"""Tests of the gait synthesis for failed legs (synthesis.py)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaitstudio.gait.files import builtin_gaits_dir, load_library
from gaitstudio.gait.phase import forward_phase_distance
from gaitstudio.robot.model import Robot, load_robot_spec
from gaitstudio.sim.runner import RunConfig, run
from gaitstudio.studio.synthesis import (
    RAISED_PHASE,
    SynthesisError,
    SynthesisParams,
    _check_run,
    _entry_failure,
    synthesize,
    wave_keyframes,
)


def test_the_wave_family_gives_the_librarys_wave_and_pentapod() -> None:
    lib = load_library(builtin_gaits_dir())
    # K_W: swing order 1 -> 4 -> 5 -> 2 -> 3 -> 6 (ERRATA)
    np.testing.assert_allclose(wave_keyframes(6, (0, 3, 4, 1, 2, 5), ()), lib["wave"].keyframes)
    # pentapod: leg 1 raised, 4 -> 5 -> 2 -> 3 -> 6
    np.testing.assert_allclose(
        wave_keyframes(6, (3, 4, 1, 2, 5), (0,)), lib["pentapod"].keyframes, atol=1e-12
    )


@settings(max_examples=60, deadline=None)
@given(st.integers(4, 8).flatmap(lambda n: st.tuples(st.just(n), st.permutations(range(n)))),
       st.data())  # fmt: skip
def test_one_leg_swings_at_a_time_and_every_leg_goes_round_once(
    drawn: tuple[int, list[int]], data: st.DataObject
) -> None:
    n, legs = drawn
    raised_count = data.draw(st.integers(0, n - 2))
    raised, order = tuple(legs[:raised_count]), tuple(legs[raised_count:])
    k = wave_keyframes(n, order, raised)
    m = len(order)
    assert k.shape == (m, n)
    np.testing.assert_allclose(k[:, list(raised)], RAISED_PHASE)
    for row in range(m):
        step = forward_phase_distance(k[row], k[(row + 1) % m])
        swing = order[row]
        assert k[row, swing] == 0.0  # it lifts here ...
        assert step[swing] == pytest.approx(math.pi)  # ... and lands at the next
        stance = [i for i in order if i != swing]
        np.testing.assert_allclose(step[stance], math.pi / (m - 1), atol=1e-12)
        assert np.all(k[row, stance] >= math.pi - 1e-12)  # on the ground all the way
        np.testing.assert_allclose(step[list(raised)], 0.0)
    total = sum(forward_phase_distance(k[r], k[(r + 1) % m]) for r in range(m))
    np.testing.assert_allclose(total[list(order)], 2 * math.pi)


def test_wave_keyframes_refuse_overlapping_legs() -> None:
    with pytest.raises(SynthesisError, match="disjoint"):
        wave_keyframes(6, (0, 1, 2, 3), (3,))
    with pytest.raises(SynthesisError, match="in \\[0, 6\\)"):
        wave_keyframes(6, (0, 1, 2, 7), ())


@settings(max_examples=1, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.sampled_from(["1", "2", "3", "4", "5", "6"]))
def test_any_single_failed_leg_gets_a_stable_gait_faster_than_wave(
    robot: Any, library: Any, leg: str
) -> None:
    result = synthesize(robot, [leg])
    g = result.gait
    i = robot.leg_names.index(leg)
    np.testing.assert_allclose(g.keyframes[:, i], RAISED_PHASE)
    assert g.num_keyframes == 5 and "synthesize" in g.description
    assert result.failed == (leg,) and set(result.order) == set(robot.leg_names) - {leg}
    assert result.min_margin_m >= 0.03 and result.check_margin_m >= 0.03
    assert result.candidates > 24 and result.seconds > 0
    _, _, wave_speed = _check_run(robot, library["wave"], SynthesisParams(), 0.001)
    assert result.speed_mps >= wave_speed
    r = run(RunConfig(gait=g.name, duration_s=3 * g.period_s), robot=robot, gaits=(g, None))
    assert r.unstable_steps == 0 and r.distance_m > 0


def test_a_gait_the_transition_from_tripod_fails_into_is_passed_over(
    robot: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without leg 6, the order 1, 2, 4, 5, 3 at 0.8 s keeps its margin
    walking, but the transition into it from tripod does not couple at
    every moment (certify's rule): the entry check finds that. Synthesis
    passes over a candidate whose entry fails and takes the next, whose
    entry passes. (Until holds ended at a 3 cm margin, 2026-12-25, the same
    order at 1 s failed on a 0.5 s stall and was synthesis's first pick;
    now no candidate for leg 6 fails, so the first one is made to fail.)"""
    from gaitstudio.gait.model import Gait
    from gaitstudio.studio import synthesis

    names = robot.leg_names
    order = tuple(names.index(x) for x in ("1", "2", "4", "5", "3"))
    failing = Gait("without-6", wave_keyframes(6, order, (5,)), 0.8, legs=names)
    bad, runs = _entry_failure(robot, failing, SynthesisParams())
    assert bad and runs and "not coupled" in bad
    assert _entry_failure(robot, failing, SynthesisParams(entry_from="")) == ("", 0)

    first = synthesize(robot, ["6"])
    assert first.entry_failure == "" and not first.rejected
    checked: list[Any] = []

    def first_fails(robot: Any, gait: Any, p: SynthesisParams) -> tuple[str, int]:
        checked.append(gait)
        if np.array_equal(gait.keyframes, first.gait.keyframes):
            return bad, runs
        return _entry_failure(robot, gait, p)

    monkeypatch.setattr(synthesis, "_entry_failure", first_fails)
    result = synthesize(robot, ["6"])
    assert len(checked) >= 2 and result.gait.keyframes.shape == first.gait.keyframes.shape
    assert not np.array_equal(result.gait.keyframes, first.gait.keyframes)
    assert any("fails certify's rule" in why and "not coupled" in why for why in result.rejected)
    ok, ran = _entry_failure(robot, result.gait, SynthesisParams())
    assert ok == "" and ran == 24  # 8 phases x 3 lambdas, all passed


def test_with_no_transition_passing_the_fastest_walking_gait_is_kept(
    robot: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """When no candidate's transition from tripod passes (Daisy's pairs of
    failed legs), the synthesis still gives the fastest gait that walks,
    and says why its transition does not pass."""
    from gaitstudio.studio import synthesis

    plain = synthesize(robot, ["1"], params=SynthesisParams(entry_from=""))
    assert plain.entry_failure == ""

    def fails(robot: Any, gait: Any, p: SynthesisParams) -> tuple[str, int]:
        return "phase 0.5, lambda 25: stall of 0.6 s", 1

    monkeypatch.setattr(synthesis, "_entry_failure", fails)
    kept = synthesize(robot, ["1"])
    assert kept.gait == plain.gait and kept.order == plain.order
    assert "stall of 0.6 s" in kept.entry_failure and "tripod" in kept.entry_failure
    assert any("fails certify's rule" in why for why in kept.rejected)


def test_refusals_say_why(robot: Any) -> None:
    with pytest.raises(SynthesisError, match="at least 4"):
        synthesize(robot, ["1", "2", "3"])
    # legs 1 and 3 gone: only leg 5 stands on the left, so the COM cannot
    # be kept 3 cm inside while it swings
    with pytest.raises(SynthesisError, match="no swing order of legs 2, 4, 5, 6"):
        synthesize(robot, ["1", "3"])
    with pytest.raises(SynthesisError, match="distinct names"):
        synthesize(robot, ["7"])
    with pytest.raises(SynthesisError, match="distinct names"):
        synthesize(robot, ["2", "2"])
    with pytest.raises(SynthesisError, match="--period"):
        synthesize(robot, ["2"], period_s=-1.0)


def test_a_four_legged_robot_with_a_leg_gone_is_refused(four_legged_robot: Path) -> None:
    quad = Robot(load_robot_spec(four_legged_robot))
    assert quad.num_legs == 4
    with pytest.raises(SynthesisError, match=r"3 working legs.*at least 4"):
        synthesize(quad, ["5"])
