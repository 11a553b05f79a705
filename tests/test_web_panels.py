"""Panel tests against a real headless viser server (port 0) and fake snapshots."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import viser
from hypothesis import given, settings
from hypothesis import strategies as st
from viser._gui_handles import GuiEvent

from gaitstudio.sim.backend import BackendState
from gaitstudio.sim.sim_loop import (
    RequestTransition,
    SetMode,
    SetParams,
    SetPaused,
    SetSpeed,
    SimLoop,
    StepOnce,
)
from gaitstudio.web_panels import InputRefused, choice, finite_in, guarded
from gaitstudio.web_panels.gait import GaitPanel, gait_info_text
from gaitstudio.web_panels.markdown import literal
from gaitstudio.web_panels.scene import Scene
from gaitstudio.web_panels.scene_geometry import (
    GRID_BACKGROUND,
    GRID_CELL_COLOR,
    GRID_SECTION_COLOR,
    body_to_world,
    fan_faces,
    grid_origin,
    ground_grid,
    ground_hull,
    joint_permutation,
    joint_rotations_wxyz,
    outline_segments,
    support_color,
    trail_cloud,
)
from gaitstudio.web_panels.sim import SimPanel, play_label, status_text
from gaitstudio.web_panels.stability import PLOT_FLOOR_M, MarginHistory, StabilityPanel
from gaitstudio.web_panels.transitions import (
    TransitionsPanel,
    default_transition_time_s,
    gait_line,
    parse_target,
    target_options,
)

REPO = Path(__file__).resolve().parents[1]
URDF = REPO / "robots" / "daisy" / "daisy.urdf"
JOINTS = tuple(f"L{i}_{j}" for i in range(1, 7) for j in ("J1_base", "J2_shoulder", "J3_elbow"))


# -- fakes -------------------------------------------------------------------
@dataclass(frozen=True)
class FakeGait:
    name: str
    period_s: float
    num_keyframes: int


@dataclass(frozen=True)
class FakeTransition:
    target_kind: str = "closest-point"
    progress: float = 0.5
    liftoffs: int = 3
    stoppage_pct: float = 1.25
    coupled: bool = False


@dataclass(frozen=True)
class FakeCtrl:
    time_s: float = 1.0
    gait_name: str = "tripod"
    destination_name: str | None = None
    transition: FakeTransition | None = None
    enabled: np.ndarray = field(default_factory=lambda: np.ones(6, dtype=bool))
    arrangements_checked: int = 1
    fallback: bool = False
    held: bool = False
    next_polygon_in_body: np.ndarray = field(
        default_factory=lambda: np.array([[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5]])
    )
    target_region_in_body: np.ndarray = field(
        default_factory=lambda: np.array([[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]])
    )
    margin_m: float = 0.05
    joint_targets: np.ndarray = field(default_factory=lambda: np.zeros((6, 3)))


def _feet() -> np.ndarray:
    xy = [(0.55, 0.55), (0.55, -0.55), (0.0, 0.55), (0.0, -0.55), (-0.55, 0.55), (-0.55, -0.55)]
    return np.array([(x, y, 0.0) for x, y in xy])


def _backend_state(time_s: float = 1.0, x: float = 0.3) -> BackendState:
    return BackendState(
        time_s=time_s,
        base_position_in_world=np.array([x, 0.0, 0.21]),
        base_wxyz_in_world=np.array([1.0, 0.0, 0.0, 0.0]),
        joint_angles=np.zeros((6, 3)),
        feet_in_world=_feet() + np.array([x, 0.0, 0.0]),
        foot_contacts=np.ones(6, dtype=bool),
        foot_forces_n=np.zeros(6),
        com_in_world=np.array([x, 0.0, 0.2]),
        fell=False,
    )


@dataclass(frozen=True)
class FakeSnap:
    tick: int = 1000
    sim_time_s: float = 1.0
    paused: bool = False
    speed: float = 1.0
    mode: str = "kinematic"
    real_time_factor: float = 1.0
    controller: Any = field(default_factory=FakeCtrl)
    backend: Any = field(default_factory=_backend_state)
    error: str | None = None
    control_dt_s: float = 0.001


class FakeClient:
    def __init__(self) -> None:
        self.notes: list[tuple[str, str]] = []

    def add_notification(self, title: str, body: str, **_: Any) -> None:
        self.notes.append((title, body))


GAITS = {
    "tripod": FakeGait("tripod", 1.2, 2),
    "wave": FakeGait("wave", 3.0, 6),
    "tetrapod": FakeGait("tetrapod", 1.5, 3),
}


@pytest.fixture(scope="module")
def server() -> Any:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield srv
    srv.stop()


def _fire(handle: Any, client: Any = None) -> None:
    """Run a handle's callbacks as if a browser client had changed it."""
    for cb in handle._impl.update_cb:
        cb(GuiEvent(client=client, client_id=None if client is None else 1, target=handle))


