"""Tests of gaitstudio.sim.physics_batch: runs of fast ticks in one compiled
loop leave the controller, its CPG and MuJoCo exactly where the same ticks
one by one do, and stop where Python must take over."""

from __future__ import annotations

import copy
import dataclasses
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from gaitstudio.control.body import BodyParams
from gaitstudio.control.controller import GaitController
from gaitstudio.control.controller_types import ControllerParams
from gaitstudio.gait.model import Gait
from gaitstudio.robot.model import Robot
from gaitstudio.sim import batch_kernel, runner
from gaitstudio.sim.physics import MujocoBackend, PhysicsError, PhysicsParams
from gaitstudio.sim.physics_batch import MAX_TICKS, FastRecord, eligible, fast_ticks
from gaitstudio.sim.runner import RunConfig

DT = 0.001
_FIELDS = ("time_s", "tick", "phases", "amplitudes", "grounded", "enabled",
           "foot_targets_in_body", "joint_targets", "ik_clamped", "body_offset_m",
           "body_target_m", "com_in_body", "margin_m", "held")  # fmt: skip


def _pair(
    robot: Robot,
    gait: Gait,
    reference: bool = False,
    params: PhysicsParams | None = None,
    control: ControllerParams | None = None,
) -> tuple[GaitController, MujocoBackend]:
    """A controller on MuJoCo; ``reference``: one that ticks in Python only
    (not the compiled tick the batch loops)."""
    controller = GaitController(robot, gait, control)
    controller._use_kernel = not reference
    backend = MujocoBackend(robot, params)
    backend.reset(controller.standing_joint_angles)
    return controller, backend


def _tick(controller: GaitController, backend: MujocoBackend, dt: float) -> None:
    controller.observe(backend.step(controller.step(dt).joint_targets, dt))


def _same(fast: GaitController, ref: GaitController, fast_b: MujocoBackend,
          ref_b: MujocoBackend) -> None:  # fmt: skip
    """The two controllers and backends hold the same numbers."""
    a, b = ref.snapshot(), fast.snapshot()
    for field in _FIELDS:
        np.testing.assert_array_equal(getattr(b, field), getattr(a, field), err_msg=field)
    np.testing.assert_array_equal(fast_b.data.qpos, ref_b.data.qpos)
    np.testing.assert_array_equal(fast_b.data.qvel, ref_b.data.qvel)
    assert fast_b.data.time == ref_b.data.time
    assert fast.search_stats == ref.search_stats
    for attr in ("unstable_steps", "min_margin_m", "ik_clamped_count", "held_s"):
        assert getattr(fast, attr) == getattr(ref, attr), attr
    assert fast._cpg.clock_s == ref._cpg.clock_s and fast._cpg.time_s == ref._cpg.time_s
    assert fast_b._next_body_check_s == ref_b._next_body_check_s
    np.testing.assert_array_equal(fast._measured_contacts, ref._measured_contacts)
    np.testing.assert_array_equal(fast._velocity, ref._velocity)
    for row in ("x", "y"):
        np.testing.assert_array_equal(getattr(fast._cpg.state, row), getattr(ref._cpg.state, row))


