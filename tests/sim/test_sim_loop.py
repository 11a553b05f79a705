"""Tests of the simulation thread with a fake controller and a fake backend."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from gaitstudio.sim.backend import Backend, BackendState, FloatArray
from gaitstudio.sim.sim_loop import (
    Call,
    RequestTransition,
    Reset,
    SetMode,
    SetParams,
    SetPaused,
    SetSpeed,
    SimLoop,
    SimSnapshot,
    StepOnce,
)

DT = 0.001
N = 2


@dataclass(frozen=True)
class FakeSnap:
    """What the fake controller returns: its step count in every field."""

    count: int
    joint_targets: FloatArray


class FakeController:
    """Counts steps; records set_params calls; optionally fails at one step."""

    standing_joint_angles = np.zeros((N, 3))

    def __init__(self, log: list[dict[str, Any]], fail_at: int | None = None) -> None:
        self.count = 0
        self.observed = 0
        self.log = log
        self.fail_at = fail_at
        self.requests: list[tuple[int, Any, float | None, Any]] = []

    @property
    def time_s(self) -> float:
        return self.count * DT

    def request_transition(
        self, gait: Any, duration_s: float | None = None, target: Any = None
    ) -> None:
        self.requests.append((self.count, gait, duration_s, target))

    def step(self, dt: float) -> FakeSnap:
        self.count += 1
        if self.fail_at is not None and self.count == self.fail_at:
            raise RuntimeError("boom at tick")
        return FakeSnap(self.count, np.full((N, 3), float(self.count)))

    def snapshot(self) -> FakeSnap:
        return FakeSnap(self.count, np.zeros((N, 3)))

    def observe(self, state: BackendState) -> None:
        self.observed += 1
        assert state.joint_angles[0, 0] == self.count

    def set_params(self, **changes: Any) -> None:
        self.log.append(dict(changes))


class FakeBackend(Backend):
    """Joint angles follow the targets exactly; time advances by dt."""

    def __init__(self, mode: str) -> None:
        self.mode = mode
        self.t = 0.0
        self.q = np.zeros((N, 3))
        self.resets = 0

    def reset(self, joint_angles: FloatArray) -> BackendState:
        self.t = 0.0
        self.q = np.array(joint_angles, dtype=float)
        self.resets += 1
        return self.state()

    def step(self, joint_targets: FloatArray, dt: float) -> BackendState:
        self.t += dt
        self.q = np.array(joint_targets, dtype=float)
        return self.state()

    def state(self) -> BackendState:
        z3 = np.zeros(3)
        return BackendState(
            time_s=self.t,
            base_position_in_world=z3,
            base_wxyz_in_world=np.array([1.0, 0, 0, 0]),
            joint_angles=self.q.copy(),
            feet_in_world=np.zeros((N, 3)),
            foot_contacts=np.ones(N, bool),
            foot_forces_n=np.zeros(N),
            com_in_world=z3,
            fell=False,
        )


class Harness:
    """A loop plus the objects its factories made."""

    def __init__(self, fail_at: int | None = None, **kwargs: Any) -> None:
        self.log: list[dict[str, Any]] = []
        self.controllers: list[FakeController] = []
        self.backend_modes: list[str] = []
        self.fail_at = fail_at

        def make_controller() -> FakeController:
            c = FakeController(self.log, self.fail_at)
            self.controllers.append(c)
            return c

        def make_backend(mode: str) -> FakeBackend:
            self.backend_modes.append(mode)
            return FakeBackend(mode)

        kwargs.setdefault("control_dt_s", DT)
        self.loop = SimLoop(make_controller, make_backend, **kwargs)


@pytest.fixture
def harness() -> Iterator[Harness]:
    h = Harness(speed=math.inf, publish_hz=500.0)
    h.loop.start()
    yield h
    assert h.loop.stop(1.0)


def _wait(loop: SimLoop, pred: Any, timeout_s: float = 3.0) -> SimSnapshot:
    snap = loop.wait_for(pred, timeout_s)
    assert snap is not None, f"timed out; latest = {loop.latest()}"
    return snap


def test_commands_from_several_threads_apply_in_order_per_thread(harness: Harness) -> None:
    loop = harness.loop
    _wait(loop, lambda s: s.tick > 0)
    per_thread = 300

    def poster(k: int) -> None:
        for i in range(per_thread):
            loop.post(SetParams({"thread": k, "seq": i}))

    threads = [threading.Thread(target=poster, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    loop.post(Call(lambda c: c.set_params(done=True)))
    _wait(loop, lambda s: any("done" in e for e in list(harness.log)))
    for k in range(4):
        seqs = [e["seq"] for e in harness.log if e.get("thread") == k]
        assert seqs == list(range(per_thread))
    assert harness.log[-1] == {"done": True}


def test_snapshots_are_never_torn_at_max_speed() -> None:
    h = Harness(speed=math.inf, publish_hz=2000.0)
    seen: list[SimSnapshot] = []
    bad: list[str] = []
    stop = threading.Event()

    def reader() -> None:
        last = None
        while not stop.is_set():
            s = h.loop.latest()
            if s is None or s is last:
                time.sleep(0.0002)  # a real reader polls; a busy spin hogs the GIL
                continue
            last = s
            seen.append(s)
            if s.controller is None:
                continue
            c = s.controller.count
            q = s.backend.joint_angles if s.backend is not None else None
            ok = (
                c == s.tick
                and q is not None
                and np.all(q == c)
                and abs(s.backend.time_s - s.tick * DT) < 1e-6  # type: ignore[union-attr]
                and abs(s.sim_time_s - s.tick * DT) < 1e-12
            )
            if not ok:
                bad.append(repr(s))

    h.loop.start()
    t = threading.Thread(target=reader)
    t.start()
    time.sleep(0.6)
    stop.set()
    t.join()
    assert h.loop.stop(1.0)
    assert not bad, bad[:2]
    ticks = [s.tick for s in seen]
    assert len(seen) > 30
    assert ticks == sorted(ticks) and ticks[-1] > 1000  # really ran fast
    assert seen[-1].real_time_factor > 1.0


def test_exception_in_tick_pauses_reports_and_keeps_thread_alive() -> None:
    h = Harness(fail_at=40, speed=math.inf, publish_hz=500.0)
    h.loop.start()
    try:
        snap = _wait(h.loop, lambda s: s.error is not None)
        assert snap.paused
        assert "boom at tick" in snap.error  # type: ignore[operator]
        assert "Traceback" in snap.error  # type: ignore[operator]
        assert snap.tick == 39  # the failing tick did not count
        time.sleep(0.05)
        assert h.loop.running
        assert h.loop.latest().tick == 39  # type: ignore[union-attr]
        # Reset rebuilds the controller (fresh count) and clears the error.
        h.fail_at = None
        h.loop.post(Reset())
        h.loop.post(SetPaused(False))
        snap = _wait(h.loop, lambda s: s.error is None and s.tick > 100)
        assert len(h.controllers) == 2
        assert not snap.paused
    finally:
        assert h.loop.stop(1.0)


def test_bad_command_reports_error_without_pausing(harness: Harness) -> None:
    loop = harness.loop
    loop.post(SetSpeed(-1.0))
    snap = _wait(loop, lambda s: s.error is not None)
    assert "speed" in snap.error  # type: ignore[operator]
    assert not snap.paused
    t0 = snap.tick
    _wait(loop, lambda s: s.tick > t0 + 100)


@pytest.mark.parametrize("paused", [False, True])
def test_stop_joins_within_a_second(paused: bool) -> None:
    h = Harness(speed=1.0, start_paused=paused)
    h.loop.start()
    _wait(h.loop, lambda s: s.controller is not None or s.paused)
    t0 = time.monotonic()
    assert h.loop.stop(1.0)
    assert time.monotonic() - t0 < 1.0
    assert not h.loop.running


def test_pacing_at_speed_one_follows_wall_time() -> None:
    h = Harness(speed=1.0, publish_hz=100.0)
    h.loop.start()
    try:
        a = _wait(h.loop, lambda s: s.tick > 20)
        time.sleep(0.5)
        b = h.loop.latest()
        assert b is not None
        wall = b.published_wall_time - a.published_wall_time
        sim = b.sim_time_s - a.sim_time_s
        assert 0.8 * wall <= sim <= 1.2 * wall
        assert 0.4 < wall < 0.8
        assert 0.7 < b.real_time_factor < 1.3
        # Half speed: half the sim time per wall time.
        h.loop.post(SetSpeed(0.5))
        a = _wait(h.loop, lambda s: s.speed == 0.5)
        time.sleep(0.4)
        b = h.loop.latest()
        assert b is not None
        ratio = (b.sim_time_s - a.sim_time_s) / (b.published_wall_time - a.published_wall_time)
        assert 0.35 < ratio < 0.65
    finally:
        assert h.loop.stop(1.0)


def test_pause_freezes_and_step_once_advances_exactly(harness: Harness) -> None:
    loop = harness.loop
    _wait(loop, lambda s: s.tick > 50)
    loop.post(SetPaused(True))
    frozen = _wait(loop, lambda s: s.paused)
    time.sleep(0.1)
    later = loop.latest()
    assert later is not None and later.tick == frozen.tick
    assert later.sim_time_s == frozen.sim_time_s == frozen.tick * frozen.control_dt_s
    assert frozen.control_dt_s == DT  # the snapshot says its tick
    assert later.published_wall_time > frozen.published_wall_time  # still publishing
    loop.post(StepOnce(7))
    stepped = _wait(loop, lambda s: s.tick != frozen.tick)
    time.sleep(0.05)
    final = loop.latest()
    assert final is not None
    assert stepped.tick == final.tick == frozen.tick + 7
    assert final.controller.count == frozen.tick + 7
    assert final.paused
    loop.post(StepOnce())
    _wait(loop, lambda s: s.tick == frozen.tick + 8)
    controller = harness.controllers[-1]
    assert controller.observed == controller.count  # observe() ran every tick


def test_reset_while_paused_publishes_the_new_controller_state() -> None:
    h = Harness(speed=math.inf, start_paused=True)
    h.loop.start()
    try:
        snap = _wait(h.loop, lambda s: s.controller is not None)
        assert snap.tick == 0 and snap.controller.count == 0  # before any tick
        h.loop.post(StepOnce())
        h.loop.post(StepOnce())
        _wait(h.loop, lambda s: s.tick == 2)
        h.loop.post(Reset())
        snap = _wait(h.loop, lambda s: s.tick == 0)
        assert snap.paused and snap.controller is not None
        assert snap.controller.count == 0 and len(h.controllers) == 2  # the new one
    finally:
        assert h.loop.stop(1.0)


def test_set_mode_swaps_backend_and_resets(harness: Harness) -> None:
    loop = harness.loop
    _wait(loop, lambda s: s.tick > 100)
    loop.post(SetPaused(True))
    loop.post(SetMode("kinematic"))
    snap = _wait(loop, lambda s: s.mode == "kinematic")
    assert snap.tick == 0 and snap.sim_time_s == 0.0
    assert harness.backend_modes == ["physics", "kinematic"]
    assert len(harness.controllers) == 2
    assert snap.backend is not None and snap.backend.time_s == 0.0


def test_constructor_validates() -> None:
    with pytest.raises(ValueError):
        Harness(mode="flying")
    with pytest.raises(ValueError):
        Harness(speed=0.0)
    with pytest.raises(ValueError):
        Harness(control_dt_s=-0.001)


def test_real_controller_and_backends_run_in_the_loop() -> None:
    """GaitController + MujocoBackend (then the kinematic one) in the thread."""
    from gaitstudio.control.controller import GaitController
    from gaitstudio.gait.files import resolve_gait
    from gaitstudio.robot.model import Robot, load_robot_spec
    from gaitstudio.sim.backend import KinematicBackend
    from gaitstudio.sim.physics import MujocoBackend

    robot = Robot(load_robot_spec("daisy"))
    gait = resolve_gait("tripod", robot.leg_names)

    def make_backend(mode: str) -> Backend:
        return MujocoBackend(robot) if mode == "physics" else KinematicBackend(robot)

    loop = SimLoop(lambda: GaitController(robot, gait), make_backend, speed=math.inf)
    loop.start()
    try:
        snap = _wait(loop, lambda s: s.tick >= 200 or s.error is not None, 20.0)
        assert snap.error is None, snap.error
        assert snap.mode == "physics" and snap.backend is not None
        assert not snap.backend.fell and snap.backend.foot_contacts.sum() >= 3
        assert snap.controller.joint_targets.shape == (robot.num_legs, 3)
        loop.post(SetMode("kinematic"))
        snap = _wait(loop, lambda s: s.mode == "kinematic" and s.tick >= 50, 20.0)
        assert snap.error is None, snap.error
    finally:
        assert loop.stop(1.0)


def test_a_scheduled_transition_fires_at_its_time_and_a_newer_request_replaces_it() -> None:
    h = Harness(speed=math.inf, start_paused=True)
    loop = h.loop
    loop.start()
    try:
        _wait(loop, lambda s: s.controller is not None)
        scheduled = RequestTransition("wave", 0.4, "auto", at_time_s=0.0103)
        loop.post(scheduled)
        snap = _wait(loop, lambda s: s.scheduled is not None)
        assert snap.scheduled == scheduled
        loop.post(StepOnce(20))
        snap = _wait(loop, lambda s: s.tick == 20)
        controller = h.controllers[-1]
        # fired at the top of the first tick at controller time >= 10.3 ms - half a tick
        assert controller.requests == [(10, "wave", 0.4, "auto")]
        assert snap.scheduled is None
        # a newer request, now, replaces one scheduled; so does a reset
        loop.post(RequestTransition("hind", 1.0, "auto", at_time_s=1.0))
        loop.post(RequestTransition("tripod", 0.5, "auto"))
        loop.post(StepOnce(5))
        snap = _wait(loop, lambda s: s.tick == 25)
        assert controller.requests[1:] == [(20, "tripod", 0.5, "auto")]
        assert snap.scheduled is None
        loop.post(RequestTransition("hind", 1.0, "auto", at_time_s=0.03))
        loop.post(Reset())
        loop.post(StepOnce(40))
        snap = _wait(loop, lambda s: s.tick == 40 and s.controller.count == 40)
        assert h.controllers[-1].requests == [] and snap.scheduled is None
        # a time that is not a number is refused, the loop goes on
        loop.post(RequestTransition("hind", 1.0, "auto", at_time_s=math.nan))
        snap = _wait(loop, lambda s: s.error is not None)
        assert "at_time_s" in snap.error and snap.scheduled is None
    finally:
        assert loop.stop(1.0)