# -- validation helpers -------------------------------------------------------
def test_finite_in_refuses_nan_inf_bool_and_out_of_range() -> None:
    assert finite_in(2, 0.0, 4.0, "x") == 2.0
    for bad in (float("nan"), float("inf"), True, "1", 4.5, -0.1):
        with pytest.raises(InputRefused):
            finite_in(bad, 0.0, 4.0, "x")


def test_choice_refuses_values_not_offered() -> None:
    assert choice("b", ("a", "b"), "x") == "b"
    with pytest.raises(InputRefused, match="not one of"):
        choice("c", ("a", "b"), "x")


# -- simulation panel ------------------------------------------------------------
def test_sim_panel_play_pause_toggles_and_posts(server: viser.ViserServer) -> None:
    posted: list[Any] = []
    panel = SimPanel(server.gui, posted.append, mode="kinematic")
    _fire(panel.handles.play)
    assert posted == [SetPaused(True)]
    panel.update(FakeSnap(paused=True))
    assert panel.handles.play.label == play_label(True) == "Play"
    _fire(panel.handles.play)
    assert posted[-1] == SetPaused(False)
    _fire(panel.handles.step)
    assert posted[-1] == StepOnce()


def test_sim_panel_speed_and_mode_validated(server: viser.ViserServer) -> None:
    posted: list[Any] = []
    panel = SimPanel(server.gui, posted.append, mode="kinematic", settle_s=0.0)
    panel.handles.speed.value = 2.5
    assert posted[-1] == SetSpeed(2.5)
    client = FakeClient()
    panel.handles.speed._impl.value = float("nan")
    _fire(panel.handles.speed, client)
    assert posted[-1] == SetSpeed(2.5) and client.notes, "NaN speed must be refused"
    assert panel.handles.speed.value == 2.5  # the widget shows the speed the sim runs at
    panel.handles.speed._impl.value = 9.0  # typed into the slider's box
    _fire(panel.handles.speed, client)
    assert "9.0" in client.notes[-1][1] and panel.handles.speed.value == 2.5
    assert posted[-1] == SetSpeed(2.5)
    panel.handles.mode.value = "physics"
    assert posted[-1] == SetMode("physics")
    panel.handles.mode._impl.value = "kinematic"
    _fire(panel.handles.mode, client)  # a user's switch says that it restarts
    assert posted[-1] == SetMode("kinematic") and client.notes[-1][0] == "Simulation restarted"
    n = len(posted)
    panel.handles.mode._impl.value = "warp-drive"
    _fire(panel.handles.mode, client)
    assert len(posted) == n and "warp-drive" in client.notes[-1][1]


def test_typing_a_speed_is_not_undone_between_keys(server: viser.ViserServer) -> None:
    """Typing 0.5 over 2 sends 0 (out of range) then 0.5: the 0 must not be
    put back at once (the box then read 2.5, a browser review). A value
    left refused is put back, with the refusal, once typing has paused."""
    posted: list[Any] = []
    panel = SimPanel(server.gui, posted.append, mode="kinematic", speed=2.0, settle_s=1.0)
    client = FakeClient()
    box = panel.handles.speed
    for value in (0.0, 0.5):
        box._impl.value = value
        _fire(box, client)
    assert posted == [SetSpeed(0.5)] and box.value == 0.5
    time.sleep(1.3)  # past the settle time of the 0
    assert client.notes == [] and box.value == 0.5  # the 0 was moot: nothing shown
    box._impl.value = 0.0
    _fire(box, client)
    assert box.value == 0.0 and client.notes == []  # still typing, perhaps
    deadline = time.monotonic() + 4.0
    while box.value != 0.5 and time.monotonic() < deadline:
        time.sleep(0.02)
    assert box.value == 0.5  # then put back ...
    assert client.notes and "0.0" in client.notes[-1][1]  # ... and said why
    assert posted == [SetSpeed(0.5)]
    box._impl.value = 9.0
    _fire(box, client)
    panel.close()  # the app closes: no put-back after it
    n = len(client.notes)
    time.sleep(1.3)
    assert len(client.notes) == n and box.value == 9.0


class _Box:
    """A handle whose value set runs its callback, as viser's do; putting
    ``slow_value`` takes 0.4 s first (a busy server)."""

    def __init__(self, value: float, slow_value: float) -> None:
        self._value, self._slow = value, slow_value
        self.handler: Any = None

    @property
    def value(self) -> float:
        return self._value

    @value.setter
    def value(self, value: float) -> None:
        self._value = value
        if value == self._slow:
            time.sleep(0.4)
        if self.handler is not None:
            self.handler(SimpleNamespace(client=None, target=self))


def test_a_newer_value_during_a_put_back_is_taken() -> None:
    """The put-back runs on a timer thread. A value the user sends while it
    runs (on viser's threads) must be taken after it, not dropped as if it
    were the put-back's own echo, nor overwritten by the old value."""
    taken: list[float] = []

    def take(event: Any) -> None:
        value = float(event.target.value)
        if not 0.1 <= value <= 4.0:
            raise InputRefused(f"{value} is out of range")
        taken.append(value)

    box = _Box(2.0, slow_value=2.0)
    handler = guarded(take, restore=box, settle_s=0.1)
    box.handler = handler
    box._value = 9.0
    handler(SimpleNamespace(client=None, target=box))  # refused: 2.0 back in 0.1 s
    time.sleep(0.25)  # the put-back of 2.0 is under way (0.4 s)
    newer = threading.Thread(target=lambda: setattr(box, "value", 0.5))
    newer.start()
    newer.join(5.0)
    time.sleep(0.4)
    assert taken == [0.5] and box.value == 0.5