@pytest.mark.parametrize(
    ("name", "dt", "variant"),
    [("tripod", 0.001, ""), ("hind", 0.001, ""), ("wave", 0.005, ""),
     ("quadruped", 0.001, "toggle"), ("hind", 0.001, "strict"), ("hind", 0.001, "no-search")],
)  # fmt: skip
def test_fast_ticks_leave_everything_as_the_ticks_one_by_one(
    robot: Robot, library: dict[str, Gait], name: str, dt: float, variant: str
) -> None:
    """After every run of fast ticks, the same as the reference after the
    same ticks one by one. ``toggle``: body translation switched off at
    1.2 s, on at 1.6 s and off at 2.0 s, live; ``strict``: a search margin
    of 5 cm, so that a held tick keeps a body move only when it does not
    lower the margin (else the body stops: the other branch); ``no-search``:
    the stable-arrangement search off (every tick updates every leg, whatever
    its margin: below 0, and with fewer than three feet touching, after which
    the loop stops, in hind's walk; there with contacts by force alone:
    counting feet within 1 mm of the floor, hind keeps three)."""
    ticks = round(2.5 / dt)
    toggle = variant == "toggle"
    events = {round(t / dt): t == 1.6 for t in (1.2, 1.6, 2.0)} if toggle else {}
    physics = PhysicsParams(contact_height_m=0.0) if variant == "no-search" else None
    # no-search: drawn to the centre of all feet from the start (not hind's
    # home), so that without the search hind's walk loses its support
    control = ControllerParams(body=BodyParams(home_shift=False)) if physics else None
    ref, ref_b = _pair(robot, library[name], reference=True, params=physics, control=control)
    fast, fast_b = _pair(robot, library[name], params=physics, control=control)
    for c in (ref, fast):
        if variant == "strict":
            c.set_params(search_margin_m=0.05)
        if variant == "no-search":
            c.set_params(leg_search=False)
    stops = []
    record = FastRecord.empty(MAX_TICKS, 6)
    done = batched = 0
    while done < ticks:
        if done in events:
            fast.set_params(body_enabled=events[done])
            ref.set_params(body_enabled=events[done])
        upcoming = [t for t in events if t > done]
        run = fast_ticks(fast, fast_b, dt, min([ticks, *upcoming]) - done, record)
        for _ in range(max(run.ticks, 1)):
            _tick(ref, ref_b, dt)
        if run.ticks:
            assert run.state is not None
            np.testing.assert_array_equal(run.state.foot_contacts, record.contacts[run.ticks - 1])
            batched += run.ticks
            stops.append(np.isfinite(record.margin_m[run.ticks - 1]))
            _same(fast, ref, fast_b, ref_b)
        else:
            _tick(fast, fast_b, dt)
        done += max(run.ticks, 1)
    assert batched > ticks // 4  # the batches ran (after the start-up, between retargets)
    if variant == "no-search":
        assert ref.unstable_steps > 0  # margins below 0, counted in the batches too
        assert stops.count(False) >= 5  # batches that ended with < 3 contacts
    _same(fast, ref, fast_b, ref_b)
    for _ in range(50):  # and the run goes on the same from there
        _tick(ref, ref_b, dt)
        _tick(fast, fast_b, dt)
    np.testing.assert_array_equal(fast_b.data.qpos, ref_b.data.qpos)


@pytest.mark.parametrize(
    ("source", "dest", "search", "at_s"),
    [("tripod", "wave", True, 1.5), ("quadruped", "hind", True, 1.5),
     ("hind", "tripod", False, 1.5), ("wave", "tripod", True, 9.0)],
)  # fmt: skip
def test_a_batched_physics_run_reports_what_the_ticks_one_by_one_do(
    robot: Robot, library: dict[str, Gait], monkeypatch: pytest.MonkeyPatch, source: str,
    dest: str, search: bool, at_s: float,
) -> None:  # fmt: skip
    """`run --physics`, with a live transition and its early stop: the same
    JSON and trace with and without the compiled batches (but step times).
    (Quadruped and hind hold the CPG for the body in half their ticks; one
    run without the search; one whose request comes after its end.)"""
    config = RunConfig(
        gait=source, to=dest, at_s=at_s, duration_s=4.0, physics=True,
        stop_after_coupled_s=0.3, leg_search=search,
    )  # fmt: skip
    gaits = (library[source], library[dest])
    calls: tuple[list[float], list[float]] = ([], [])
    fast = runner.run(config, robot, gaits, progress=calls[0].append)
    import gaitstudio.sim.physics_batch as physics_batch

    monkeypatch.setattr(
        physics_batch, "fast_ticks",
        lambda *a: physics_batch.FastRun(0, batch_kernel.STOP_PYTHON, None),
    )  # fmt: skip
    slow = runner.run(config, robot, gaits, progress=calls[1].append)
    assert calls[0] == calls[1] and len(calls[1]) > 10  # the same progress reports
    # batched (hind -> tripod: 15 % of its ticks; 23 % before foothold
    # adaptation, whose shifts fade tick by tick in Python after coupling)
    assert np.isnan(fast.trace.step_time_s).mean() > 0.1
    assert not np.isnan(slow.trace.step_time_s).any()
    batched = np.isnan(fast.trace.step_time_s)
    for field in dataclasses.fields(fast.trace):
        if field.name != "step_time_s":
            got, want = getattr(fast.trace, field.name), getattr(slow.trace, field.name)
            if field.name in ("theta", "clock_s"):  # not kept by the compiled loop
                assert np.array_equal(np.isnan(got).reshape(len(batched), -1).any(axis=1), batched)
                got = np.where(np.isnan(got), want, got)
            np.testing.assert_array_equal(got, want, err_msg=field.name)
    a, b = fast.as_json_dict(), slow.as_json_dict()
    times = a.pop("step_time_us"), b.pop("step_time_us")
    assert a == b
    for t in times:  # of the ticks the Python controller ran
        assert 0 < t["median"] <= t["p99"] <= t["max"] < 1e6  # type: ignore[index]
    ticks = len(fast.trace.time_s)
    assert times[1]["ticks_timed"] == ticks > times[0]["ticks_timed"]  # type: ignore[index]
    if at_s < config.duration_s:
        assert slow.transition is not None and slow.transition.coupled
    else:
        assert len(fast.trace.time_s) == round(config.duration_s / config.dt_s)