def test_status_text_shows_time_rtf_fell_and_error() -> None:
    trace = "Traceback (most recent call last):\n  File x\nRuntimeError: boom"
    snap = FakeSnap(sim_time_s=12.3456, real_time_factor=0.75, error=trace)
    text = status_text(replace(snap, backend=replace(_backend_state(), fell=True)))
    assert "Sim time: 12.346 s" in text and "0.75x" in text and "FELL" in text
    assert literal("RuntimeError: boom") in text and "Traceback" not in text
    assert "FELL" not in status_text(FakeSnap())
    # a speed the machine does not reach: the status says what was asked
    assert "RTF: 0.75x (asked 1x)" in text
    assert "RTF: 2.34x (asked 4x)" in status_text(FakeSnap(speed=4.0, real_time_factor=2.34))
    assert "asked" not in status_text(FakeSnap(speed=4.0, real_time_factor=3.9))
    assert "asked" not in status_text(FakeSnap(speed=4.0, real_time_factor=0.0, paused=True))
    fast = status_text(FakeSnap(speed=math.inf, real_time_factor=31.0))
    assert "RTF: 31.00x (asked: as fast as possible)" in fast
    assert "mode: kinematic, control 1000 Hz" in fast  # the control rate
    assert "control 200 Hz" in status_text(FakeSnap(control_dt_s=0.005))


# -- gait panel ----------------------------------------------------------------------
def test_gait_panel_lambda_posts_params_and_refuses_nan(server: viser.ViserServer) -> None:
    posted: list[Any] = []
    panel = GaitPanel(server.gui, posted.append, GAITS, lam=2.0, settle_s=0.0)
    panel.handles.lam.value = 3.5
    assert posted == [SetParams({"lam": 3.5})]
    panel.handles.lam._impl.value = float("nan")
    _fire(panel.handles.lam, FakeClient())
    assert len(posted) == 1  # refused, and the put-back posts nothing
    assert panel.handles.lam.value == 3.5
    panel.update(FakeSnap(controller=FakeCtrl(gait_name="wave")))
    assert "wave" in panel.handles.info.content and "3.000 s" in panel.handles.info.content
    assert gait_info_text("stand", FakeGait("stand", 1.0, 1)).endswith(", 1 keyframe")
    assert gait_info_text("wave", FakeGait("wave", 1.0, 6)).endswith(", 6 keyframes")
    # during a transition, and after it until the legs couple (as the Transitions panel)
    assert gait_info_text("wave", None, "tripod") == "Running: **wave** -> **tripod**"
    assert gait_info_text("tripod", None, "tripod") == "Running: **tripod** (coupling)"
    panel.update(FakeSnap(controller=FakeCtrl(gait_name="wave", destination_name="wave")))
    assert "(coupling)" in panel.handles.info.content


# -- transitions panel -------------------------------------------------------------
def test_default_transition_time_is_period_over_keyframes() -> None:
    assert default_transition_time_s(GAITS["wave"]) == pytest.approx(0.5)
    assert default_transition_time_s(GAITS["tripod"]) == pytest.approx(0.6)


def test_parse_target_maps_labels_to_zero_based_keyframes() -> None:
    wave = GAITS["wave"]
    assert target_options(wave)[-1] == "keyframe 6"
    assert parse_target("keyframe 1", wave) == 0
    assert parse_target("keyframe 6", wave) == 5
    assert parse_target("closest point", wave) == "closest-point"
    assert parse_target("auto", wave) == "auto"
    with pytest.raises(InputRefused):
        parse_target("keyframe 7", wave)


def test_gait_line_shows_destination_only_during_a_transition() -> None:
    assert gait_line("tripod", "wave", True) == "Gait: tripod -> wave"
    assert gait_line("tripod", "wave", False) == "Gait: tripod"
    assert gait_line("wave", "wave", True) == "Gait: wave"


def test_transitions_panel_posts_request(server: viser.ViserServer) -> None:
    posted: list[Any] = []
    panel = TransitionsPanel(server.gui, posted.append, GAITS, initial_destination="wave")
    assert panel.handles.duration.value == pytest.approx(0.5)
    panel.handles.destination.value = "tetrapod"
    assert panel.handles.duration.value == pytest.approx(0.5)
    assert panel.handles.target.options[-1] == "keyframe 3"
    panel.handles.target.value = "keyframe 2"
    # Auto time (the default): the controller's own time, which covers the
    # body's way (the box, greyed, shows the paper's advice)
    assert panel.handles.auto_time.value and panel.handles.duration.disabled
    _fire(panel.handles.go)
    assert posted == [RequestTransition(GAITS["tetrapod"], None, 1)]
    panel.handles.auto_time.value = False
    assert not panel.handles.duration.disabled
    panel.handles.duration.value = 0.8
    _fire(panel.handles.go)
    assert posted[1:] == [RequestTransition(GAITS["tetrapod"], 0.8, 1)]


def test_transitions_panel_refuses_bad_input(server: viser.ViserServer) -> None:
    posted: list[Any] = []
    panel = TransitionsPanel(server.gui, posted.append, GAITS)
    client = FakeClient()
    panel.handles.destination._impl.value = "moonwalk"
    _fire(panel.handles.go, client)
    panel.handles.destination._impl.value = "wave"
    panel.handles.auto_time.value = False
    panel.handles.duration._impl.value = float("nan")
    _fire(panel.handles.go, client)
    assert posted == [] and len(client.notes) == 2
    panel.set_gait_names(("tripod", "wave", "new"), {"new": FakeGait("new", 1.0, 4)})
    assert panel.gait_names == ("tripod", "wave", "new")


def test_a_refused_transition_time_is_said_and_put_back(server: viser.ViserServer) -> None:
    panel = TransitionsPanel(server.gui, lambda _c: None, GAITS, settle_s=0.0)
    client = FakeClient()
    panel.handles.duration.value = 0.8  # accepted
    for bad in (0.0, -1.0, 100.0, float("nan")):
        panel.handles.duration._impl.value = bad  # typed into the box
        _fire(panel.handles.duration, client)
        assert panel.handles.duration.value == 0.8, bad
        assert "Transition time" in client.notes[-1][1] and "[0.001, 60]" in client.notes[-1][1]
    assert len(client.notes) == 4
    panel.close()


def test_transitions_status_during_and_after(server: viser.ViserServer) -> None:
    panel = TransitionsPanel(server.gui, lambda _c: None, GAITS)
    during = FakeCtrl(gait_name="tripod", destination_name="wave", transition=FakeTransition())
    panel.update(FakeSnap(controller=during))
    text = panel.handles.status.content
    assert "Gait: tripod -> wave" in text and "Liftoffs: 3" in text and "1.25%" in text
    done = FakeTransition(progress=1.0, coupled=True)
    panel.update(FakeSnap(controller=FakeCtrl(gait_name="wave", transition=done)))
    text = panel.handles.status.content
    assert text.startswith("Gait: wave\n") and "Last transition" in text and "100%" in text
    panel.update(FakeSnap(controller=FakeCtrl(gait_name="tripod")))  # after a reset
    assert panel.handles.status.content == "Gait: tripod"


# -- stability panel ---------------------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0.001, 0.5), min_size=1, max_size=200), st.floats(0.5, 5.0))
def test_margin_history_keeps_only_the_window(steps: list[float], window: float) -> None:
    history = MarginHistory(window)
    times = np.cumsum(steps)
    for t in times:
        history.add(float(t), 0.01)
    kept, _ = history.arrays()
    assert kept[-1] == times[-1]
    assert np.all(kept >= times[-1] - window)
    assert len(kept) == int(np.count_nonzero(times >= times[-1] - window))


def test_margin_history_reset_and_undefined_margin() -> None:
    history = MarginHistory(10.0)
    history.add(5.0, 0.1)
    history.add(6.0, -math.inf)
    _, margins = history.arrays()
    assert margins.tolist() == [0.1, PLOT_FLOOR_M]
    history.add(0.0, 0.2)  # time went back: a reset
    assert len(history) == 1


def test_stability_panel_counts_fallbacks_and_frozen_legs(server: viser.ViserServer) -> None:
    panel = StabilityPanel(server.gui)
    enabled = np.array([True, False, True, True, False, True])
    for k in range(3):
        panel.update(FakeSnap(controller=FakeCtrl(time_s=k, fallback=k > 0, enabled=enabled)))
    assert panel.fallback_frames == 2
    assert "legs frozen by the search: 2" in panel.handles.stats.content
    assert len(panel.handles.plot.data[0]) == 3
    # a CPG hold stops every leg by design: said so, not counted as frozen
    none = np.zeros(6, dtype=bool)
    panel.update(FakeSnap(controller=FakeCtrl(time_s=4, enabled=none, held=True)))
    text = panel.handles.stats.content
    assert "CPG held: the body shifts" in text and "frozen" not in text


# -- scene geometry ------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(st.permutations(list(range(18))))
def test_joint_permutation_reorders_by_name(order: list[int]) -> None:
    urdf_names = [JOINTS[i] for i in order]
    perm = joint_permutation(JOINTS, urdf_names)
    angles = np.arange(18.0)
    assert np.array_equal(angles[perm], np.array(order, dtype=float))