def test_no_batch_during_a_transition_a_hold_or_without_physics(
    robot: Robot, library: dict[str, Gait]
) -> None:
    controller, backend = _pair(robot, library["tripod"])
    record = FastRecord.empty(MAX_TICKS, 6)
    assert not eligible(controller, backend)  # the start-up transition
    assert fast_ticks(controller, backend, DT, 10, record).ticks == 0
    while not eligible(controller, backend):
        _tick(controller, backend, DT)
    assert fast_ticks(controller, backend, DT, 10, record).ticks >= 1
    controller.request_transition(library["wave"])
    assert fast_ticks(controller, backend, DT, 10, record).ticks == 0
    assert not eligible(controller, runner.make_backend(robot, physics=False))
    controller._planner._holding = True
    assert not eligible(controller, backend)


@pytest.mark.parametrize("how", ["height", "tilt", "body"])
def test_a_fall_stops_the_batch_and_the_backend_latches_it(
    robot: Robot, library: dict[str, Gait], how: str
) -> None:
    """The batch stops after the tick whose state may be a fall (``height``:
    the base below the fall height; ``tilt``: tilted past the fall tilt;
    ``body``: the periodic body check finds a geom on the floor, here the
    feet, checked as if they were the body's), and MujocoBackend.state,
    which then judges it, latches the fall."""
    controller, backend = _pair(robot, library["tripod"])
    while not eligible(controller, backend):
        _tick(controller, backend, DT)
    if how == "height":
        backend.params = dataclasses.replace(backend.params, fall_height_m=10.0)  # below it now
    elif how == "tilt":
        backend._cos_fall_tilt = 1.5  # every attitude is past it
    else:
        ids = backend.foot_geoms
        m = backend.model
        backend._check_geoms, backend._check_kinds = ids, m.geom_type[ids].astype(np.int64)
        backend._check_sizes, backend._check_rbound = np.array(m.geom_size[ids]), m.geom_rbound[ids]
    run = fast_ticks(controller, backend, DT, 30, FastRecord.empty(MAX_TICKS, 6))
    assert run.stop == batch_kernel.STOP_MEASURE and 1 <= run.ticks <= 6  # checked every 5 ms
    assert run.state is not None and run.state.fell
    assert fast_ticks(controller, backend, DT, 30, FastRecord.empty(MAX_TICKS, 6)).ticks == 0


def test_the_cached_loop_finds_mj_step_in_a_new_process(tmp_path: Path) -> None:
    """The compiled loop is cached on disk, and MuJoCo loads at another
    address in every process (ASLR): the C function's address must come in
    with each call, not from the cache. A fresh interpreter (loading the
    cached loop) walks the same with batches as one by one."""
    script = tmp_path / "walk.py"
    script.write_text(
        textwrap.dedent(f"""
        import sys
        import numpy as np
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_physics_batch import _pair, _tick
        from gaitstudio.gait.files import resolve_gait
        from gaitstudio.sim.physics_batch import MAX_TICKS, FastRecord, fast_ticks
        from gaitstudio.robot.model import Robot, load_robot_spec
        robot = Robot(load_robot_spec("daisy"))
        gait = resolve_gait("tripod", robot.leg_names)
        (a, ab), (b, bb) = _pair(robot, gait, True), _pair(robot, gait)
        record, done, batched = FastRecord.empty(MAX_TICKS, 6), 0, 0
        while done < 1200:
            run = fast_ticks(b, bb, 0.001, 1200 - done, record)
            if not run.ticks:
                _tick(b, bb, 0.001)
            done, batched = done + max(run.ticks, 1), batched + run.ticks
        for _ in range(1200):
            _tick(a, ab, 0.001)
        assert batched > 300 and np.array_equal(ab.data.qpos, bb.data.qpos)
        print("same")
    """)
    )
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 0 and out.stdout.strip() == "same", out.stderr[-2000:]