@settings(max_examples=10, deadline=None)
@given(st.lists(st.floats(-1.5, 1.5), min_size=18, max_size=18))
def test_joint_rotations_match_yourdfpy(angles: list[float]) -> None:
    import viser.transforms as vtf
    import yourdfpy

    urdf = _URDF_CACHE.setdefault("u", yourdfpy.URDF.load(str(URDF), build_scene_graph=True))
    urdf.update_cfg(np.array(angles))
    q = dict(zip(urdf.actuated_joint_names, angles, strict=True))
    joints = [urdf.joint_map[name] for name in urdf.actuated_joint_names]
    origins = np.array([vtf.SO3.from_matrix(j.origin[:3, :3]).wxyz for j in joints])
    axes = np.array([j.axis for j in joints])
    ours = joint_rotations_wxyz(origins, axes, np.array([q[j.name] for j in joints]))
    for joint, wxyz in zip(joints, ours, strict=True):
        expected = urdf.get_transform(joint.child, joint.parent)[:3, :3]
        assert np.allclose(vtf.SO3(wxyz).as_matrix(), expected, atol=1e-7), joint.name


_URDF_CACHE: dict[str, Any] = {}


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1),
    st.floats(-3, 3),
)
def test_joint_rotation_is_origin_then_axis(
    rotvec: list[float], axis: list[float], q: float
) -> None:
    import viser.transforms as vtf

    origin = vtf.SO3.exp(np.array(rotvec))
    unit = np.array(axis) / np.linalg.norm(axis)
    ours = joint_rotations_wxyz(origin.wxyz[None], np.array([axis]), np.array([q]))[0]
    expected = origin.as_matrix() @ vtf.SO3.exp(q * unit).as_matrix()
    assert np.allclose(vtf.SO3(ours).as_matrix(), expected, atol=1e-9)


def test_joint_permutation_rejects_unknown_joint() -> None:
    with pytest.raises(Exception, match="L9_J1"):
        joint_permutation(JOINTS, [*JOINTS, "L9_J1"])


def test_body_to_world_rotates_then_translates() -> None:
    yaw90 = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])
    world = body_to_world(np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([2.0, 3.0, 0.2]), yaw90)
    # body +x faces world +y after a +90 deg yaw; body +y faces world -x.
    assert np.allclose(world, [[2.0, 4.0, 0.2], [1.0, 3.0, 0.2]])


def test_ground_hull_drops_interior_and_degenerate() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], dtype=float)
    hull = ground_hull(square)
    assert len(hull) == 4 and not np.any(np.all(hull == 0.5, axis=1))
    assert len(ground_hull(np.array([[0, 0], [1, 1], [2, 2.0]]))) == 0
    assert len(ground_hull(np.array([[0, 0], [1, 1.0]]))) == 0


@settings(max_examples=30, deadline=None)
@given(st.integers(3, 12))
def test_fan_faces_cover_a_regular_polygon(n: int) -> None:
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = np.column_stack([np.cos(angle), np.sin(angle)])
    faces = fan_faces(n)
    a, b, c = pts[faces[:, 0]], pts[faces[:, 1]], pts[faces[:, 2]]
    u, v = b - a, c - a
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
    assert len(faces) == n - 2
    assert area == pytest.approx(0.5 * n * math.sin(2 * math.pi / n))


def test_outline_segments_close_the_polygon() -> None:
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    seg = outline_segments(tri)
    assert np.array_equal(seg[0], [tri[0], tri[1]])
    assert np.array_equal(seg[-1], [tri[2], tri[0]])


def test_trail_cloud_keeps_every_sample_and_fades_the_oldest() -> None:
    hist = np.arange(3 * 2 * 3, dtype=float).reshape(3, 2, 3)  # 3 samples, 2 legs
    points, colors = trail_cloud(hist, color=(90, 90, 90))
    assert points.shape == (6, 3) and colors.shape == (6, 3)
    assert points.dtype == np.float32 and colors.dtype == np.uint8
    assert np.array_equal(points[1], hist[0, 1])  # sample 0, leg 1
    assert np.array_equal(points[4], hist[2, 0])  # sample 2, leg 0
    assert np.array_equal(colors[4], [90, 90, 90])  # newest: the trail colour
    assert np.all(colors[0] > colors[2]) and np.all(colors[2] > colors[4])  # oldest lightest
    assert np.array_equal(colors[0], colors[1])  # one colour per sample
    for empty in (np.zeros((0, 6, 3)), np.asarray([])):  # no samples yet
        empty_points, empty_colors = trail_cloud(empty)
        assert empty_points.shape == (0, 3) and empty_colors.shape == (0, 3)
    with pytest.raises(ValueError, match="trail history"):
        trail_cloud(np.zeros((3, 6, 2)))


def test_ground_grid_lines_sections_and_fade() -> None:
    seg, rgb = ground_grid(half_m=2.0, cell_m=0.5, section_m=1.0, fade_from_m=1.0, pieces=4)
    assert seg.shape == rgb.shape and seg.shape[1:] == (2, 3)
    assert seg.dtype == np.float32 and rgb.dtype == np.uint8
    assert np.all(seg[..., 2] == 0.0)  # on the floor
    assert np.all(np.abs(seg[..., :2]) <= 2.0 + 1e-6)  # inside the square
    d = seg[:, 1, :2] - seg[:, 0, :2]
    assert np.allclose(np.hypot(d[:, 0], d[:, 1]), 1.0)  # 4 m lines in 4 pieces
    assert np.all((d[:, 0] == 0) | (d[:, 1] == 0))  # axis-aligned
    assert len(seg) == 2 * 7 * 4  # 7 lines each way (-1.5, ..., 1.5; the edges are all white)
    offset = np.where(d[:, 0] == 0, seg[:, 0, 0], seg[:, 0, 1])
    assert sorted(set(np.round(offset, 6))) == pytest.approx(np.arange(-1.5, 1.51, 0.5))
    distance = np.hypot(seg[..., 0], seg[..., 1])
    on_section = np.isclose(np.abs(offset) % 1.0, 0.0)[:, None] & np.ones((1, 2), bool)
    # no fade within fade_from: sections (whole metres) darker than cells
    near = distance <= 1.0
    assert np.all(rgb[near & on_section] == GRID_SECTION_COLOR)
    assert np.all(rgb[near & ~on_section] == GRID_CELL_COLOR)
    # then towards the background: white from half_m on, in between lighter
    assert np.all(rgb[distance >= 2.0] == GRID_BACKGROUND)
    mid = np.isclose(distance, 1.5) & ~on_section
    assert mid.any() and np.all((rgb[mid] > GRID_CELL_COLOR) & (rgb[mid] < 255))
    # the default: every line in 2 pieces, its middle vertex at its offset
    seg2, _ = ground_grid()
    assert len(seg2) == 2 * 39 * 2  # 10 m every 0.25 m, without the two edges
    d2 = seg2[:, 1, :2] - seg2[:, 0, :2]
    along = np.where((d2[:, 0] == 0)[:, None], seg2[..., 1], seg2[..., 0])  # (K, 2 ends)
    assert np.allclose(np.sort(np.abs(along), axis=1), [0.0, 5.0])  # middle to one end
    for bad in (
        {"section_m": 4.0},
        {"fade_from_m": 2.0},
        {"pieces": 0},
        {"half_m": 1.1, "cell_m": 0.4},  # the lines would pass the edge
        {"cell_m": 0.3, "section_m": 1.0, "half_m": 3.0},  # sections every 0.9 m
    ):
        with pytest.raises(ValueError, match="ground grid"):
            ground_grid(**{"half_m": 2.0, "cell_m": 0.5, **bad})  # type: ignore[arg-type]


@settings(max_examples=50, deadline=None)
@given(st.floats(-50, 50), st.floats(-50, 50))
def test_grid_origin_snaps_to_the_nearest_section(x: float, y: float) -> None:
    origin = grid_origin(np.array([x, y, 0.3]), section_m=1.0)
    assert origin[2] == 0.0
    assert np.allclose(origin[:2], np.round(origin[:2]))  # whole sections: the pattern is the same
    assert np.all(np.abs(origin[:2] - [x, y]) <= 0.5 + 1e-12)  # the robot stays near the centre


def test_support_color_threshold() -> None:
    assert support_color(0.02) == support_color(0.1) != support_color(0.019)
    assert support_color(-math.inf) == support_color(0.0)


def test_scene_poses_robot_and_marks_frozen_feet(server: viser.ViserServer) -> None:
    scene = Scene(server, URDF, JOINTS, 6)
    enabled = np.array([True, True, False, True, True, True])
    snap = FakeSnap(controller=FakeCtrl(enabled=enabled), backend=_backend_state(x=0.4))
    scene.update(snap)
    assert np.allclose(scene.handles.robot_frame.position, [0.4, 0.0, 0.21])
    assert np.allclose(scene.handles.com.position[:2], [0.4, 0.0])
    assert np.allclose(scene.handles.com_line.position, [0.4, 0.0, 0.0])  # its plumb line
    visible = [s.visible for s in scene.handles.frozen_feet]
    assert visible == [False, False, True, False, False, False]
    assert np.allclose(scene.handles.frozen_feet[2].position, [0.4, 0.55, 0.0])
    # a CPG hold (every leg still while the body shifts) marks no foot
    held = FakeCtrl(enabled=np.zeros(6, dtype=bool), held=True)
    scene.update(FakeSnap(controller=held, backend=_backend_state(time_s=1.1, x=0.4)))
    assert not any(s.visible for s in scene.handles.frozen_feet)
    assert np.allclose(scene.handles.ground.position, 0.0)  # 0.4 m: the nearest section is 0
    scene.update(replace(FakeSnap(controller=held), backend=_backend_state(time_s=1.2, x=2.7)))
    assert np.allclose(scene.handles.ground.position, [3.0, 0.0, 0.0])  # the grid followed