def test_switching_the_body_off_clears_its_target_in_a_batch_too(
    robot: Robot, library: dict[str, Gait]
) -> None:
    """Off, the planner drops the body target every tick; a batch does it
    once before its ticks. (At a tick the batch can run, with the body away
    from the centre.)"""
    ref, ref_b = _pair(robot, library["quadruped"], reference=True)
    for _ in range(4000):
        _tick(ref, ref_b, DT)
        if ref.time_s > 1.0 and eligible(ref, ref_b) and np.any(ref._planner.target):
            # a copy tries it: the first tick with the body off may need the
            # search (the Python controller), then the batch runs no tick
            fast, fast_b = copy.deepcopy((ref, ref_b))
            fast.set_params(body_enabled=False)
            run = fast_ticks(fast, fast_b, DT, 5, FastRecord.empty(MAX_TICKS, 6))
            if run.ticks >= 1:
                break
    else:
        pytest.fail("no tick with the body away from the centre that a batch could run")
    ref.set_params(body_enabled=False)
    for _ in range(run.ticks):
        _tick(ref, ref_b, DT)
    np.testing.assert_array_equal(ref.snapshot().body_target_m, [0.0, 0.0])
    _same(fast, ref, fast_b, ref_b)


def test_a_held_tick_whose_body_move_hurts_stops_the_body_in_a_batch_too(
    robot: Robot, library: dict[str, Gait]
) -> None:
    """While the CPG is held, a PD step that lowers the margin (below the
    search margin) is undone and the body stops. Rare in the library's
    walks; forced here by sending the body, at rest, toward a target 1 m
    toward the nearest edge of the support (so the COM heads out of it)
    with a search margin no stance reaches."""
    ref, ref_b = _pair(robot, library["hind"], reference=True)
    fast, fast_b = _pair(robot, library["hind"])
    for _ in range(4000):
        _tick(ref, ref_b, DT)
        _tick(fast, fast_b, DT)
        held = fast._planner.holding
        # (and not about to end for a COM already safe at the next keyframe)
        if fast.time_s > 1.0 and eligible(fast, fast_b) and held and not _safe(fast):
            break
    else:
        pytest.fail("no held tick a batch could run")
    toward_edge = _toward_nearest_edge(fast.snapshot())
    for c in (ref, fast):  # out of the support from rest, and any lower margin is too low
        c._planner._target = c._offset + toward_edge
        c._planner._target.flags.writeable = False
        c._velocity = np.zeros(2)
        c.set_params(search_margin_m=1.0)
    offset = ref._offset.copy()
    run = fast_ticks(fast, fast_b, DT, 3, FastRecord.empty(MAX_TICKS, 6))
    assert run.ticks >= 1 and run.state is not None
    for _ in range(run.ticks):
        _tick(ref, ref_b, DT)
    _same(fast, ref, fast_b, ref_b)
    np.testing.assert_array_equal(fast._velocity, ref._velocity)
    assert np.array_equal(ref._offset, offset) and not np.any(ref._velocity)  # it stopped


def _safe(controller: GaitController) -> bool:
    """The hold rule's "COM safe at the next keyframe" flag."""
    return bool(controller._planner.hold_rule(controller.params.body)[4])


def _toward_nearest_edge(snap: object) -> np.ndarray:
    """(2,) unit vector from the COM to the nearest point of the edges of
    the support polygon (body frame): moving the body that way lowers the
    margin."""
    poly = np.asarray(snap.support_polygon_in_body)  # type: ignore[attr-defined]
    com = np.asarray(snap.com_in_body)[:2]  # type: ignore[attr-defined]
    best, nearest = np.inf, com
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        t = np.clip((com - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        q = a + t * (b - a)
        if np.linalg.norm(q - com) < best:
            best, nearest = float(np.linalg.norm(q - com)), q
    assert 0.0 < best < np.inf
    return (nearest - com) / best


def test_a_record_of_the_wrong_size_is_refused(robot: Robot, library: dict[str, Gait]) -> None:
    controller, backend = _pair(robot, library["tripod"])
    bad = FastRecord.empty(MAX_TICKS, 6)._replace(contacts=np.zeros((MAX_TICKS, 4), bool))
    with pytest.raises(PhysicsError, match="contacts"):
        fast_ticks(controller, backend, DT, 10, bad)
    short = FastRecord.empty(MAX_TICKS, 6)._replace(held=np.zeros(3, bool))
    with pytest.raises(PhysicsError, match="rows"):
        fast_ticks(controller, backend, DT, 10, short)