def test_follow_moves_the_world_under_the_camera_not_the_cameras(
    server: viser.ViserServer,
) -> None:
    scene = Scene(server, URDF, JOINTS, 6)
    scene.update(FakeSnap(controller=FakeCtrl(), backend=_backend_state(x=2.4)))
    # following: the world frame shifts the robot over the origin, where the camera looks
    assert np.allclose(scene._world.position, [-2.4, 0.0, 0.0])
    assert np.allclose(scene.handles.robot_frame.position, [2.4, 0.0, 0.21])  # world coords
    scene.handles.follow.value = False
    scene.update(FakeSnap(controller=FakeCtrl(), backend=_backend_state(time_s=1.1, x=3.0)))
    assert np.allclose(scene._world.position, [-2.4, 0.0, 0.0])  # not following: it stays
    scene.handles.follow.value = True
    scene.update(FakeSnap(controller=FakeCtrl(), backend=_backend_state(time_s=1.2, x=3.1)))
    assert np.allclose(scene._world.position, [-3.1, 0.0, 0.0])
    # a reset (the clock goes back) shows the robot at the origin, following or not
    scene.handles.follow.value = False
    scene.update(FakeSnap(controller=FakeCtrl(), backend=_backend_state(time_s=0.1, x=0.2)))
    assert np.allclose(scene._world.position, [-0.2, 0.0, 0.0])


def test_cameras_are_aimed_again_once_when_follow_turns_on_or_after_a_reset(
    server: viser.ViserServer, monkeypatch: pytest.MonkeyPatch
) -> None:
    scene = Scene(server, URDF, JOINTS, 6)
    aims: list[float] = []
    monkeypatch.setattr(scene, "_aim_cameras", lambda look_at: aims.append(1.0))

    def at(t: float, x: float) -> None:
        scene.update(FakeSnap(controller=FakeCtrl(), backend=_backend_state(time_s=t, x=x)))

    at(1.0, 0.5)
    at(1.1, 0.6)
    assert aims == []  # following from the start: nothing to re-aim
    scene.handles.follow.value = False
    at(1.2, 0.7)
    scene.handles.follow.value = True
    at(1.3, 0.8)
    at(1.4, 0.9)
    assert aims == [1.0]  # once, when it was turned on
    at(0.1, 0.0)  # a reset
    at(0.2, 0.1)
    assert aims == [1.0, 1.0]
    # a NaN pose leaves the world frame and the grid where they were
    scene.update(
        FakeSnap(controller=FakeCtrl(), backend=_backend_state(time_s=0.3, x=float("nan")))
    )
    assert np.allclose(scene._world.position, [-0.1, 0.0, 0.0])
    assert np.allclose(scene.handles.ground.position, 0.0)


def test_scene_trail_grows_then_moves_in_place(server: viser.ViserServer) -> None:
    scene = Scene(server, URDF, JOINTS, 6, fps=4.0)  # a 4-sample trail
    handles = []
    for k in range(6):
        state = _backend_state(time_s=1.0 + 0.25 * k, x=0.1 * k)
        scene.update(FakeSnap(controller=FakeCtrl(), backend=state))
        handles.append(scene._nodes["/world/overlay/trails"][0])
    trail: Any = handles[-1]
    assert trail.points.shape == (4 * 6, 3)  # the newest 4 samples of 6 feet
    assert np.allclose(trail.points[-6:], _feet() + [0.5, 0.0, 0.0], atol=1e-6)
    assert handles[3] is handles[4] is handles[5]  # full: updated in place
    assert handles[0] is not handles[3]  # while it grew, re-added


# -- the app, with the real sim loop and a fake controller/backend --------------------
class _FakeController:
    standing_joint_angles = np.zeros((6, 3))

    def __init__(self) -> None:
        self.t = 0.0

    def step(self, dt: float) -> FakeCtrl:
        self.t += dt
        return FakeCtrl(time_s=self.t)

    def set_params(self, **_: Any) -> None:
        pass


class _FakeBackend:
    mode = "kinematic"

    def __init__(self) -> None:
        self.t = 0.0

    def reset(self, _angles: np.ndarray) -> BackendState:
        self.t = 0.0
        return _backend_state(0.0, 0.0)

    def step(self, _targets: np.ndarray, dt: float) -> BackendState:
        self.t += dt
        return _backend_state(self.t, 0.1 * self.t)

    def state(self) -> BackendState:
        return _backend_state(self.t, 0.1 * self.t)


def test_app_renders_and_closes_quickly() -> None:
    from gaitstudio.app import App, RobotView

    sim = SimLoop(_FakeController, lambda _m: _FakeBackend(), "kinematic")  # type: ignore[arg-type,return-value]
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = App(srv, sim, RobotView(URDF, JOINTS, 6, 0.21), GAITS, initial_gait="tripod")
    assert app.url.endswith(str(srv.get_port()))
    app.start()
    try:
        deadline = time.monotonic() + 5.0
        while len(app.frame_times_s) < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(app.frame_times_s) >= 5
        assert app.render_errors == 0
        assert "Sim time" in app.sim_panel.handles.status.content
        assert app.transitions.handles.destination.value == "wave"
    finally:
        start = time.monotonic()
        app.close()
        assert time.monotonic() - start < 3.0
    assert not sim.running


def test_a_failing_panel_does_not_stop_the_others_or_the_scene() -> None:
    from gaitstudio.app import App, RobotView

    sim = SimLoop(_FakeController, lambda _m: _FakeBackend(), "kinematic")  # type: ignore[arg-type,return-value]
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = App(srv, sim, RobotView(URDF, JOINTS, 6, 0.21), GAITS, initial_gait="tripod")

    def broken(_snapshot: Any) -> None:
        raise RuntimeError("broken panel")

    app.stability.update = broken  # type: ignore[method-assign]
    app.start()
    try:
        deadline = time.monotonic() + 5.0
        while app.panel_errors.get("StabilityPanel", 0) < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert app.panel_errors.get("StabilityPanel", 0) >= 5
        assert set(app.panel_errors) == {"StabilityPanel"}
        x = float(app.scene.handles.robot_frame.position[0])
        time.sleep(0.3)
        assert float(app.scene.handles.robot_frame.position[0]) > x  # the scene still moves
        assert "Sim time" in app.sim_panel.handles.status.content  # panels after it too
    finally:
        app.close()


def test_an_edit_holds_the_scene_still_while_the_panels_go_on() -> None:
    from gaitstudio.app import App, RobotView

    sim = SimLoop(_FakeController, lambda _m: _FakeBackend(), "kinematic")  # type: ignore[arg-type,return-value]
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = App(srv, sim, RobotView(URDF, JOINTS, 6, 0.21), GAITS, initial_gait="tripod")
    app.edit_hold_s = app.edit_wait_s = 0.6  # at most 0.6 s, previews or not
    robot = app.scene.handles.robot_frame
    app.start()
    try:
        deadline = time.monotonic() + 5.0
        while len(app.frame_times_s) < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
        app.editor.set_draft(replace(app.editor.draft, name="edited"))  # an edit
        time.sleep(0.1)
        held_x, status = float(robot.position[0]), app.sim_panel.handles.status.content
        skips = app.scene_skips
        time.sleep(0.3)
        assert float(robot.position[0]) == held_x  # the scene holds still
        assert app.scene_skips > skips  # while frames go on
        assert app.sim_panel.handles.status.content != status  # with the panels
        deadline = time.monotonic() + 5.0  # and then moves again
        while float(robot.position[0]) == held_x and time.monotonic() < deadline:
            time.sleep(0.05)
        assert float(robot.position[0]) > held_x
    finally:
        app.close()


def _glb_materials(mesh: Any) -> list[dict[str, Any]]:
    import io
    import json
    import struct

    buffer = io.BytesIO()
    mesh.copy().export(buffer, file_type="glb")  # as ViserUrdf sends it
    data = buffer.getvalue()
    length = struct.unpack("<I", data[12:16])[0]
    return list(json.loads(data[20 : 20 + length]).get("materials", []))


def test_matte_gives_urdf_colours_a_non_metallic_material() -> None:
    import trimesh
    import yourdfpy

    from gaitstudio.web_panels.scene_geometry import matte

    urdf = yourdfpy.URDF.load(str(URDF), load_meshes=True, build_scene_graph=True)
    meshes = list(urdf.scene.geometry.values())
    colors = [tuple(m.visual.main_color) for m in meshes]
    assert _glb_materials(meshes[0]) == []  # glTF's default: fully metallic
    assert matte(meshes) == len(meshes)
    for mesh, rgba in zip(meshes, colors, strict=True):
        (material,) = _glb_materials(mesh)
        pbr = material["pbrMetallicRoughness"]
        assert pbr["metallicFactor"] == 0.0
        assert pbr["baseColorFactor"] == pytest.approx([c / 255 for c in rgba])
    box = trimesh.creation.box()
    box.visual.face_colors[::2] = (255, 0, 0, 255)  # two colours: kept as they are
    assert matte([box, trimesh.creation.box()]) == 1
    assert isinstance(box.visual, trimesh.visual.ColorVisuals)


def test_the_view_legend_names_every_overlay_colour() -> None:
    from gaitstudio.web_panels.scene_geometry import (
        GREEN,
        NEXT_COLOR,
        RED,
        SAFE_MARGIN_M,
        TARGET_COLOR,
        legend_html,
    )

    text = legend_html()
    for rgb in (GREEN, RED, NEXT_COLOR, TARGET_COLOR):
        assert "background:#{:02x}{:02x}{:02x}".format(*rgb) in text
    assert text.count("<li>") == 7 and "`" not in text  # swatches, not hex codes
    assert f"{100 * SAFE_MARGIN_M:g} cm" in text


def test_the_first_destination_offered_walks_on_every_leg(library: dict) -> None:
    """Not hind (first alphabetically; it raises two legs), nor pentapod or
    quadruped (one and two raised legs)."""
    from gaitstudio.app import first_destination

    assert next(iter(library)) == "hind"
    assert first_destination(library, "tripod") == "tetrapod"
    assert first_destination(library, "tetrapod") == "tripod"
    raised_only = {name: library[name] for name in ("tripod", "hind", "pentapod")}
    assert first_destination(raised_only, "tripod") == "hind"  # none walks on every leg
    assert first_destination({"tripod": library["tripod"]}, "tripod") is None
